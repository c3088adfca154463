"""Hybrid force/position control in the robot tool space (thesis §4.3) — the project's core."""

import dataclasses
import math
import typing

import numpy as np

from drake_hfp.common.checks import require_nonnegative, require_positive
from drake_hfp.control.config import TOOL_HYBRID, ControllerKind, validate_config
from drake_hfp.control.contact_loss import filter_coefficient
from drake_hfp.control.hybrid_config import HYBRID_INPUTS, HYBRID_STATE, ForceLoopConfig, ImpactDetectionConfig
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.params import base_params, hybrid_params
from drake_hfp.control.surface import normal_filter_coefficients
from drake_hfp.control.surface_config import SurfaceFollowingConfig
from drake_hfp.control.tool_load import tool_inertia, tool_load
from drake_hfp.control.tool_options import (
    ApproachConfig,
    ForceAxisConfig,
    FrictionEstimatorConfig,
    WrenchNormalConfig,
    approach_speed,
    rotation_to_axis,
)
from drake_hfp.control.vectors import P
from drake_hfp.systems.controllers.base import CONTROL_PERIOD, declare_mode_ports
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig

__all__ = ["AlignmentConfig", "ContactLossConfig", "ToolHybridConfig", "ToolHybrid"]


@dataclasses.dataclass
class AlignmentConfig:
    """The orientation loop that turns tool z toward the sensed force (§4.3).

    ν_tilt = Kp_align · e_align − Kv_align · ω_xy, with e_align the rotation
    vector (x, y components, in C) that turns tool z onto −f/|f|. With
    ``feedforward`` (beyond the thesis) the damping acts on ω − ω_n instead,
    ω_n the filtered angular velocity of the sensed force direction, so the
    tool tracks a normal that turns as the ball slides over a curved surface
    without the velocity lag Kv ω_n / Kp (:mod:`drake_hfp.control.surface_config`).
    """

    # Alignment stiffness, 1/s² (> 0); 100 gives ≈ 10 rad/s bandwidth.
    kp: float = 100.0
    # Alignment damping, 1/s (>= 0).
    kv: float = 20.0
    # The tilt rate past which the loop brakes the tool's tilt, rad/s (> 0), or null: derived from the arm
    # (docs/arms.md), the slowest wrist joint's speed limit times `wrist_speed_factor` (and, with
    # `joint_speed_factor` set, at each step the tilt rate at which any joint reaches that fraction of its limit).
    max_rate: float | None = None
    # The derived max_rate's factor on the slowest wrist joint's speed limit (> 0): under the safety screen's
    # 1.5 by the overshoot of a 1 ms loop braking a fast turn.
    wrist_speed_factor: float = 1.25
    # With max_rate null, the tilt is also braked where it would take any joint, with the rest of the
    # motion, past this fraction of its speed limit (> 0; e.g. 0.8), or null: off (docs/beyond_the_thesis.md).
    joint_speed_factor: float | None = None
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
    # ω_n is faded in with the force, from 0 at the contact-loss threshold to 1 at this |f|, N (> 0): the
    # sensed direction's noise grows as 1/|f| (a smooth step, docs/surface_following.md).
    feedforward_full_force: float = 2.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a gain is out of range."""
        if not self.kp > 0 or not self.kv >= 0:
            raise ValueError(f"alignment gains need kp > 0 and kv >= 0; got kp={self.kp}, kv={self.kv}")
        require_positive(
            self,
            (
                "feedforward_bandwidth",
                "max_feedforward_rate",
                "feedforward_half_speed",
                "feedforward_full_force",
                "wrist_speed_factor",
            ),
        )
        if self.joint_speed_factor is not None and not self.joint_speed_factor > 0:
            raise ValueError(f"joint_speed_factor must be > 0 (or null: off); got {self.joint_speed_factor}")
        if self.max_rate is not None and not (math.isfinite(self.max_rate) and self.max_rate > 0):
            raise ValueError(f"max_rate must be > 0 rad/s (or null: derived from the arm); got {self.max_rate}")

    def rate_limit(self, wrist_speed_limits) -> float:
        """ω_max, rad/s: ``max_rate``, or ``wrist_speed_factor`` × the slowest of the wrist's speed limits."""
        if self.max_rate is not None:
            return float(self.max_rate)
        return self.wrist_speed_factor * float(min(wrist_speed_limits))


