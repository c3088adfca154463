"""Piecewise polynomials plus sinusoids of time as one Drake trajectory, evaluated in C++.

The references of a run (the desired pose and its rates, the desired force and
its rate) are, piece by piece, polynomials in time (Hold, Line with its quintic
time scaling, the Sampled spline, constants and linear ramps) plus sinusoids
(the §5.2 circle, the §5.4 sine force, the cosine ramp). Drake's
``ExponentialPlusPiecewisePolynomial`` represents exactly that:

    x(t) = K e^{A (t − t_j)} α_j + Σ_i β_{j,i} (t − t_j)^i      on piece j,

with A block-diagonal of 2×2 rotation generators [[0, ω], [−ω, 0]], whose
exponential is [[cos ωτ, sin ωτ], [−sin ωτ, cos ωτ]]. :func:`exact_trajectory`
builds it (a plain ``PiecewisePolynomial`` when there is no sinusoid), so a
``TrajectorySource`` outputs the references with no Python call per step.

Drake evaluates e^{Aτ} as a matrix exponential (scaling and squaring), whose
rounding grows with the phase ωτ (1.5e-13 at 250 rad); so a piece with
sinusoids is cut into pieces at most one turn (2π/ω) or 1 s long, whichever
is longer, each starting with its own phase (:func:`rebased`).

Drake needs breaks at least machine epsilon (2.2e-16 s) apart
(:func:`after`).

The rows are independent functions: a caller puts a value and its rates in
rows of their own (their polynomials and sinusoid amplitudes are the exact
derivatives, or, where a rate is defined otherwise at a break, what the caller
defines). Beyond the last break the polynomial part holds its value at that
break (Drake clamps the time) and the sinusoids go on; callers end with a
constant piece, or with sinusoids that hold for all later times.
"""

import dataclasses
import math

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.trajectories import ExponentialPlusPiecewisePolynomial, PiecewisePolynomial

__all__ = ["Wave", "Piece", "exact_trajectory", "rebased", "wave_rates", "after", "norm_bound"]

_EPSILON_TIME = np.finfo(float).eps  # Drake's smallest piece duration (PiecewiseTrajectory)


def after(t: float) -> float:
    """The first time Drake accepts as a break after t: t + 2.2e-16 s or the next double, whichever is later."""
    later = t + _EPSILON_TIME
    if later - t < _EPSILON_TIME:
        later = math.nextafter(later, math.inf)
    return max(later, math.nextafter(t, math.inf))


def _rotation_generator(omega: float) -> np.ndarray:
    return np.array([[0.0, omega], [-omega, 0.0]])


@dataclasses.dataclass
class Wave:
    """A sinusoid K e^{A_ω τ} α of τ = t − the piece's start; K (rows, 2), α (2,)."""

    omega: float
    K: np.ndarray
    alpha: np.ndarray


@dataclasses.dataclass
class Piece:
    """One piece from ``start`` to the next piece's start.

    Attributes:
        start: t_j, s.
        coefficients: (rows, n): row r is Σ_i coefficients[r, i] (t − t_j)^i.
        waves: sinusoids added to the rows.
    """

    start: float
    coefficients: np.ndarray
    waves: tuple = ()


def rebased(piece: Piece, start: float) -> Piece:
    """The same function written from another start time (the polynomial shifted, the sinusoids' phase moved)."""
    shift = start - piece.start
    c = np.asarray(piece.coefficients, dtype=float)
    n = c.shape[1]
    out = np.zeros_like(c)
    for i in range(n):  # (τ' + shift)^i = Σ_k C(i, k) shift^(i−k) τ'^k
        for k in range(i + 1):
            out[:, k] += c[:, i] * math.comb(i, k) * shift ** (i - k)
    waves = []
    for wave in piece.waves:
        cs, sn = math.cos(wave.omega * shift), math.sin(wave.omega * shift)
        waves.append(Wave(wave.omega, wave.K, np.array([[cs, sn], [-sn, cs]]) @ wave.alpha))
    return Piece(start, out, tuple(waves))


