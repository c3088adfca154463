"""Task ↔ tool conversions of thesis §3.5 and App. B (twist form, docs/conventions.md).

Pure numpy (no pydrake).

Definitions
-----------
* Task frame T (fixed). y = (x, y, z, O, A, T): position p of a frame's origin
  (the tool tip C) in T, in m, and its OAT angles in rad (:mod:`drake_hfp.math.oat`).
* ẏ = (ṗ, Ȯ, Ȧ, Ṫ): ṗ is the velocity of the point C itself in T (m/s, in T).
* E: the frame the tool-space rates are expressed in, orientation R_TE in T
  (the actual tool frame in the controller; in a pure test the pose's own
  frame). ω_TE_T is its angular velocity in T, expressed in T.
* Tool-space rate ḣ = (R_TEᵀ ṗ, R_TEᵀ ω_T): the twist of C expressed in E
  (m/s, rad/s) — no OAT angles in the tool frame, so App. A's tool-frame
  singularity cannot occur; only the task-side Phi(oat) is singular (A = ±π/2).

Where the thesis's equations are
---------------------------------
* Eqs. 3.5.4 and 3.5.6 (ḣ_d = Λ ẏ_d, ḧ_d = Λ ÿ_d + Λ̇ ẏ_d): the controllers
  compute them inline in the compiled step
  (:func:`drake_hfp.control.tool_step.tool_terms`); here they have one numpy
  implementation, :func:`tool_rates_and_accel` (from ω and α;
  :func:`tool_rates_from_task_rates` and :func:`tool_accel_from_task_rates`
  call it with OAT rates), which tests/test_control_step.py checks the step
  against. :func:`Lambda` and :func:`Lambda_dot` are the thesis's matrices
  written out (with :func:`Gamma`, eq. B.3), the reference tests/test_frames.py
  checks it against.
* The pose error in the tool frame (§3.5.1, eqs. 3.4.1 and 3.5.1):
  :func:`tool_frame_errors` (in the step: the same, inline).

Vector order everywhere: translational first, then rotational.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from drake_hfp.math.oat import Phi, Phi_dot, angular_acceleration, omega_from_oat_rates

__all__ = [
    "skew",
    "cross3",
    "Gamma",
    "Lambda",
    "Lambda_dot",
    "tool_rates_from_task_rates",
    "tool_accel_from_task_rates",
    "tool_rates_and_accel",
    "tool_frame_errors",
    "rotation_vector_from_R",
    "pose_error_in_tool_frame",
    "twist_angle_about_z",
]


def skew(v) -> np.ndarray:
    """Cross-product matrix: skew(v) @ u = v × u.

    Args:
        v: 3-vector.

    Returns:
        [v]×, shape (3, 3).
    """
    x, y, z = np.asarray(v, dtype=float).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def Gamma(R_TE, p_TE=None) -> np.ndarray:
    """The thesis's Γ (eq. B.3 / §3.5): rows n, s, a with (p × n) terms.

    Γ = [[R_TEᵀ, −R_TEᵀ [p]×], [0, R_TEᵀ]]; row i of the upper-right block is
    (p × column_i(R_TE))ᵀ, as printed in the thesis. It maps the *spatial*
    twist (v_O, ω) — v_O the velocity of the body-fixed point at the task
    origin, ω the angular velocity, both in T — to (v_p, ω) expressed in E,
    since v_p = v_O + ω × p.

    With the project's ẏ, whose ṗ is already the velocity of C itself, the p
    term drops: Gamma(R_TE, None) = λ = diag(R_TEᵀ, R_TEᵀ) (docs/conventions.md, tool-space rates). The
    thesis prints its App. B λ with the p × n terms, i.e. as this Γ.

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        p_TE: Position in T (m) of the point whose velocity is wanted, or None.

    Returns:
        Shape (6, 6).
    """
    Rt = np.asarray(R_TE, dtype=float).T
    G = np.zeros((6, 6))
    G[:3, :3] = Rt
    G[3:, 3:] = Rt
    if p_TE is not None:
        G[:3, 3:] = -Rt @ skew(p_TE)
    return G


def Lambda(R_TE, oat) -> np.ndarray:
    """Λ = diag(I, Φ_tool) · Γ · diag(I, Φ_task⁻¹) of §3.5, so ḣ = Λ ẏ (3.5.4).

    Here Φ_tool = I (tool rates are the angular velocity in E) and Φ_task⁻¹ of
    the thesis is :func:`drake_hfp.math.oat.Phi`; Γ is λ (no p term, ṗ is the
    velocity of C)::

        Λ = [[R_TEᵀ, 0], [0, R_TEᵀ · Phi(oat)]]

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        oat: Task OAT angles (O, A, T) of the pose, rad.

    Returns:
        Shape (6, 6); maps ẏ (m/s, rad/s OAT rates) to ḣ (m/s, rad/s in E).
    """
    Rt = np.asarray(R_TE, dtype=float).T
    L = np.zeros((6, 6))
    L[:3, :3] = Rt
    L[3:, 3:] = Rt @ Phi(oat)
    return L


def Lambda_dot(R_TE, omega_TE_T, oat, oat_dot) -> np.ndarray:
    """Exact dΛ/dt when E rotates at omega_TE_T (thesis eq. 3.5.6 needs it).

    With d(R_TEᵀ)/dt = −R_TEᵀ [ω]×::

        Λ̇ = [[−R_TEᵀ[ω]×, 0], [0, −R_TEᵀ[ω]× Phi + R_TEᵀ Phi_dot]]

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        omega_TE_T: Angular velocity of E in T, expressed in T, rad/s.
        oat: Task OAT angles of the pose, rad.
        oat_dot: Their rates, rad/s.

    Returns:
        Shape (6, 6), in 1/s.
    """
    Rt = np.asarray(R_TE, dtype=float).T
    Rt_w = -Rt @ skew(omega_TE_T)
    Ld = np.zeros((6, 6))
    Ld[:3, :3] = Rt_w
    Ld[3:, 3:] = Rt_w @ Phi(oat) + Rt @ Phi_dot(oat, oat_dot)
    return Ld


def tool_rates_from_task_rates(R_TE, oat, ydot) -> np.ndarray:
    """ḣ = Λ ẏ (thesis eq. 3.5.4), without forming Λ.

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        oat: Task OAT angles of the pose, rad.
        ydot: ẏ = (ṗ, Ȯ, Ȧ, Ṫ), m/s and rad/s.

    Returns:
        ḣ = (R_TEᵀ ṗ, R_TEᵀ ω_T), shape (6,): twist of C expressed in E.
    """
    ydot = np.asarray(ydot, dtype=float)
    zero = np.zeros(3)
    return tool_rates_and_accel(R_TE, zero, ydot[:3], zero, omega_from_oat_rates(oat, ydot[3:]), zero)[0]


def tool_accel_from_task_rates(R_TE, omega_TE_T, oat, ydot, yddot) -> np.ndarray:
    """ḧ = Λ ÿ + Λ̇ ẏ (thesis eq. 3.5.6), without forming Λ or Λ̇.

    Equals (R_TEᵀ(p̈ − ω_E × ṗ), R_TEᵀ(α − ω_E × ω)) with ω = Phi·oat_dot,
    α = Phi·oat_ddot + Phi_dot·oat_dot, ω_E = omega_TE_T.

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        omega_TE_T: Angular velocity of E in T, expressed in T, rad/s.
        oat: Task OAT angles of the pose, rad.
        ydot: ẏ = (ṗ, Ȯ, Ȧ, Ṫ), m/s and rad/s.
        yddot: ÿ = (p̈, Ö, Ä, T̈), m/s² and rad/s².

    Returns:
        d/dt of ḣ = Λ ẏ, shape (6,), m/s² and rad/s², in E.
    """
    R_TE = np.asarray(R_TE, dtype=float)
    ydot = np.asarray(ydot, dtype=float)
    yddot = np.asarray(yddot, dtype=float)
    w = omega_from_oat_rates(oat, ydot[3:])
    alpha = angular_acceleration(oat, ydot[3:], yddot[3:])
    omega_E = R_TE.T @ np.asarray(omega_TE_T, dtype=float)
    return tool_rates_and_accel(R_TE, omega_E, ydot[:3], yddot[:3], w, alpha)[1]


def tool_rates_and_accel(R_TE, omega_E, pdot, pddot, omega, alpha) -> tuple[np.ndarray, np.ndarray]:
    """ḣ = Λ ẏ and ḧ = Λ ÿ + Λ̇ ẏ (eqs. 3.5.4, 3.5.6) from the task-frame rates, in one pass.

    ḣ = (R_TEᵀ ṗ, R_TEᵀ ω), ḧ = (R_TEᵀ p̈ − ω_E × R_TEᵀ ṗ, R_TEᵀ α − ω_E × R_TEᵀ ω),
    using R_TEᵀ(ω_T × u) = (R_TEᵀ ω_T) × (R_TEᵀ u).

    Args:
        R_TE: Orientation of E in T, shape (3, 3).
        omega_E: Angular velocity of E in T, expressed in E, rad/s.
        pdot, pddot: velocity and acceleration of the point in T, m/s and m/s².
        omega, alpha: angular velocity and acceleration of the pose in T,
            expressed in T (e.g. from :func:`drake_hfp.math.oat.oat_kinematics`).

    Returns:
        (ḣ, ḧ), shape (6,) each, in E.
    """
    cols = np.asarray(R_TE, dtype=float).T @ np.column_stack((pdot, omega, pddot, alpha))
    hdot = np.concatenate((cols[:, 0], cols[:, 1]))
    hddot = np.concatenate((cols[:, 2] - cross3(omega_E, cols[:, 0]), cols[:, 3] - cross3(omega_E, cols[:, 1])))
    return hdot, hddot


def cross3(u, v) -> np.ndarray:
    """u × v of the first three entries (np.cross costs ~10x more for 3-vectors)."""
    return np.array(
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    )


def rotation_vector_from_R(R) -> np.ndarray:
    """Log map of SO(3): rotation vector u·θ of R, θ ∈ [0, π].

    Robust over the whole range: θ = atan2(|v|, (tr R − 1)/2) with
    v = vee(R − Rᵀ)/2 = sin θ · u; for small θ the factor θ/sin θ uses its
    series; for θ > π/2 the axis comes from the symmetric part
    (R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ, its sign from v.

    Args:
        R: Rotation matrix, shape (3, 3).

    Returns:
        u·θ in rad, shape (3,).
    """
    out = np.empty(3)
    rotation_vector_into(np.ascontiguousarray(R, dtype=float), out)
    return out


@numba.njit(cache=True)
def rotation_vector_into(R: np.ndarray, out: np.ndarray) -> None:
    """out ← the rotation vector of R (:func:`rotation_vector_from_R`, compiled)."""
    v0, v1, v2 = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    theta = math.atan2(s, c)
    if c >= 0.0:
        # theta <= pi/2: axis from the skew part.
        factor = 1.0 + theta * theta / 6.0 if theta < 1e-4 else theta / s
        out[0], out[1], out[2] = factor * v0, factor * v1, factor * v2
        return
    # theta > pi/2: the axis from the symmetric part B = (R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ.
    k, best = 0, -1e300
    for i in range(3):
        if R[i, i] - c > best:
            k, best = i, R[i, i] - c
    scale = 1.0 / math.sqrt(best * (1.0 - c))
    u0 = (0.5 * (R[0, k] + R[k, 0]) - (c if k == 0 else 0.0)) * scale
    u1 = (0.5 * (R[1, k] + R[k, 1]) - (c if k == 1 else 0.0)) * scale
    u2 = (0.5 * (R[2, k] + R[k, 2]) - (c if k == 2 else 0.0)) * scale
    if u0 * v0 + u1 * v1 + u2 * v2 < 0.0:
        u0, u1, u2 = -u0, -u1, -u2
    out[0], out[1], out[2] = theta * u0, theta * u1, theta * u2


def twist_angle_about_z(R) -> float:
    """Angle of the twist about z in the swing-twist split R = R_swing · Rz(θ).

    R_swing turns z without turning about it; θ = 2 atan2(q_z, q_w) for R's
    unit quaternion, i.e. θ = 2 atan2(R[1,0] − R[0,1], 1 + tr R), wrapped to
    (−π, π]. Used for the roll error about tool z that the tool-space hybrid
    controller keeps from the trajectory while the force aligns the tilt.

    Args:
        R: Rotation matrix, shape (3, 3).

    Returns:
        θ in rad (0 where the twist is undefined, a half-turn about an axis
        in the xy plane).
    """
    return twist_angle_z(np.ascontiguousarray(R, dtype=float))


@numba.njit(cache=True)
def twist_angle_z(R: np.ndarray) -> float:
    """:func:`twist_angle_about_z` of a (3, 3) array, compiled."""
    num = R[1, 0] - R[0, 1]
    den = 1.0 + R[0, 0] + R[1, 1] + R[2, 2]
    if abs(num) < 1e-15 and abs(den) < 1e-15:
        return 0.0
    theta = 2.0 * math.atan2(num, den)
    return theta - 2.0 * math.pi if theta > math.pi else (theta + 2.0 * math.pi if theta <= -math.pi else theta)


def pose_error_in_tool_frame(p_TC, R_TC, p_des, R_des) -> np.ndarray:
    """Pose error of C expressed in C (eq. 3.4.1; docs/thesis_in_code.md).

    e = (R_TCᵀ (p_des − p_TC), rotation vector of R_TCᵀ R_des); the
    rotational part is axis·angle with angle in [0, π], so that
    R_des = R_TC · exp([e_o]×).

    Args:
        p_TC: Actual position of C in T, m.
        R_TC: Actual orientation of C in T, shape (3, 3).
        p_des: Desired position in T, m.
        R_des: Desired orientation in T, shape (3, 3).

    Returns:
        (e_p in m, e_o in rad), shape (6,), both expressed in C.
    """
    return tool_frame_errors(p_TC, R_TC, p_des, R_des)[0]


def tool_frame_errors(p_TC, R_TC, p_des, R_des) -> tuple[np.ndarray, np.ndarray]:
    """(e, R_err): the pose error in the tool frame (thesis §3.5.1) and the rotation R_err = R_TCᵀ R_des.

    The thesis takes the desired pose into the actual tool frame, h_α = T y_α
    (eqs. 3.4.1, 3.5.1), and subtracts OAT angles there, e = h_des − h; here
    the desired pose in C is (R_TCᵀ (p_des − p_TC), R_TCᵀ R_des) and its
    orientation part is the rotation vector of R_err (docs/conventions.md), so no OAT
    angles are taken in the tool frame. :func:`pose_error_in_tool_frame` is
    e alone.
    """
    Rt = np.asarray(R_TC, dtype=float).T
    R_err = Rt @ np.asarray(R_des, dtype=float)
    e = np.empty(6)
    e[:3] = Rt @ (np.asarray(p_des, dtype=float) - np.asarray(p_TC, dtype=float))
    e[3:] = rotation_vector_from_R(R_err)
    return e, R_err
