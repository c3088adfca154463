"""The compiled control step: each controller's whole 1 kHz update as one numba call over flat arrays.

The five LeafSystems (joint, task and tool computed torque, task and tool hybrid) are thin adapters:
they copy their input ports into one input vector ``u``, call one of the steps below with the constant
parameter vector ``p`` built from their config, their discrete state ``x`` (HybridState) and a work
buffer, and write the torque. The kinematics and dynamics come from the kernel of
:mod:`drake_hfp.kernel` (built from the controller's own plant); nothing here allocates on the hot path
but small numba arrays. The laws, with the thesis equations:

* :func:`joint_step` — eqs. 3.2.1–3.2.2;
* :func:`task_step` — eqs. 3.3.1–3.3.6 (and §4.2, eqs. 4.2.1–4.2.7, with ``P_HYBRID``);
* :func:`tool_step` — eqs. 3.4.5–3.4.6 with the task → tool conversion of §3.5 (eqs. 3.5.4, 3.5.6)
  and App. B (B.5–B.6); with ``P_HYBRID`` the tool-space hybrid of §4.3 (eqs. 4.3.1–4.3.5, 4.4.7–4.4.8)
  and its options (:mod:`~drake_hfp.systems.tool_hybrid_options`,
  :mod:`~drake_hfp.systems.tool_hybrid_surface`).

The Python classes' docstrings describe each law in full; this module is their only implementation.
"""

import math

import numba
import numpy as np

from drake_hfp.frames import rotation_vector_into, twist_angle_z
from drake_hfp.kernel.algorithms import (
    _frame_kinematics,
    _inverse_dynamics,
    _update_kinematics,
    data_views,
    model_views,
)
from drake_hfp.oat import oat_near_into, oat_rates_into, oat_rotation_into, phi_dot_into, phi_inv_into
from drake_hfp.systems.contact_loss import count_weak, inertial_force_into, low_pass_into, search_advance
from drake_hfp.systems.hybrid_common import CONTACT, FREE, LOST, HybridState, force_loop_nu, impact_switch
from drake_hfp.systems.tool_hybrid_options import (
    contact_point_velocity_along,
    friction_belief,
    friction_split,
    normal_force_estimate,
    normal_within_cone,
    sliding_weight,
    update_friction,
)
from drake_hfp.systems.tool_hybrid_surface import (
    follow_surface,
    force_weight,
    normal_rate,
    projected_rate_damping,
    roll_keep,
    scaled_roll,
    update_normal_filter,
)

__all__ = [
    "joint_step",
    "task_step",
    "tool_step",
    "damped_solve_into",
    "alignment_error",
    "WORK_SIZE",
    "U_SIZE",
    "P_SIZE",
    "STEP_SINGULAR",
]

# --- the input vector u -------------------------------------------------------------------------
U_Q, U_V = 0, 6  # q, q̇ (rad, rad/s)
U_REF = 12  # y_des, ẏ_des, ÿ_des (task/tool: 3 × 6) or q_des, q̇_des, q̈_des (joint)
U_WRENCH = 30  # sensed wrench at C in C, (f, τ)
U_FDES, U_FDES_DOT = 36, 37
U_T, U_DT = 38, 39  # time of the update, its period (0 at initialisation)
U_HAS_WRENCH = 40  # 1 when the wrench port is connected (computed torque: the Jᵀf feed-forward)
U_SIZE = 41

# --- the parameter vector p ---------------------------------------------------------------------
P_KP, P_KV = 0, 6  # PD gains (6 each)
P_EFFORT = 12  # effort limits (6)
P_DLS_W0, P_DLS_LMAX = 18, 19  # damped least squares: threshold on |det J|, λ at w = 0
P_HYBRID = 20  # 1 for the hybrid controllers
P_KPF, P_KVF, P_KIF, P_KDV, P_ILIM = 21, 22, 23, 24, 25  # force loop (eqs. 4.2.7, 4.3.5)
P_IMPACT_F, P_IMPACT_N = 26, 27  # impact detection
# tool hybrid
P_HAS_RCF, P_RCF = 28, 29  # force axis: R_CF (9, row-major) when ≠ I
P_AL_KP, P_AL_KV = 38, 39  # alignment loop
P_FF, P_FF_COEF, P_FF_MAX, P_FF_VHALF = 40, 41, 47, 48  # feed-forward: on, filter coefficients (6), max rate, v½
P_LOSS_F, P_LOSS_N, P_LOSS_SPEED, P_LOSS_KV = 49, 50, 51, 52  # contact loss
P_EST, P_EST_VHALF, P_EST_MU, P_EST_TILT, P_EST_R = 53, 54, 55, 56, 57  # friction estimator
P_APP, P_APP_SPEED, P_IMP_T, P_IMP_D = 58, 59, 60, 61  # soft transition
P_SF, P_SF_AXIS, P_SF_COSMIN = 62, 63, 66  # surface following: on, approach axis in T (3), cos of the largest tilt
# task hybrid
P_SELECT, P_PUSH = 67, 70  # selected task axes (3 of 0/1), push direction in T (3)
# tool hybrid, contact loss (drake_hfp.systems.contact_loss): search distance, filter coefficient, load mass,
# its centre of mass from C in F (3)
P_LOSS_SEARCH, P_LOSS_ALPHA, P_LOAD_M, P_LOAD_R = 73, 74, 75, 76
P_EST_GAIN, P_EST_MIN = 79, 80  # friction estimator: μ̂ filter gain per period, smallest μ̂ believed
P_FF_FULL = 81  # feed-forward: |f| from which it is fed in full
P_SIZE = 82

