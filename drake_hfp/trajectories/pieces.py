"""The segments compiled for evaluation: one piece per segment, in local time τ ∈ [0, duration].

Each piece evaluates (y, ẏ, ÿ) at τ, samples its A angle for the singularity
check, and gives its exact form as rows [y; ẏ; ÿ] of polynomials plus
sinusoids (:mod:`drake_hfp.trajectories.exact`) where it has one.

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
  would be one Python callback per order; an ``Analytic`` segment calls the user's
  function once for y, ẏ and ÿ together).
"""

import numpy as np
from pydrake.trajectories import BezierCurve, PathParameterizedTrajectory, PiecewisePolynomial

from drake_hfp.trajectories.exact import Piece, Wave, wave_rates
from drake_hfp.trajectories.segments import TrajectoryError

__all__ = [
    "A_INDEX",
    "ZERO6",
    "frozen",
    "quintic",
    "SegmentPiece",
    "hold_rows",
    "HoldPiece",
    "LinePiece",
    "AnalyticPiece",
    "SampledPiece",
]

A_INDEX = 4  # index of the A angle in y = (x, y, z, O, A, T)


def frozen(x) -> np.ndarray:
    x = np.array(x, dtype=float)
    x.setflags(write=False)
    return x


ZERO6 = frozen(np.zeros(6))


def quintic(tau: float) -> float:
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))


class SegmentPiece:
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


def hold_rows(start: float, pose) -> Piece:
    return Piece(start, np.concatenate([np.asarray(pose, dtype=float), np.zeros(12)])[:, None])


class HoldPiece(SegmentPiece):
    kind = "Hold"

    def __init__(self, index, start, duration, pose):
        super().__init__(index, start, duration)
        self._out = (frozen(pose), ZERO6, ZERO6)

    def eval(self, tau):
        return self._out

    def exact_pieces(self):
        return [hold_rows(self.start, self._out[0])]


class LinePiece(SegmentPiece):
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
        return (
            traj.value(tau).reshape(6),
            traj.EvalDerivative(tau, 1).reshape(6),
            traj.EvalDerivative(tau, 2).reshape(6),
        )

    def exact_pieces(self):
        """y = y_start + (10 u³ − 15 u⁴ + 6 u⁵) Δ, u = τ / duration, as a quintic in τ; its derivatives."""
        d = self.target - self.y_start
        T = self.duration
        c3, c4, c5 = 10.0 * d / T**3, -15.0 * d / T**4, 6.0 * d / T**5
        z = np.zeros(6)
        rows = np.vstack(
            [
                np.column_stack([self.y_start, z, z, c3, c4, c5]),
                np.column_stack([z, z, 3 * c3, 4 * c4, 5 * c5, z]),
                np.column_stack([z, 6 * c3, 12 * c4, 20 * c5, z, z]),
            ]
        )
        return [Piece(self.start, rows)]


class AnalyticPiece(SegmentPiece):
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
        return (
            np.asarray(y, dtype=float).reshape(6),
            np.asarray(yd, dtype=float).reshape(6),
            np.asarray(ydd, dtype=float).reshape(6),
        )

    def sample_A(self, taus):
        if self._vectorized:
            return np.asarray(self._function(taus)[0])[A_INDEX]
        values = np.empty(len(taus))
        for i, tau in enumerate(taus):
            y = self.eval(float(tau))[0]
            if not np.all(np.isfinite(y)):
                raise TrajectoryError(
                    f"{self.label}: the function returned a non-finite pose {y.tolist()} at t_local = {tau:.6g} s"
                )
            values[i] = y[A_INDEX]
        return values


class SampledPiece(SegmentPiece):
    kind = "Sampled"

    def __init__(self, index, start, times, values):
        super().__init__(index, start, float(times[-1]))
        zero = np.zeros((6, 1))
        self._pp = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            list(times), np.asarray(values, dtype=float).T, zero, zero
        )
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
                    rows[6 * block + r, : len(c)] = c
            pieces.append(Piece(self.start + times[i], rows))
        return pieces

    def sample_A(self, taus):
        return self._pp.vector_values(list(taus))[A_INDEX]
