"""The joint-space and task-space (OAT) steps: eqs. 3.2.1–3.2.2, eqs. 3.3.1–3.3.6, and the task-space hybrid
of §4.2 (eqs. 4.2.1–4.2.7); the torque out, shared by every step.
"""

import math

import numba
import numpy as np

from drake_hfp.control.hybrid import FREE, force_loop_nu, impact_switch
from drake_hfp.control.linalg import damped_solve_into, damped_wide_solve_into, rotate_pairs_into
from drake_hfp.control.vectors import P, U, W, X
from drake_hfp.kernel.dynamics import inverse_dynamics_views
from drake_hfp.kernel.kinematics import frame_kinematics_views, update_kinematics_views
from drake_hfp.kernel.model import data_views, model_views
from drake_hfp.math.oat import oat_near_into, phi_dot_into, phi_inv_into, wrap_angle_scalar

__all__ = ["STEP_SINGULAR", "torque_out", "joint_step", "task_step", "joint_state", "joint_acceleration"]

STEP_SINGULAR = -1.0  # task_step's return value at the OAT singularity A = ±π/2


_OAT_TOL = 1e-6


@numba.njit(cache=True)
def torque_out(m, d, qdd, J, wrench, has_wrench, effort, tau) -> float:
    """τ ← D q̈ + C q̇ − τ_g − Jᵀ F (eqs. 3.2.1, 3.3.4, 3.4.5), clipped to the effort limits; returns 1 if clipped."""
    n = d.J_T.shape[1]
    t = inverse_dynamics_views(m, d, qdd[:n], True)
    clipped = 0.0
    for i in range(n):
        value = t[i]
        if has_wrench:
            for k in range(6):
                value -= J[k, i] * wrench[k]
        if value > effort[i]:
            value, clipped = effort[i], 1.0
        elif value < -effort[i]:
            value, clipped = -effort[i], 1.0
        tau[i] = value
    return clipped


@numba.njit(cache=True)
def joint_step(model, data, p, u, x, w, tau) -> float:
    """τ = D(q̈_d + Kv ė + Kp e) + C + G, e = q_d − q (eqs. 3.2.1–3.2.2); returns 1 when a torque was clipped.

    ``x`` (no state) is unused: every step takes the same arguments.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    qdd = w[W.QDD]
    ref, ref_dot, ref_ddot, kp, kv = u[U.REF], u[U.REF_DOT], u[U.REF_DDOT], p[P.KP], p[P.KV]
    for i in range(q.shape[0]):
        qdd[i] = ref_ddot[i] + kv[i] * (ref_dot[i] - v[i]) + kp[i] * (ref[i] - q[i])
    return torque_out(m, d, qdd, d.J_T, u[U.WRENCH], False, p[P.EFFORT], tau)


@numba.njit(cache=True)
def task_step(model, data, p, u, x, w, tau) -> float:
    """Task computed torque (eqs. 3.3.1–3.3.6), or the task-space hybrid (§4.2) with ``p[P.HYBRID]``.

    y = (p_TC, OAT on the branch nearest y_des), ẏ = J0 q̇ with J0 = [Jv; Φ⁻¹ Jω] and
    J̇0 q̇ = [J̇v q̇; Φ⁻¹ (J̇ω q̇ − Φ̇ Φ⁻¹ ω)]; ν = ÿ_d + Kv(ẏ_d − ẏ) + Kp(y_d − y) with the angle
    errors wrapped; after the impact switch the selected task axes run the force PID of eq. 4.2.7 on the
    push along them; q̈ = J0*(ν − J̇0 q̇) (damped); τ = D q̈ + C − τ_g (− J_Tᵀ F_T for the hybrid).
    Returns 1 when a torque was clipped, 0 otherwise, :data:`STEP_SINGULAR` at A = ±π/2.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    frame_kinematics_views(m, d)
    if not _task_terms(d, u, w):
        return STEP_SINGULAR
    nu = w[W.NU]
    _task_position_nu(p, u, w, nu)
    wrench_T = w[W.WRENCH]
    hybrid = p[P.HYBRID] > 0.0
    if hybrid:
        rotate_pairs_into(d.R_TC, u[U.WRENCH], wrench_T)
        _task_force_nu(p, u, x, w[W.YDOT], wrench_T, nu)
    qdd = joint_acceleration(p, u, w, q.shape[0])
    return torque_out(m, d, qdd, d.J_T, wrench_T, hybrid, p[P.EFFORT], tau)