# --- the work buffer ----------------------------------------------------------------------------
W_J, W_JDV, W_V = 0, 36, 42  # Jacobian (6×6), J̇q̇ (6), twist (6)
W_E, W_HD, W_HDD = 48, 54, 60  # pose error, desired rates (6 each)
W_RERR, W_RDES, W_R = 66, 75, 84  # 3×3 each
W_WD, W_AD = 93, 96  # desired ω, α (3 each)
W_NU, W_RHS, W_QDD = 99, 105, 111  # 6 each
W_A, W_LU = 117, 153  # 6×6 scratch matrices
W_Y, W_B = 189, 195  # 6 each
W_WR = 201  # wrench in the law's frame (6)
W_OAT, W_PINV, W_PDOT = 207, 210, 219  # task step: OAT (3), Φ⁻¹ (3×3), Φ̇ (3×3)
WORK_SIZE = 228

_X_MODE, _X_T_SWITCH, _X_IMPACTS, _X_LOSSES = (
    HybridState.MODE,
    HybridState.T_SWITCH,
    HybridState.IMPACTS,
    HybridState.LOSSES,
)
_X_INT, _X_FPREV, _X_FSWITCH = HybridState.INTEGRAL.start, HybridState.F_PREV.start, HybridState.F_SWITCH
_X_N0, _X_N1 = HybridState.NORMAL.start, HybridState.NORMAL.stop
_X_NR0, _X_NR1 = HybridState.NORMAL_RATE.start, HybridState.NORMAL_RATE.stop
_X_FC0, _X_FC1 = HybridState.F_CONTACT.start, HybridState.F_CONTACT.stop
_X_IN0, _X_IN1 = HybridState.INERTIAL.start, HybridState.INERTIAL.stop
_X_LP0, _X_LP1 = HybridState.LOSS_P.start, HybridState.LOSS_P.stop
_X_LA0, _X_LA1 = HybridState.LOSS_AXIS.start, HybridState.LOSS_AXIS.stop
_X_SEARCH = HybridState.SEARCH
_X_MU, _X_NE0, _X_NE1 = HybridState.FRICTION, HybridState.NORMAL_ESTIMATE.start, HybridState.NORMAL_ESTIMATE.stop
_X_READ = HybridState.FRICTION_READ

STEP_SINGULAR = -1.0  # task_step's return value at the OAT singularity A = ±π/2
_Z_AXIS = np.array([0.0, 0.0, 1.0])  # the force axis in the force frame F
_OAT_TOL = 1e-6


# --- small linear algebra -------------------------------------------------------------------------


@numba.njit(cache=True)
def _lu_factor(A, n):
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
def _lu_solve(LU, piv, b, x, n):
    """x ← A⁻¹ b from :func:`_lu_factor`'s factors."""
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
    det, piv = _lu_factor(LU, n)
    w = abs(det)
    if w >= w0:
        _lu_solve(LU, piv, b, x, n)
        return 0.0
    lam2 = lam_max * lam_max * (1.0 - w / w0) ** 2
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += J[i, k] * J[j, k]
            A[i, j] = s + (lam2 if i == j else 0.0)
    det, piv = _lu_factor(A, n)
    _lu_solve(A, piv, b, y, n)
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += J[k, i] * y[k]
        x[i] = s
    return lam2


@numba.njit(cache=True)
def _mul3(R, v, out):
    """out ← R v for a 3×3 R (numba's @ on such small arrays goes through BLAS: slower than this)."""
    for i in range(3):
        out[i] = R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2]
    return out


@numba.njit(cache=True)
def _mul3t(R, v, out):
    """out ← Rᵀ v for a 3×3 R."""
    for i in range(3):
        out[i] = R[0, i] * v[0] + R[1, i] * v[1] + R[2, i] * v[2]
    return out


@numba.njit(cache=True)
def _rotate_pairs_into(R, u, out):
    """out ← diag(R, R) u for a 6-vector u (R 3×3; out may not alias u)."""
    for h in (0, 3):
        for i in range(3):
            out[h + i] = R[i, 0] * u[h] + R[i, 1] * u[h + 1] + R[i, 2] * u[h + 2]


@numba.njit(cache=True)
def _torque_out(m, d, qdd, J, wrench, has_wrench, effort, tau) -> float:
    """τ ← D q̈ + C q̇ − τ_g − Jᵀ F (eqs. 3.2.1, 3.3.4, 3.4.5), clipped to the effort limits; returns 1 if clipped."""
    t = _inverse_dynamics(m, d, qdd, True)
    clipped = 0.0
    for i in range(6):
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


# --- joint space ------------------------------------------------------------------------------------


@numba.njit(cache=True)
def joint_step(model, data, p, u, x, w, tau) -> float:
    """τ = D(q̈_d + Kv ė + Kp e) + C + G, e = q_d − q (eqs. 3.2.1–3.2.2); returns 1 when a torque was clipped.

    ``x`` (no state) is unused: every step takes the same arguments.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = u[U_Q : U_Q + 6], u[U_V : U_V + 6]
    _update_kinematics(m, d, q, v)
    qdd = w[W_QDD : W_QDD + 6]
    for i in range(6):
        qdd[i] = u[U_REF + 12 + i] + p[P_KV + i] * (u[U_REF + 6 + i] - v[i]) + p[P_KP + i] * (u[U_REF + i] - q[i])
    return _torque_out(m, d, qdd, d.J_T, u[U_WRENCH : U_WRENCH + 6], False, p[P_EFFORT : P_EFFORT + 6], tau)


# --- task space (OAT) -------------------------------------------------------------------------------


@numba.njit(cache=True)
def _wrap(a):
    """a wrapped to (−π, π]."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@numba.njit(cache=True)
