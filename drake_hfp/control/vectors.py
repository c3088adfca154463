"""The control step's vectors: the inputs u, the parameters p and the work buffer w, each laid out from one
declared field list (:class:`~drake_hfp.control.layout.Layout`), and their slots ``U``, ``P``, ``W``, ``X``.
"""

from drake_hfp.control.hybrid import HybridState
from drake_hfp.control.layout import Layout

__all__ = ["MAX_JOINTS", "INPUTS", "PARAMETERS", "WORK", "U", "P", "W", "X", "U_SIZE", "P_SIZE", "WORK_SIZE"]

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
        ("AL_JLIM", MAX_JOINTS, "alignment loop: each joint's speed the tilt may take, rad/s (0: no joint limit)"),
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
        ("WN", 1, "wrench normal on"),
        ("WN_R", 1, "wrench normal: the ball's radius, m"),
        ("WN_E", 1, "wrench normal: the ball's hydroelastic modulus, Pa (0: rigid)"),
        ("WN_FULL", 1, "wrench normal: |f| from which the lean is trusted in full, N"),
        ("WN_SHARE", 1, "wrench normal: the inertial share of the moment at which the lean is dropped"),
        ("WN_SETTLE", 1, "wrench normal: time after the switch over which the lean is faded in, s"),
        ("WN_MAXSIN", 1, "wrench normal: sine of the largest lean believed"),
        ("WN_ALPHA", 1, "wrench normal: the lean filter's coefficient per period"),
        ("WN_BETA", 1, "wrench normal: the lever's averaging coefficient per period"),
        ("WN_PRIOR", 1, "wrench normal: the lever's prior weight, (m/s)²"),
        ("WN_VHALF", 1, "wrench normal: sliding speed of half weight for the lever, m/s"),
        ("WN_LEARN", 1, "wrench normal: time after the switch from which the lever is learned, s"),
        ("LOAD_I", 9, "the tool's rotational inertia about its centre of mass, in F, kg m², row-major"),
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
        ("TILT_H", 6, "tool hybrid: a unit tilt rate about C, in C (the governor's joint limit)"),
        ("TILT_Q", MAX_JOINTS, "tool hybrid: the joint rates that tilt takes"),
    ),
)

U, P, W, X = INPUTS.slots, PARAMETERS.slots, WORK.slots, HybridState
U_SIZE, P_SIZE, WORK_SIZE = INPUTS.size, PARAMETERS.size, WORK.size
