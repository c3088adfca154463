"""Joint-space computed-torque controller (thesis §3.2, eqs. 3.2.1–3.2.2)."""

import dataclasses

from drake_hfp.robot import NUM_JOINTS
from drake_hfp.systems import control_step
from drake_hfp.systems.controller_base import (CONTROL_PERIOD, ControllerModel, PDGains, TorqueController, set_gains,
                                               validate_config)

__all__ = ["JointComputedTorqueConfig", "JointComputedTorque"]


@dataclasses.dataclass
class JointComputedTorqueConfig:
    """Gains of :class:`JointComputedTorque` (joint order 1–6)."""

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

    def __init__(self, model: ControllerModel, config: JointComputedTorqueConfig | None = None,
                 *, period: float = CONTROL_PERIOD):
        super().__init__(model, period=period)
        self.config = config or JointComputedTorqueConfig()
        validate_config(self.config)
        set_gains(self._params, self.config.gains)
        self._q_des = self.DeclareVectorInputPort("q_des", NUM_JOINTS)
        self._qd_des = self.DeclareVectorInputPort("qdot_des", NUM_JOINTS)
        self._qdd_des = self.DeclareVectorInputPort("qddot_des", NUM_JOINTS)

    def _fill_inputs(self, context, u) -> None:
        r = control_step.U_REF
        u[r:r + 6] = self._q_des.Eval(context)
        u[r + 6:r + 12] = self._qd_des.Eval(context)
        u[r + 12:r + 18] = self._qdd_des.Eval(context)

    def _run_step(self, u, x, tau) -> float:
        return control_step.joint_step(self._model.kernel_model, self._kernel_data, self._params, u, self._work, tau)
