"""Desired task-space pose of the tool tip, y = (x, y, z, O, A, T), and its rates.

The thesis plans in y (docs/conventions.md): positions of the tool tip C in the task
frame T (m), then the OAT angles of R_TC (rad, :mod:`drake_hfp.oat`). A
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

:class:`TaskSpaceTrajectorySource` is the LeafSystem that outputs it.

Drake classes used (all give exact derivatives, checked by the tests):

* Line: the path y(s) = y_start + s (target − y_start), s ∈ [0, 1], is a
  ``PiecewisePolynomial.FirstOrderHold``; the time scaling s(t_local) is a
  scalar quintic ``BezierCurve`` with control points [0, 0, 0, 1, 1, 1]
  (its Bernstein form is exactly 10τ³ − 15τ⁴ + 6τ⁵); the two are composed with
  ``PathParameterizedTrajectory`` (chain rule for ẏ and ÿ).
* Sampled: ``PiecewisePolynomial.CubicWithContinuousSecondDerivatives`` with
  zero end velocities (clamped spline) and its ``derivative(1)``,
  ``derivative(2)`` piecewise polynomials.
* Not used: ``CompositeTrajectory`` (the segment look-up is a bisection here,
  so holds before t = 0 and after the end have exactly zero rates, and Python
  segments need no wrapper) and ``FunctionHandleTrajectory`` (its derivatives
  would be one Python callback per order; :class:`Analytic` calls the user's
  function once for y, ẏ and ÿ together).

Segment classes are plain, default-constructible dataclasses (a YAML loader
such as ``pydrake.common.yaml.yaml_load_typed`` builds the default and then
sets the fields), so their parameters are validated when the
:class:`TaskTrajectory` is built, with errors that name the segment.
"""

import bisect
import dataclasses
import math
from typing import Callable, Sequence

import numpy as np
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, TrajectorySource
from pydrake.trajectories import BezierCurve, PathParameterizedTrajectory, PiecewisePolynomial

from drake_hfp.exceptions import DrakeHfpError, OatSingularityError
from drake_hfp.systems.exact_trajectory import Piece, Wave, exact_trajectory, norm_bound, wave_rates

__all__ = [
    "TrajectoryError",
    "Hold",
    "Line",
    "ThesisCircle",
    "Analytic",
    "Sampled",
    "Segment",
    "TaskTrajectory",
    "TaskSpaceTrajectorySource",
    "QUINTIC_PEAK_RATE",
]

#: Peak of ds/dτ of the quintic time scaling, at τ = 1/2: 30/16 = 1.875.
QUINTIC_PEAK_RATE = 1.875

_A_INDEX = 4  # index of the A angle in y = (x, y, z, O, A, T)


class TrajectoryError(DrakeHfpError, ValueError):
    """A desired trajectory is ill-formed (bad parameters, or a jump in y)."""


# --------------------------------------------------------------------------
# Segments (user-facing parameters only)
# --------------------------------------------------------------------------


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
_SEGMENT_TYPES = (Hold, Line, ThesisCircle, Analytic, Sampled)


# --------------------------------------------------------------------------
# Compiled pieces (internal, immutable)
# --------------------------------------------------------------------------


def _frozen(x) -> np.ndarray:
    x = np.array(x, dtype=float)
    x.setflags(write=False)
    return x


_ZERO6 = _frozen(np.zeros(6))


def _quintic(tau: float) -> float:
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))


class _Piece:
    """One segment compiled for evaluation; local time tau ∈ [0, duration]."""

    kind = ""

    def __init__(self, index: int, start: float, duration: float):
        self.index = index
        self.start = start
        self.duration = duration
        self.list_name = "segments"  # the TaskTrajectory's name of its segment list, for messages

    @property
    def label(self) -> str:
        return f"{self.list_name}[{self.index}] ({self.kind})"

    def eval(self, tau: float):
        raise NotImplementedError

    def sample_A(self, taus: np.ndarray) -> np.ndarray:
        """A angle (rad) at local times taus, for the singularity check."""
        raise NotImplementedError

    def exact_pieces(self) -> list[Piece] | None:
        """The segment as pieces of rows [y; ẏ; ÿ] (18) in absolute time, or None when it has no exact form."""
        return None


