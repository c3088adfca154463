"""Joint-space computed-torque controller (thesis §3.2, eqs. 3.2.1–3.2.2)."""

import dataclasses
import typing

import numpy as np

from drake_hfp.control import joint_task_step
from drake_hfp.control.config import JOINT_CT, ControllerKind, validate_config
from drake_hfp.control.gains import PDGains
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.params import base_params, set_gain_arrays
from drake_hfp.systems.controllers.base import CONTROL_PERIOD, JOINTS, STATE, TorqueController

__all__ = ["JointComputedTorqueConfig", "JointComputedTorque"]


@dataclasses.dataclass
class JointComputedTorqueConfig:
    """Gains of :class:`JointComputedTorque` (joint order base to flange)."""

    KIND: typing.ClassVar[ControllerKind] = JOINT_CT

    # PD gains on the joint error e = q_des − q: one per joint of a 6-joint arm; for an arm of another
    # number of joints, 6 equal ones (each gain repeated for every joint).
    gains: PDGains = dataclasses.field(default_factory=PDGains)


class JointComputedTorque(TorqueController):
    """τ = D(q̈_des + Kv ė + Kp e) + C + G, e = q_des − q (eqs. 3.2.1–3.2.2).

    Input ports:
        estimated_state: (2n,) q, q̇ (rad, rad/s) of the arm's n joints.
        q_des: (n,) desired joint angles, rad.
        qdot_des: (n,) desired joint rates, rad/s.
        qddot_des: (n,) desired joint accelerations, rad/s².
    Output ports:
        actuation: (n,) joint torques, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
    """

    INPUTS = (
        ("estimated_state", STATE),
        ("q_des", JOINTS),
        ("qdot_des", JOINTS),
        ("qddot_des", JOINTS),
    )
    STEP = staticmethod(joint_task_step.joint_step)

    def __init__(
        self, model: ControllerModel, config: JointComputedTorqueConfig | None = None, *, period: float = CONTROL_PERIOD
    ):
        config = config or JointComputedTorqueConfig()
        validate_config(config)
        params = base_params(model.effort_limits)
        set_gain_arrays(params, *joint_gains(config.gains, model.num_joints))
        super().__init__(model, type(self).STEP, params, period=period)
        self.config = config


def joint_gains(gains: PDGains, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(Kp, Kv) for an n-joint arm: the 6 given for n = 6, else 6 equal ones repeated n times.

    Raises:
        ValueError: naming ``gains.kp``/``gains.kv`` when they are not equal and the arm has not 6 joints.
    """
    out = []
    for name in ("kp", "kv"):
        values = np.asarray(getattr(gains, name), dtype=float)
        if values.size != n:
            if not np.all(values == values[0]):
                raise ValueError(f"gains.{name} needs {n} entries (one per arm joint); got {values.size}")
            values = np.full(n, values[0])
        out.append(values)
    return out[0], out[1]