@dataclasses.dataclass
class ContactLossConfig:
    """What the controller does when the force vanishes after the switch (docs/contact_loss.md).

    The test runs on the contact-force estimate f̂ = f + m a_cm: the sensed force plus the tool's own
    inertial force predicted from the commanded acceleration (the gravity-compensated sensor reads
    f_env − m a_cm), low-passed with time constant ``filter_time``. A sample with |f̂| <
    ``force_threshold`` is weak: weak samples count up, others down, and at ``samples`` the mode becomes
    2 (contact lost). Whenever |f̂| is under ``force_threshold`` the alignment is frozen (the force
    defines no direction). After the loss the force integral is held, the tool holds the pose it had
    and searches along the force axis of that moment, at ``approach_speed`` (no faster than the soft
    transition's approach), at most ``search_distance``, and then holds there; while f_des <
    ``force_threshold`` (a lift-off asked by the force profile) it backs away along that axis instead,
    to ``search_distance`` behind the point of the loss, and holds there. ``impact.samples``
    samples with |f̂| over the impact threshold return to mode 1 with the integral as it was.

    A loss opens an *episode* with one search budget: a loss inside the episode goes on searching from the
    distance already spent (the search does not restart). A regain counts only when the push −f̂ is
    within ``regain_max_angle_deg`` of the axis recorded at the episode's first loss (a face that faces
    the approach); a regain on a face beside it (a side face past a rim), or the one after
    ``max_regains``, makes the tool back off ``backoff_distance`` along that axis and hold for the rest
    of the run (mode 2). ``close_time`` of admitted contact closes the episode.
    """

    # Force magnitude under which a sample counts as no contact, N (> 0).
    force_threshold: float = 0.3
    # Weak samples (counted up, strong ones down) that make a loss (>= 1).
    samples: int = 20
    # Speed of the search along the force axis, m/s (> 0).
    approach_speed: float = 0.02
    # Velocity gain of the search and hold, 1/s (> 0); the position gain is kv²/4 (critical damping).
    kv: float = 40.0
    # Longest search along the force axis after a loss, m (>= 0); then the tool holds its pose.
    search_distance: float = 0.02
    # Time constant of the low-pass filter on the contact-force estimate, s (>= 0; 0: no filter).
    filter_time: float = 0.005
    # Add the tool's predicted inertial force m a_cm to the sensed force in the loss test.
    inertia_compensation: bool = True
    # Largest angle between a regain's push −f̂ and the approach axis of the episode's loss, deg (0–90).
    regain_max_angle_deg: float = 45.0
    # Back-off along the approach axis before the hold, on a refused regain, m (>= 0).
    backoff_distance: float = 0.003
    # Time in admitted contact after a regain that closes the loss episode, s (> 0).
    close_time: float = 0.2
    # Most regains in one loss episode (>= 0); the next one backs off and holds.
    max_regains: int = 2

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not (self.force_threshold > 0 and self.approach_speed > 0 and self.kv > 0):
            raise ValueError("contact_loss: force_threshold, approach_speed and kv must be > 0")
        require_nonnegative(self, ("search_distance", "filter_time", "backoff_distance"))
        if int(self.samples) != self.samples or self.samples < 1:
            raise ValueError(f"contact_loss.samples must be an integer >= 1; got {self.samples}")
        if not 0.0 <= self.regain_max_angle_deg <= 90.0:
            raise ValueError(f"contact_loss.regain_max_angle_deg must be in [0, 90]; got {self.regain_max_angle_deg}")
        if not self.close_time > 0:
            raise ValueError(f"contact_loss.close_time must be > 0; got {self.close_time}")
        if int(self.max_regains) != self.max_regains or self.max_regains < 0:
            raise ValueError(f"contact_loss.max_regains must be an integer >= 0; got {self.max_regains}")


