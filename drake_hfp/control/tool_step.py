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

from drake_hfp.control.alignment import Z_AXIS, alignment_nu, contact_direction, update_normal_estimate
from drake_hfp.control.contact_loss import (
    contact_evidence,
    measure_inertia,
    record_inertial_force,
    update_contact_loss,
    weak_force_nu,
)
from drake_hfp.control.friction import (
    contact_point_velocity_along,
    friction_belief,
    friction_split,
    normal_force_estimate,
    sliding_weight,
    update_friction,
)
from drake_hfp.control.hybrid import (
    CONTACT,
    FREE,
    LOST,
    force_loop_nu,
    impact_switch,
)
from drake_hfp.control.joint_task_step import joint_acceleration, joint_state, torque_out
from drake_hfp.control.linalg import mul3, mul3t, rotate_pairs_into
from drake_hfp.control.surface import (
    follow_surface,
    projected_rate_damping,
)
from drake_hfp.control.vectors import P, U, W, X
from drake_hfp.control.wrench_normal import (
    contact_lever,
    lean_gate,
    lean_into,
    lever_sample,
    push_direction_into,
    refined_lever,
    update_held_normal,
)
from drake_hfp.kernel.kinematics import frame_kinematics_views, update_kinematics_views
from drake_hfp.kernel.model import data_views, model_views
from drake_hfp.math.frames import rotation_vector_into, twist_angle_z
from drake_hfp.math.oat import (
    oat_rates_into,
    oat_rotation_into,
)

__all__ = ["tool_terms", "tool_step"]

# --- tool space -------------------------------------------------------------------------------------


@numba.njit(cache=True)
def tool_terms(d, u, w) -> None:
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
        rotate_pairs_into(R_FC, w[o], tmp)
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
    q, v = joint_state(m, u)
    update_kinematics_views(m, d, q, v)
    frame_kinematics_views(m, d)
    tool_terms(d, u, w)
    wrench_C, wrench = u[U.WRENCH], w[W.WRENCH]
    wrench[:] = wrench_C
    n = q.shape[0]
    J_C = w[W.J][: 6 * n].reshape((6, n))
    hybrid = p[P.HYBRID] > 0.0
    nu = w[W.NU]
    if not hybrid:
        _position_nu(p, w, nu)
    else:
        _tool_hybrid_nu(p, u, x, w, d.R_TC, d.p_TC, n, nu)
    qdd = joint_acceleration(p, u, w, n)
    has_wrench = hybrid or u[U.HAS_WRENCH] > 0.0
    return torque_out(m, d, qdd, J_C, wrench_C, has_wrench, p[P.EFFORT], tau)


@numba.njit(cache=True)
def _position_nu(p, w, nu) -> None:
    """ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e (eq. 3.4.6), from the work buffer's terms."""
    hdd, hd, hdot, e, kp, kv = w[W.HDD], w[W.HD], w[W.V], w[W.E], p[P.KP], p[P.KV]
    for i in range(6):
        nu[i] = hdd[i] + kv[i] * (hd[i] - hdot[i]) + kp[i] * e[i]