def task_step(model, data, p, u, x, w, tau) -> float:
    """Task computed torque (eqs. 3.3.1–3.3.6), or the task-space hybrid (§4.2) with ``p[P_HYBRID]``.

    y = (p_TC, OAT on the branch nearest y_des), ẏ = J0 q̇ with J0 = [Jv; Φ⁻¹ Jω] and
    J̇0 q̇ = [J̇v q̇; Φ⁻¹ (J̇ω q̇ − Φ̇ Φ⁻¹ ω)]; ν = ÿ_d + Kv(ẏ_d − ẏ) + Kp(y_d − y) with the angle
    errors wrapped; after the impact switch the selected task axes run the force PID of eq. 4.2.7 on the
    push along them; q̈ = J0*(ν − J̇0 q̇) (damped); τ = D q̈ + C − τ_g (− J_Tᵀ F_T for the hybrid).
    Returns 1 when a torque was clipped, 0 otherwise, :data:`STEP_SINGULAR` at A = ±π/2.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = u[U_Q : U_Q + 6], u[U_V : U_V + 6]
    y_d, yd_d, ydd_d = u[U_REF : U_REF + 6], u[U_REF + 6 : U_REF + 12], u[U_REF + 12 : U_REF + 18]
    _update_kinematics(m, d, q, v)
    _frame_kinematics(m, d)
    J0, J0dv, V = w[W_J : W_J + 36].reshape((6, 6)), w[W_JDV : W_JDV + 6], w[W_V : W_V + 6]
    oat, P, Pd = w[W_OAT : W_OAT + 3], w[W_PINV : W_PINV + 9].reshape((3, 3)), w[W_PDOT : W_PDOT + 9].reshape((3, 3))
    for i in range(6):
        V[i] = 0.0
        for j in range(6):
            V[i] += d.J_T[i, j] * v[j]
    if oat_near_into(d.R_TC, y_d[3:], oat) < _OAT_TOL:
        return STEP_SINGULAR
    phi_inv_into(oat[0], oat[1], P)
    ydot, e = w[W_Y : W_Y + 6], w[W_E : W_E + 6]
    for i in range(3):
        ydot[i] = V[i]
        ydot[3 + i] = P[i, 0] * V[3] + P[i, 1] * V[4] + P[i, 2] * V[5]
    phi_dot_into(oat[0], oat[1], ydot[3], ydot[4], Pd)
    for i in range(3):
        for j in range(6):
            J0[i, j] = d.J_T[i, j]
            J0[3 + i, j] = P[i, 0] * d.J_T[3, j] + P[i, 1] * d.J_T[4, j] + P[i, 2] * d.J_T[5, j]
    c = w[W_B : W_B + 6]
    for i in range(3):
        c[i] = d.Jdotv_T[3 + i] - (Pd[i, 0] * ydot[3] + Pd[i, 1] * ydot[4] + Pd[i, 2] * ydot[5])
    for i in range(3):
        J0dv[i] = d.Jdotv_T[i]
        J0dv[3 + i] = P[i, 0] * c[0] + P[i, 1] * c[1] + P[i, 2] * c[2]
    nu = w[W_NU : W_NU + 6]
    for i in range(3):
        e[i] = y_d[i] - d.p_TC[i]
        e[3 + i] = _wrap(y_d[3 + i] - oat[i])
    for i in range(6):
        nu[i] = ydd_d[i] + p[P_KV + i] * (yd_d[i] - ydot[i]) + p[P_KP + i] * e[i]
    wrench_T = w[W_WR : W_WR + 6]
    hybrid = p[P_HYBRID] > 0.0
    if hybrid:
        _rotate_pairs_into(d.R_TC, u[U_WRENCH : U_WRENCH + 6], wrench_T)
        _task_force_nu(p, u, x, ydot, wrench_T, nu)
    rhs, qdd = w[W_RHS : W_RHS + 6], w[W_QDD : W_QDD + 6]
    for i in range(6):
        rhs[i] = nu[i] - J0dv[i]
    damped_solve_into(
        J0,
        rhs,
        p[P_DLS_W0],
        p[P_DLS_LMAX],
        qdd,
        w[W_A : W_A + 36].reshape((6, 6)),
        w[W_LU : W_LU + 36].reshape((6, 6)),
        w[W_B : W_B + 6],
    )
    return _torque_out(m, d, qdd, d.J_T, wrench_T, hybrid, p[P_EFFORT : P_EFFORT + 6], tau)


@numba.njit(cache=True)
def _task_force_nu(p, u, x, ydot, wrench_T, nu) -> None:
    """Impact switch, then ν on the selected task axes from the force law (eq. 4.2.7), in place."""
    dt, t = u[U_DT], u[U_T]
    f = u[U_WRENCH : U_WRENCH + 3]
    magnitude = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    switched = impact_switch(x, magnitude, t, p[P_IMPACT_F], p[P_IMPACT_N], dt)
    if x[_X_MODE] != FREE:
        f_des, fd_des = u[U_FDES], u[U_FDES_DOT]
        for axis in range(3):
            if p[P_SELECT + axis] > 0.0:
                push = p[P_PUSH + axis]
                nu[axis], x[_X_INT + axis] = force_loop_nu(
                    p[P_KPF],
                    p[P_KVF],
                    p[P_KIF],
                    p[P_KDV],
                    p[P_ILIM],
                    f_des * push,
                    fd_des * push,
                    -wrench_T[axis],
                    x[_X_FPREV + axis],
                    ydot[axis],
                    x[_X_INT + axis],
                    dt,
                    not switched,
                )
    if dt > 0:
        for axis in range(3):
            x[_X_FPREV + axis] = -wrench_T[axis]


# --- tool space -------------------------------------------------------------------------------------


@numba.njit(cache=True)
def alignment_error(f_C: np.ndarray, min_force: float) -> np.ndarray:
    """Rotation vector (in C) that turns tool z onto the push direction −f_C/|f_C| (§4.3).

    f_C is the environment's force on the tool; the tool pushes along −f_C,
    so aligning z with −f_C puts the whole contact force on the controlled
    axis. Only its x, y components are non-zero. Zero when |f_C| < min_force.
    """
    norm = math.sqrt(f_C[0] ** 2 + f_C[1] ** 2 + f_C[2] ** 2)
    if norm < min_force:
        return np.zeros(3)
    d0, d1, d2 = -f_C[0] / norm, -f_C[1] / norm, -f_C[2] / norm
    s = math.hypot(d0, d1)  # |z × d|
    angle = math.atan2(s, d2)
    if s < 1e-12:
        return np.zeros(3) if d2 > 0 else np.array([math.pi, 0.0, 0.0])
    return np.array([-d1 / s * angle, d0 / s * angle, 0.0])


@numba.njit(cache=True)
def _tool_terms(d, u, w) -> None:
    """The desired trajectory converted to the actual tool frame C, and the actual rates (§3.5, App. B).

    Into the work buffer: 𝔍 = λJ (eq. B.5), ḣ = 𝔍 q̇ (eq. 3.4.2), 𝔍̇q̇ = λJ̇q̇ + λ̇Jq̇ = λJ̇q̇ − (ω_C × v_C, 0)
    (eq. B.6), e = (R_TCᵀ(p_d − p), rotation vector of R_err = R_TCᵀ R_d), ḣ_d = Λẏ_d (eq. 3.5.4) and
    ḧ_d = Λÿ_d + Λ̇ẏ_d (eq. 3.5.6) as (R_TCᵀ p̈_d − ω_C × R_TCᵀ ṗ_d, R_TCᵀ α_d − ω_C × R_TCᵀ ω_d).
    """
    v = u[U_V : U_V + 6]
    y_d, yd_d, ydd_d = u[U_REF : U_REF + 6], u[U_REF + 6 : U_REF + 12], u[U_REF + 12 : U_REF + 18]
    J, Jdv, V = w[W_J : W_J + 36].reshape((6, 6)), w[W_JDV : W_JDV + 6], w[W_V : W_V + 6]
    e, hd, hdd = w[W_E : W_E + 6], w[W_HD : W_HD + 6], w[W_HDD : W_HDD + 6]
    R_err, R_des = w[W_RERR : W_RERR + 9].reshape((3, 3)), w[W_RDES : W_RDES + 9].reshape((3, 3))
    wd, ad = w[W_WD : W_WD + 3], w[W_AD : W_AD + 3]
    R = d.R_TC
    for i in range(6):
        V[i] = 0.0
        for j in range(6):
            J[i, j] = d.J_C[i, j]
            V[i] += J[i, j] * v[j]
        Jdv[i] = d.Jdotv_C[i]
    Jdv[0] -= V[4] * V[2] - V[5] * V[1]
    Jdv[1] -= V[5] * V[0] - V[3] * V[2]
    Jdv[2] -= V[3] * V[1] - V[4] * V[0]
    oat_rotation_into(y_d[3], y_d[4], y_d[5], R_des)
    oat_rates_into(y_d[3], y_d[4], yd_d[3], yd_d[4], yd_d[5], ydd_d[3], ydd_d[4], ydd_d[5], wd, ad)
    for i in range(3):
        e[i] = hd[i] = hdd[i] = hd[3 + i] = hdd[3 + i] = 0.0
        for k in range(3):
            e[i] += R[k, i] * (y_d[k] - d.p_TC[k])
            hd[i] += R[k, i] * yd_d[k]
            hdd[i] += R[k, i] * ydd_d[k]
            hd[3 + i] += R[k, i] * wd[k]
            hdd[3 + i] += R[k, i] * ad[k]
        for j in range(3):
            R_err[i, j] = R[0, i] * R_des[0, j] + R[1, i] * R_des[1, j] + R[2, i] * R_des[2, j]
    wx, wy, wz = V[3], V[4], V[5]
    for h in (0, 3):  # ḧ_d −= ω_C × ḣ_d, translational and rotational halves
        a0, a1, a2 = hd[h], hd[h + 1], hd[h + 2]
        hdd[h] -= wy * a2 - wz * a1
        hdd[h + 1] -= wz * a0 - wx * a2
        hdd[h + 2] -= wx * a1 - wy * a0
    rotation_vector_into(R_err, e[3:])


@numba.njit(cache=True)
def _to_force_frame(p, w) -> None:
    """Re-expresses e, ḣ_d, ḧ_d, ḣ (in place), R_err (as R_FC R_err R_CF) and the wrench in F = C·R_CF."""
    R_CF = p[P_RCF : P_RCF + 9].reshape((3, 3))
    R_FC = R_CF.T
    tmp = w[W_Y : W_Y + 6]
    for o in (W_E, W_HD, W_HDD, W_V, W_WR):
        _rotate_pairs_into(R_FC, w[o : o + 6], tmp)
        w[o : o + 6] = tmp
    R_err, M = w[W_RERR : W_RERR + 9].reshape((3, 3)), w[W_A : W_A + 9].reshape((3, 3))
    M[:, :] = R_FC @ R_err @ R_CF
    R_err[:, :] = M


@numba.njit(cache=True)
def tool_step(model, data, p, u, x, w, tau) -> float:
    """Tool computed torque (eqs. 3.4.5–3.4.6), or the tool-space hybrid (§4.3) with ``p[P_HYBRID]``.

    ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e in C (or in the force frame F); the hybrid overwrites the force axis,
    the tilt and the roll after the impact switch (:class:`~drake_hfp.systems.tool_hybrid.ToolHybrid`);
    q̈ = 𝔍*(ν − 𝔍̇ q̇) (damped); τ = D q̈ + C − τ_g − 𝔍ᵀ F_C with the sensed wrench fed forward
    (eq. 4.4.7). ``x`` is the hybrid state (unused by the computed-torque law). Returns 1 when a torque
    was clipped.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = u[U_Q : U_Q + 6], u[U_V : U_V + 6]
    _update_kinematics(m, d, q, v)
    _frame_kinematics(m, d)
    _tool_terms(d, u, w)
    wrench_C, wrench = u[U_WRENCH : U_WRENCH + 6], w[W_WR : W_WR + 6]
    wrench[:] = wrench_C
    J_C = w[W_J : W_J + 36].reshape((6, 6))
    hybrid = p[P_HYBRID] > 0.0
    nu = w[W_NU : W_NU + 6]
    if not hybrid:
        _position_nu(p, w, nu)
    else:
        _tool_hybrid_nu(p, u, x, w, d.R_TC, d.p_TC, nu)
    rhs, qdd = w[W_RHS : W_RHS + 6], w[W_QDD : W_QDD + 6]
    for i in range(6):
        rhs[i] = nu[i] - w[W_JDV + i]
    damped_solve_into(
        J_C,
        rhs,
        p[P_DLS_W0],
        p[P_DLS_LMAX],
        qdd,
        w[W_A : W_A + 36].reshape((6, 6)),
        w[W_LU : W_LU + 36].reshape((6, 6)),
        w[W_B : W_B + 6],
    )
    has_wrench = hybrid or u[U_HAS_WRENCH] > 0.0
    return _torque_out(m, d, qdd, J_C, wrench_C, has_wrench, p[P_EFFORT : P_EFFORT + 6], tau)


