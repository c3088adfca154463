"""A desired task-space trajectory: segments played one after the other from the robot's initial pose.

:class:`TaskTrajectory` compiles its segments (:mod:`~drake_hfp.trajectories.segments`)
into pieces (:mod:`~drake_hfp.trajectories.pieces`), checks them (jumps
at the joints, the OAT singularity) and evaluates y, ẏ, ÿ at any time; it is
a pure evaluation object (the LeafSystem is
:class:`~drake_hfp.systems.sources.trajectory_source.TaskSpaceTrajectorySource`).
"""

import bisect
import math
from collections.abc import Sequence

import numpy as np

from drake_hfp.common.errors import OatSingularityError
from drake_hfp.trajectories.checks import finite_vector, format_pose, positive_number
from drake_hfp.trajectories.exact import exact_trajectory, norm_bound
from drake_hfp.trajectories.pieces import (
    A_INDEX,
    ZERO6,
    AnalyticPiece,
    HoldPiece,
    LinePiece,
    SampledPiece,
    SegmentPiece,
    frozen,
    hold_rows,
    quintic,
)
from drake_hfp.trajectories.segments import (
    QUINTIC_PEAK_RATE,
    SEGMENT_TYPES,
    Analytic,
    Hold,
    Line,
    Segment,
    ThesisCircle,
    TrajectoryError,
)

