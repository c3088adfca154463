"""The segments of a desired task-space path of the tool tip, y = (x, y, z, O, A, T): what the user writes.

The thesis plans in y (docs/conventions.md): positions of the tool tip C in the task
frame T (m), then the OAT angles of R_TC (rad, :mod:`drake_hfp.math.oat`). A
:class:`TaskTrajectory` is a list of segments played one after the other from
t = 0, starting at the robot's initial pose ``y0``:

* :class:`Hold` — stay at the current pose.
* :class:`Line` — straight line in y (position straight, OAT angles
  interpolated linearly) to a target, quintic time scaling
  s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t_local/duration (rest to rest: zero velocity
  and acceleration at both ends); §5.3–§5.5 moves.
* :class:`ThesisCircle` — the §5.2 circle on a tilted plane with sinusoidal
  OAT angles, analytic derivatives.
* :class:`Analytic` — any callable t_local → (y, ẏ, ÿ).
* :class:`Sampled` — a table of poses, interpolated with a C2 cubic spline.

They are played by :class:`~drake_hfp.trajectories.trajectory.TaskTrajectory`;
:class:`~drake_hfp.systems.sources.trajectory_source.TaskSpaceTrajectorySource` is the
LeafSystem that outputs it.

Segment classes are plain, default-constructible dataclasses (a YAML loader
such as ``pydrake.common.yaml.yaml_load_typed`` builds the default and then
sets the fields), so their parameters are validated when the
:class:`TaskTrajectory` is built, with errors that name the segment.
"""

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from drake_hfp.common.errors import DrakeHfpError

__all__ = [
    "TrajectoryError",
    "Hold",
    "Line",
    "ThesisCircle",
    "Analytic",
    "Sampled",
    "Segment",
    "SEGMENT_TYPES",
    "QUINTIC_PEAK_RATE",
]

#: Peak of ds/dτ of the quintic time scaling, at τ = 1/2: 30/16 = 1.875.
QUINTIC_PEAK_RATE = 1.875


class TrajectoryError(DrakeHfpError, ValueError):
    """A desired trajectory is ill-formed (bad parameters, or a jump in y)."""


@dataclasses.dataclass
class Hold:
    """Stay at the pose where the previous segment ended (zero rates).

    Attributes:
        duration: How long to hold, s, > 0.
    """

    duration: float = math.nan


@dataclasses.dataclass
class Line:
    """Straight line in y from the previous segment's end to ``target``.

    Position moves on a straight line, the OAT angles change linearly (no
    wrapping: write the target angles near the start ones), all along the
    quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t_local/duration, so
    velocity and acceleration are zero at both ends.

    Give exactly one of ``duration`` or the speed limits. From the limits the
    duration is the shortest one whose peak rates, 1.875 · distance /
    duration at τ = 1/2, meet both of them: distance = |Δp| (m) for
    ``max_speed`` and |Δ(O, A, T)| (Euclidean norm, rad) for
    ``max_angular_rate``. A limit may be left out only if that part does not
    move. A line that does not move gets zero duration from the limits (it is
    then skipped).

    Attributes:
        target: End pose (x, y, z, O, A, T) in m and rad, 6 numbers.
        duration: Duration, s, > 0; or None to compute it from the limits.
        max_speed: Peak speed of the tool tip, m/s, > 0.
        max_angular_rate: Peak norm of the OAT-angle rates |(Ȯ, Ȧ, Ṫ)|,
            rad/s, > 0. (The angular velocity is ω = Φ·(Ȯ, Ȧ, Ṫ) and Φ has
            unit columns, so |ω| ≤ √3 times this.)
    """

    target: list[float] = dataclasses.field(default_factory=list)
    duration: float | None = None
    max_speed: float | None = None
    max_angular_rate: float | None = None


@dataclasses.dataclass
class ThesisCircle:
    """The thesis's §5.2 position-control path (t measured from the segment start).

    x = 0.707 R cos ωt + cx,  y = R sin ωt + cy,  z = 0.707 R cos ωt + cz,
    O = A = T = −0.5 sin ωt + 0.5   (the factor 0.707 as printed).

    It starts at (0.707R + cx, cy, 0.707R + cz, 0.5, 0.5, 0.5) already moving
    (ẏ(0) = (0, Rω, 0, −ω/2, −ω/2, −ω/2)): the previous segment must end at
    that pose, and the rates step there, as in the thesis.

    Attributes:
        duration: s, > 0; one turn is 2π/ω (16 s with the default ω).
        radius: R, m, >= 0.
        omega: ω, rad/s.
        center: (cx, cy, cz), m.
    """

    duration: float = 16.0
    radius: float = 0.25
    omega: float = math.pi / 8
    center: list[float] = dataclasses.field(default_factory=lambda: [0.4, 0.3, 0.1])

    def evaluate(self, t_local):
        """The path and its analytic derivatives at segment-local time(s).

        Args:
            t_local: Time(s) since the segment start, s; scalar or 1-D array.

        Returns:
            (y, ẏ, ÿ): each of shape (6,) for a scalar time, (6, n) for n
            times; m, rad and their first/second time derivatives.
        """
        r, w = float(self.radius), float(self.omega)
        cx, cy, cz = (float(v) for v in self.center)
        if isinstance(t_local, (float, int)):  # scalar fast path (1 kHz loop)
            c, s = math.cos(w * t_local), math.sin(w * t_local)
        else:
            wt = w * np.asarray(t_local, dtype=float)
            c, s = np.cos(wt), np.sin(wt)
        k = 0.707 * r
        ang = -0.5 * s + 0.5
        ang_d = -0.5 * w * c
        ang_dd = 0.5 * w * w * s
        y = np.array([k * c + cx, r * s + cy, k * c + cz, ang, ang, ang])
        yd = np.array([-k * w * s, r * w * c, -k * w * s, ang_d, ang_d, ang_d])
        ydd = np.array([-k * w * w * c, -r * w * w * s, -k * w * w * c, ang_dd, ang_dd, ang_dd])
        return y, yd, ydd


@dataclasses.dataclass
class Analytic:
    """Any path given by a function of the segment-local time.

    Attributes:
        duration: s, > 0.
        function: Callable t_local → (y, ẏ, ÿ), each 6 numbers (m, rad and
            their rates, order of y), for t_local in [0, duration]. The
            derivatives are trusted, not checked. The path must start where
            the previous segment ends.
    """

    duration: float = math.nan
    function: Callable[[float], tuple] | None = None


@dataclasses.dataclass
class Sampled:
    """A table of poses interpolated with a C2 cubic spline.

    The spline (Drake's ``CubicWithContinuousSecondDerivatives``) passes
    through every sample with continuous ẏ and ÿ, and is *clamped* with zero
    velocity at the first and last sample, so the segment starts and ends at
    rest; the acceleration at the ends is in general not zero (ÿ steps
    there). It can overshoot between samples.

    Attributes:
        times: Sample times from the segment start, s: times[0] = 0, strictly
            increasing, at least 2. The duration is times[-1].
        values: N rows of (x, y, z, O, A, T), m and rad; row 0 must equal the
            previous segment's end.
    """

    times: list[float] = dataclasses.field(default_factory=list)
    values: list[list[float]] = dataclasses.field(default_factory=list)


Segment = Hold | Line | ThesisCircle | Analytic | Sampled
SEGMENT_TYPES = (Hold, Line, ThesisCircle, Analytic, Sampled)
