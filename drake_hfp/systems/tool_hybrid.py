"""Hybrid force/position control in the robot tool space (thesis §4.3) — the project's core."""

import dataclasses
import math

import numpy as np

from drake_hfp.checks import require_positive
from drake_hfp.frames import twist_angle_about_z
from drake_hfp.systems.controller_base import CONTROL_PERIOD, ControllerModel, validate_config
from drake_hfp.systems.hybrid_common import (CONTACT, FREE, HYBRID_STATE, LOST, ForceLoopConfig, HybridState,
                                             ImpactDetectionConfig, setup_hybrid, update_impact_mode)
from drake_hfp.systems.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig, ToolSpaceTerms
from drake_hfp.systems.tool_hybrid_options import (ApproachConfig, ForceAxisConfig, FrictionEstimatorConfig,
                                                   approach_speed, normal_force_estimate, rotation_to_axis,
                                                   contact_point_velocity, sliding_weight)
from drake_hfp.systems.tool_hybrid_surface import (SurfaceFollowingConfig, follow_surface, normal_filter_coefficients,
                                                   normal_rate, update_normal_filter, without_roll)

__all__ = ["AlignmentConfig", "ContactLossConfig", "ToolHybridConfig", "ToolHybrid", "alignment_error",
           "ApproachConfig", "ForceAxisConfig", "FrictionEstimatorConfig", "SurfaceFollowingConfig"]

Z = 2  # the force-controlled tool axis
_AXIS = np.array([0.0, 0.0, 1.0])  # the force axis in the force frame F
_ZERO3 = np.zeros(3)