@numba.njit(cache=True)
def _tool_hybrid_nu(p, u, x, w, R_TC, p_TC, n, nu) -> None:
    """The tool-space hybrid's ν in C (§4.3): the position law, then each option and contact mode in turn.

    In F: the impact switch (t_sw) and the contact evidence; surface following's projected terms
    (:func:`_surface_following_terms`); the position law (eq. 4.3.2, :func:`_position_nu`); surface
    following's damping (:func:`_surface_following_damping`); in free motion the soft transition's
    approach-speed limit (:func:`_approach_speed_limit_nu`); in contact the loss test, the force the
    laws steer by (the friction estimate, :func:`_controlled_force`), the force loop, the roll and the
    alignment (:func:`_contact_nu`) and the weak-force overwrites (:func:`weak_force_nu`). ν back to C.
    """
    has_rcf = p[P.HAS_RCF] > 0.0
    if has_rcf:
        _to_force_frame(p, w)
    R_TF = _force_frame_rotation(p, w, R_TC, has_rcf)
    wrench, hdot = w[W.WRENCH], w[W.V]
    dt, t = u[U.DT], u[U.T]
    magnitude = math.sqrt(wrench[0] ** 2 + wrench[1] ** 2 + wrench[2] ** 2)
    switched = impact_switch(x, magnitude, t, p[P.IMPACT_F], p[P.IMPACT_N], dt)
    evidence = contact_evidence(p, x, wrench, dt, switched)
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
        switched = update_contact_loss(p, x, evidence, p_TC, R_TF, dt) or switched
        f = _controlled_force(p, x, w, R_TF, t, dt, switched)
        _contact_nu(p, u, x, w, f, R_TF, n, nu, not switched)
        weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu)
    if dt > 0:
        x[X.F_PREV][0] = -wrench[2]
    record_inertial_force(p, x, hdot, nu, dt)
    if has_rcf:  # ν back to C
        tmp = w[W.NU_C]
        rotate_pairs_into(p[P.RCF].reshape((3, 3)), nu, tmp)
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
    follow_surface(e, hd, hdd, mul3t(R_TF, axis, w[W.SF_AXIS_F]), hdot[3:], p[P.SF_COSMIN])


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
def _controlled_force(p, x, w, R_TF, t, dt, reset) -> np.ndarray:
    """The force the alignment and the force loop use: sensed, its part along the wrench normal
    (:func:`_wrench_normal_force`, with ``p[P.WN]``), or its normal-force estimate (friction).

    μ̂ is learned while the contact point slips tangent to the normal estimate (a tool turning about the
    ball centre counts, an approach does not). Once it is believed
    (:func:`~drake_hfp.control.friction.friction_belief`, b), the estimate f − w b a_f v̂
    removes the friction part along the contact point's velocity with the sliding weight w
    (:func:`~drake_hfp.control.friction.normal_force_estimate`) and the alignment turns to
    the normal estimate of :func:`update_normal_estimate` (held within the friction cone at rest).
    Below the belief the sensed force is used as it is (a frictionless surface: nothing removed).
    """
    wrench, hdot = w[W.WRENCH], w[W.V]
    if p[P.WN] > 0.0:
        return _wrench_normal_force(p, x, w, R_TF, t, dt, reset)
    if p[P.EST] <= 0.0:
        return wrench[:3].copy()
    f = wrench[:3]
    d = contact_direction(p, x, f, R_TF)
    v = contact_point_velocity_along(hdot[:3], hdot[3:], p[P.EST_R], d)
    weight = sliding_weight(v, Z_AXIS, p[P.EST_VHALF], p[P.EST_TILT])
    slip = sliding_weight(v, d, p[P.EST_VHALF], p[P.EST_TILT])  # the contact point slips, tangent to the normal
    sliding = sliding_weight(hdot[:3], d, p[P.EST_VHALF], p[P.EST_TILT]) ** 4  # the ball centre clearly slides
    if dt > 0 and x[X.MODE] == CONTACT:
        x[X.FRICTION] = update_friction(x[X.FRICTION], f, v, slip, p[P.EST_MU], p[P.EST_GAIN])
        a_friction, perp = friction_split(f, v, p[P.EST_MU])
        x[X.FRICTION_READ] = -a_friction / perp * slip if perp > 0.0 else 0.0
    belief = friction_belief(x[X.FRICTION], p[P.EST_MIN])
    if dt > 0 or reset:
        f_n = normal_force_estimate(f, v, belief, p[P.EST_MU])
        update_normal_estimate(p, x, f, f_n, sliding, x[X.FRICTION] * belief, R_TF, reset)
    return normal_force_estimate(f, v, weight * belief, p[P.EST_MU])