@numba.njit(cache=True)
def _position_nu(p, w, nu) -> None:
    """ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e (eq. 3.4.6), from the work buffer's terms."""
    for i in range(6):
        nu[i] = w[W_HDD + i] + p[P_KV + i] * (w[W_HD + i] - w[W_V + i]) + p[P_KP + i] * w[W_E + i]


@numba.njit(cache=True)
def _tool_hybrid_nu(p, u, x, w, R_TC, p_TC, nu) -> None:
    """The tool-space hybrid's ν in C (§4.3): the position law, then the contact modes' overwrites."""
    has_rcf = p[P_HAS_RCF] > 0.0
    if has_rcf:
        _to_force_frame(p, w)
    R_TF = w[W_R : W_R + 9].reshape((3, 3))
    if has_rcf:
        R_CF = p[P_RCF : P_RCF + 9].reshape((3, 3))
        for i in range(3):
            for j in range(3):
                R_TF[i, j] = R_TC[i, 0] * R_CF[0, j] + R_TC[i, 1] * R_CF[1, j] + R_TC[i, 2] * R_CF[2, j]
    else:
        R_TF[:, :] = R_TC
    e, hd, hdd, hdot, wrench = (
        w[W_E : W_E + 6],
        w[W_HD : W_HD + 6],
        w[W_HDD : W_HDD + 6],
        w[W_V : W_V + 6],
        w[W_WR : W_WR + 6],
    )
    dt, t = u[U_DT], u[U_T]
    magnitude = math.sqrt(wrench[0] ** 2 + wrench[1] ** 2 + wrench[2] ** 2)
    switched = impact_switch(x, magnitude, t, p[P_IMPACT_F], p[P_IMPACT_N], dt)
    evidence = _contact_evidence(p, x, wrench, dt, switched)
    if switched:
        x[_X_FSWITCH] = -wrench[2]
    if x[_X_MODE] != FREE and p[P_SF] > 0.0:
        axis = p[P_SF_AXIS : P_SF_AXIS + 3]
        follow_surface(e, hd, hdd, _mul3t(R_TF, axis, w[W_B : W_B + 3]), hdot[3:], p[P_SF_COSMIN])
    _position_nu(p, w, nu)
    if x[_X_MODE] != FREE and p[P_SF] > 0.0:
        projected_rate_damping(
            nu, hdot, _mul3t(R_TF, p[P_SF_AXIS : P_SF_AXIS + 3], np.empty(3)), p[P_KV], p[P_KV + 1], p[P_SF_COSMIN]
        )
    if x[_X_MODE] == FREE and p[P_APP] > 0.0:
        kp, kv = p[P_KP + 2], p[P_KV + 2]
        if kv > 0 and hd[2] + kp / kv * e[2] > p[P_APP_SPEED]:
            nu[2] = kv * (p[P_APP_SPEED] - hdot[2])
    if x[_X_MODE] != FREE:
        switched = _update_contact_loss(p, x, evidence, p_TC, R_TF, dt) or switched
        f = _controlled_force(p, x, w, R_TF, dt, switched)
        _contact_nu(p, u, x, w, f, R_TF, nu, not switched)
        _weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu)
    if dt > 0:
        x[_X_FPREV] = -wrench[2]
    _record_inertial_force(p, x, hdot, nu, dt)
    if has_rcf:  # ν back to C
        tmp = w[W_Y : W_Y + 6]
        _rotate_pairs_into(p[P_RCF : P_RCF + 9].reshape((3, 3)), nu, tmp)
        nu[:] = tmp


