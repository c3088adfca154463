"""Joint-space computed-torque controller (thesis §3.2, eqs. 3.2.1–3.2.2)."""

import dataclasses
import typing

from drake_hfp.control import control_step
from drake_hfp.robot import NUM_JOINTS
from drake_hfp.systems.controller_base import (
    CONTROL_PERIOD,
    JOINT_CT,
    ControllerKind,
    ControllerModel,
    PDGains,
    TorqueController,
    base_params,
    set_gains,
    validate_config,
)

__all__ = ["JointComputedTorqueConfig", "JointComputedTorque"]


@dataclasses.dataclass
class JointComputedTorqueConfig:
    """Gains of :class:`JointComputedTorque` (joint order 1–6)."""

    KIND: typing.ClassVar[ControllerKind] = JOINT_CT

    # PD gains on the joint error e = q_des − q.
    gains: PDGains = dataclasses.field(default_factory=PDGains)


class JointComputedTorque(TorqueController):
    """τ = D(q̈_des + Kv ė + Kp e) + C + G, e = q_des − q (eqs. 3.2.1–3.2.2).

    Input ports:
        estimated_state: (12,) q, q̇ (rad, rad/s).
        q_des: (6,) desired joint angles, rad.
        qdot_des: (6,) desired joint rates, rad/s.
        qddot_des: (6,) desired joint accelerations, rad/s².
    Output ports:
        actuation: (6,) joint torques, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
    """

    INPUTS = (
        ("estimated_state", 2 * NUM_JOINTS),
        ("q_des", NUM_JOINTS),
        ("qdot_des", NUM_JOINTS),
        ("qddot_des", NUM_JOINTS),
    )
    STEP = staticmethod(control_step.joint_step)

    def __init__(
        self, model: ControllerModel, config: JointComputedTorqueConfig | None = None, *, period: float = CONTROL_PERIOD
    ):
        config = config or JointComputedTorqueConfig()
        validate_config(config)
        params = base_params(model.effort_limits)
        set_gains(params, config.gains)
        super().__init__(model, type(self).STEP, params, period=period)
        self.config = config
