"""Task-space computed-torque controller with OAT angles (thesis §3.3)."""

import dataclasses
import typing

from drake_hfp.common.errors import OatSingularityError
from drake_hfp.control import joint_task_step
from drake_hfp.control.config import TASK_CT, ControllerKind
from drake_hfp.control.gains import CartesianGainsConfig
from drake_hfp.kernel.model import data_views
from drake_hfp.math.oat import oat_from_R
from drake_hfp.systems.controllers.base import PoseReferenceController

__all__ = ["TaskComputedTorqueConfig", "TaskComputedTorque"]


@dataclasses.dataclass
class TaskComputedTorqueConfig(CartesianGainsConfig):
    """Gains of :class:`TaskComputedTorque`, order (x, y, z, O, A, T).

    ``gains``: PD gains on e_y = y_des − y (eq. 3.3.6); ``dls``: the damped
    inverse of the OAT Jacobian J0 (eqs. 3.3.4–3.3.6).
    """

    KIND: typing.ClassVar[ControllerKind] = TASK_CT


class TaskComputedTorque(PoseReferenceController):
    """τ = D J0⁻¹(ν − J̇0 q̇) + C + G, ν = ÿ_d + Kv(ẏ_d − ẏ) + Kp(y_d − y) (eqs. 3.3.4, 3.3.6).

    J0⁻¹ is the damped least-squares inverse below a manipulability threshold
    (:class:`DampedLeastSquaresConfig`). The orientation error is the
    difference of OAT angles, so the controller cannot pass A = ±π/2.

    Input ports:
        estimated_state: (12,) q, q̇ (rad, rad/s).
        y_des: (6,) desired tool pose (x, y, z, O, A, T) in T, m and rad.
        ydot_des: (6,) its rate, m/s and rad/s.
        yddot_des: (6,) its second derivative, m/s² and rad/s².
    Output ports:
        actuation: (n,) joint torques of the arm's n joints, N·m (held, clipped to effort limits).
        torque_clipped: (1,) 1 when the last update clipped.
    """

    CONFIG = TaskComputedTorqueConfig
    STEP = staticmethod(joint_task_step.task_step)
    SINGULAR_ERROR = staticmethod(lambda controller: _singular_error(controller))


def _singular_error(controller) -> Exception:
    """At A = ±π/2 the OAT rates and the task-space law do not exist (§3.3, §4.4): oat_from_R's error."""
    try:
        oat_from_R(data_views(controller.model.kernel_model, controller._kernel_data).R_TC)
    except OatSingularityError as error:
        return error
    return OatSingularityError("the task-space controller's orientation is at the OAT singularity A = ±pi/2")