@numba.njit(cache=True)
def _update_contact_loss(p, x, evidence, p_TC, R_TF, dt) -> bool:
    """CONTACT → LOST on weak contact evidence; LOST → CONTACT when it is strong again (True then).

    ``evidence`` is |f̂|, the low-passed contact-force estimate (:func:`_contact_evidence`). Weak samples
    (|f̂| < the loss threshold) count up, others down (:func:`~drake_hfp.systems.contact_loss.count_weak`);
    at ``samples`` the loss is declared and its pose recorded (the search starts there). Contact is
    regained after ``impact.samples`` samples with |f̂| over the impact threshold (hysteresis).
    """
    if dt <= 0:
        return False
    if x[_X_MODE] == CONTACT:
        x[_X_LOSSES], lost = count_weak(x[_X_LOSSES], evidence < p[P_LOSS_F], p[P_LOSS_N])
        if lost:
            x[_X_MODE], x[_X_IMPACTS], x[_X_SEARCH] = LOST, 0.0, 0.0
            for i in range(3):
                x[_X_LP0 + i], x[_X_LA0 + i] = p_TC[i], R_TF[i, 2]
        return False
    x[_X_IMPACTS] = x[_X_IMPACTS] + 1.0 if evidence > p[P_IMPACT_F] else 0.0
    if x[_X_IMPACTS] >= p[P_IMPACT_N]:
        x[_X_MODE], x[_X_LOSSES] = CONTACT, 0.0
        return True
    return False