@dataclasses.dataclass
class ToolHybridConfig:
    """Gains and thresholds of :class:`ToolHybrid` (position part as ToolComputedTorque)."""

    KIND: typing.ClassVar[ControllerKind] = TOOL_HYBRID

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
    # Beyond the thesis (drake_hfp.control.tool_options): the normal-force estimate while sliding
    # with friction (on by default; it removes nothing on a frictionless surface),
    friction_estimator: FrictionEstimatorConfig = dataclasses.field(default_factory=FrictionEstimatorConfig)
    # the normal read from the whole wrench (the force leaned by the moment; in the estimate's place when on),
    wrench_normal: WrenchNormalConfig = dataclasses.field(default_factory=WrenchNormalConfig)
    # and, off by default, the force-controlled axis in the tool frame (default tool z),
    force_axis: ForceAxisConfig = dataclasses.field(default_factory=ForceAxisConfig)
    # and the soft contact transition (speed-limited approach, impedance phase).
    approach: ApproachConfig = dataclasses.field(default_factory=ApproachConfig)
    # For unknown surfaces (drake_hfp.control.surface_config), on by default: trace the path's
    # projection along the approach axis (alignment.feedforward is the other one). Both off is the
    # thesis's §4.3 law.
    surface_following: SurfaceFollowingConfig = dataclasses.field(default_factory=SurfaceFollowingConfig)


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

    Options beyond the thesis (:mod:`drake_hfp.control.tool_options`):
    with ``force_axis`` ≠ z the law above is evaluated in the frame F = C·R_CF
    whose z is the force axis (every 6-vector rotated by the constant R_FC,
    ν rotated back before the solve); ``friction_estimator`` replaces the
    sensed force by its normal-force estimate in the alignment and the force
    loop (the feed-forward Jᵀf keeps the sensed wrench); ``wrench_normal``, off
    by default and in the estimator's place when on, reads the normal from the
    force and the moment (docs/wrench_normal.md); ``approach`` limits
    the free-motion speed along the axis and adds the impedance phase.
    For unknown surfaces (:mod:`drake_hfp.control.surface_config`):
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
        actuation: (n,) joint torques of the arm's n joints, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
        mode: (1,) 0 free motion, 1 contact, 2 contact lost.
        t_switch: (1,) impact switch time t_sw, s (NaN before).
    """

    INPUTS = ToolComputedTorque.INPUTS + HYBRID_INPUTS
    WRENCH_PORT = False  # the sensed wrench is one of INPUTS (required)

    def __init__(
        self, model: ControllerModel, config: ToolHybridConfig | None = None, *, period: float = CONTROL_PERIOD
    ):
        config = config or ToolHybridConfig()
        validate_config(config)
        speed = (
            approach_speed(config.approach, config.force.kpf, config.approach.impedance_damping, config.force.kvf)
            if config.approach.enabled
            else None
        )
        params = hybrid_params(base_params(model.effort_limits), config)
        set_tool_hybrid_params(params, config, period, speed, model.robot.velocity_limits())
        set_contact_loss_params(params, config, model, period)
        set_wrench_normal_params(params, config, model, period)
        self._build(model, config.position, period, params=params, declare=declare_mode_ports, **HYBRID_STATE)
        self.hybrid_config = config
        self.approach_speed = speed


def set_tool_hybrid_params(
    p: np.ndarray, config: ToolHybridConfig, period: float, speed: float | None, joint_speed_limits=None
) -> None:
    """The tool hybrid's own parameters into its step's parameter vector (``drake_hfp.control.vectors.P`` slots).

    ``joint_speed_limits``: the speed limits of the arm's joints, rad/s (the alignment's rate limit: its last
    three are the wrist's); None: no limit.
    """
    align, loss, est = config.alignment, config.contact_loss, config.friction_estimator
    R_CF = rotation_to_axis(config.force_axis.unit())
    if R_CF is not None:
        p[P.HAS_RCF], p[P.RCF] = 1.0, R_CF.ravel()
    p[P.AL_KP], p[P.AL_KV] = align.kp, align.kv
    limits = np.full(3, math.inf) if joint_speed_limits is None else np.asarray(joint_speed_limits, dtype=float)
    p[P.AL_WMAX] = align.rate_limit(limits[-3:])
    if align.max_rate is None and align.joint_speed_factor is not None and joint_speed_limits is not None:
        p[P.AL_JLIM][: limits.size] = align.joint_speed_factor * limits
    p[P.FF] = float(align.feedforward)
    p[P.FF_COEF] = normal_filter_coefficients(align.feedforward_bandwidth, period)
    p[P.FF_MAX], p[P.FF_VHALF] = align.max_feedforward_rate, align.feedforward_half_speed
    p[P.LOSS_F], p[P.LOSS_N] = loss.force_threshold, loss.samples
    p[P.LOSS_SPEED], p[P.LOSS_KV] = loss.approach_speed, loss.kv
    p[P.EST], p[P.EST_VHALF], p[P.EST_MU] = float(est.enabled), est.half_speed, est.max_friction
    p[P.EST_TILT], p[P.EST_R] = est.max_velocity_tilt_deg, est.contact_radius
    p[P.EST_GAIN] = 1.0 - math.exp(-period / est.friction_time_constant)
    p[P.EST_MIN], p[P.FF_FULL] = est.min_friction, align.feedforward_full_force
    if speed is not None:
        p[P.APP], p[P.APP_SPEED] = 1.0, speed
    p[P.IMP_T], p[P.IMP_D] = config.approach.impedance_time, config.approach.impedance_damping
    follow = config.surface_following
    p[P.SF] = float(follow.enabled)
    p[P.SF_AXIS] = follow.unit_axis()
    p[P.SF_COSMIN] = math.cos(math.radians(follow.max_tilt_deg))


def set_contact_loss_params(p: np.ndarray, config: ToolHybridConfig, model: ControllerModel, period: float) -> None:
    """The contact-loss test's and search's parameters (``P.LOSS_SEARCH`` ...): the search
    distance, the filter coefficient, and the tool load beyond the sensor (mass, centre of mass in F) from
    the controller's own model (:func:`~drake_hfp.control.tool_load.tool_load`)."""
    loss = config.contact_loss
    p[P.LOSS_SEARCH] = loss.search_distance
    p[P.LOSS_ALPHA] = filter_coefficient(loss.filter_time, period)
    p[P.LOSS_COS] = math.cos(math.radians(loss.regain_max_angle_deg))
    p[P.LOSS_BACKOFF], p[P.LOSS_CLOSE], p[P.LOSS_REGAINS] = loss.backoff_distance, loss.close_time, loss.max_regains
    if loss.inertia_compensation:
        mass, r_C = tool_load(model)
        R_CF = rotation_to_axis(config.force_axis.unit())
        p[P.LOAD_M] = mass
        p[P.LOAD_R] = r_C if R_CF is None else R_CF.T @ r_C


