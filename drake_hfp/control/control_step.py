"""The compiled control step: each controller's whole 1 kHz update as one numba call over flat arrays.

The five LeafSystems (joint, task and tool computed torque, task and tool hybrid) are thin adapters:
they copy their input ports into one input vector ``u``, call one of the steps below with the constant
parameter vector ``p`` built from their config, their discrete state ``x`` (the hybrid state) and a
work buffer ``w``, and write the torque. Each vector is laid out from one declared field list
(:class:`~drake_hfp.control.layout.Layout`): :data:`INPUTS`, :data:`PARAMETERS`, :data:`WORK` and
:data:`~drake_hfp.control.hybrid.HYBRID_STATE_LAYOUT`, indexed by name through their slots
``U``, ``P``, ``W``, ``X`` (``p[P.KP]``, ``x[X.MODE]``) here and where the vectors are filled. The
kinematics and dynamics come from the kernel of :mod:`drake_hfp.kernel` (built from the controller's
own plant); nothing here allocates on the hot path but small numba arrays. The laws, with the thesis
equations:

* :func:`joint_step` — eqs. 3.2.1–3.2.2;
* :func:`task_step` — eqs. 3.3.1–3.3.6 (and §4.2, eqs. 4.2.1–4.2.7, with ``p[P.HYBRID]``);
* :func:`tool_step` — eqs. 3.4.5–3.4.6 with the task → tool conversion of §3.5 (eqs. 3.5.4, 3.5.6)
  and App. B (B.5–B.6); with ``p[P.HYBRID]`` the tool-space hybrid of §4.3 (eqs. 4.3.1–4.3.5,
  4.4.7–4.4.8), :func:`_tool_hybrid_nu`: one free function per law and per option (the position law,
  the force loop, the roll, the alignment and its feed-forward, surface following, the friction
  estimate, the contact loss, the soft transition), the options' maths in
  :mod:`~drake_hfp.control.friction`, :mod:`~drake_hfp.control.surface` and
  :mod:`~drake_hfp.control.contact_loss`.

The Python classes' docstrings describe each law in full; this module is their only implementation.
"""

import math

import numba
import numpy as np

from drake_hfp.control.contact_loss import count_weak, inertial_force_into, low_pass_into, search_advance
from drake_hfp.control.friction import (
    contact_point_velocity_along,
    friction_belief,
    friction_split,
    normal_force_estimate,
    normal_within_cone,
    sliding_weight,
    update_friction,
)
from drake_hfp.control.hybrid import (
    CONTACT,
    FREE,
    LOST,
    HybridState,
    count_impacts,
    force_loop_nu,
    impact_switch,
)
from drake_hfp.control.layout import Layout
from drake_hfp.control.surface import (
    follow_surface,
    force_weight,
    normal_rate,
    projected_rate_damping,
    roll_keep,
    scaled_roll,
    update_normal_filter,
)
from drake_hfp.kernel.algorithms import (
    data_views,
    frame_kinematics_views,
    inverse_dynamics_views,
    model_views,
    update_kinematics_views,
)
from drake_hfp.math.frames import rotation_vector_into, twist_angle_z
from drake_hfp.math.oat import (
    oat_near_into,
    oat_rates_into,
    oat_rotation_into,
    phi_dot_into,
    phi_inv_into,
    wrap_angle_scalar,
)

__all__ = [
    "joint_step",
    "task_step",
    "tool_step",
    "damped_solve_into",
    "damped_wide_solve_into",
    "MAX_JOINTS",
    "alignment_error",
    "STEP_SINGULAR",
    "U_SIZE",
    "P_SIZE",
    "WORK_SIZE",
]

# --- the vectors' layouts (drake_hfp.control.layout): one declared field list each -------------------

#: The most joints an arm may have: the joint-sized fields hold this many, the first n of them used
#: (n = the kernel model's joints, ``d.J_T.shape[1]``).
MAX_JOINTS = 12

#: The input vector u: each input port into the field named for it (drake_hfp.systems.controllers.base),
#: then the update's time.
INPUTS = Layout(
    "StepInputs",
    (
        ("QV", 2 * MAX_JOINTS, "the arm's state: joint angles q (rad), then rates q̇ (rad/s), 2n entries"),
        ("REF", MAX_JOINTS, "y_des (task/tool: p_TC, OAT; 6) or q_des (joint; n)"),
        ("REF_DOT", MAX_JOINTS, "ẏ_des or q̇_des"),
        ("REF_DDOT", MAX_JOINTS, "ÿ_des or q̈_des"),
        ("WRENCH", 6, "sensed wrench at C in C, (f, τ), N and N·m"),
        ("F_DES", 1, "desired push f_des, N (hybrids)"),
        ("F_DES_DOT", 1, "its rate, N/s"),
        ("T", 1, "time of the update, s"),
        ("DT", 1, "its period, s (0 at initialisation: nothing advances)"),
        ("HAS_WRENCH", 1, "1 when the wrench port is connected (computed torque: the Jᵀf feed-forward)"),
    ),
)