def _hold_rows(start: float, pose) -> Piece:
    return Piece(start, np.concatenate([np.asarray(pose, dtype=float), np.zeros(12)])[:, None])


class _HoldPiece(_Piece):
    kind = "Hold"

    def __init__(self, index, start, duration, pose):
        super().__init__(index, start, duration)
        self._out = (_frozen(pose), _ZERO6, _ZERO6)

    def eval(self, tau):
        return self._out

    def exact_pieces(self):
        return [_hold_rows(self.start, self._out[0])]


class _LinePiece(_Piece):
    kind = "Line"

    def __init__(self, index, start, duration, y_start, target):
        super().__init__(index, start, duration)
        self.y_start = np.array(y_start, dtype=float)
        self.target = np.array(target, dtype=float)
        path = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.column_stack([self.y_start, self.target]))
        time_scaling = BezierCurve(0.0, duration, np.array([[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]]))
        self._traj = PathParameterizedTrajectory(path, time_scaling)

    def eval(self, tau):
        traj = self._traj
        return (traj.value(tau).reshape(6), traj.EvalDerivative(tau, 1).reshape(6),
                traj.EvalDerivative(tau, 2).reshape(6))

    def exact_pieces(self):
        """y = y_start + (10 u³ − 15 u⁴ + 6 u⁵) Δ, u = τ / duration, as a quintic in τ; its derivatives."""
        d = self.target - self.y_start
        T = self.duration
        c3, c4, c5 = 10.0 * d / T**3, -15.0 * d / T**4, 6.0 * d / T**5
        z = np.zeros(6)
        rows = np.vstack([np.column_stack([self.y_start, z, z, c3, c4, c5]),
                          np.column_stack([z, z, 3 * c3, 4 * c4, 5 * c5, z]),
                          np.column_stack([z, 6 * c3, 12 * c4, 20 * c5, z, z])])
        return [Piece(self.start, rows)]


class _AnalyticPiece(_Piece):
    def __init__(self, index, start, duration, kind, function, vectorized=False, circle=None):
        super().__init__(index, start, duration)
        self.kind = kind
        self._function = function
        self._vectorized = vectorized
        self._circle = circle  # a ThesisCircle: it has an exact form

    def exact_pieces(self):
        """The §5.2 circle: constants plus K e^{A_ω τ} [1, 0] = K [cos ωτ, −sin ωτ] (None for Analytic)."""
        c = self._circle
        if c is None:
            return None
        r, w = float(c.radius), float(c.omega)
        k = 0.707 * r
        K = np.array([[k, 0.0], [0.0, -r], [k, 0.0], [0.0, 0.5], [0.0, 0.5], [0.0, 0.5]])
        constants = np.concatenate([np.asarray(c.center, dtype=float), [0.5, 0.5, 0.5], np.zeros(12)])
        K_rows = np.vstack([K, wave_rates(K, w, 1), wave_rates(K, w, 2)])
        return [Piece(self.start, constants[:, None], (Wave(w, K_rows, np.array([1.0, 0.0])),))]

    def eval(self, tau):
        y, yd, ydd = self._function(tau)
        return (np.asarray(y, dtype=float).reshape(6), np.asarray(yd, dtype=float).reshape(6),
                np.asarray(ydd, dtype=float).reshape(6))

    def sample_A(self, taus):
        if self._vectorized:
            return np.asarray(self._function(taus)[0])[_A_INDEX]
        values = np.empty(len(taus))
        for i, tau in enumerate(taus):
            y = self.eval(float(tau))[0]
            if not np.all(np.isfinite(y)):
                raise TrajectoryError(
                    f"{self.label}: the function returned a non-finite pose {y.tolist()} at "
                    f"t_local = {tau:.6g} s")
            values[i] = y[_A_INDEX]
        return values


