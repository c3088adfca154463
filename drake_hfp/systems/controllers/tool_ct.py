"""Tool-space computed-torque controller (thesis §3.4–3.5, App. B)."""

import dataclasses
import typing

from drake_hfp.control import tool_step
from drake_hfp.control.config import TOOL_CT, ControllerKind
from drake_hfp.control.gains import CartesianGainsConfig
from drake_hfp.systems.controllers.base import PoseReferenceController

__all__ = ["ToolComputedTorqueConfig", "ToolComputedTorque"]


@dataclasses.dataclass
class ToolComputedTorqueConfig(CartesianGainsConfig):
    """Gains of :class:`ToolComputedTorque`, order (x, y, z, rx, ry, rz) of the tool frame C.

    ``gains``: PD gains on the tool-frame error (eq. 3.4.6); ``dls``: the
    damped inverse of the tool Jacobian 𝔍 (as eqs. 3.3.4–3.3.6).
    """

    KIND: typing.ClassVar[ControllerKind] = TOOL_CT


class ToolComputedTorque(PoseReferenceController):
    """τ = D 𝔍⁻¹(ν − 𝔍̇ q̇) + C + G + Jᵀf, ν = ḧ_d + Kv(ḣ_d − ḣ) + Kp e (eqs. 3.4.5–3.4.6).

    The desired task trajectory is converted to the tool frame at every step
    with the actual tool pose (§3.5); the orientation error is a rotation vector
    in C, so no OAT angles are taken in the tool frame and the App. A
    tool-frame singularity cannot occur. 𝔍⁻¹ is damped near singular 𝔍.

    Input ports:
        estimated_state: (12,) q, q̇ (rad, rad/s).
        y_des, ydot_des, yddot_des: (6,) desired pose (x, y, z, O, A, T) in T
            and its first and second derivatives (m, rad, s).
        wrench_C: (6,) optional; sensed wrench of the environment on the tool
            at C, expressed in C, (f, τ) in N and N·m. When connected its
            effect is fed forward (the Jᵀf term); unconnected means free motion.
    Output ports:
        actuation: (n,) joint torques of the arm's n joints, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
    """

    CONFIG = ToolComputedTorqueConfig
    STEP = staticmethod(tool_step.tool_step)
    WRENCH_PORT = True
