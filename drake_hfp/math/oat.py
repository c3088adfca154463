"""OAT angles: the project's orientation convention, its rate map and inverses.

Pure numpy (no pydrake), so it can be imported and tested anywhere.

Convention (the only place it is defined; docs/conventions.md)
--------------------------------------------------------
The orientation of the tool frame C in the task frame T is::

    R_TC(O, A, T) = Rz(O) · Rx(−A) · Ry(T) · Rx(π)

with Rx, Ry, Rz the right-handed, active elementary rotations and O, A, T in
radians. The columns of R_TC are the thesis's ``[n s a]`` (normal, sliding and
approach vectors of the tool, expressed in T). This convention

* reproduces the only explicit OAT formula of the thesis (§5.4)::

      a = (sO sA cT − cO sT,  −cO sA cT − sO sT,  −cA cT),

* points the tool straight down at O = A = T = 0 (a = (0, 0, −1),
  R_TC = diag(1, −1, −1)),
* has a rate map Φ that is singular exactly at A = ±π/2 (thesis §4.4). There
  cos A = 0, the sliding vector s (tool y) is vertical, s = (0, 0, ±1), the
  approach vector a is horizontal, and only O − T (A = +π/2) or O + T
  (A = −π/2) is defined. Tool-down orientations are far from it.

Inverse. M = R · Rx(π)ᵀ = Rz(O) Rx(−A) Ry(T) is a z-x-y Euler sequence with::

    M[2, 1] = −sin A,   (M[0, 1], M[1, 1]) = cos A · (−sin O, cos O),
    (M[2, 0], M[2, 2]) = cos A · (−sin T, cos T).

A regular R has exactly two angle triples (up to 2π): the principal branch
with A ∈ (−π/2, π/2) (cos A > 0; the thesis's App. A.1 range) and the second
branch (π − A, O + π, T + π), because Rz(π) Rx(θ) Ry(π) = Rx(π − θ).

Rates. ω_T = Phi(oat) · (Ȯ, Ȧ, Ṫ), with ω_T the angular velocity of C in T,
expressed in T ([ω_T]× = Ṙ_TC R_TCᵀ). The thesis (eq. 3.5.2) names the
inverse map Φ: ``Phi`` here is Φ_thesis⁻¹ (eq. 3.5.3) and ``Phi_inv`` is
Φ_thesis.

Relocation (thesis App. A.3). The thesis relocates the singularity of *its*
Euler OAT (at a vertical approach vector) with R' = R · P_thesis,
P_thesis = [[0, 0, 1], [0, −1, 0], [1, 0, 0]], i.e. [n' s' a'] = [a, −s, n].
In the project's convention that P does **not** move the singularity: it is
at |s_z| = 1 and s' = −s. :func:`relocate` therefore uses the same
construction applied to the axis that is singular here — swap it (s) with n
and negate the remaining one: ``RELOCATION_P`` = [[0, 1, 0], [1, 0, 0],
[0, 0, −1]], [n' s' a'] = [s, n, −a]. Like P_thesis it is a half-turn
(about (n + s)/√2), symmetric and its own inverse (P = Pᵀ = P⁻¹, det P = +1).
The relocated angles are singular where |n_z| = 1 (tool x vertical), which is
regular for the plain angles.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from drake_hfp.common.errors import OatSingularityError

__all__ = [
    "RELOCATION_P",
    "THESIS_RELOCATION_P",
    "wrap_angle",
    "wrap_angle_scalar",
    "R_from_oat",
    "oat_from_R",
    "oat_branches",
    "oat_track",
    "oat_rates_from_omega_along",
    "relocate",
    "relocated_oat_from_R",
    "R_from_relocated_oat",
    "Phi",
    "Phi_inv",
    "Phi_dot",
    "det_Phi",
    "omega_from_oat_rates",
    "oat_rates_from_omega",
    "angular_acceleration",
    "oat_kinematics",
]

_TWO_PI = 2.0 * math.pi

#: Relocation used by :func:`relocate`: [n' s' a'] = [s, n, −a] (see module doc).
RELOCATION_P = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
RELOCATION_P.setflags(write=False)

#: The thesis's App. A.3 matrix, [n' s' a'] = [a, −s, n]. Kept for reference:
#: it does not move the singularity of the project's convention.
THESIS_RELOCATION_P = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
THESIS_RELOCATION_P.setflags(write=False)

# Rx(pi) = diag(1, -1, -1); right-multiplying by it (or its transpose, the
# same matrix) negates the second and third columns.
_RX_PI_DIAG = np.array([1.0, -1.0, -1.0])


def wrap_angle(x):
    """Wrap angles to (−π, π]: the project's one angle wrap (numpy; compiled code calls :func:`wrap_angle_scalar`).

    Args:
        x: Angle(s) in rad, scalar or array (NaN stays NaN).

    Returns:
        The angle(s) plus the multiple of 2π that lands in (−π, π], same
        shape as ``x`` (a numpy float64 for a scalar).
    """
    with np.errstate(invalid="ignore"):  # NaN stays NaN and raises no floating-point warning
        return math.pi - np.remainder(math.pi - np.asarray(x, dtype=np.float64), _TWO_PI)[()]


@numba.njit(cache=True)
def wrap_angle_scalar(x: float) -> float:
    """:func:`wrap_angle` of one angle (rad), for compiled code: the same float remainder, bit for bit."""
    if x != x:  # NaN stays NaN
        return x
    return math.pi - (math.pi - x) % _TWO_PI


def _as_oat(oat) -> tuple[float, float, float]:
    if not (isinstance(oat, np.ndarray) and oat.shape == (3,)):
        oat = np.asarray(oat, dtype=float).reshape(3)
    o, a, t = oat.tolist()
    return float(o), float(a), float(t)


def R_from_oat(oat) -> np.ndarray:
    """Orientation of the tool frame C in the task frame T from OAT angles.

    R_TC = Rz(O) · Rx(−A) · Ry(T) · Rx(π) (the module's convention). Its third
    column is the approach vector of thesis §5.4.

    Args:
        oat: (O, A, T) in rad.

    Returns:
        R_TC, shape (3, 3): columns n, s, a of the tool frame, expressed in T.
    """
    o, a, t = _as_oat(oat)
    R = np.empty((3, 3))
    oat_rotation_into(o, a, t, R)
    return R


@numba.njit(cache=True)
def oat_rotation_into(o: float, a: float, t: float, R: np.ndarray) -> None:
    """R ← R_TC(O, A, T) (:func:`R_from_oat`, compiled: the controllers call it at 1 kHz)."""
    so, co = math.sin(o), math.cos(o)
    sa, ca = math.sin(a), math.cos(a)
    st, ct = math.sin(t), math.cos(t)
    # M = Rz(O) Rx(-A) Ry(T), then R = M diag(1, -1, -1).
    R[0, 0], R[0, 1], R[0, 2] = co * ct + so * sa * st, so * ca, so * sa * ct - co * st
    R[1, 0], R[1, 1], R[1, 2] = so * ct - co * sa * st, -co * ca, -co * sa * ct - so * st
    R[2, 0], R[2, 1], R[2, 2] = -ca * st, sa, -ca * ct


def _singularity_error(cos_a: float, a_value: float, what: str) -> OatSingularityError:
    return OatSingularityError(
        f"{what}: orientation at the OAT singularity, A = {a_value:+.9f} rad "
        f"(|cos A| = {abs(cos_a):.3g}); O and T are not separable at "
        "A = ±pi/2 (tool y axis vertical). Use "
        "drake_hfp.math.oat.relocated_oat_from_R (thesis App. A relocation) for "
        "OAT output of such orientations, or avoid them in the trajectory."
    )


def _principal_oat(R, tol: float) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3), got {R.shape}")
    out = np.empty(3)
    cos_a = principal_oat_into(R, out)
    if cos_a < tol:
        raise _singularity_error(cos_a, out[1], "oat_from_R")
    return out


@numba.njit(cache=True)
def principal_oat_into(R: np.ndarray, out: np.ndarray) -> float:
    """out ← the principal OAT angles of R (A ∈ [−π/2, π/2]); returns |cos A| (singular when ≈ 0)."""
    # M = R Rx(pi)^T: column 1 and 2 of R negated.
    m01, m11, m21 = -R[0, 1], -R[1, 1], -R[2, 1]
    m20, m22 = R[2, 0], -R[2, 2]
    cos_a = math.hypot(m01, m11)
    out[0] = math.atan2(-m01, m11)
    out[1] = math.atan2(-m21, cos_a)
    out[2] = math.atan2(-m20, m22)
    return cos_a


@numba.njit(cache=True)
def oat_near_into(R: np.ndarray, near: np.ndarray, out: np.ndarray) -> float:
    """out ← the OAT angles of R on the branch and 2π shifts nearest ``near``; returns |cos A|.

    The compiled form of :func:`oat_from_R` with ``near`` (the task-space controllers, at 1 kHz):
    both branches (O, A, T) and (O + π, π − A, T + π), each angle shifted by the multiple of 2π
    nearest ``near``, the nearer candidate (Euclidean) kept.
    """
    cos_a = principal_oat_into(R, out)
    o, a, t = out[0], out[1], out[2]
    best = 1e300
    for branch in range(2):
        c0, c1, c2 = (o, a, t) if branch == 0 else (o + math.pi, math.pi - a, t + math.pi)
        c0 += _TWO_PI * np.round((near[0] - c0) / _TWO_PI)
        c1 += _TWO_PI * np.round((near[1] - c1) / _TWO_PI)
        c2 += _TWO_PI * np.round((near[2] - c2) / _TWO_PI)
        dist = (c0 - near[0]) ** 2 + (c1 - near[1]) ** 2 + (c2 - near[2]) ** 2
        if dist < best:
            best = dist
            out[0], out[1], out[2] = c0, c1, c2
    return cos_a


def oat_branches(R, tol: float = 1e-6) -> np.ndarray:
    """Both OAT solutions of a rotation matrix, principal first.

    Principal: A ∈ (−π/2, π/2). Second: (O + π, π − A, T + π). All angles are
    wrapped to (−π, π]. Both give the same R (see the module doc).

    Args:
        R: R_TC, shape (3, 3), a rotation matrix.
        tol: Singularity threshold on |cos A|.

    Returns:
        Array of shape (2, 3): rows (O, A, T) in rad.

    Raises:
        OatSingularityError: If |cos A| < tol.
    """
    first = _principal_oat(R, tol)
    second = first + np.array([math.pi, 0.0, math.pi])
    second[1] = math.pi - first[1]
    return np.vstack([first, wrap_angle(second)])


def oat_from_R(R, *, near=None, tol: float = 1e-6) -> np.ndarray:
    """OAT angles of a rotation matrix (inverse of :func:`R_from_oat`).

    Args:
        R: R_TC, shape (3, 3), a rotation matrix.
        near: Optional previous (O, A, T) in rad. If given, the result is the
            branch, and for each angle the 2π-shift, nearest to it (for
            continuous logs and trajectories); otherwise the principal branch
            wrapped to (−π, π].
        tol: Singularity threshold on |cos A|.

    Returns:
        (O, A, T) in rad, shape (3,).

    Raises:
        OatSingularityError: If |cos A| < tol (A within about tol of ±π/2).
    """
    if near is None:
        return _principal_oat(R, tol)
    prev = np.asarray(near, dtype=float).reshape(3)
    candidates = oat_branches(R, tol)
    candidates = candidates + _TWO_PI * np.round((prev - candidates) / _TWO_PI)
    distances = np.linalg.norm(candidates - prev, axis=1)
    return candidates[int(np.argmin(distances))]


def oat_track(R, near, tol: float = 1e-6) -> np.ndarray:
    """OAT angles of a sequence of rotations, each as :func:`oat_from_R` with ``near`` = the previous result.

    The first is nearest ``near``; a sample at the singularity (|cos A| <
    tol) gets NaN and the next one is nearest the last defined angles. One
    compiled loop of :func:`oat_near_into`.

    Args:
        R: (N, 3, 3) rotations R_TC.
        near: (O, A, T) the first sample is to be nearest, rad.
        tol: Singularity threshold on |cos A|.

    Returns:
        (N, 3) (O, A, T) in rad (NaN at the singular samples).
    """
    R = np.ascontiguousarray(R, dtype=float).reshape(-1, 3, 3)
    out = np.empty((R.shape[0], 3))
    _oat_track_into(R, np.array(near, dtype=float).reshape(3), float(tol), out)
    return out


@numba.njit(cache=True)
def _oat_track_into(R: np.ndarray, near: np.ndarray, tol: float, out: np.ndarray) -> None:
    angles = np.empty(3)
    for k in range(R.shape[0]):
        if oat_near_into(R[k], near, angles) < tol:
            out[k, :] = np.nan
        else:
            out[k, :] = angles
            near[:] = angles


def oat_rates_from_omega_along(oat, omega, tol: float = 1e-6) -> np.ndarray:
    """:func:`oat_rates_from_omega` for N samples at once (rows of ``oat`` and ``omega``), compiled.

    Returns:
        (N, 3) (Ȯ, Ȧ, Ṫ) in rad/s; NaN where |cos A| < tol or an input is NaN.
    """
    oat = np.ascontiguousarray(oat, dtype=float).reshape(-1, 3)
    omega = np.ascontiguousarray(omega, dtype=float).reshape(-1, 3)
    out = np.empty_like(oat)
    _oat_rates_along_into(oat, omega, float(tol), out)
    return out


@numba.njit(cache=True)
def _oat_rates_along_into(oat: np.ndarray, omega: np.ndarray, tol: float, out: np.ndarray) -> None:
    P = np.empty((3, 3))
    for k in range(oat.shape[0]):
        if not abs(math.cos(oat[k, 1])) >= tol:  # the singularity, or NaN angles
            out[k, :] = np.nan
            continue
        phi_inv_into(oat[k, 0], oat[k, 1], P)
        for i in range(3):
            out[k, i] = P[i, 0] * omega[k, 0] + P[i, 1] * omega[k, 1] + P[i, 2] * omega[k, 2]


def relocate(R) -> np.ndarray:
    """Relocated tool frame R' = R · P, P = ``RELOCATION_P`` (App. A.3).

    [n' s' a'] = [s, n, −a]. P is its own inverse, so relocate(relocate(R)) = R.

    Args:
        R: R_TC, shape (3, 3).

    Returns:
        R', shape (3, 3).
    """
    return np.asarray(R, dtype=float) @ RELOCATION_P


def relocated_oat_from_R(R, **kwargs) -> np.ndarray:
    """OAT angles of the relocated frame, oat_from_R(relocate(R), **kwargs).

    Singular where the tool x axis n is vertical (|n_z| = 1) instead of the
    tool y axis, so it works at A = ±π/2 of the plain angles.

    Args:
        R: R_TC, shape (3, 3).
        **kwargs: ``near`` and ``tol`` of :func:`oat_from_R` (``near`` is a
            previous *relocated* triple).

    Returns:
        Relocated (O', A', T') in rad, shape (3,).

    Raises:
        OatSingularityError: If |n_z| is within tol of 1.
    """
    return oat_from_R(relocate(R), **kwargs)


def R_from_relocated_oat(oat) -> np.ndarray:
    """Inverse of :func:`relocated_oat_from_R`: R = R_from_oat(oat) · Pᵀ.

    Args:
        oat: Relocated (O', A', T') in rad.

    Returns:
        R_TC, shape (3, 3).
    """
    return R_from_oat(oat) @ RELOCATION_P.T


def Phi(oat) -> np.ndarray:
    """Rate map ω_T = Phi(oat) · (Ȯ, Ȧ, Ṫ), thesis Φ⁻¹ of eq. (3.5.3).

    From ω = Ȯ z + Rz(O)(−Ȧ x) + Rz(O) Rx(−A)(Ṫ y)::

        Phi = [[0, −cO, −sO cA],
               [0, −sO,  cO cA],
               [1,   0,  −sA  ]]

    det Phi = −cos A (see :func:`det_Phi`). Note the direction: the thesis's Φ
    (eq. 3.5.2) maps ω to OAT rates; that is :func:`Phi_inv` here.

    Args:
        oat: (O, A, T) in rad.

    Returns:
        Shape (3, 3); maps OAT rates in rad/s to the angular velocity of C in
        T, expressed in T, in rad/s.
    """
    o, a, _ = _as_oat(oat)
    so, co = math.sin(o), math.cos(o)
    sa, ca = math.sin(a), math.cos(a)
    return np.array([[0.0, -co, -so * ca], [0.0, -so, co * ca], [1.0, 0.0, -sa]])


def det_Phi(oat) -> float:
    """Closed-form determinant of :func:`Phi`: det Phi = −cos A.

    Args:
        oat: (O, A, T) in rad.

    Returns:
        −cos A (dimensionless); zero exactly at A = ±π/2.
    """
    return -math.cos(_as_oat(oat)[1])


def Phi_inv(oat, tol: float = 1e-6) -> np.ndarray:
    """Inverse rate map (Ȯ, Ȧ, Ṫ) = Phi_inv · ω_T, the thesis's Φ (eq. 3.5.2).

    Closed form::

        Phi_inv = [[−tA sO, tA cO, 1],
                   [  −cO,   −sO,  0],
                   [−sO/cA, cO/cA, 0]]      (tA = tan A)

    Args:
        oat: (O, A, T) in rad.
        tol: Singularity threshold on |cos A|.

    Returns:
        Shape (3, 3); maps ω_T (rad/s, in T) to OAT rates (rad/s).

    Raises:
        OatSingularityError: If |cos A| < tol.
    """
    o, a, _ = _as_oat(oat)
    ca = math.cos(a)
    if abs(ca) < tol:
        raise _singularity_error(ca, a, "Phi_inv")
    P = np.empty((3, 3))
    phi_inv_into(o, a, P)
    return P


@numba.njit(cache=True)
def phi_inv_into(o: float, a: float, P: np.ndarray) -> None:
    """P ← Phi_inv(O, A) (:func:`Phi_inv`, compiled; cos A ≠ 0 is the caller's check)."""
    so, co, ca = math.sin(o), math.cos(o), math.cos(a)
    ta = math.sin(a) / ca
    P[0, 0], P[0, 1], P[0, 2] = -ta * so, ta * co, 1.0
    P[1, 0], P[1, 1], P[1, 2] = -co, -so, 0.0
    P[2, 0], P[2, 1], P[2, 2] = -so / ca, co / ca, 0.0


def Phi_dot(oat, oat_dot) -> np.ndarray:
    """Exact time derivative of :func:`Phi` along (oat, oat_dot), closed form.

    Args:
        oat: (O, A, T) in rad.
        oat_dot: (Ȯ, Ȧ, Ṫ) in rad/s.

    Returns:
        dPhi/dt, shape (3, 3), in 1/s.
    """
    o, a, _ = _as_oat(oat)
    od, ad, _ = _as_oat(oat_dot)
    P = np.empty((3, 3))
    phi_dot_into(o, a, od, ad, P)
    return P


@numba.njit(cache=True)
def phi_dot_into(o: float, a: float, od: float, ad: float, P: np.ndarray) -> None:
    """P ← Phi_dot(O, A; Ȯ, Ȧ) (:func:`Phi_dot`, compiled)."""
    so, co, sa, ca = math.sin(o), math.cos(o), math.sin(a), math.cos(a)
    P[0, 0], P[0, 1], P[0, 2] = 0.0, so * od, -co * ca * od + so * sa * ad
    P[1, 0], P[1, 1], P[1, 2] = 0.0, -co * od, -so * ca * od - co * sa * ad
    P[2, 0], P[2, 1], P[2, 2] = 0.0, 0.0, -ca * ad


def oat_kinematics(oat, oat_dot, oat_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R_TC(oat), ω = Phi·ȯ and α = Phi·ö + Phi_dot·ȯ in one pass.

    The same as :func:`R_from_oat`, :func:`omega_from_oat_rates` and
    :func:`angular_acceleration` together (compiled: :func:`oat_rates_into`).

    Args:
        oat, oat_dot, oat_ddot: (O, A, T) in rad and its first and second
            time derivatives.

    Returns:
        (R, ω, α): shape (3, 3), and (3,) in rad/s and rad/s², ω and α
        expressed in T.
    """
    o, a, t = _as_oat(oat)
    od, ad, td = _as_oat(oat_dot)
    odd, add, tdd = _as_oat(oat_ddot)
    omega, alpha = np.empty(3), np.empty(3)
    oat_rates_into(o, a, od, ad, td, odd, add, tdd, omega, alpha)
    return R_from_oat(oat), omega, alpha


@numba.njit(cache=True)
def oat_rates_into(o, a, od, ad, td, odd, add, tdd, omega, alpha) -> None:
    """ω ← Phi(O, A)·ȯ (eq. 3.5.3) and α ← Phi·ö + Phi_dot·ȯ, written out (the controllers call it at 1 kHz)."""
    so, co, sa, ca = math.sin(o), math.cos(o), math.sin(a), math.cos(a)
    omega[0] = -co * ad - so * ca * td
    omega[1] = -so * ad + co * ca * td
    omega[2] = od - sa * td
    alpha[0] = -co * add - so * ca * tdd + so * od * ad + (so * sa * ad - co * ca * od) * td
    alpha[1] = -so * add + co * ca * tdd - co * od * ad - (so * ca * od + co * sa * ad) * td
    alpha[2] = odd - sa * tdd - ca * ad * td


def omega_from_oat_rates(oat, oat_dot) -> np.ndarray:
    """Angular velocity ω_T = Phi(oat) · oat_dot (thesis eq. 3.5.3).

    Args:
        oat: (O, A, T) in rad.
        oat_dot: (Ȯ, Ȧ, Ṫ) in rad/s.

    Returns:
        ω of C in T, expressed in T, rad/s, shape (3,).
    """
    return oat_kinematics(oat, oat_dot, np.zeros(3))[1]


def oat_rates_from_omega(oat, omega, tol: float = 1e-6) -> np.ndarray:
    """OAT rates from angular velocity, Phi_inv(oat) · ω (thesis eq. 3.5.2).

    Args:
        oat: (O, A, T) in rad.
        omega: ω of C in T, expressed in T, rad/s.
        tol: Singularity threshold on |cos A|.

    Returns:
        (Ȯ, Ȧ, Ṫ) in rad/s, shape (3,).

    Raises:
        OatSingularityError: If |cos A| < tol.
    """
    return Phi_inv(oat, tol) @ np.asarray(omega, dtype=float).reshape(3)


def angular_acceleration(oat, oat_dot, oat_ddot) -> np.ndarray:
    """Angular acceleration α_T = Phi · oat_ddot + Phi_dot · oat_dot.

    The time derivative of eq. (3.5.3).

    Args:
        oat: (O, A, T) in rad.
        oat_dot: (Ȯ, Ȧ, Ṫ) in rad/s.
        oat_ddot: (Ö, Ä, T̈) in rad/s².

    Returns:
        dω_T/dt of C in T, expressed in T, rad/s², shape (3,).
    """
    return oat_kinematics(oat, oat_dot, oat_ddot)[2]