#: The parameter vector p, constant during a run (filled by drake_hfp.control.params and the hybrids).
PARAMETERS = Layout(
    "StepParameters",
    (
        ("KP", MAX_JOINTS, "PD gain Kp per axis (eqs. 3.2.4, 3.3.9, 3.4.9): 6 task axes, or n joints"),
        ("KV", MAX_JOINTS, "PD gain Kv per axis"),
        ("EFFORT", MAX_JOINTS, "effort limits of the n joints, N·m"),
        ("NULL_KP", 1, "null-space posture task Kp, 1/s² (n > 6)"),
        ("NULL_KV", 1, "null-space posture task Kv, 1/s (n > 6)"),
        ("POSTURE", MAX_JOINTS, "null-space posture task: the nominal posture q_nom, rad (n > 6)"),
        ("DLS_W0", 1, "damped least squares: threshold w0 on |det J| (eqs. 3.3.4–3.3.6)"),
        ("DLS_LMAX", 1, "damped least squares: λ at w = 0"),
        ("HYBRID", 1, "1 for the hybrid controllers"),
        ("KPF", 1, "force loop Kpf (eqs. 4.2.7, 4.3.5)"),
        ("KVF", 1, "force loop Kvf"),
        ("KIF", 1, "force loop Kif"),
        ("KDV", 1, "force loop velocity damping Kdv"),
        ("ILIM", 1, "force loop anti-windup limit, N·s"),
        ("IMPACT_F", 1, "impact detection: force threshold, N"),
        ("IMPACT_N", 1, "impact detection: samples"),
        ("HAS_RCF", 1, "tool hybrid: 1 when the force frame F differs from C"),
        ("RCF", 9, "tool hybrid: R_CF, row-major"),
        ("AL_KP", 1, "alignment loop Kp"),
        ("AL_KV", 1, "alignment loop Kv"),
        ("AL_WMAX", 1, "alignment loop: the tilt rate limit its governor brakes at, rad/s (0: none)"),
        ("FF", 1, "alignment feed-forward on"),
        ("FF_COEF", 6, "feed-forward: the normal filter's coefficients"),
        ("FF_MAX", 1, "feed-forward: largest rate, rad/s"),
        ("FF_VHALF", 1, "feed-forward: sliding speed of half weight v½, m/s"),
        ("FF_FULL", 1, "feed-forward: |f| from which it is fed in full, N"),
        ("LOSS_F", 1, "contact loss: force threshold, N"),
        ("LOSS_N", 1, "contact loss: samples"),
        ("LOSS_SPEED", 1, "contact loss: search speed, m/s"),
        ("LOSS_KV", 1, "contact loss: search gain Kv, 1/s"),
        ("LOSS_SEARCH", 1, "contact loss: search distance, m"),
        ("LOSS_ALPHA", 1, "contact loss: the evidence filter's coefficient"),
        ("LOSS_COS", 1, "contact loss: cos of the largest angle between a regain's push and the loss's axis"),
        ("LOSS_BACKOFF", 1, "contact loss: back-off along the axis before the hold, m"),
        ("LOSS_CLOSE", 1, "contact loss: time in admitted contact that closes an episode, s"),
        ("LOSS_REGAINS", 1, "contact loss: most regains in one episode"),
        ("LOAD_M", 1, "contact loss: the tool's mass below the sensor, kg"),
        ("LOAD_R", 3, "contact loss: its centre of mass from C, in F, m"),
        ("EST", 1, "friction estimate on"),
        ("EST_VHALF", 1, "friction estimate: sliding speed of half weight, m/s"),
        ("EST_MU", 1, "friction estimate: largest μ"),
        ("EST_TILT", 1, "friction estimate: largest velocity tilt, deg"),
        ("EST_R", 1, "friction estimate: contact radius, m"),
        ("EST_GAIN", 1, "friction estimate: μ̂ filter gain per period"),
        ("EST_MIN", 1, "friction estimate: smallest μ̂ believed"),
        ("APP", 1, "soft transition on (approach speed limit)"),
        ("APP_SPEED", 1, "soft transition: approach speed, m/s"),
        ("IMP_T", 1, "soft transition: impedance phase duration, s"),
        ("IMP_D", 1, "soft transition: impedance damping, 1/s"),
        ("SF", 1, "surface following on"),
        ("SF_AXIS", 3, "surface following: approach axis in T"),
        ("SF_COSMIN", 1, "surface following: cos of the largest tilt"),
        ("SELECT", 3, "task hybrid: selected task axes (0/1)"),
        ("PUSH", 3, "task hybrid: push direction in T"),
    ),
)

#: The work buffer, allocated once per controller: every intermediate of a step has its own field.
WORK = Layout(
    "StepWork",
    (
        ("J", 6 * MAX_JOINTS, "the law's Jacobian, 6×n: J0 (task, eq. 3.3.2) or 𝔍 = λJ (tool, eq. B.5)"),
        ("JDV", 6, "its J̇q̇"),
        ("V", 6, "twist of C: J_T q̇ (task, in T) or ḣ (tool, in C or F)"),
        ("E", 6, "pose error e"),
        ("HD", 6, "desired rates ḣ_d (tool)"),
        ("HDD", 6, "desired accelerations ḧ_d (tool)"),
        ("RERR", 9, "R_err = R_TCᵀ R_d (tool)"),
        ("RDES", 9, "R_d from the OAT reference (tool)"),
        ("R", 9, "R_TF (tool hybrid)"),
        ("WD", 3, "desired ω_d in T (tool)"),
        ("AD", 3, "desired α_d in T (tool)"),
        ("NU", 6, "the commanded task acceleration ν"),
        ("RHS", 6, "ν − J̇q̇"),
        ("QDD", MAX_JOINTS, "q̈"),
        ("DLS_A", 36, "damped solve: J Jᵀ + λ² I, 6×6"),
        ("DLS_LU", 36, "damped solve: the LU factors of J (n = 6) or of J Jᵀ (n > 6), 6×6"),
        ("DLS_Y", 6, "damped solve: (J Jᵀ + λ² I)⁻¹ b"),
        ("NULL_Z", MAX_JOINTS, "null space: the posture task's joint acceleration z (n > 6)"),
        ("NULL_RHS", 6, "null space: ν − J̇q̇ − J z (n > 6)"),
        ("YDOT", 6, "task: ẏ = J0 q̇"),
        ("TASK_C", 3, "task: J̇ω q̇ − Φ̇ ẏ_rot"),
        ("WRENCH", 6, "sensed wrench in the law's frame (T for the task hybrid, C or F for the tool)"),
        ("OAT", 3, "task: OAT of R_TC"),
        ("PINV", 9, "task: Φ⁻¹, 3×3"),
        ("PDOT", 9, "task: Φ̇, 3×3"),
        ("TO_F", 6, "tool hybrid: a 6-vector re-expressed in F"),
        ("RERR_F", 9, "tool hybrid: R_FC R_err R_CF"),
        ("SF_AXIS_F", 3, "tool hybrid: the approach axis in F (surface following)"),
        ("NU_C", 6, "tool hybrid: ν re-expressed in C"),
    ),
)