@dataclasses.dataclass
class AlignmentConfig:
    """The orientation loop that turns tool z toward the sensed force (§4.3).

    ν_tilt = Kp_align · e_align − Kv_align · ω_xy, with e_align the rotation
    vector (x, y components, in C) that turns tool z onto −f/|f|. With
    ``feedforward`` (beyond the thesis) the damping acts on ω − ω_n instead,
    ω_n the filtered angular velocity of the sensed force direction, so the
    tool tracks a normal that turns as the ball slides over a curved surface
    without the velocity lag Kv ω_n / Kp (:mod:`drake_hfp.systems.tool_hybrid_surface`).
    """

    # Alignment stiffness, 1/s² (> 0); 100 gives ≈ 10 rad/s bandwidth.
    kp: float = 100.0
    # Alignment damping, 1/s (>= 0).
    kv: float = 20.0
    # Feed-forward of the sensed normal's angular velocity ω_n (on by default; false: the thesis's loop).
    feedforward: bool = True
    # Bandwidth ω_f of the critically damped filter that differentiates the force direction, rad/s (> 0).
    feedforward_bandwidth: float = 30.0
    # Largest |ω_n| fed forward, rad/s (> 0).
    max_feedforward_rate: float = 3.0
    # The normal turns only while the ball slides: ω_n is weighted by |v|⁴ / (|v|⁴ + v_half⁴), v the
    # ball centre's speed in the plane normal to the force axis; this v_half, m/s (> 0). It keeps the
    # stick-slip wobble of a ball held still on a surface with friction (mm/s) out of the feed-forward.
    feedforward_half_speed: float = 0.01

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a gain is out of range."""
        if not self.kp > 0 or not self.kv >= 0:
            raise ValueError(f"alignment gains need kp > 0 and kv >= 0; got kp={self.kp}, kv={self.kv}")
        require_positive(self, ("feedforward_bandwidth", "max_feedforward_rate", "feedforward_half_speed"))


@dataclasses.dataclass
class ContactLossConfig:
    """What the controller does when the force vanishes after the switch.

    After ``samples`` consecutive samples with |f| < ``force_threshold`` the mode
    becomes 2 (contact lost): the force integral is held, the tilt is held
    (no alignment target without a force), tool x, y and the roll keep
    following the trajectory, and tool z approaches at ``approach_speed``
    (ν_z = kv (v_approach − ḣ_z)), so the tool never runs away. The first
    impact detected again returns to mode 1 with the integral as it was.
    """

    # Force magnitude under which a sample counts as no contact, N (> 0).
    force_threshold: float = 0.3
    # Consecutive samples without contact that make a loss (>= 1).
    samples: int = 20
    # Speed of the re-approach along tool z, m/s (> 0).
    approach_speed: float = 0.02
    # Velocity gain of the re-approach, 1/s (> 0).
    kv: float = 40.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not (self.force_threshold > 0 and self.approach_speed > 0 and self.kv > 0):
            raise ValueError("contact_loss: force_threshold, approach_speed and kv must be > 0")
        if int(self.samples) != self.samples or self.samples < 1:
            raise ValueError(f"contact_loss.samples must be an integer >= 1; got {self.samples}")


@dataclasses.dataclass
class ToolHybridConfig:
    """Gains and thresholds of :class:`ToolHybrid` (position part as ToolComputedTorque)."""

    # Position/orientation loops (tool x, y, z, rx, ry, rz) and the damped inverse.
    position: ToolComputedTorqueConfig = dataclasses.field(default_factory=ToolComputedTorqueConfig)
    # Force PID along tool z after the switch.
    force: ForceLoopConfig = dataclasses.field(default_factory=ForceLoopConfig)
    # Impact detection (switch to force control).
    impact: ImpactDetectionConfig = dataclasses.field(default_factory=ImpactDetectionConfig)
    # Orientation loop toward the sensed force.
    alignment: AlignmentConfig = dataclasses.field(default_factory=AlignmentConfig)
    # Behaviour when the force vanishes after the switch.
    contact_loss: ContactLossConfig = dataclasses.field(default_factory=ContactLossConfig)
    # Beyond the thesis (drake_hfp.systems.tool_hybrid_options), these three off by default:
    # the normal-force estimate while sliding with friction,
    friction_estimator: FrictionEstimatorConfig = dataclasses.field(default_factory=FrictionEstimatorConfig)
    # the force-controlled axis in the tool frame (default tool z),
    force_axis: ForceAxisConfig = dataclasses.field(default_factory=ForceAxisConfig)
    # and the soft contact transition (speed-limited approach, impedance phase).
    approach: ApproachConfig = dataclasses.field(default_factory=ApproachConfig)
    # For unknown surfaces (drake_hfp.systems.tool_hybrid_surface), on by default: trace the path's
    # projection along the approach axis (alignment.feedforward is the other one). Both off is the
    # thesis's §4.3 law.
    surface_following: SurfaceFollowingConfig = dataclasses.field(default_factory=SurfaceFollowingConfig)


def _rotate_pairs(R: np.ndarray, u: np.ndarray) -> np.ndarray:
    """diag(R, R) u: a 6-vector (or 6-row matrix) of two 3-vector halves re-expressed by R."""
    return np.concatenate((R @ u[:3], R @ u[3:]))


def alignment_error(f_C: np.ndarray, min_force: float) -> np.ndarray:
    """Rotation vector (in C) that turns tool z onto the push direction −f_C/|f_C|.

    f_C is the environment's force on the tool; the tool pushes along −f_C,
    so aligning z with −f_C puts the whole contact force on the controlled
    axis. Only its x, y components are non-zero. Zero when |f_C| < min_force.
    """
    norm = math.sqrt(f_C[0] ** 2 + f_C[1] ** 2 + f_C[2] ** 2)
    if norm < min_force:
        return np.zeros(3)
    d = -f_C / norm
    s = math.hypot(d[0], d[1])  # |z × d|
    angle = math.atan2(s, d[2])
    if s < 1e-12:
        return np.zeros(3) if d[2] > 0 else np.array([math.pi, 0.0, 0.0])
    return np.array([-d[1] / s * angle, d[0] / s * angle, 0.0])


class ToolHybrid(ToolComputedTorque):
    """Tool-space hybrid force/position controller (§4.3, eqs. 4.3.1–4.3.5, 4.4.7–4.4.8).

    Selection S = tool z. Before the impact every tool axis is under position
    control (eq. 4.3.4). Impact detection (|f| over a threshold for N
    consecutive samples) switches the mode once (t_sw) and starts the force
    integral at zero. After the switch:

    * tool x, y: position loop on the trajectory converted to the tool frame (4.3.2);
    * tool z: explicit force PID on the push f = −F_C,z toward f_des (4.3.5);
    * tilt (rx, ry): turns tool z toward the sensed force direction (§4.3,
      "moderately high gains"); this *replaces* the trajectory's tilt error,
      so the two loops never settle at a compromise;
    * roll (rz): the twist about tool z of the trajectory's orientation error.

    τ = D 𝔍*(ν − 𝔍̇ q̇) + C + G + Jᵀf with the sensed wrench fed forward
    (eq. 4.4.7). Contact loss: see :class:`ContactLossConfig`.

    Options beyond the thesis (:mod:`drake_hfp.systems.tool_hybrid_options`):
    with ``force_axis`` ≠ z the law above is evaluated in the frame F = C·R_CF
    whose z is the force axis (every 6-vector rotated by the constant R_FC,
    ν rotated back before the solve); ``friction_estimator`` replaces the
    sensed force by its normal-force estimate in the alignment and the force
    loop (the feed-forward Jᵀf keeps the sensed wrench); ``approach`` limits
    the free-motion speed along the axis and adds the impedance phase.
    For unknown surfaces (:mod:`drake_hfp.systems.tool_hybrid_surface`):
    ``surface_following`` replaces eq. 4.3.2's error and desired rates on
    tool x, y by their projection along the approach axis onto the plane
    normal to the force axis, so the tool traces the path's projection onto
    the surface whatever the path's height; ``alignment.feedforward`` adds
    the sensed normal's angular velocity to the tilt loop's damping term.

    Input ports:
        estimated_state: (12,) q, q̇ (rad, rad/s).
        y_des, ydot_des, yddot_des: (6,) desired pose in T and derivatives.
        wrench_C: (6,) sensed wrench of the environment on the tool at C,
            expressed in C, (f, τ), N and N·m (required).
        f_des: (1,) desired push along the force axis (tool z by default), N (>= 0).
        f_des_dot: (1,) its rate, N/s.
    Output ports:
        actuation: (6,) joint torques, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
        mode: (1,) 0 free motion, 1 contact, 2 contact lost.
        t_switch: (1,) impact switch time t_sw, s (NaN before).
    """

    def __init__(self, model: ControllerModel, config: ToolHybridConfig | None = None,
                 *, period: float = CONTROL_PERIOD):
        config = config or ToolHybridConfig()
        validate_config(config)
        super().__init__(model, config.position, period=period, **HYBRID_STATE)
        setup_hybrid(self, config)
        self._R_CF = rotation_to_axis(config.force_axis.unit())
        self._approach_axis_T = config.surface_following.unit_axis()
        self._cos_max_tilt = math.cos(math.radians(config.surface_following.max_tilt_deg))
        self._normal_filter = normal_filter_coefficients(config.alignment.feedforward_bandwidth, period)
        self.approach_speed = approach_speed(config.approach, config.force.kpf, config.approach.impedance_damping,
                                             config.force.kvf) if config.approach.enabled else None

    def _control(self, context, q, v, discrete_state, dt):
        kin, terms_C = self.terms(context)
        wrench_C = self._wrench.Eval(context)
        terms, wrench = self._in_force_frame(terms_C, wrench_C)
        R_TF = kin.R_TC if self._R_CF is None else kin.R_TC @ self._R_CF
        x = self._extra(discrete_state)
        force_magnitude = float(np.linalg.norm(wrench[:3]))
        switched = update_impact_mode(x, force_magnitude, context.get_time(), self.hybrid_config.impact, dt)
        if switched:
            x[HybridState.F_SWITCH] = -wrench[Z]
        if x[HybridState.MODE] != FREE and self.hybrid_config.surface_following.enabled:
            self._follow_surface(terms, R_TF)
        nu = self.position_nu(terms)
        if x[HybridState.MODE] == FREE and self.approach_speed is not None:
            self._limit_approach_speed(terms, nu)
        if x[HybridState.MODE] != FREE:
            switched = self._update_contact_loss(x, force_magnitude, dt) or switched
            f_ctrl = self._controlled_force(terms, wrench)
            self._contact_nu(context, terms, f_ctrl, wrench[:3], R_TF, x, dt, nu, advance=not switched)
        if dt > 0:
            x[HybridState.F_PREV.start] = -wrench[Z]
        return self.torque_from_nu(terms_C, self._to_tool_frame(nu), wrench_C)

    def _follow_surface(self, terms: ToolSpaceTerms, R_TF: np.ndarray) -> None:
        """Surface following: the translational error and desired rates projected along the approach axis.

        Replaces eq. 4.3.2's h_des − h, ḣ_des, ḧ_des on tool x, y by their projections
        (:func:`drake_hfp.systems.tool_hybrid_surface.follow_surface`); the z entries are the force loop's.
        """
        follow_surface(terms.e, terms.hdot_des, terms.hddot_des, R_TF.T @ self._approach_axis_T, terms.hdot[3:],
                       self._cos_max_tilt)

    def _in_force_frame(self, terms: ToolSpaceTerms, wrench: np.ndarray) -> tuple[ToolSpaceTerms, np.ndarray]:
        """Terms and wrench expressed in F = C·R_CF (unchanged when the force axis is tool z)."""
        R_CF = self._R_CF
        if R_CF is None:
            return terms, wrench
        R_FC = R_CF.T

        def rot(u):
            return _rotate_pairs(R_FC, u)

        return ToolSpaceTerms(rot(terms.e), rot(terms.hdot_des), rot(terms.hddot_des), rot(terms.hdot),
                              rot(terms.J), rot(terms.Jdot_v), R_FC @ terms.R_err @ R_CF), rot(wrench)

    def _to_tool_frame(self, nu_F: np.ndarray) -> np.ndarray:
        return nu_F if self._R_CF is None else _rotate_pairs(self._R_CF, nu_F)

    def _controlled_force(self, terms: ToolSpaceTerms, wrench: np.ndarray) -> np.ndarray:
        """The force the alignment and the force loop use: sensed, or its normal-force estimate."""
        estimator = self.hybrid_config.friction_estimator
        if not estimator.enabled:
            return wrench[:3]
        v = contact_point_velocity(terms.hdot[:3], terms.hdot[3:], estimator.contact_radius)
        return normal_force_estimate(wrench[:3], v, sliding_weight(v, _AXIS, estimator), estimator.max_friction)

    def _limit_approach_speed(self, terms: ToolSpaceTerms, nu: np.ndarray) -> None:
        """Free motion: the speed toward the surface along the force axis stays ≤ the approach speed.

        The position loop along z asks for the speed ḣ_d,z + (Kp/Kv) e_z; when that
        exceeds v_app the axis is velocity-controlled at v_app, ν_z = Kv (v_app − ḣ_z).
        """
        kp, kv = self._kp[Z], self._kv[Z]
        if kv > 0 and terms.hdot_des[Z] + kp / kv * terms.e[Z] > self.approach_speed:
            nu[Z] = kv * (self.approach_speed - terms.hdot[Z])

    def _update_contact_loss(self, x, force_magnitude, dt) -> bool:
        """CONTACT → LOST after too many weak samples; LOST → CONTACT on the next impact.

        Returns:
            True when contact was regained at this sample.
        """
        loss, impact = self.hybrid_config.contact_loss, self.hybrid_config.impact
        if dt <= 0:
            return False
        if x[HybridState.MODE] == CONTACT:
            x[HybridState.LOSSES] = x[HybridState.LOSSES] + 1 if force_magnitude < loss.force_threshold else 0
            if x[HybridState.LOSSES] >= loss.samples:
                x[HybridState.MODE], x[HybridState.IMPACTS] = LOST, 0
            return False
        x[HybridState.IMPACTS] = x[HybridState.IMPACTS] + 1 if force_magnitude > impact.force_threshold else 0
        if x[HybridState.IMPACTS] >= impact.samples:
            x[HybridState.MODE], x[HybridState.LOSSES] = CONTACT, 0
            return True
        return False

    def _contact_nu(self, context, terms: ToolSpaceTerms, f, f_sensed, R_TF, x, dt, nu, advance: bool) -> None:
        """Overwrites ν's z, rx, ry, rz entries in the contact modes (in place).

        f: the controlled force (sensed, or its normal-force estimate); f_sensed: the sensed force (in F).
        """
        cfg = self.hybrid_config
        roll_error = twist_angle_about_z(terms.R_err)
        nu[5] = (terms.hddot_des[5] + self._kv[5] * (terms.hdot_des[5] - terms.hdot[5])
                 + self._kp[5] * roll_error)
        if x[HybridState.MODE] == LOST:
            speed = cfg.contact_loss.approach_speed
            if self.approach_speed is not None:  # soft transition: re-approach no faster than the approach
                speed = min(speed, self.approach_speed)
            nu[Z] = cfg.contact_loss.kv * (speed - terms.hdot[Z])
            nu[3:5] = -cfg.alignment.kv * terms.hdot[3:5]
            return
        i = HybridState.INTEGRAL.start
        f_des, f_des_dot = self._f_des.Eval(context)[0], self._f_des_dot.Eval(context)[0]
        phase = self._impedance_phase(context.get_time(), x)
        if phase is None:
            nu[Z], x[i] = self._force_loop.nu(f_des, f_des_dot, -f[Z], x[HybridState.F_PREV.start], terms.hdot[Z],
                                              x[i], dt, advance)
        else:
            nu[Z] = self._impedance_nu(phase, f_des, f_des_dot, -f[Z], x[HybridState.F_SWITCH], terms.hdot[Z])
        nu[3:5] = self._tilt_nu(f, f_sensed, R_TF, terms, x, dt, reset=not advance)

    def _tilt_nu(self, f, f_sensed, R_TF, terms: ToolSpaceTerms, x, dt, reset: bool) -> np.ndarray:
        """ν_rx,ry = Kp e_align + Kv (ω_n − ω) (§4.3 alignment toward f; ω_n = 0 without the feed-forward).

        ω_n is the rate of the *sensed* force direction, weighted by the sliding speed; with the friction
        estimator on, its roll part about the sliding direction is left out
        (:func:`drake_hfp.systems.tool_hybrid_surface.without_roll`).
        """
        align, threshold = self.hybrid_config.alignment, self.hybrid_config.contact_loss.force_threshold
        e_align = alignment_error(f, threshold)
        rate = _ZERO3
        if align.feedforward:
            v2 = terms.hdot[0] ** 2 + terms.hdot[1] ** 2
            weight = v2 * v2 / (v2 * v2 + align.feedforward_half_speed ** 4)
            rate = self._normal_feedforward(f_sensed, R_TF, x, dt, reset) * weight
            if self.hybrid_config.friction_estimator.enabled:
                rate = without_roll(rate, terms.hdot[0], terms.hdot[1], v2)
        return align.kp * e_align[:2] + align.kv * (rate[:2] - terms.hdot[3:5])

    def _normal_feedforward(self, f, R_TF, x, dt, reset: bool) -> np.ndarray:
        """ω_n in F: the filtered push direction's angular velocity (0 below the loss threshold).

        The filter (state in T) restarts at the measured direction at the switch and when contact
        is regained (``reset``); it advances once per period.
        """
        align = self.hybrid_config.alignment
        norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        if norm < self.hybrid_config.contact_loss.force_threshold:
            return _ZERO3
        d = R_TF @ (-f / norm)
        d_f, d_rate = x[HybridState.NORMAL], x[HybridState.NORMAL_RATE]
        if reset or not d_f.any():
            d_f[:], d_rate[:] = d, 0.0
        elif dt > 0:
            update_normal_filter(d_f, d_rate, d, self._normal_filter)
        return R_TF.T @ normal_rate(d_f, d_rate, align.max_feedforward_rate)

    def _impedance_phase(self, t: float, x: np.ndarray) -> float | None:
        """τ ∈ [0, 1) within the impedance phase after t_sw, else None (no soft transition, or after it)."""
        approach = self.hybrid_config.approach
        if not approach.enabled:
            return None
        tau = (t - x[HybridState.T_SWITCH]) / approach.impedance_time
        return tau if 0.0 <= tau < 1.0 else None

    def _impedance_nu(self, tau: float, f_des: float, f_des_dot: float, f: float, f_switch: float,
                      rate: float) -> float:
        """ν_z = Kpf (f_r − f) − D_imp ḣ_z (+ Kvf ḟ_r) on f_r ramped from f(t_sw) to f_des (quintic in τ).

        No integral in this phase (it starts at zero at its end, so ∫_{t_sw} of
        eq. 4.3.5 becomes ∫ from the end of the phase).
        """
        approach, force = self.hybrid_config.approach, self.hybrid_config.force
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        ds = 30.0 * tau * tau * (1.0 - tau) ** 2 / approach.impedance_time
        f_ref = f_switch + (f_des - f_switch) * s
        f_ref_dot = f_des_dot * s + (f_des - f_switch) * ds
        return force.kpf * (f_ref - f) + force.kvf * f_ref_dot - approach.impedance_damping * rate