@numba.njit(cache=True)
def _contact_evidence(p, x, wrench, dt, restart) -> float:
    """|f̂|: the contact-force estimate f + m a_cm, low-passed (docs/contact_loss.md), updated in place.

    f is the sensed force, m a_cm the tool's own inertial force predicted two updates ago (the sensor
    reading used now was taken under the torque of that update). ``restart`` (the impact switch) sets the
    filter to the present estimate, so the first samples of a contact are not weak by the filter's lag.
    """
    f_f = x[_X_FC0:_X_FC1]
    est = np.empty(3)
    for i in range(3):
        est[i] = wrench[i] + x[_X_IN0 + i]
    if restart:
        return low_pass_into(f_f, est, 1.0)
    if dt > 0:
        return low_pass_into(f_f, est, p[P_LOSS_ALPHA])
    return low_pass_into(f_f, est, 0.0)


@numba.njit(cache=True)
def _record_inertial_force(p, x, hdot, nu, dt) -> None:
    """Shifts the inertial-force history and records m a_cm for this update's ν (in F)."""
    if dt <= 0:
        return
    for i in range(3):
        x[_X_IN0 + i] = x[_X_IN0 + 3 + i]
    inertial_force_into(
        p[P_LOAD_M], p[P_LOAD_R : P_LOAD_R + 3], hdot[:3], hdot[3:], nu[:3], nu[3:], x[_X_IN0 + 3 : _X_IN1]
    )


@numba.njit(cache=True)
def _weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu) -> None:
    """Overwrites ν where the force is too weak to steer by (in place): the frozen alignment, the search.

    In contact with |f̂| under the loss threshold the tilt only damps its rate (ν_tilt = −Kv ω) and the
    feed-forward's filter restarts when the force is back. After a declared loss (mode 2) the tool holds
    the pose of the loss and moves along the force axis a of that moment at most ``search_distance`` D,
    at the approach speed, then holds there; while no push is asked for (f_des under the loss threshold,
    a lift-off) it backs away instead, to −D (s moves toward ±D, :func:`search_advance`):
    ν_xyz = (kv²/4) e + kv (ṡ a − ḣ) toward p_loss + s a (critically damped, so the speed along a stays
    under the approach speed), and the tilt holds a (:func:`alignment_error`).
    The roll keeps following the trajectory.
    """
    hdot = w[W_V : W_V + 6]
    kv_al = p[P_AL_KV]
    if x[_X_MODE] == CONTACT:
        if evidence < p[P_LOSS_F]:
            nu[3], nu[4] = -kv_al * hdot[3], -kv_al * hdot[4]
            x[_X_N0:_X_N1] = 0.0
        return
    if x[_X_MODE] != LOST:
        return
    speed = min(p[P_LOSS_SPEED], p[P_APP_SPEED]) if p[P_APP] > 0.0 else p[P_LOSS_SPEED]
    goal = p[P_LOSS_SEARCH] if u[U_FDES] >= p[P_LOSS_F] else -p[P_LOSS_SEARCH]  # search, or lift off
    s, rate = search_advance(x[_X_SEARCH], speed, u[U_DT], goal)
    x[_X_SEARCH] = s
    axis_T, target = x[_X_LA0:_X_LA1], np.empty(3)
    for i in range(3):
        target[i] = x[_X_LP0 + i] + s * axis_T[i] - p_TC[i]
    e, axis = _mul3t(R_TF, target, np.empty(3)), _mul3t(R_TF, axis_T, np.empty(3))
    kv = p[P_LOSS_KV]
    for i in range(3):  # critically damped: Kp = Kv² / 4
        nu[i] = 0.25 * kv * kv * e[i] + kv * (rate * axis[i] - hdot[i])
    tilt = alignment_error(-axis, 0.0)
    nu[3] = p[P_AL_KP] * tilt[0] - kv_al * hdot[3]
    nu[4] = p[P_AL_KP] * tilt[1] - kv_al * hdot[4]