U, P, W, X = INPUTS.slots, PARAMETERS.slots, WORK.slots, HybridState
U_SIZE, P_SIZE, WORK_SIZE = INPUTS.size, PARAMETERS.size, WORK.size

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
    det, piv = _lu_factor(LU, 6)
    w = math.sqrt(abs(det))
    lam2 = 0.0
    if w < w0:
        lam2 = lam_max * lam_max * (1.0 - w / w0) ** 2
        for i in range(6):
            A[i, i] += lam2
        det, piv = _lu_factor(A, 6)
        _lu_solve(A, piv, b, y, 6)
    else:
        _lu_solve(LU, piv, b, y, 6)
    for i in range(n):
        s = 0.0
        for k in range(6):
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


# --- joint space ------------------------------------------------------------------------------------


@numba.njit(cache=True)
def joint_step(model, data, p, u, x, w, tau) -> float:
    """τ = D(q̈_d + Kv ė + Kp e) + C + G, e = q_d − q (eqs. 3.2.1–3.2.2); returns 1 when a torque was clipped.

    ``x`` (no state) is unused: every step takes the same arguments.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = _joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    qdd = w[W.QDD]
    ref, ref_dot, ref_ddot, kp, kv = u[U.REF], u[U.REF_DOT], u[U.REF_DDOT], p[P.KP], p[P.KV]
    for i in range(q.shape[0]):
        qdd[i] = ref_ddot[i] + kv[i] * (ref_dot[i] - v[i]) + kp[i] * (ref[i] - q[i])
    return _torque_out(m, d, qdd, d.J_T, u[U.WRENCH], False, p[P.EFFORT], tau)


# --- task space (OAT) -------------------------------------------------------------------------------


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
    q, v = _joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    frame_kinematics_views(m, d)
    if not _task_terms(d, u, w):
        return STEP_SINGULAR
    nu = w[W.NU]
    _task_position_nu(p, u, w, nu)
    wrench_T = w[W.WRENCH]
    hybrid = p[P.HYBRID] > 0.0
    if hybrid:
        _rotate_pairs_into(d.R_TC, u[U.WRENCH], wrench_T)
        _task_force_nu(p, u, x, w[W.YDOT], wrench_T, nu)
    qdd = _joint_acceleration(p, u, w, q.shape[0])
    return _torque_out(m, d, qdd, d.J_T, wrench_T, hybrid, p[P.EFFORT], tau)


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
def _joint_state(m, u):
    """(q, q̇): views of the arm's n joint angles and rates in the input vector."""
    n = m.parent.shape[0]
    qv = u[U.QV]
    return qv[:n], qv[n : 2 * n]


@numba.njit(cache=True)
def _joint_acceleration(p, u, w, n) -> np.ndarray:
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
    n = d.J_C.shape[1]
    v = u[U.QV][n : 2 * n]
    y_d, yd_d, ydd_d = u[U.REF], u[U.REF_DOT], u[U.REF_DDOT]
    J, Jdv, V = w[W.J][: 6 * n].reshape((6, n)), w[W.JDV], w[W.V]
    e, hd, hdd = w[W.E], w[W.HD], w[W.HDD]
    R_err, R_des = w[W.RERR].reshape((3, 3)), w[W.RDES].reshape((3, 3))
    wd, ad = w[W.WD], w[W.AD]
    R = d.R_TC
    for i in range(6):
        V[i] = 0.0
        for j in range(n):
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
    R_CF = p[P.RCF].reshape((3, 3))
    R_FC = R_CF.T
    tmp = w[W.TO_F]
    for o in (W.E, W.HD, W.HDD, W.V, W.WRENCH):
        _rotate_pairs_into(R_FC, w[o], tmp)
        w[o] = tmp
    R_err, M = w[W.RERR].reshape((3, 3)), w[W.RERR_F].reshape((3, 3))
    M[:, :] = R_FC @ R_err @ R_CF
    R_err[:, :] = M


@numba.njit(cache=True)
def tool_step(model, data, p, u, x, w, tau) -> float:
    """Tool computed torque (eqs. 3.4.5–3.4.6), or the tool-space hybrid (§4.3) with ``p[P.HYBRID]``.

    ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e in C (or in the force frame F); the hybrid overwrites the force axis,
    the tilt and the roll after the impact switch (:class:`~drake_hfp.systems.controllers.tool_hybrid.ToolHybrid`);
    q̈ = 𝔍*(ν − 𝔍̇ q̇) (damped); τ = D q̈ + C − τ_g − 𝔍ᵀ F_C with the sensed wrench fed forward
    (eq. 4.4.7). ``x`` is the hybrid state (unused by the computed-torque law). Returns 1 when a torque
    was clipped.
    """
    m, d = model_views(model), data_views(model, data)
    q, v = _joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    frame_kinematics_views(m, d)
    _tool_terms(d, u, w)
    wrench_C, wrench = u[U.WRENCH], w[W.WRENCH]
    wrench[:] = wrench_C
    n = q.shape[0]
    J_C = w[W.J][: 6 * n].reshape((6, n))
    hybrid = p[P.HYBRID] > 0.0
    nu = w[W.NU]
    if not hybrid:
        _position_nu(p, w, nu)
    else:
        _tool_hybrid_nu(p, u, x, w, d.R_TC, d.p_TC, nu)
    qdd = _joint_acceleration(p, u, w, n)
    has_wrench = hybrid or u[U.HAS_WRENCH] > 0.0
    return _torque_out(m, d, qdd, J_C, wrench_C, has_wrench, p[P.EFFORT], tau)