@numba.njit(cache=True)
def _wrench_normal_force(p, x, w, R_TF, t, dt, reset) -> np.ndarray:
    """f_c = min(f_env · d, 0) d: the contact force's part along the push direction d read from the whole wrench.

    The environment's wrench is the sensed one plus the tool's inertial force and moment from its measured
    acceleration (:func:`~drake_hfp.control.contact_loss.measure_inertia`).
    This sample's push direction is −f̂_env leaned by the moment's λ
    (:func:`~drake_hfp.control.wrench_normal.lean_into`, on the lever ρ₀ = r − δ of
    :func:`~drake_hfp.control.wrench_normal.contact_lever` refined while sliding, :func:`_refine_lever`,
    from ``WN_LEARN`` after the switch on: not in the impact's transient);
    the held normal d (in T, ``x[X.NORMAL_ESTIMATE]``) moves toward it as far as the sample's gate
    (:func:`~drake_hfp.control.wrench_normal.lean_gate`: the force, the inertial share of the moment, the
    time since the switch over ``WN_SETTLE``; :func:`~drake_hfp.control.wrench_normal.update_held_normal`).
    The switch and a regain restart it at −f̂_env. d is the normal the contact point's velocity and the
    feed-forward read. The force loop regulates f_env's part along d, the contact force estimate's (the
    tool's inertia read by the sensor is not a push: right after an impact it can point into the surface,
    and then f_c = 0). Under the loss threshold the sensed force as it is.
    """
    wrench = w[W.WRENCH]
    measure_inertia(p, x, w[W.V], dt)
    inertia = x[X.MEASURED_INERTIA]
    moment = inertia[3:]
    f_env, tau_env, lean, d = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        f_env[i] = wrench[i] + inertia[i]
        tau_env[i] = wrench[3 + i] + moment[i]
    norm = math.sqrt(f_env[0] ** 2 + f_env[1] ** 2 + f_env[2] ** 2)
    if norm < p[P.LOSS_F]:
        return wrench[:3].copy()
    rho0 = contact_lever(p[P.WN_R], p[P.WN_E], norm)
    rho = refined_lever(rho0, x[X.LEVER], p[P.WN_PRIOR], p[P.WN_R])
    lean_into(f_env, tau_env, rho, lean)
    ramp = (t - x[X.T_SWITCH]) / p[P.WN_SETTLE] if p[P.WN_SETTLE] > 0.0 else 1.0
    inertial_moment = math.sqrt(moment[0] ** 2 + moment[1] ** 2 + moment[2] ** 2)
    gate = lean_gate(norm, p[P.LOSS_F], p[P.WN_FULL], inertial_moment, rho * norm, p[P.WN_SHARE], ramp)
    push_direction_into(f_env, lean, 1.0, p[P.WN_MAXSIN], d)
    held = x[X.NORMAL_ESTIMATE]
    if reset or (held[0] == 0.0 and held[1] == 0.0 and held[2] == 0.0):
        mul3(R_TF, -f_env / norm, held)
    elif dt > 0:
        update_held_normal(held, mul3(R_TF, d, np.empty(3)), gate * p[P.WN_ALPHA])
        if t - x[X.T_SWITCH] >= p[P.WN_LEARN]:
            _refine_lever(p, x, w[W.V][:3], f_env, tau_env, rho0, gate, d)
    mul3t(R_TF, held, d)
    along = min(f_env[0] * d[0] + f_env[1] * d[1] + f_env[2] * d[2], 0.0)
    return along * d


#: The lever's samples: the ball centre's velocity at most this far out of the plane normal to the push, °.
LEVER_TILT_DEG = 30.0


@numba.njit(cache=True)
def _refine_lever(p, x, v, f_env, tau_env, rho0, gate, d) -> None:
    """The lever's sliding sums (``x[X.LEVER]``) one period on: averaged with the sliding weight of the ball
    centre's velocity v across this sample's push direction d (:func:`~drake_hfp.control.friction.sliding_weight`:
    the speed weight |v|²/(|v|² + v½²) times the tangency ramp, full within 15° of the plane normal to d,
    none past 30°), so the sums hold at rest and an approach or an impact (v along d) is no sample
    (:func:`~drake_hfp.control.wrench_normal.lever_sample`)."""
    if x[X.MODE] != CONTACT:
        return
    weight = p[P.WN_BETA] * sliding_weight(v, d, p[P.WN_VHALF], LEVER_TILT_DEG)
    e, b = lever_sample(v, f_env, tau_env, rho0)
    sums = x[X.LEVER]
    sums[0] += weight * (gate * e * b - sums[0])
    sums[1] += weight * (gate * b * b - sums[1])


@numba.njit(cache=True)
def _contact_nu(p, u, x, w, f, R_TF, n, nu, advance) -> None:
    """Overwrites ν's z, rx, ry, rz entries in the contact modes (in place); f: the controlled force.

    The roll (:func:`_roll_nu`) in both contact modes; in contact the force axis (:func:`_force_axis_nu`)
    and the tilt (:func:`alignment_nu`). A lost contact's search and hold: :func:`weak_force_nu`.
    """
    _roll_nu(p, w, nu)
    if x[X.MODE] == LOST:
        return
    _force_axis_nu(p, u, x, f, w[W.V], nu, advance)
    alignment_nu(p, x, w, f, R_TF, u[U.DT], not advance, u[U.QV][n : 2 * n], nu)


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