@numba.njit(cache=True)
def _controlled_force(p, x, w, R_TF, dt, reset) -> np.ndarray:
    """The force the alignment and the force loop use: sensed, or its normal-force estimate (friction).

    μ̂ is learned while the contact point slips tangent to the normal estimate (a tool turning about the
    ball centre counts, an approach does not). Once it is believed
    (:func:`~drake_hfp.systems.tool_hybrid_options.friction_belief`, b), the estimate f − w b a_f v̂
    removes the friction part along the contact point's velocity with the sliding weight w
    (:func:`~drake_hfp.systems.tool_hybrid_options.normal_force_estimate`) and the alignment turns to
    the normal estimate of :func:`_update_normal_estimate` (held within the friction cone at rest).
    Below the belief the sensed force is used as it is (a frictionless surface: nothing removed).
    """
    wrench, hdot = w[W_WR : W_WR + 6], w[W_V : W_V + 6]
    if p[P_EST] <= 0.0:
        return wrench[:3].copy()
    f = wrench[:3]
    d = _contact_direction(p, x, f, R_TF)
    v = contact_point_velocity_along(hdot[:3], hdot[3:], p[P_EST_R], d)
    weight = sliding_weight(v, _Z_AXIS, p[P_EST_VHALF], p[P_EST_TILT])
    slip = sliding_weight(v, d, p[P_EST_VHALF], p[P_EST_TILT])  # the contact point slips, tangent to the normal
    sliding = sliding_weight(hdot[:3], d, p[P_EST_VHALF], p[P_EST_TILT]) ** 4  # the ball centre clearly slides
    if dt > 0 and x[_X_MODE] == CONTACT:
        x[_X_MU] = update_friction(x[_X_MU], f, v, slip, p[P_EST_MU], p[P_EST_GAIN])
        a_friction, perp = friction_split(f, v, p[P_EST_MU])
        x[_X_READ] = -a_friction / perp * slip if perp > 0.0 else 0.0
    belief = friction_belief(x[_X_MU], p[P_EST_MIN])
    if dt > 0 or reset:
        f_n = normal_force_estimate(f, v, belief, p[P_EST_MU])
        _update_normal_estimate(p, x, f, f_n, sliding, x[_X_MU] * belief, R_TF, reset)
    return normal_force_estimate(f, v, weight * belief, p[P_EST_MU])


@numba.njit(cache=True)
def _contact_direction(p, x, f, R_TF) -> np.ndarray:
    """Where the contact point is from the ball centre (unit, in F): the normal estimate, else −f/|f|, else z."""
    n = x[_X_NE0:_X_NE1]
    if x[_X_MODE] == CONTACT and not (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        return _mul3t(R_TF, n, np.empty(3))
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P_LOSS_F]:
        return _Z_AXIS
    return -f / norm


@numba.njit(cache=True)
def _update_normal_estimate(p, x, f, f_n, weight, tan_cone, R_TF, reset) -> None:
    """The push direction (in T) the alignment turns to: the estimate's while sliding, held at rest.

    n ← normalise((1 − w) n_cone + w d_n): d_n the direction of the normal-force estimate, n_cone the
    last estimate turned just enough that the sensed direction lies within the friction cone atan μ̂
    around it (:func:`~drake_hfp.systems.tool_hybrid_options.normal_within_cone`; static friction at
    rest holds the force anywhere in the cone), w = w_s⁴ of the sliding weight w_s: the velocity's
    direction is that of the slip only while the ball clearly slides (at a few mm/s it carries the
    penetration rate and the tool's wobble). Restarts at d_n at the switch and on re-contact; holds
    below the loss threshold.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    norm_n = math.sqrt(f_n[0] * f_n[0] + f_n[1] * f_n[1] + f_n[2] * f_n[2])
    if norm < p[P_LOSS_F] or norm_n == 0.0:
        return
    d_n = _mul3(R_TF, -f_n / norm_n, np.empty(3))
    n = x[_X_NE0:_X_NE1]
    if reset or (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        n[:] = d_n
        return
    cone = normal_within_cone(n, _mul3(R_TF, -f / norm, np.empty(3)), tan_cone)
    m = (1.0 - weight) * cone + weight * d_n
    n[:] = m / math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])


@numba.njit(cache=True)
def _alignment_force(p, x, f, R_TF) -> np.ndarray:
    """The force the alignment turns tool z against: f, or |f| along the normal estimate once friction is believed."""
    if p[P_EST] <= 0.0 or friction_belief(x[_X_MU], p[P_EST_MIN]) <= 0.0:
        return f
    n = x[_X_NE0:_X_NE1]
    if n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0:
        return f
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    return -norm * _mul3t(R_TF, n, np.empty(3))


@numba.njit(cache=True)
def _contact_nu(p, u, x, w, f, R_TF, nu, advance) -> None:
    """Overwrites ν's z, rx, ry, rz entries in the contact modes (in place); f: the controlled force."""
    hd, hdd, hdot = w[W_HD : W_HD + 6], w[W_HDD : W_HDD + 6], w[W_V : W_V + 6]
    roll_error = twist_angle_z(w[W_RERR : W_RERR + 9].reshape((3, 3)))
    nu[5] = hdd[5] + p[P_KV + 5] * (hd[5] - hdot[5]) + p[P_KP + 5] * roll_error
    if x[_X_MODE] == LOST:  # the search and hold: _weak_force_nu
        return
    dt, t = u[U_DT], u[U_T]
    f_des, f_des_dot = u[U_FDES], u[U_FDES_DOT]
    phase = (t - x[_X_T_SWITCH]) / p[P_IMP_T] if p[P_APP] > 0.0 else -1.0
    if 0.0 <= phase < 1.0:
        nu[2] = _impedance_nu(p, phase, f_des, f_des_dot, -f[2], x[_X_FSWITCH], hdot[2])
    else:
        nu[2], x[_X_INT] = force_loop_nu(
            p[P_KPF],
            p[P_KVF],
            p[P_KIF],
            p[P_KDV],
            p[P_ILIM],
            f_des,
            f_des_dot,
            -f[2],
            x[_X_FPREV],
            hdot[2],
            x[_X_INT],
            dt,
            advance,
        )
    _tilt_nu(p, x, w, f, R_TF, dt, not advance, nu)