@numba.njit(cache=True)
def _position_nu(p, w, nu) -> None:
    """ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e (eq. 3.4.6), from the work buffer's terms."""
    hdd, hd, hdot, e, kp, kv = w[W.HDD], w[W.HD], w[W.V], w[W.E], p[P.KP], p[P.KV]
    for i in range(6):
        nu[i] = hdd[i] + kv[i] * (hd[i] - hdot[i]) + kp[i] * e[i]


@numba.njit(cache=True)
def _tool_hybrid_nu(p, u, x, w, R_TC, p_TC, nu) -> None:
    """The tool-space hybrid's ν in C (§4.3): the position law, then each option and contact mode in turn.

    In F: the impact switch (t_sw) and the contact evidence; surface following's projected terms
    (:func:`_surface_following_terms`); the position law (eq. 4.3.2, :func:`_position_nu`); surface
    following's damping (:func:`_surface_following_damping`); in free motion the soft transition's
    approach-speed limit (:func:`_approach_speed_limit_nu`); in contact the loss test, the force the
    laws steer by (the friction estimate, :func:`_controlled_force`), the force loop, the roll and the
    alignment (:func:`_contact_nu`) and the weak-force overwrites (:func:`_weak_force_nu`). ν back to C.
    """
    has_rcf = p[P.HAS_RCF] > 0.0
    if has_rcf:
        _to_force_frame(p, w)
    R_TF = _force_frame_rotation(p, w, R_TC, has_rcf)
    wrench, hdot = w[W.WRENCH], w[W.V]
    dt, t = u[U.DT], u[U.T]
    magnitude = math.sqrt(wrench[0] ** 2 + wrench[1] ** 2 + wrench[2] ** 2)
    switched = impact_switch(x, magnitude, t, p[P.IMPACT_F], p[P.IMPACT_N], dt)
    evidence = _contact_evidence(p, x, wrench, dt, switched)
    if switched:
        x[X.F_SWITCH] = -wrench[2]
    following = x[X.MODE] != FREE and p[P.SF] > 0.0
    if following:
        _surface_following_terms(p, w, R_TF)
    _position_nu(p, w, nu)
    if following:
        _surface_following_damping(p, w, nu)
    if x[X.MODE] == FREE and p[P.APP] > 0.0:
        _approach_speed_limit_nu(p, w, nu)
    if x[X.MODE] != FREE:
        switched = _update_contact_loss(p, x, evidence, p_TC, R_TF, dt) or switched
        f = _controlled_force(p, x, w, R_TF, dt, switched)
        _contact_nu(p, u, x, w, f, R_TF, nu, not switched)
        _weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu)
    if dt > 0:
        x[X.F_PREV][0] = -wrench[2]
    _record_inertial_force(p, x, hdot, nu, dt)
    if has_rcf:  # ν back to C
        tmp = w[W.NU_C]
        _rotate_pairs_into(p[P.RCF].reshape((3, 3)), nu, tmp)
        nu[:] = tmp


@numba.njit(cache=True)
def _force_frame_rotation(p, w, R_TC, has_rcf) -> np.ndarray:
    """R_TF = R_TC R_CF, the force frame F in T (F = C when the force axis is tool z), into the work buffer."""
    R_TF = w[W.R].reshape((3, 3))
    if has_rcf:
        R_CF = p[P.RCF].reshape((3, 3))
        for i in range(3):
            for j in range(3):
                R_TF[i, j] = R_TC[i, 0] * R_CF[0, j] + R_TC[i, 1] * R_CF[1, j] + R_TC[i, 2] * R_CF[2, j]
    else:
        R_TF[:, :] = R_TC
    return R_TF


@numba.njit(cache=True)
def _surface_following_terms(p, w, R_TF) -> None:
    """Surface following (beyond eq. 4.3.2): e, ḣ_d, ḧ_d projected along the approach axis u (in place).

    e* = e − (e_z / u_z) u, and ḣ_d, ḧ_d the same way (:func:`~drake_hfp.control.surface.follow_surface`;
    docs/surface_following.md): only the task-plane error drives tool x and y.
    """
    e, hd, hdd, hdot = w[W.E], w[W.HD], w[W.HDD], w[W.V]
    axis = p[P.SF_AXIS]
    follow_surface(e, hd, hdd, _mul3t(R_TF, axis, w[W.SF_AXIS_F]), hdot[3:], p[P.SF_COSMIN])


@numba.njit(cache=True)
def _surface_following_damping(p, w, nu) -> None:
    """Surface following: x–y damping on the rate of e* (:func:`~drake_hfp.control.surface.projected_rate_damping`).

    The approach axis in F is the one :func:`_surface_following_terms` put in the work buffer this update.
    """
    hdot = w[W.V]
    projected_rate_damping(nu, hdot, w[W.SF_AXIS_F], p[P.KV][0], p[P.KV][1], p[P.SF_COSMIN])