class _SampledPiece(_Piece):
    kind = "Sampled"

    def __init__(self, index, start, times, values):
        super().__init__(index, start, float(times[-1]))
        zero = np.zeros((6, 1))
        self._pp = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            list(times), np.asarray(values, dtype=float).T, zero, zero)
        self._pp_d = self._pp.derivative(1)
        self._pp_dd = self._pp.derivative(2)

    def eval(self, tau):
        return self._pp.value(tau).reshape(6), self._pp_d.value(tau).reshape(6), self._pp_dd.value(tau).reshape(6)

    def exact_pieces(self):
        """The spline's own cubic pieces (value, derivative and second derivative rows)."""
        pieces = []
        times = self._pp.get_segment_times()
        for i in range(self._pp.get_number_of_segments()):
            rows = np.zeros((18, 4))
            for block, pp in enumerate((self._pp, self._pp_d, self._pp_dd)):
                matrix = pp.getPolynomialMatrix(i)
                for r in range(6):
                    c = matrix[r, 0].GetCoefficients()
                    rows[6 * block + r, :len(c)] = c
            pieces.append(Piece(self.start + times[i], rows))
        return pieces

    def sample_A(self, taus):
        return self._pp.vector_values(list(taus))[_A_INDEX]


# --------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------


def _positive(label: str, name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{label}: {name} must be a number > 0; got {value!r}") from None
    if math.isnan(v):
        raise TrajectoryError(f"{label}: {name} is not set; give a finite number > 0")
    if not (math.isfinite(v) and v > 0):
        raise TrajectoryError(f"{label}: {name} must be a finite number > 0; got {value!r}")
    return v


def _vector(label: str, name: str, value, size: int) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{label}: {name} must be {size} numbers; got {value!r}") from None
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise TrajectoryError(f"{label}: {name} must be {size} finite numbers; got {value!r}")
    return v


def _fmt(y, digits: int = 6) -> str:
    return "[" + ", ".join(f"{v:.{digits}g}" for v in y) + "]"


# --------------------------------------------------------------------------
# TaskTrajectory
# --------------------------------------------------------------------------


class TaskTrajectory:
    """Segments played one after the other from t = 0; pure evaluation object.

    Time convention: segment k occupies [t_k, t_{k+1}) (right-continuous at
    the joints); before t = 0 the trajectory holds ``y0`` and from
    ``end_time`` on it holds the final pose, both with zero rates.

    Checks when built:

    * Every segment starts where the previous one ends (``y0`` for the
      first): Line and Hold do by construction; a ThesisCircle, Analytic or
      Sampled segment whose start pose differs by more than
      ``jump_tolerance`` (position distance in m, largest angle difference in
      rad, no 2π wrapping) raises :class:`TrajectoryError`. Only the pose is
      checked: the rates may step at a joint (a circle starts moving at
      once; a Sampled segment starts with a nonzero acceleration).
    * OAT singularity: |cos A| >= ``singularity_margin`` everywhere — exactly
      for Line (A is monotone along it) and Hold, and on a grid of step
      ``check_step`` (both ends included) for the other kinds. The grid finds
      a crossing of A = ±π/2 as long as |Ȧ| < 2·margin/check_step there
      (20 rad/s with the defaults).

    Args:
        y0: Initial pose of the robot (x, y, z, O, A, T), m and rad.
        segments: Sequence of :class:`Hold`, :class:`Line`,
            :class:`ThesisCircle`, :class:`Analytic`, :class:`Sampled`. Their
            parameters are copied: changing them later has no effect.
        singularity_margin: Smallest allowed |cos A| (1e-2: A stays > 0.57°
            from ±π/2).
        jump_tolerance: Largest allowed jump of the pose at a joint, m / rad.
        check_step: Grid step of the singularity check, s.
        segments_name: What messages call the segment list (``segments[i]``); a
            scenario's is ``trajectory``, its YAML field.
        y0_name: What messages call the initial pose (``start`` in a scenario).

    Raises:
        TrajectoryError: A bad segment parameter or a jump; the message names
            the segment index and kind.
        OatSingularityError: A segment gets too near A = ±π/2; the message
            names the segment, the time and A.
    """

    def __init__(self, y0: Sequence[float], segments: Sequence[Segment], *,
                 singularity_margin: float = 1e-2, jump_tolerance: float = 1e-6, check_step: float = 1e-3,
                 segments_name: str = "segments", y0_name: str = "the initial pose y0"):
        self._segments_name, self._y0_name = segments_name, y0_name
        self._margin = float(singularity_margin)
        self._jump_tolerance = float(jump_tolerance)
        if not 0.0 <= self._margin < 1.0:
            raise TrajectoryError(f"TaskTrajectory: singularity_margin is a bound on |cos A|, in [0, 1); "
                                  f"got {singularity_margin!r}")
        if not self._jump_tolerance >= 0.0:
            raise TrajectoryError(f"TaskTrajectory: jump_tolerance must be >= 0 (m / rad); got {jump_tolerance!r}")
        self._check_step = _positive("TaskTrajectory", "check_step", check_step)
        y0 = _vector("TaskTrajectory", "y0", y0, 6)
        self._check_pose_margin(self._y0_name, 0.0, y0[_A_INDEX])

        pieces: list[_Piece] = []
        boundaries = [0.0]
        y_prev = y0
        for index, segment in enumerate(segments):
            piece = self._compile(index, boundaries[-1], segment, y_prev)
            piece.list_name = self._segments_name
            if not isinstance(segment, (Hold, Line)):  # those start at y_prev by construction
                self._check_jump(piece, y_prev)
            self._check_singularity(piece)
            boundaries.append(piece.start + piece.duration)
            if piece.duration > 0:
                pieces.append(piece)
                y_prev = np.array(piece.eval(piece.duration)[0])
        self._y0 = _frozen(y0)
        self._y_end = _frozen(y_prev)
        self._pieces = pieces
        self._starts = [p.start for p in pieces]
        self._end = boundaries[-1]
        self._segment_times = _frozen(boundaries)
        self._before = (self._y0, _ZERO6, _ZERO6)
        self._after = (self._y_end, _ZERO6, _ZERO6)

    # ----- public API

    @property
    def end_time(self) -> float:
        """Time at which the last segment ends, s (0 without segments)."""
        return self._end

    @property
    def segment_times(self) -> np.ndarray:
        """Segment boundaries, s: shape (n + 1,), [0, t_1, …, end_time]; segment k is [t_k, t_{k+1})."""
        return self._segment_times

    @property
    def y0(self) -> np.ndarray:
        """Initial pose (held before t = 0), shape (6,), m and rad."""
        return self._y0

    @property
    def y_end(self) -> np.ndarray:
        """Final pose (held from end_time on), shape (6,), m and rad."""
        return self._y_end

    def eval(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired pose and its first two time derivatives at time t.

        Args:
            t: Time, s (any real).

        Returns:
            (y, ẏ, ÿ), each shape (6,): (x, y, z, O, A, T) in m, rad; m/s,
            rad/s; m/s², rad/s². Treat them as read-only (held values are
            shared arrays).
        """
        if t < 0.0:
            return self._before
        if t >= self._end:
            return self._after
        piece = self._pieces[bisect.bisect_right(self._starts, t) - 1]
        tau = t - piece.start
        return piece.eval(tau if tau < piece.duration else piece.duration)

    def exact_trajectory(self):
        """The whole trajectory as one Drake trajectory of rows [y; ẏ; ÿ] (18), or None (an Analytic segment).

        A hold of y0 from t = −1 s and of the final pose after the end, so
        that it holds both with zero rates outside [0, end_time]
        (:mod:`drake_hfp.systems.exact_trajectory`).
        """
        pieces = [_hold_rows(-1.0, self._y0)]
        for piece in self._pieces:
            exact = piece.exact_pieces()
            if exact is None:
                return None
            pieces += exact
        pieces.append(_hold_rows(self._end, self._y_end))
        return exact_trajectory(pieces, self._end + 1.0)

    def speed_bound(self) -> float | None:
        """An upper bound of the desired tool-tip speed |ẏ_des[:3]| at any time, m/s (None: an Analytic segment).

        From the exact form of each segment (:func:`~drake_hfp.systems.exact_trajectory.norm_bound`);
        zero outside [0, end_time]. The run's safety monitor uses it to skip position-error checks
        that cannot fail.
        """
        pieces = []
        for piece in self._pieces:
            exact = piece.exact_pieces()
            if exact is None:
                return None
            pieces += exact
        ends = [p.start for p in pieces[1:]] + [self._end]
        return max((norm_bound(p, range(6, 9), range(12, 15), end - p.start) for p, end in zip(pieces, ends)),
                   default=0.0)

    # ----- building

    def _compile(self, index: int, start: float, segment, y_prev: np.ndarray) -> _Piece:
        kind = type(segment).__name__
        label = f"{self._segments_name}[{index}] ({kind})"
        if not isinstance(segment, _SEGMENT_TYPES):
            raise TrajectoryError(
                f"{self._segments_name}[{index}] is a {kind}; expected one of "
                + ", ".join(t.__name__ for t in _SEGMENT_TYPES))

        if isinstance(segment, Hold):
            return _HoldPiece(index, start, _positive(label, "duration (s)", segment.duration), y_prev)

        if isinstance(segment, Line):
            target = _vector(label, "target (x, y, z, O, A, T)", segment.target, 6)
            duration = self._line_duration(label, segment, y_prev, target)
            if duration == 0.0:
                return _HoldPiece(index, start, 0.0, target)
            return _LinePiece(index, start, duration, y_prev, target)

        if isinstance(segment, ThesisCircle):
            duration = _positive(label, "duration (s)", segment.duration)
            circle = ThesisCircle(duration=duration,
                                  radius=self._finite(label, "radius (m)", segment.radius, nonneg=True),
                                  omega=self._finite(label, "omega (rad/s)", segment.omega),
                                  center=_vector(label, "center (m)", segment.center, 3).tolist())
            piece = _AnalyticPiece(index, start, duration, kind, circle.evaluate, vectorized=True, circle=circle)

        elif isinstance(segment, Analytic):
            duration = _positive(label, "duration (s)", segment.duration)
            if not callable(segment.function):
                raise TrajectoryError(f"{label}: function must be a callable t_local -> (y, ydot, yddot); "
                                      f"got {segment.function!r}")
            piece = _AnalyticPiece(index, start, duration, kind, segment.function)
            try:
                out = piece.eval(0.0)
            except (TypeError, ValueError) as e:
                raise TrajectoryError(f"{label}: function(0.0) must return (y, ydot, yddot), each 6 "
                                      f"numbers: {e}") from e
            if not all(np.all(np.isfinite(v)) for v in out):
                raise TrajectoryError(f"{label}: function(0.0) returned non-finite values")

        else:  # Sampled
            times = np.asarray(segment.times, dtype=float)
            values = np.asarray(segment.values, dtype=float)
            if times.ndim != 1 or len(times) < 2 or not np.all(np.isfinite(times)):
                raise TrajectoryError(f"{label}: times must be at least 2 finite numbers; got {segment.times!r}")
            if times[0] != 0.0 or np.any(np.diff(times) <= 0):
                raise TrajectoryError(f"{label}: times are relative to the segment start: times[0] must be 0 "
                                      f"and they must increase strictly; got {times.tolist()}")
            if values.shape != (len(times), 6) or not np.all(np.isfinite(values)):
                raise TrajectoryError(f"{label}: values must be {len(times)} rows (one per time) of 6 finite "
                                      f"numbers (x, y, z, O, A, T); got shape {values.shape}")
            piece = _SampledPiece(index, start, times, values)
        return piece

    @staticmethod
    def _finite(label, name, value, nonneg=False) -> float:
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v) or (nonneg and v < 0):
            raise TrajectoryError(f"{label}: {name} must be a finite number{' >= 0' if nonneg else ''}; "
                                  f"got {value!r}")
        return v

    @staticmethod
    def _line_duration(label, line: Line, y_start, target) -> float:
        limits_given = line.max_speed is not None or line.max_angular_rate is not None
        if line.duration is not None:
            if limits_given:
                raise TrajectoryError(f"{label}: give either duration or max_speed/max_angular_rate, not both")
            return _positive(label, "duration (s)", line.duration)
        if not limits_given:
            raise TrajectoryError(f"{label}: give a duration (s) or max_speed (m/s) and/or "
                                  "max_angular_rate (rad/s)")
        distance = float(np.linalg.norm(target[:3] - y_start[:3]))
        angle = float(np.linalg.norm(target[3:] - y_start[3:]))
        duration = 0.0
        for moved, limit, name, unit in ((distance, line.max_speed, "max_speed", "m"),
                                         (angle, line.max_angular_rate, "max_angular_rate", "rad")):
            if moved == 0.0:
                continue
            if limit is None:
                raise TrajectoryError(f"{label}: the line moves {moved:.6g} {unit} but {name} is not given; "
                                      "give it (or a duration)")
            duration = max(duration, QUINTIC_PEAK_RATE * moved / _positive(label, name, limit))
        return duration

    def _check_jump(self, piece: _Piece, y_prev: np.ndarray) -> None:
        y_start = piece.eval(0.0)[0]
        dp = float(np.linalg.norm(y_start[:3] - y_prev[:3]))
        da = float(np.max(np.abs(y_start[3:] - y_prev[3:])))
        if dp > self._jump_tolerance or da > self._jump_tolerance:
            previous = self._y0_name if piece.index == 0 else f"{self._segments_name}[{piece.index - 1}]"
            raise TrajectoryError(
                f"{piece.label} starts at {_fmt(y_start)}, a jump of {dp:.6g} m in position and "
                f"{da:.6g} rad in angle from where {previous} ends, {_fmt(y_prev)} (tolerance "
                f"{self._jump_tolerance:g}). Insert Line(target={_fmt(y_start, 12)}, duration=...) before "
                f"{self._segments_name}[{piece.index}], or start the segment at the previous end.")

    def _check_pose_margin(self, what: str, t: float, a: float) -> None:
        if abs(math.cos(a)) < self._margin:
            raise OatSingularityError(
                f"{what}: at t = {t:.6g} s the orientation is at A = {a:+.6f} rad (|cos A| = "
                f"{abs(math.cos(a)):.3g} < singularity_margin {self._margin:g}), too near the OAT "
                "singularity A = ±pi/2 where O and T are not separable. Keep A away from ±pi/2: "
                "choose the target's other OAT branch (O + pi, pi - A, T + pi, the same "
                "orientation; drake_hfp.oat.oat_branches), go around through intermediate Lines, "
                "or lower singularity_margin.")

    def _check_singularity(self, piece: _Piece) -> None:
        if piece.duration == 0.0:
            return
        if isinstance(piece, _HoldPiece):
            self._check_pose_margin(piece.label, piece.start, piece.eval(0.0)[0][_A_INDEX])
            return
        if isinstance(piece, _LinePiece):
            a0, a1 = piece.y_start[_A_INDEX], piece.target[_A_INDEX]
            lo, hi = min(a0, a1), max(a0, a1)
            k = math.ceil((lo - math.pi / 2) / math.pi)
            crossing = math.pi / 2 + k * math.pi
            # |cos| has no interior minimum between its zeros: the worst A is a
            # zero of cos inside [lo, hi] if any, else an end point.
            worst = crossing if crossing <= hi else (a0 if abs(math.cos(a0)) <= abs(math.cos(a1)) else a1)
            if abs(math.cos(worst)) >= self._margin:
                return
            sigma = 0.0 if a1 == a0 else (worst - a0) / (a1 - a0)
            lo_tau, hi_tau = 0.0, 1.0  # invert the monotone quintic by bisection
            for _ in range(60):
                mid = 0.5 * (lo_tau + hi_tau)
                lo_tau, hi_tau = (mid, hi_tau) if _quintic(mid) < sigma else (lo_tau, mid)
            self._check_pose_margin(piece.label, piece.start + 0.5 * (lo_tau + hi_tau) * piece.duration, worst)
            return
        n = max(2, math.ceil(piece.duration / self._check_step) + 1)
        taus = np.linspace(0.0, piece.duration, n)
        cos_a = np.abs(np.cos(piece.sample_A(taus)))
        i = int(np.argmin(cos_a))
        if cos_a[i] < self._margin:
            self._check_pose_margin(piece.label, piece.start + taus[i], float(piece.sample_A(taus[i:i + 1])[0]))


# --------------------------------------------------------------------------
# LeafSystem
# --------------------------------------------------------------------------


class TaskSpaceTrajectorySource(Diagram):
    """Outputs the desired task-space pose of ``tool_tip`` and its rates at the context time.

    Output ports (all depend on time only):

    ============  ====  =========================================================
    port          size  content, order (x, y, z, O, A, T)
    ============  ====  =========================================================
    y_des         6     position of C in T (m), OAT angles of R_TC (rad)
    ydot_des      6     ẏ: m/s, rad/s (OAT-angle rates, not ω)
    yddot_des     6     ÿ: m/s², rad/s²
    ============  ====  =========================================================

    Before t = 0 and after the trajectory's end the outputs hold the first /
    last pose with zero rates (:class:`TaskTrajectory`).

    Hold, Line, ThesisCircle and Sampled segments are exact polynomials plus
    sinusoids of time: the trajectory is then one Drake trajectory
    (:meth:`TaskTrajectory.exact_trajectory`) in a C++ ``TrajectorySource``
    whose 18 rows a ``Demultiplexer`` splits into the three ports — no Python
    per step; it equals :meth:`TaskTrajectory.eval` to rounding (≤ 1e-12,
    tested). With an Analytic segment (a Python function) the ports are one
    Python system calling :meth:`TaskTrajectory.eval` (memoised: the three
    ports at one time cost one evaluation).

    Args:
        trajectory: The :class:`TaskTrajectory` to output.
    """

    def __init__(self, trajectory: TaskTrajectory):
        super().__init__()
        if not isinstance(trajectory, TaskTrajectory):
            raise TrajectoryError(
                f"TaskSpaceTrajectorySource needs a TaskTrajectory; got {type(trajectory).__name__}")
        self._trajectory = trajectory
        builder = DiagramBuilder()
        exact = trajectory.exact_trajectory()
        if exact is not None:
            source = builder.AddNamedSystem("trajectory", TrajectorySource(exact))
            split = builder.AddNamedSystem("rates", Demultiplexer([6, 6, 6]))
            builder.Connect(source.get_output_port(), split.get_input_port())
            ports = [split.get_output_port(i) for i in range(3)]
        else:
            leaf = builder.AddNamedSystem("trajectory", _TrajectoryLeaf(trajectory))
            ports = [leaf.get_output_port(i) for i in range(3)]
        self.compiled = exact is not None  # evaluated in C++
        for port, name in zip(ports, ("y_des", "ydot_des", "yddot_des")):
            builder.ExportOutput(port, name)
        builder.BuildInto(self)

    @property
    def trajectory(self) -> TaskTrajectory:
        """The trajectory this source outputs."""
        return self._trajectory


class _TrajectoryLeaf(LeafSystem):
    """The three ports from :meth:`TaskTrajectory.eval` in Python (for trajectories with an Analytic segment).

    The last evaluation (t → y, ẏ, ÿ) is memoised, so the three ports at one
    time cost one trajectory evaluation. This is context-independent and safe:
    the outputs are a pure function of time and the trajectory is immutable.
    """

    def __init__(self, trajectory: TaskTrajectory):
        super().__init__()
        self._trajectory = trajectory
        self._memo = (math.nan, trajectory.eval(0.0))
        ticket = {self.time_ticket()}
        self.DeclareVectorOutputPort(name="y_des", size=6, calc=self._calc_y, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(name="ydot_des", size=6, calc=self._calc_ydot, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(name="yddot_des", size=6, calc=self._calc_yddot, prerequisites_of_calc=ticket)

    def _eval(self, t: float):
        memo = self._memo  # one tuple: read and replaced atomically
        if memo[0] == t:
            return memo[1]
        out = self._trajectory.eval(t)
        self._memo = (t, out)
        return out

    def _calc_y(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[0])

    def _calc_ydot(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[1])

    def _calc_yddot(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[2])