@numba.njit(cache=True)
def _impedance_nu(p, tau, f_des, f_des_dot, f, f_switch, rate) -> float:
    """ν_z = Kpf (f_r − f) − D_imp ḣ_z (+ Kvf ḟ_r) on f_r ramped from f(t_sw) to f_des (quintic in τ).

    No integral in this phase (it starts at zero at its end, so ∫_{t_sw} of eq. 4.3.5 becomes ∫ from
    the end of the phase).
    """
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / p[P_IMP_T]
    f_ref = f_switch + (f_des - f_switch) * s
    f_ref_dot = f_des_dot * s + (f_des - f_switch) * ds
    return p[P_KPF] * (f_ref - f) + p[P_KVF] * f_ref_dot - p[P_IMP_D] * rate


@numba.njit(cache=True)
def _tilt_nu(p, x, w, f, R_TF, dt, reset, nu) -> None:
    """ν_rx,ry = Kp e_align + Kv (w_v w_f ω_n − ω) (§4.3 alignment; ω_n = 0 without the feed-forward).

    e_align turns tool z toward f, or toward the normal estimate once friction is believed
    (:func:`_alignment_force`). ω_n is the rate of the *sensed* force direction, weighted by the sliding
    speed w_v = |v|⁴/(|v|⁴ + v½⁴) and by the force w_f (a smooth step from the loss threshold to
    ``feedforward_full_force``, :func:`~drake_hfp.systems.tool_hybrid_surface.force_weight`); with
    the estimator on its roll part about the sliding direction is scaled by
    :func:`~drake_hfp.systems.tool_hybrid_surface.roll_keep` for the friction of :func:`_roll_friction`
    (docs/surface_following.md).
    """
    hdot = w[W_V : W_V + 6]
    e_align = alignment_error(_alignment_force(p, x, f, R_TF), p[P_LOSS_F])
    r0, r1 = 0.0, 0.0
    if p[P_FF] > 0.0:
        v2 = hdot[0] * hdot[0] + hdot[1] * hdot[1]
        vh2 = p[P_FF_VHALF] * p[P_FF_VHALF]
        sensed = w[W_WR : W_WR + 3]
        weight = (
            v2
            * v2
            / (v2 * v2 + vh2 * vh2)
            * force_weight(math.sqrt(sensed[0] ** 2 + sensed[1] ** 2 + sensed[2] ** 2), p[P_LOSS_F], p[P_FF_FULL])
        )
        rate = _normal_feedforward(p, x, sensed, R_TF, dt, reset) * weight
        if p[P_EST] > 0.0:
            rate = scaled_roll(
                rate, hdot[0], hdot[1], v2, roll_keep(math.sqrt(v2), _roll_friction(p, x), p[P_AL_KV], p[P_EST_R])
            )
        r0, r1 = rate[0], rate[1]
    nu[3] = p[P_AL_KP] * e_align[0] + p[P_AL_KV] * (r0 - hdot[3])
    nu[4] = p[P_AL_KP] * e_align[1] + p[P_AL_KV] * (r1 - hdot[4])


@numba.njit(cache=True)
def _roll_friction(p, x) -> float:
    """The friction the roll feed-forward is scaled for: max(b μ̂, b_now μ_now), b the belief of each.

    μ_now = |a_f|/|f_⊥| times the slip weight, this sample's reading of the friction opposing the
    contact point's slip (:func:`~drake_hfp.systems.tool_hybrid_options.friction_split`): it is there
    from the first sample of a slide, before μ̂ is learned; on a frictionless surface it reads the
    few hundredths of a not quite tangent velocity.
    """
    now = x[_X_READ]
    return max(x[_X_MU] * friction_belief(x[_X_MU], p[P_EST_MIN]), now * friction_belief(now, p[P_EST_MIN]))


@numba.njit(cache=True)
def _normal_feedforward(p, x, f, R_TF, dt, reset) -> np.ndarray:
    """ω_n in F: the filtered push direction's angular velocity (0 below the loss threshold).

    The filter (state in T) restarts at the measured direction at the switch and when contact is
    regained (``reset``); it advances once per period.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P_LOSS_F]:
        return np.zeros(3)
    push = np.empty(3)
    for i in range(3):
        push[i] = -f[i] / norm
    d = _mul3(R_TF, push, np.empty(3))
    d_f, d_rate = x[_X_N0:_X_N1], x[_X_NR0:_X_NR1]
    if reset or (d_f[0] == 0.0 and d_f[1] == 0.0 and d_f[2] == 0.0):
        d_f[:] = d
        d_rate[:] = 0.0
    elif dt > 0:
        c = p[P_FF_COEF : P_FF_COEF + 6]
        update_normal_filter(d_f, d_rate, d, (c[0], c[1], c[2], c[3], c[4], c[5]))
    return _mul3t(R_TF, normal_rate(d_f, d_rate, p[P_FF_MAX]), np.empty(3))