@numba.njit(cache=True)
def _approach_speed_limit_nu(p, w, nu) -> None:
    """The soft transition in free motion: ν_z = Kv (v_app − ḣ_z) when eq. 4.3.2's z asks for more than v_app.

    The position law's z would settle at the rate ḣ_d,z + (Kp/Kv) e_z; above the approach speed v_app
    the tool approaches at v_app instead (docs/thesis_in_code.md, ch. 6 limits).
    """
    e, hd, hdot = w[W.E], w[W.HD], w[W.V]
    kp, kv = p[P.KP][2], p[P.KV][2]
    if kv > 0 and hd[2] + kp / kv * e[2] > p[P.APP_SPEED]:
        nu[2] = kv * (p[P.APP_SPEED] - hdot[2])


@numba.njit(cache=True)
def _update_contact_loss(p, x, evidence, p_TC, R_TF, dt) -> bool:
    """CONTACT → LOST on weak contact evidence; LOST → CONTACT when it is strong again on a facing surface (True then).

    ``evidence`` is |f̂|, the low-passed contact-force estimate (:func:`_contact_evidence`). Weak samples
    (|f̂| < the loss threshold) count up, others down (:func:`~drake_hfp.control.contact_loss.count_weak`);
    at ``samples`` the loss is declared (:func:`_declare_loss`: it opens a loss episode, or goes on with
    the open one). Contact is regained after ``impact.samples`` samples with |f̂| over the impact threshold
    (hysteresis), if :func:`_regain_admitted`; otherwise the tool backs off and holds (:func:`_hold_off`),
    and nothing is regained for the rest of the run. ``close_time`` in contact closes the episode
    (:func:`_advance_episode`).
    """
    if dt <= 0:
        return False
    if x[X.MODE] == CONTACT:
        _advance_episode(p, x, dt)
        x[X.LOSSES], lost = count_weak(x[X.LOSSES], evidence < p[P.LOSS_F], p[P.LOSS_N])
        if lost:
            _declare_loss(x, p_TC, R_TF)
        return False
    if x[X.HELD] > 0.0:
        return False
    if count_impacts(x, evidence, p[P.IMPACT_F], p[P.IMPACT_N]):
        if _regain_admitted(p, x, R_TF):
            x[X.MODE], x[X.LOSSES] = CONTACT, 0.0
            x[X.REGAINS] += 1.0
            x[X.EPISODE_CONTACT] = 0.0
            return True
        _hold_off(x, p_TC)
    return False


@numba.njit(cache=True)
def _declare_loss(x, p_TC, R_TF) -> None:
    """Mode 2 and the search's origin: a new episode starts at the pose of the loss with the force axis of
    that moment and nothing searched; a loss in the open episode goes on from the distance already searched
    along the episode's axis (the origin moved so that the search's target is the present position)."""
    x[X.MODE], x[X.IMPACTS] = LOST, 0.0
    if x[X.EPISODE] == 0.0:
        x[X.EPISODE], x[X.REGAINS], x[X.SEARCH] = 1.0, 0.0, 0.0
        for i in range(3):
            x[X.LOSS_P][i], x[X.LOSS_AXIS][i] = p_TC[i], R_TF[i, 2]
        return
    for i in range(3):
        x[X.LOSS_P][i] = p_TC[i] - x[X.SEARCH] * x[X.LOSS_AXIS][i]


@numba.njit(cache=True)
def _regain_admitted(p, x, R_TF) -> bool:
    """A regain counts when the push −f̂ (in T) is within the largest angle of the episode's axis and the
    episode has had fewer than ``max_regains`` regains."""
    if x[X.REGAINS] >= p[P.LOSS_REGAINS]:
        return False
    f_T = _mul3(R_TF, x[X.F_CONTACT], np.empty(3))
    norm = math.sqrt(f_T[0] * f_T[0] + f_T[1] * f_T[1] + f_T[2] * f_T[2])
    axis = x[X.LOSS_AXIS]
    push = -(f_T[0] * axis[0] + f_T[1] * axis[1] + f_T[2] * axis[2])  # −f̂ · a
    return norm > 0.0 and push >= p[P.LOSS_COS] * norm


@numba.njit(cache=True)
def _hold_off(x, p_TC) -> None:
    """A refused regain: the search restarts at the present position, toward the back-off behind it, then holds."""
    x[X.HELD], x[X.IMPACTS], x[X.SEARCH] = 1.0, 0.0, 0.0
    for i in range(3):
        x[X.LOSS_P][i] = p_TC[i]


@numba.njit(cache=True)
def _advance_episode(p, x, dt) -> None:
    """In contact: the open episode's time in contact since its last regain; at ``close_time`` it closes."""
    if x[X.EPISODE] == 0.0:
        return
    x[X.EPISODE_CONTACT] += dt
    if x[X.EPISODE_CONTACT] >= p[P.LOSS_CLOSE] - 0.5 * dt:
        x[X.EPISODE], x[X.REGAINS], x[X.EPISODE_CONTACT] = 0.0, 0.0, 0.0


@numba.njit(cache=True)
def _contact_evidence(p, x, wrench, dt, restart) -> float:
    """|f̂|: the contact-force estimate f + m a_cm, low-passed (docs/contact_loss.md), updated in place.

    f is the sensed force, m a_cm the tool's own inertial force predicted two updates ago (the sensor
    reading used now was taken under the torque of that update). ``restart`` (the impact switch) sets the
    filter to the present estimate, so the first samples of a contact are not weak by the filter's lag.
    """
    f_f, inertial = x[X.F_CONTACT], x[X.INERTIAL]
    est = np.empty(3)
    for i in range(3):
        est[i] = wrench[i] + inertial[i]
    if restart:
        return low_pass_into(f_f, est, 1.0)
    if dt > 0:
        return low_pass_into(f_f, est, p[P.LOSS_ALPHA])
    return low_pass_into(f_f, est, 0.0)


