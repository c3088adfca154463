"""Small linear algebra of the control step, allocation-free: LU, the damped least-squares solves
(eqs. 3.3.4–3.3.6), 3×3 products.
"""

import math

import numba
import numpy as np

__all__ = ["lu_factor", "lu_solve", "damped_solve_into", "damped_wide_solve_into", "mul3", "mul3t", "rotate_pairs_into"]


@numba.njit(cache=True)
def lu_factor(A, n):
    """In-place LU with partial pivoting of A[:n, :n]; returns (det, piv) (piv[i]: the row swapped with i)."""
    piv = np.empty(n, dtype=np.int64)
    det = 1.0
    for k in range(n):
        r, big = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                r, big = i, abs(A[i, k])
        piv[k] = r
        if r != k:
            for j in range(n):
                A[k, j], A[r, j] = A[r, j], A[k, j]
            det = -det
        det *= A[k, k]
        if A[k, k] != 0.0:
            for i in range(k + 1, n):
                A[i, k] /= A[k, k]
                for j in range(k + 1, n):
                    A[i, j] -= A[i, k] * A[k, j]
    return det, piv


@numba.njit(cache=True)
def lu_solve(LU, piv, b, x, n):
    """x ← A⁻¹ b from :func:`lu_factor`'s factors."""
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        r = piv[k]
        if r != k:
            x[k], x[r] = x[r], x[k]
    for i in range(n):
        for j in range(i):
            x[i] -= LU[i, j] * x[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]


@numba.njit(cache=True)
def damped_solve_into(J, b, w0, lam_max, x, A, LU, y) -> float:
    """x ← J⁻¹ b, damped near singular J (eqs. 3.3.4–3.3.6); returns λ² (0 for the exact solve).

    The manipulability w = |det J| (Nakamura & Hanafusa 1986): for w ≥ w0 the exact solve, else
    x = Jᵀ (J Jᵀ + λ² I)⁻¹ b with λ² = λ_max² (1 − w/w0)². ``A``, ``LU`` (6×6) and ``y`` (6) are scratch.
    """
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            LU[i, j] = J[i, j]
    det, piv = lu_factor(LU, n)
    w = abs(det)
    if w >= w0:
        lu_solve(LU, piv, b, x, n)
        return 0.0
    lam2 = lam_max * lam_max * (1.0 - w / w0) ** 2
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += J[i, k] * J[j, k]
            A[i, j] = s + (lam2 if i == j else 0.0)
    det, piv = lu_factor(A, n)
    lu_solve(A, piv, b, y, n)
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += J[k, i] * y[k]
        x[i] = s
    return lam2


@numba.njit(cache=True)
def damped_wide_solve_into(J, b, w0, lam_max, x, A, LU, y) -> float:
    """x ← J* b for a wide 6×n J (n > 6), J* = Jᵀ (J Jᵀ + λ² I)⁻¹; returns λ².

    The manipulability w = √det(J Jᵀ) (Yoshikawa 1985; |det J| for a square J) sets the damping as for
    the square solve (:func:`damped_solve_into`): λ² = 0 for w ≥ w0, else λ_max² (1 − w/w0)². ``A``,
    ``LU`` (6×6) and ``y`` (6) are scratch.
    """
    n = J.shape[1]
    for i in range(6):
        for j in range(6):
            s = 0.0
            for k in range(n):
                s += J[i, k] * J[j, k]
            A[i, j] = s
            LU[i, j] = s
    det, piv = lu_factor(LU, 6)
    w = math.sqrt(abs(det))
    lam2 = 0.0
    if w < w0:
        lam2 = lam_max * lam_max * (1.0 - w / w0) ** 2
        for i in range(6):
            A[i, i] += lam2
        det, piv = lu_factor(A, 6)
        lu_solve(A, piv, b, y, 6)
    else:
        lu_solve(LU, piv, b, y, 6)
    for i in range(n):
        s = 0.0
        for k in range(6):
            s += J[k, i] * y[k]
        x[i] = s
    return lam2


@numba.njit(cache=True)
def mul3(R, v, out):
    """out ← R v for a 3×3 R (numba's @ on such small arrays goes through BLAS: slower than this)."""
    for i in range(3):
        out[i] = R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2]
    return out


@numba.njit(cache=True)
def mul3t(R, v, out):
    """out ← Rᵀ v for a 3×3 R."""
    for i in range(3):
        out[i] = R[0, i] * v[0] + R[1, i] * v[1] + R[2, i] * v[2]
    return out


@numba.njit(cache=True)
def rotate_pairs_into(R, u, out):
    """out ← diag(R, R) u for a 6-vector u (R 3×3; out may not alias u)."""
    for h in (0, 3):
        for i in range(3):
            out[h + i] = R[i, 0] * u[h] + R[i, 1] * u[h + 1] + R[i, 2] * u[h + 2]
