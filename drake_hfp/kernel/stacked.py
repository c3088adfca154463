"""Small helpers on stacked arrays (row or matrix i of an (n,3) / (n,3,3) array), allocation-free."""

import numba
import numpy as np

__all__ = ["mm", "mv", "add_cross_diff", "add_scaled_cross", "add_wwr", "add_moment", "rotation_about_axis"]


@numba.njit(cache=True)
def mm(A, a, B, b, C, c):
    """C[c] = A[a] · B[b]."""
    for i in range(3):
        x0, x1, x2 = A[a, i, 0], A[a, i, 1], A[a, i, 2]
        for j in range(3):
            C[c, i, j] = x0 * B[b, 0, j] + x1 * B[b, 1, j] + x2 * B[b, 2, j]


@numba.njit(cache=True)
def mv(A, a, x, i, y, j):
    """y[j] = A[a] · x[i]."""
    x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
    for r in range(3):
        y[j, r] = A[a, r, 0] * x0 + A[a, r, 1] * x1 + A[a, r, 2] * x2


@numba.njit(cache=True)
def add_cross_diff(a, ia, p, ip, o, io, out, k):
    """out[k] += a[ia] × (p[ip] − o[io])."""
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    out[k, 0] += a[ia, 1] * d2 - a[ia, 2] * d1
    out[k, 1] += a[ia, 2] * d0 - a[ia, 0] * d2
    out[k, 2] += a[ia, 0] * d1 - a[ia, 1] * d0


@numba.njit(cache=True)
def add_scaled_cross(a, ia, b, ib, s, out, k):
    """out[k] += s (a[ia] × b[ib])."""
    out[k, 0] += s * (a[ia, 1] * b[ib, 2] - a[ia, 2] * b[ib, 1])
    out[k, 1] += s * (a[ia, 2] * b[ib, 0] - a[ia, 0] * b[ib, 2])
    out[k, 2] += s * (a[ia, 0] * b[ib, 1] - a[ia, 1] * b[ib, 0])


@numba.njit(cache=True)
def add_wwr(w, iw, p, ip, o, io, out, k):
    """out[k] += w × (w × (p[ip] − o[io])), w = w[iw]: the centripetal acceleration of p about o."""
    w0, w1, w2 = w[iw, 0], w[iw, 1], w[iw, 2]
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    c0, c1, c2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0
    out[k, 0] += w1 * c2 - w2 * c1
    out[k, 1] += w2 * c0 - w0 * c2
    out[k, 2] += w0 * c1 - w1 * c0


@numba.njit(cache=True)
def add_moment(p, ip, o, io, f, i_f, out, k):
    """out[k] += (p[ip] − o[io]) × f[i_f]: the moment about o of a force f acting at p."""
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    out[k, 0] += d1 * f[i_f, 2] - d2 * f[i_f, 1]
    out[k, 1] += d2 * f[i_f, 0] - d0 * f[i_f, 2]
    out[k, 2] += d0 * f[i_f, 1] - d1 * f[i_f, 0]


@numba.njit(cache=True)
def rotation_about_axis(axis, k, angle, R, r):
    """R[r] = Rot(axis[k], angle) (Rodrigues), axis[k] a unit vector."""
    s, c = np.sin(angle), np.cos(angle)
    t = 1.0 - c
    x, y, z = axis[k, 0], axis[k, 1], axis[k, 2]
    R[r, 0, 0], R[r, 0, 1], R[r, 0, 2] = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    R[r, 1, 0], R[r, 1, 1], R[r, 1, 2] = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    R[r, 2, 0], R[r, 2, 1], R[r, 2, 2] = t * x * z - s * y, t * y * z + s * x, c + t * z * z