def set_wrench_normal_params(p: np.ndarray, config: ToolHybridConfig, model: ControllerModel, period: float) -> None:
    """The wrench normal's parameters (``P.WN`` ...): the ball (null fields: the model file's ball), the
    gates, and the tool's rotational inertia about its centre of mass in F
    (:func:`~drake_hfp.control.tool_load.tool_inertia`, the moment's inertial part; its mass and centre
    are the loss test's: ``contact_loss.inertia_compensation`` false takes the sensed wrench as the
    contact's, force and moment)."""
    from drake_hfp.robots.puma560.model import ToolBallConfig

    normal = config.wrench_normal
    if not normal.enabled:
        return
    ball = ToolBallConfig()
    p[P.WN] = 1.0
    p[P.WN_R] = normal.ball_radius if normal.ball_radius is not None else ball.radius
    p[P.WN_E] = normal.ball_modulus if normal.ball_modulus is not None else ball.hydroelastic_modulus
    p[P.WN_FULL], p[P.WN_SHARE] = normal.full_force, normal.max_inertial_share
    p[P.WN_SETTLE], p[P.WN_MAXSIN] = normal.settle_time, math.sin(math.radians(normal.max_lean_deg))
    p[P.WN_ALPHA] = filter_coefficient(normal.filter_time, period)
    p[P.WN_BETA] = filter_coefficient(normal.lever_time, period)
    p[P.WN_PRIOR], p[P.WN_VHALF] = normal.lever_prior**2, normal.lever_half_speed
    p[P.WN_LEARN] = normal.lever_time
    if config.contact_loss.inertia_compensation:
        inertia = tool_inertia(model)
        R_CF = rotation_to_axis(config.force_axis.unit())
        p[P.LOAD_I] = (inertia if R_CF is None else R_CF.T @ inertia @ R_CF).ravel()