@numba.njit(cache=True)
def _task_terms(d, u, w) -> bool:
    """The task-space terms into the work buffer (eqs. 3.3.1–3.3.3); False at the OAT singularity A = ±π/2.

    y = (p_TC, OAT on the branch nearest y_des), ẏ = J0 q̇ with J0 = [Jv; Φ⁻¹ Jω],
    J̇0 q̇ = [J̇v q̇; Φ⁻¹ (J̇ω q̇ − Φ̇ Φ⁻¹ ω)], and the pose error e = y_d − y, its angles wrapped.
    """
    n = d.J_T.shape[1]
    v, y_d = u[U.QV][n : 2 * n], u[U.REF]
    J0, J0dv, V = w[W.J][: 6 * n].reshape((6, n)), w[W.JDV], w[W.V]
    oat, Pinv, Pd = w[W.OAT], w[W.PINV].reshape((3, 3)), w[W.PDOT].reshape((3, 3))
    for i in range(6):
        V[i] = 0.0
        for j in range(n):
            V[i] += d.J_T[i, j] * v[j]
    if oat_near_into(d.R_TC, y_d[3:], oat) < _OAT_TOL:
        return False
    phi_inv_into(oat[0], oat[1], Pinv)
    ydot, e = w[W.YDOT], w[W.E]
    for i in range(3):
        ydot[i] = V[i]
        ydot[3 + i] = Pinv[i, 0] * V[3] + Pinv[i, 1] * V[4] + Pinv[i, 2] * V[5]
    phi_dot_into(oat[0], oat[1], ydot[3], ydot[4], Pd)
    for i in range(3):
        for j in range(n):
            J0[i, j] = d.J_T[i, j]
            J0[3 + i, j] = Pinv[i, 0] * d.J_T[3, j] + Pinv[i, 1] * d.J_T[4, j] + Pinv[i, 2] * d.J_T[5, j]
    c = w[W.TASK_C]
    for i in range(3):
        c[i] = d.Jdotv_T[3 + i] - (Pd[i, 0] * ydot[3] + Pd[i, 1] * ydot[4] + Pd[i, 2] * ydot[5])
    for i in range(3):
        J0dv[i] = d.Jdotv_T[i]
        J0dv[3 + i] = Pinv[i, 0] * c[0] + Pinv[i, 1] * c[1] + Pinv[i, 2] * c[2]
    for i in range(3):
        e[i] = y_d[i] - d.p_TC[i]
        e[3 + i] = wrap_angle_scalar(y_d[3 + i] - oat[i])
    return True


@numba.njit(cache=True)
def _task_position_nu(p, u, w, nu) -> None:
    """ν = ÿ_d + Kv(ẏ_d − ẏ) + Kp(y_d − y) (eq. 3.3.4's outer loop), from the work buffer's terms."""
    yd_d, ydd_d, ydot, e = u[U.REF_DOT], u[U.REF_DDOT], w[W.YDOT], w[W.E]
    kp, kv = p[P.KP], p[P.KV]
    for i in range(6):
        nu[i] = ydd_d[i] + kv[i] * (yd_d[i] - ydot[i]) + kp[i] * e[i]


@numba.njit(cache=True)
def joint_state(m, u):
    """(q, q̇): views of the arm's n joint angles and rates in the input vector."""
    n = m.parent.shape[0]
    qv = u[U.QV]
    return qv[:n], qv[n : 2 * n]


@numba.njit(cache=True)
def joint_acceleration(p, u, w, n) -> np.ndarray:
    """q̈ = J*(ν − J̇q̇), J* the damped inverse of the law's 6×n Jacobian (eqs. 3.3.4–3.3.6, 3.4.5); the view of q̈.

    For n = 6 the damped inverse of the square J. For n > 6 the damped right pseudo-inverse
    J* = Jᵀ(J Jᵀ + λ² I)⁻¹ with the null-space posture task (docs/arms.md, "The controllers on n joints"):
    q̈ = z + J*(ν − J̇q̇ − J z), z = Kp,null (q_nom − q) − Kv,null q̇, which is J*(ν − J̇q̇) + (I − J*J) z.
    """
    nu, Jdv, rhs, qdd = w[W.NU], w[W.JDV], w[W.RHS], w[W.QDD][:n]
    for i in range(6):
        rhs[i] = nu[i] - Jdv[i]
    J = w[W.J][: 6 * n].reshape((6, n))
    A, LU, y = w[W.DLS_A].reshape((6, 6)), w[W.DLS_LU].reshape((6, 6)), w[W.DLS_Y]
    if n == 6:
        damped_solve_into(J, rhs, p[P.DLS_W0], p[P.DLS_LMAX], qdd, A, LU, y)
        return qdd
    z, b = w[W.NULL_Z][:n], w[W.NULL_RHS]
    qv, q_nom, kp, kv = u[U.QV], p[P.POSTURE], p[P.NULL_KP], p[P.NULL_KV]
    for j in range(n):
        z[j] = kp * (q_nom[j] - qv[j]) - kv * qv[n + j]
    for i in range(6):
        s = rhs[i]
        for j in range(n):
            s -= J[i, j] * z[j]
        b[i] = s
    damped_wide_solve_into(J, b, p[P.DLS_W0], p[P.DLS_LMAX], qdd, A, LU, y)
    for j in range(n):
        qdd[j] += z[j]
    return qdd


@numba.njit(cache=True)
def _task_force_nu(p, u, x, ydot, wrench_T, nu) -> None:
    """Impact switch, then ν on the selected task axes from the force law (eq. 4.2.7), in place."""
    dt, t = u[U.DT], u[U.T]
    f = u[U.WRENCH][:3]
    magnitude = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    switched = impact_switch(x, magnitude, t, p[P.IMPACT_F], p[P.IMPACT_N], dt)
    if x[X.MODE] != FREE:
        f_des, fd_des = u[U.F_DES], u[U.F_DES_DOT]
        for axis in range(3):
            if p[P.SELECT][axis] > 0.0:
                push = p[P.PUSH][axis]
                nu[axis], x[X.INTEGRAL][axis] = force_loop_nu(
                    p[P.KPF],
                    p[P.KVF],
                    p[P.KIF],
                    p[P.KDV],
                    p[P.ILIM],
                    f_des * push,
                    fd_des * push,
                    -wrench_T[axis],
                    x[X.F_PREV][axis],
                    ydot[axis],
                    x[X.INTEGRAL][axis],
                    dt,
                    not switched,
                )
    if dt > 0:
        for axis in range(3):
            x[X.F_PREV][axis] = -wrench_T[axis]