def exact_trajectory(pieces: list[Piece], end: float):
    """One Drake trajectory of the pieces, played from pieces[0].start to ``end``.

    Args:
        pieces: in time order, strictly increasing starts, all with the same rows.
        end: the last piece's end (> its start); beyond it the polynomial part holds.

    Returns:
        A ``PiecewisePolynomial`` (no sinusoids) or an ``ExponentialPlusPiecewisePolynomial``
        with one rotation block per distinct sinusoid (ω and amplitudes; the pieces hold its phase).
    """
    pieces = _short_waves(pieces, end)
    breaks = [float(p.start) for p in pieces] + [float(end)]
    rows = pieces[0].coefficients.shape[0]
    matrices = [
        np.array([[Polynomial(np.asarray(row, dtype=float))] for row in p.coefficients], dtype=object) for p in pieces
    ]
    polynomial = PiecewisePolynomial(matrices, breaks)
    # One rotation block per distinct sinusoid (ω, K); pieces differ only in their phase α.
    blocks: dict[tuple, int] = {}
    for p in pieces:
        for wave in p.waves:
            blocks.setdefault((float(wave.omega), np.asarray(wave.K, dtype=float).tobytes()), len(blocks))
    if not blocks:
        return polynomial
    m = len(blocks)
    K = np.zeros((rows, 2 * m))
    A = np.zeros((2 * m, 2 * m))
    alpha = np.zeros((2 * m, len(pieces)))
    for j, p in enumerate(pieces):
        for wave in p.waves:
            b = blocks[(float(wave.omega), np.asarray(wave.K, dtype=float).tobytes())]
            K[:, 2 * b : 2 * b + 2] = wave.K
            A[2 * b : 2 * b + 2, 2 * b : 2 * b + 2] = _rotation_generator(wave.omega)
            alpha[2 * b : 2 * b + 2, j] += wave.alpha
    return ExponentialPlusPiecewisePolynomial(K, A, alpha, polynomial)


def _short_waves(pieces: list[Piece], end: float) -> list[Piece]:
    """The pieces with sinusoids cut into pieces at most max(2π/ω, 1 s) long (see the module doc)."""
    out = []
    for piece, stop in zip(pieces, [p.start for p in pieces[1:]] + [end]):
        if not piece.waves:
            out.append(piece)
            continue
        step = max(max(2.0 * math.pi / abs(w.omega) if w.omega else math.inf for w in piece.waves), 1.0)
        n = max(1, math.ceil((stop - piece.start) / step))
        out += [piece] + [rebased(piece, piece.start + (stop - piece.start) * k / n) for k in range(1, n)]
    return out


def wave_rates(K: np.ndarray, omega: float, order: int) -> np.ndarray:
    """K A_ω^order: the amplitudes of the order-th time derivative of K e^{A_ω τ} α."""
    return K @ np.linalg.matrix_power(_rotation_generator(omega), order)


def _values(piece: Piece, taus: np.ndarray) -> np.ndarray:
    """(rows, n): the piece's rows at local times taus (polynomials by Horner, sinusoids in closed form)."""
    c = np.asarray(piece.coefficients, dtype=float)
    out = np.zeros((c.shape[0], len(taus)))
    for i in range(c.shape[1] - 1, -1, -1):
        out = out * taus + c[:, i : i + 1]
    for wave in piece.waves:
        cs, sn = np.cos(wave.omega * taus), np.sin(wave.omega * taus)
        a0, a1 = wave.alpha
        out += np.outer(wave.K[:, 0], cs * a0 + sn * a1) + np.outer(wave.K[:, 1], -sn * a0 + cs * a1)
    return out


def norm_bound(piece: Piece, rows, rate_rows, length: float, grid: int = 1025) -> float:
    """An upper bound of |x(τ)| (the Euclidean norm of ``rows``) for τ in [0, length].

    The largest value on a grid of ``grid`` times plus half the grid step times a
    bound of |ẋ| (``rate_rows``, their time derivatives): |Σ c_i τ^i| ≤ Σ |c_i|
    length^i and |K e^{Aτ} α| ≤ |K| |α| (the mean value theorem between grid times).
    """
    taus = np.linspace(0.0, length, grid)
    peak = float(np.max(np.linalg.norm(_values(piece, taus)[list(rows)], axis=0)))
    c = np.abs(np.asarray(piece.coefficients, dtype=float)[list(rate_rows)])
    rate = c @ (length ** np.arange(c.shape[1]))
    for wave in piece.waves:
        rate = rate + np.linalg.norm(wave.K[list(rate_rows)], axis=1) * float(np.linalg.norm(wave.alpha))
    return peak + float(np.linalg.norm(rate)) * length / (2 * (grid - 1))