@numba.njit(cache=True)
def _record_inertial_force(p, x, hdot, nu, dt) -> None:
    """Shifts the inertial-force history and records m a_cm for this update's ν (in F)."""
    if dt <= 0:
        return
    inertial = x[X.INERTIAL]
    for i in range(3):
        inertial[i] = inertial[3 + i]
    inertial_force_into(p[P.LOAD_M], p[P.LOAD_R], hdot[:3], hdot[3:], nu[:3], nu[3:], inertial[3:])


@numba.njit(cache=True)
def _weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu) -> None:
    """Overwrites ν where the force is too weak to steer by (in place): the frozen alignment, the search.

    In contact with |f̂| under the loss threshold the tilt only damps its rate (ν_tilt = −Kv ω) and the
    feed-forward's filter restarts when the force is back. After a declared loss (mode 2) the tool holds
    the pose of the loss and moves along the force axis a of the episode's first loss at most ``search_distance`` D
    in the episode, at the approach speed, then holds there; while no push is asked for (f_des under the loss threshold,
    a lift-off) it backs away instead, to −D (s moves toward ±D, :func:`search_advance`); after a refused
    regain (:func:`_hold_off`) toward the back-off −``backoff_distance`` from where the regain was:
    ν_xyz = (kv²/4) e + kv (ṡ a − ḣ) toward p_loss + s a (critically damped, so the speed along a stays
    under the approach speed), and the tilt holds a (:func:`alignment_error`).
    The roll keeps following the trajectory.
    """
    hdot = w[W.V]
    kv_al = p[P.AL_KV]
    if x[X.MODE] == CONTACT:
        if evidence < p[P.LOSS_F]:
            nu[3], nu[4] = -kv_al * hdot[3], -kv_al * hdot[4]
            x[X.NORMAL] = 0.0
        return
    if x[X.MODE] != LOST:
        return
    speed = min(p[P.LOSS_SPEED], p[P.APP_SPEED]) if p[P.APP] > 0.0 else p[P.LOSS_SPEED]
    goal = p[P.LOSS_SEARCH] if u[U.F_DES] >= p[P.LOSS_F] else -p[P.LOSS_SEARCH]  # search, or lift off
    if x[X.HELD] > 0.0:
        goal = -p[P.LOSS_BACKOFF]  # a refused regain: back off, then hold
    s, rate = search_advance(x[X.SEARCH], speed, u[U.DT], goal)
    x[X.SEARCH] = s
    axis_T, target = x[X.LOSS_AXIS], np.empty(3)
    for i in range(3):
        target[i] = x[X.LOSS_P][i] + s * axis_T[i] - p_TC[i]
    e, axis = _mul3t(R_TF, target, np.empty(3)), _mul3t(R_TF, axis_T, np.empty(3))
    kv = p[P.LOSS_KV]
    for i in range(3):  # critically damped: Kp = Kv² / 4
        nu[i] = 0.25 * kv * kv * e[i] + kv * (rate * axis[i] - hdot[i])
    tilt = alignment_error(-axis, 0.0)
    nu[3] = p[P.AL_KP] * tilt[0] - kv_al * hdot[3]
    nu[4] = p[P.AL_KP] * tilt[1] - kv_al * hdot[4]


@numba.njit(cache=True)
def _controlled_force(p, x, w, R_TF, dt, reset) -> np.ndarray:
    """The force the alignment and the force loop use: sensed, or its normal-force estimate (friction).

    μ̂ is learned while the contact point slips tangent to the normal estimate (a tool turning about the
    ball centre counts, an approach does not). Once it is believed
    (:func:`~drake_hfp.control.friction.friction_belief`, b), the estimate f − w b a_f v̂
    removes the friction part along the contact point's velocity with the sliding weight w
    (:func:`~drake_hfp.control.friction.normal_force_estimate`) and the alignment turns to
    the normal estimate of :func:`_update_normal_estimate` (held within the friction cone at rest).
    Below the belief the sensed force is used as it is (a frictionless surface: nothing removed).
    """
    wrench, hdot = w[W.WRENCH], w[W.V]
    if p[P.EST] <= 0.0:
        return wrench[:3].copy()
    f = wrench[:3]
    d = _contact_direction(p, x, f, R_TF)
    v = contact_point_velocity_along(hdot[:3], hdot[3:], p[P.EST_R], d)
    weight = sliding_weight(v, _Z_AXIS, p[P.EST_VHALF], p[P.EST_TILT])
    slip = sliding_weight(v, d, p[P.EST_VHALF], p[P.EST_TILT])  # the contact point slips, tangent to the normal
    sliding = sliding_weight(hdot[:3], d, p[P.EST_VHALF], p[P.EST_TILT]) ** 4  # the ball centre clearly slides
    if dt > 0 and x[X.MODE] == CONTACT:
        x[X.FRICTION] = update_friction(x[X.FRICTION], f, v, slip, p[P.EST_MU], p[P.EST_GAIN])
        a_friction, perp = friction_split(f, v, p[P.EST_MU])
        x[X.FRICTION_READ] = -a_friction / perp * slip if perp > 0.0 else 0.0
    belief = friction_belief(x[X.FRICTION], p[P.EST_MIN])
    if dt > 0 or reset:
        f_n = normal_force_estimate(f, v, belief, p[P.EST_MU])
        _update_normal_estimate(p, x, f, f_n, sliding, x[X.FRICTION] * belief, R_TF, reset)
    return normal_force_estimate(f, v, weight * belief, p[P.EST_MU])


@numba.njit(cache=True)
def _contact_direction(p, x, f, R_TF) -> np.ndarray:
    """Where the contact point is from the ball centre (unit, in F): the normal estimate, else −f/|f|, else z."""
    n = x[X.NORMAL_ESTIMATE]
    if x[X.MODE] == CONTACT and not (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        return _mul3t(R_TF, n, np.empty(3))
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P.LOSS_F]:
        return _Z_AXIS
    return -f / norm