__all__ = ["TaskTrajectory"]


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

    def __init__(
        self,
        y0: Sequence[float],
        segments: Sequence[Segment],
        *,
        singularity_margin: float = 1e-2,
        jump_tolerance: float = 1e-6,
        check_step: float = 1e-3,
        segments_name: str = "segments",
        y0_name: str = "the initial pose y0",
    ):
        self._segments_name, self._y0_name = segments_name, y0_name
        self._margin = float(singularity_margin)
        self._jump_tolerance = float(jump_tolerance)
        if not 0.0 <= self._margin < 1.0:
            raise TrajectoryError(
                f"TaskTrajectory: singularity_margin is a bound on |cos A|, in [0, 1); got {singularity_margin!r}"
            )
        if not self._jump_tolerance >= 0.0:
            raise TrajectoryError(f"TaskTrajectory: jump_tolerance must be >= 0 (m / rad); got {jump_tolerance!r}")
        self._check_step = positive_number("TaskTrajectory", "check_step", check_step)
        y0 = finite_vector("TaskTrajectory", "y0", y0, 6)
        self._check_pose_margin(self._y0_name, 0.0, y0[A_INDEX])

        pieces: list[SegmentPiece] = []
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
        self._y0 = frozen(y0)
        self._y_end = frozen(y_prev)
        self._pieces = pieces
        self._starts = [p.start for p in pieces]
        self._end = boundaries[-1]
        self._segment_times = frozen(boundaries)
        self._before = (self._y0, ZERO6, ZERO6)
        self._after = (self._y_end, ZERO6, ZERO6)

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
        (:mod:`drake_hfp.trajectories.exact`).
        """
        pieces = [hold_rows(-1.0, self._y0)]
        for piece in self._pieces:
            exact = piece.exact_pieces()
            if exact is None:
                return None
            pieces += exact
        pieces.append(hold_rows(self._end, self._y_end))
        return exact_trajectory(pieces, self._end + 1.0)

    def speed_bound(self) -> float | None:
        """An upper bound of the desired tool-tip speed |ẏ_des[:3]| at any time, m/s (None: an Analytic segment).

        From the exact form of each segment (:func:`~drake_hfp.trajectories.exact.norm_bound`);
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
        return max(
            (norm_bound(p, range(6, 9), range(12, 15), end - p.start) for p, end in zip(pieces, ends)), default=0.0
        )

    # ----- building

    def _compile(self, index: int, start: float, segment, y_prev: np.ndarray) -> SegmentPiece:
        kind = type(segment).__name__
        label = f"{self._segments_name}[{index}] ({kind})"
        if not isinstance(segment, SEGMENT_TYPES):
            raise TrajectoryError(
                f"{self._segments_name}[{index}] is a {kind}; expected one of "
                + ", ".join(t.__name__ for t in SEGMENT_TYPES)
            )

        if isinstance(segment, Hold):
            return HoldPiece(index, start, positive_number(label, "duration (s)", segment.duration), y_prev)

        if isinstance(segment, Line):
            target = finite_vector(label, "target (x, y, z, O, A, T)", segment.target, 6)
            duration = self._line_duration(label, segment, y_prev, target)
            if duration == 0.0:
                return HoldPiece(index, start, 0.0, target)
            return LinePiece(index, start, duration, y_prev, target)

        if isinstance(segment, ThesisCircle):
            duration = positive_number(label, "duration (s)", segment.duration)
            circle = ThesisCircle(
                duration=duration,
                radius=self._finite(label, "radius (m)", segment.radius, nonneg=True),
                omega=self._finite(label, "omega (rad/s)", segment.omega),
                center=finite_vector(label, "center (m)", segment.center, 3).tolist(),
            )
            piece = AnalyticPiece(index, start, duration, kind, circle.evaluate, vectorized=True, circle=circle)

        elif isinstance(segment, Analytic):
            duration = positive_number(label, "duration (s)", segment.duration)
            if not callable(segment.function):
                raise TrajectoryError(
                    f"{label}: function must be a callable t_local -> (y, ydot, yddot); got {segment.function!r}"
                )
            piece = AnalyticPiece(index, start, duration, kind, segment.function)
            try:
                out = piece.eval(0.0)
            except (TypeError, ValueError) as e:
                raise TrajectoryError(
                    f"{label}: function(0.0) must return (y, ydot, yddot), each 6 numbers: {e}"
                ) from e
            if not all(np.all(np.isfinite(v)) for v in out):
                raise TrajectoryError(f"{label}: function(0.0) returned non-finite values")

        else:  # Sampled
            times = np.asarray(segment.times, dtype=float)
            values = np.asarray(segment.values, dtype=float)
            if times.ndim != 1 or len(times) < 2 or not np.all(np.isfinite(times)):
                raise TrajectoryError(f"{label}: times must be at least 2 finite numbers; got {segment.times!r}")
            if times[0] != 0.0 or np.any(np.diff(times) <= 0):
                raise TrajectoryError(
                    f"{label}: times are relative to the segment start: times[0] must be 0 "
                    f"and they must increase strictly; got {times.tolist()}"
                )
            if values.shape != (len(times), 6) or not np.all(np.isfinite(values)):
                raise TrajectoryError(
                    f"{label}: values must be {len(times)} rows (one per time) of 6 finite "
                    f"numbers (x, y, z, O, A, T); got shape {values.shape}"
                )
            piece = SampledPiece(index, start, times, values)
        return piece

    @staticmethod
    def _finite(label, name, value, nonneg=False) -> float:
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v) or (nonneg and v < 0):
            raise TrajectoryError(f"{label}: {name} must be a finite number{' >= 0' if nonneg else ''}; got {value!r}")
        return v

    @staticmethod
    def _line_duration(label, line: Line, y_start, target) -> float:
        limits_given = line.max_speed is not None or line.max_angular_rate is not None
        if line.duration is not None:
            if limits_given:
                raise TrajectoryError(f"{label}: give either duration or max_speed/max_angular_rate, not both")
            return positive_number(label, "duration (s)", line.duration)
        if not limits_given:
            raise TrajectoryError(f"{label}: give a duration (s) or max_speed (m/s) and/or max_angular_rate (rad/s)")
        distance = float(np.linalg.norm(target[:3] - y_start[:3]))
        angle = float(np.linalg.norm(target[3:] - y_start[3:]))
        duration = 0.0
        for moved, limit, name, unit in (
            (distance, line.max_speed, "max_speed", "m"),
            (angle, line.max_angular_rate, "max_angular_rate", "rad"),
        ):
            if moved == 0.0:
                continue
            if limit is None:
                raise TrajectoryError(
                    f"{label}: the line moves {moved:.6g} {unit} but {name} is not given; give it (or a duration)"
                )
            duration = max(duration, QUINTIC_PEAK_RATE * moved / positive_number(label, name, limit))
        return duration

    def _check_jump(self, piece: SegmentPiece, y_prev: np.ndarray) -> None:
        y_start = piece.eval(0.0)[0]
        dp = float(np.linalg.norm(y_start[:3] - y_prev[:3]))
        da = float(np.max(np.abs(y_start[3:] - y_prev[3:])))
        if dp > self._jump_tolerance or da > self._jump_tolerance:
            previous = self._y0_name if piece.index == 0 else f"{self._segments_name}[{piece.index - 1}]"
            raise TrajectoryError(
                f"{piece.label} starts at {format_pose(y_start)}, a jump of {dp:.6g} m in position and "
                f"{da:.6g} rad in angle from where {previous} ends, {format_pose(y_prev)} (tolerance "
                f"{self._jump_tolerance:g}). Insert Line(target={format_pose(y_start, 12)}, duration=...) before "
                f"{self._segments_name}[{piece.index}], or start the segment at the previous end."
            )

    def _check_pose_margin(self, what: str, t: float, a: float) -> None:
        if abs(math.cos(a)) < self._margin:
            raise OatSingularityError(
                f"{what}: at t = {t:.6g} s the orientation is at A = {a:+.6f} rad (|cos A| = "
                f"{abs(math.cos(a)):.3g} < singularity_margin {self._margin:g}), too near the OAT "
                "singularity A = ±pi/2 where O and T are not separable. Keep A away from ±pi/2: "
                "choose the target's other OAT branch (O + pi, pi - A, T + pi, the same "
                "orientation; drake_hfp.math.oat.oat_branches), go around through intermediate Lines, "
                "or lower singularity_margin."
            )

    def _check_singularity(self, piece: SegmentPiece) -> None:
        if piece.duration == 0.0:
            return
        if isinstance(piece, HoldPiece):
            self._check_pose_margin(piece.label, piece.start, piece.eval(0.0)[0][A_INDEX])
            return
        if isinstance(piece, LinePiece):
            a0, a1 = piece.y_start[A_INDEX], piece.target[A_INDEX]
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
                lo_tau, hi_tau = (mid, hi_tau) if quintic(mid) < sigma else (lo_tau, mid)
            self._check_pose_margin(piece.label, piece.start + 0.5 * (lo_tau + hi_tau) * piece.duration, worst)
            return
        n = max(2, math.ceil(piece.duration / self._check_step) + 1)
        taus = np.linspace(0.0, piece.duration, n)
        cos_a = np.abs(np.cos(piece.sample_A(taus)))
        i = int(np.argmin(cos_a))
        if cos_a[i] < self._margin:
            self._check_pose_margin(piece.label, piece.start + taus[i], float(piece.sample_A(taus[i : i + 1])[0]))