@numba.njit(cache=True)
def _update_normal_estimate(p, x, f, f_n, weight, tan_cone, R_TF, reset) -> None:
    """The push direction (in T) the alignment turns to: the estimate's while sliding, held at rest.

    n ← normalise((1 − w) n_cone + w d_n): d_n the direction of the normal-force estimate, n_cone the
    last estimate turned just enough that the sensed direction lies within the friction cone atan μ̂
    around it (:func:`~drake_hfp.control.friction.normal_within_cone`; static friction at
    rest holds the force anywhere in the cone), w = w_s⁴ of the sliding weight w_s: the velocity's
    direction is that of the slip only while the ball clearly slides (at a few mm/s it carries the
    penetration rate and the tool's wobble). Restarts at d_n at the switch and on re-contact; holds
    below the loss threshold.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    norm_n = math.sqrt(f_n[0] * f_n[0] + f_n[1] * f_n[1] + f_n[2] * f_n[2])
    if norm < p[P.LOSS_F] or norm_n == 0.0:
        return
    d_n = _mul3(R_TF, -f_n / norm_n, np.empty(3))
    n = x[X.NORMAL_ESTIMATE]
    if reset or (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        n[:] = d_n
        return
    cone = normal_within_cone(n, _mul3(R_TF, -f / norm, np.empty(3)), tan_cone)
    m = (1.0 - weight) * cone + weight * d_n
    n[:] = m / math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])


@numba.njit(cache=True)
def _alignment_force(p, x, f, R_TF) -> np.ndarray:
    """The force the alignment turns tool z against: f, or |f| along the normal estimate once friction is believed."""
    if p[P.EST] <= 0.0 or friction_belief(x[X.FRICTION], p[P.EST_MIN]) <= 0.0:
        return f
    n = x[X.NORMAL_ESTIMATE]
    if n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0:
        return f
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    return -norm * _mul3t(R_TF, n, np.empty(3))


@numba.njit(cache=True)
def _contact_nu(p, u, x, w, f, R_TF, nu, advance) -> None:
    """Overwrites ν's z, rx, ry, rz entries in the contact modes (in place); f: the controlled force.

    The roll (:func:`_roll_nu`) in both contact modes; in contact the force axis (:func:`_force_axis_nu`)
    and the tilt (:func:`_alignment_nu`). A lost contact's search and hold: :func:`_weak_force_nu`.
    """
    _roll_nu(p, w, nu)
    if x[X.MODE] == LOST:
        return
    _force_axis_nu(p, u, x, f, w[W.V], nu, advance)
    _alignment_nu(p, x, w, f, R_TF, u[U.DT], not advance, nu)


@numba.njit(cache=True)
def _roll_nu(p, w, nu) -> None:
    """ν_rz = ḧ_d,z + Kv (ḣ_d,z − ω_z) + Kp e_roll (eq. 4.3.2's roll), e_roll the twist of R_err about z."""
    hd, hdd, hdot = w[W.HD], w[W.HDD], w[W.V]
    roll_error = twist_angle_z(w[W.RERR].reshape((3, 3)))
    nu[5] = hdd[5] + p[P.KV][5] * (hd[5] - hdot[5]) + p[P.KP][5] * roll_error


@numba.njit(cache=True)
def _force_axis_nu(p, u, x, f, hdot, nu, advance) -> None:
    """ν_z on the force axis: the force loop (eq. 4.3.5, :func:`~drake_hfp.control.hybrid.force_loop_nu`),
    or during the soft transition's impedance phase :func:`_soft_transition_nu`."""
    dt, t = u[U.DT], u[U.T]
    f_des, f_des_dot = u[U.F_DES], u[U.F_DES_DOT]
    phase = (t - x[X.T_SWITCH]) / p[P.IMP_T] if p[P.APP] > 0.0 else -1.0
    if 0.0 <= phase < 1.0:
        nu[2] = _soft_transition_nu(p, phase, f_des, f_des_dot, -f[2], x[X.F_SWITCH], hdot[2])
    else:
        nu[2], x[X.INTEGRAL][0] = force_loop_nu(
            p[P.KPF],
            p[P.KVF],
            p[P.KIF],
            p[P.KDV],
            p[P.ILIM],
            f_des,
            f_des_dot,
            -f[2],
            x[X.F_PREV][0],
            hdot[2],
            x[X.INTEGRAL][0],
            dt,
            advance,
        )


@numba.njit(cache=True)
def _soft_transition_nu(p, tau, f_des, f_des_dot, f, f_switch, rate) -> float:
    """The soft transition's impedance phase: ν_z = Kpf (f_r − f) − D_imp ḣ_z (+ Kvf ḟ_r) on f_r ramped from f(t_sw) to f_des (quintic in τ).

    No integral in this phase (it starts at zero at its end, so ∫_{t_sw} of eq. 4.3.5 becomes ∫ from
    the end of the phase).
    """
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / p[P.IMP_T]
    f_ref = f_switch + (f_des - f_switch) * s
    f_ref_dot = f_des_dot * s + (f_des - f_switch) * ds
    return p[P.KPF] * (f_ref - f) + p[P.KVF] * f_ref_dot - p[P.IMP_D] * rate


@numba.njit(cache=True)
def _alignment_nu(p, x, w, f, R_TF, dt, reset, nu) -> None:
    """ν_rx,ry = Kp e_align + Kv (ω_ff − ω) (§4.3 alignment; ω_ff = 0 without the feed-forward).

    Past the tilt rate limit ω_max (``alignment.max_rate``: from the arm's wrist speed limits), the tilt is
    braked back to it (:func:`_tilt_rate_governor`).

    e_align turns tool z toward f, or toward the normal estimate once friction is believed
    (:func:`_alignment_force`); ω_ff: :func:`_alignment_feedforward`.
    """
    hdot = w[W.V]
    e_align = alignment_error(_alignment_force(p, x, f, R_TF), p[P.LOSS_F])
    r0, r1 = 0.0, 0.0
    if p[P.FF] > 0.0:
        r0, r1 = _alignment_feedforward(p, x, w, R_TF, dt, reset)
    kp, kv = p[P.AL_KP], p[P.AL_KV]
    nu[3] = kp * e_align[0] + kv * (r0 - hdot[3])
    nu[4] = kp * e_align[1] + kv * (r1 - hdot[4])
    _tilt_rate_governor(p[P.AL_WMAX], kv, hdot, nu)


#: Where the tilt-rate governor starts, as a fraction of the rate limit (docs/beyond_the_thesis.md).
GOVERNOR_ONSET = 0.95


@numba.njit(cache=True)
def _tilt_rate_governor(w_max, kv, hdot, nu) -> None:
    """Near and past the tilt rate limit ω_max, the tilt's acceleration along ω is capped so the rate cannot pass it.

    ω = (ω_x, ω_y) the tool's tilt rate, r = |ω|, r₀ = :data:`GOVERNOR_ONSET` ω_max. For r > r₀ the part of ν
    along ω̂ is replaced by the smaller of itself and the cap Kv (ω_max − r)(ω_max − r₀)/(r − r₀), which is
    unbounded at r₀, 0 at ω_max and a brake above it: continuous in r, so the loop does not chatter at the
    limit. Below r₀ (or with ω_max = 0) ν is untouched.
    """
    w0, w1 = hdot[3], hdot[4]
    rate = math.sqrt(w0 * w0 + w1 * w1)
    onset = GOVERNOR_ONSET * w_max
    if w_max <= 0.0 or rate <= onset:
        return
    u0, u1 = w0 / rate, w1 / rate
    along = nu[3] * u0 + nu[4] * u1
    cap = kv * (w_max - rate) * (w_max - onset) / (rate - onset)
    if along > cap:
        nu[3] += (cap - along) * u0
        nu[4] += (cap - along) * u1


@numba.njit(cache=True)
def _alignment_feedforward(p, x, w, R_TF, dt, reset) -> tuple[float, float]:
    """ω_ff = w_v w_f ω_n (x, y in F): the alignment feed-forward (beyond §4.3, docs/surface_following.md).

    ω_n is the rate of the *sensed* force direction (:func:`_normal_feedforward`), weighted by the sliding
    speed w_v = |v|⁴/(|v|⁴ + v½⁴) and by the force w_f (a smooth step from the loss threshold to
    ``feedforward_full_force``, :func:`~drake_hfp.control.surface.force_weight`); with the friction
    estimate on, its roll part about the sliding direction is scaled by
    :func:`~drake_hfp.control.surface.roll_keep` for the friction of :func:`_roll_friction`.
    """
    hdot = w[W.V]
    v2 = hdot[0] * hdot[0] + hdot[1] * hdot[1]
    vh2 = p[P.FF_VHALF] * p[P.FF_VHALF]
    sensed = w[W.WRENCH][:3]
    weight = (
        v2
        * v2
        / (v2 * v2 + vh2 * vh2)
        * force_weight(math.sqrt(sensed[0] ** 2 + sensed[1] ** 2 + sensed[2] ** 2), p[P.LOSS_F], p[P.FF_FULL])
    )
    rate = _normal_feedforward(p, x, sensed, R_TF, dt, reset) * weight
    if p[P.EST] > 0.0:
        rate = scaled_roll(
            rate, hdot[0], hdot[1], v2, roll_keep(math.sqrt(v2), _roll_friction(p, x), p[P.AL_KV], p[P.EST_R])
        )
    return rate[0], rate[1]


@numba.njit(cache=True)
def _roll_friction(p, x) -> float:
    """The friction the roll feed-forward is scaled for: max(b μ̂, b_now μ_now), b the belief of each.

    μ_now = |a_f|/|f_⊥| times the slip weight, this sample's reading of the friction opposing the
    contact point's slip (:func:`~drake_hfp.control.friction.friction_split`): it is there
    from the first sample of a slide, before μ̂ is learned; on a frictionless surface it reads the
    few hundredths of a not quite tangent velocity.
    """
    now = x[X.FRICTION_READ]
    return max(x[X.FRICTION] * friction_belief(x[X.FRICTION], p[P.EST_MIN]), now * friction_belief(now, p[P.EST_MIN]))


@numba.njit(cache=True)
def _normal_feedforward(p, x, f, R_TF, dt, reset) -> np.ndarray:
    """ω_n in F: the filtered push direction's angular velocity (0 below the loss threshold).

    The filter (state in T) restarts at the measured direction at the switch and when contact is
    regained (``reset``); it advances once per period.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P.LOSS_F]:
        return np.zeros(3)
    push = np.empty(3)
    for i in range(3):
        push[i] = -f[i] / norm
    d = _mul3(R_TF, push, np.empty(3))
    d_f, d_rate = x[X.NORMAL], x[X.NORMAL_RATE]
    if reset or (d_f[0] == 0.0 and d_f[1] == 0.0 and d_f[2] == 0.0):
        d_f[:] = d
        d_rate[:] = 0.0
    elif dt > 0:
        c = p[P.FF_COEF]
        update_normal_filter(d_f, d_rate, d, (c[0], c[1], c[2], c[3], c[4], c[5]))
    return _mul3t(R_TF, normal_rate(d_f, d_rate, p[P.FF_MAX]), np.empty(3))
