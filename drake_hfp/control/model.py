"""A controller's own robot model: a robot-only plant and context, and the compiled kernel built from it.

:class:`ControllerModel` owns a robot-only plant and context (never the
simulation's, never any surface) and evaluates, once per control step, the
dynamics terms (D, C q̇, G) and the tool kinematics (pose, Jacobian, J̇q̇) the
control laws need, with the compiled kernel :mod:`drake_hfp.kernel` built
from that plant (tests/test_kernel.py checks it against the plant's queries).
:class:`ModelErrorConfig` is the model's deliberate mass error. The sign
convention of its torque is that of :mod:`drake_hfp.systems.controllers.base`.
"""

import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import Context

from drake_hfp.kernel.algorithms import bias_term, gravity_forces, inverse_dynamics, mass_matrix, update_tool_kinematics
from drake_hfp.kernel.from_plant import kernel_model_from_plant
from drake_hfp.kernel.model import data_views, make_data
from drake_hfp.math.frames import cross3
from drake_hfp.robots.arm import Arm
from drake_hfp.robots.config import Puma560, RobotConfig
from drake_hfp.robots.loading import make_arm_plant, size_scale

__all__ = ["ModelErrorConfig", "ToolKinematics", "ControllerModel"]


@dataclasses.dataclass
class ModelErrorConfig:
    """Deliberate error of the controller's robot model (robustness studies; the plant is untouched).

    Each link's mass is multiplied by its factor with the centre of mass and
    the unit inertia (inertia per kg) kept, so the link's whole spatial inertia
    scales; ``tool_mass_scale`` does the same to the tool body (ball included).
    All factors 1 (the default) is the exact model.
    """

    # Factors of the masses of the links the arm's joints move, base to flange (> 0; the PUMA's
    # link1 ... link6). One factor per arm joint; all 1 is the exact model whatever their number.
    link_mass_scale: list[float] = dataclasses.field(default_factory=lambda: [1.0] * 6)
    # Factor of the tool's mass (> 0).
    tool_mass_scale: float = 1.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a factor is out of range."""
        scales = np.asarray(self.link_mass_scale, dtype=float)
        if scales.ndim != 1 or not np.all(scales > 0) or not np.all(np.isfinite(scales)):
            raise ValueError(f"link_mass_scale needs one finite factor > 0 per arm joint; got {self.link_mass_scale}")
        if not (self.tool_mass_scale > 0 and math.isfinite(self.tool_mass_scale)):
            raise ValueError(f"tool_mass_scale must be > 0; got {self.tool_mass_scale}")

    def scales(self, arm: Arm) -> list[tuple[object, float]]:
        """(body, mass factor) for the arm's links and its tool whose factor is not 1.

        Raises:
            ValueError: naming ``link_mass_scale`` when it has not one factor per arm joint.
        """
        links = [float(s) for s in self.link_mass_scale]
        if any(s != 1.0 for s in links) and len(links) != arm.num_joints:
            raise ValueError(
                f"link_mass_scale needs {arm.num_joints} factors (one per joint of the arm); got {len(links)}"
            )
        named = [(joint.child_body(), s) for joint, s in zip(arm.joints, links)]
        named.append((arm.plant.GetBodyByName("tool", arm.tool_instance), float(self.tool_mass_scale)))
        return [(body, s) for body, s in named if s != 1.0]


def _scale_body_masses(context, scales: list[tuple[object, float]]) -> None:
    """Multiplies bodies' spatial inertias (mass, same CoM and unit inertia) in a context."""
    for body, factor in scales:
        M = body.CalcSpatialInertiaInBodyFrame(context)
        body.SetSpatialInertiaInBodyFrame(
            context, SpatialInertia(M.get_mass() * factor, M.get_com(), M.get_unit_inertia())
        )


class ToolKinematics:
    """Kinematics of the tool frame C at one step, expressed in C (tool-space controllers).

    Attributes:
        p_TC: (3,) position of C in T, m.
        R_TC: (3, 3) orientation of C in T.
        J_C: (6, 6) tool Jacobian 𝔍 = λ J, λ = diag(R_TCᵀ, R_TCᵀ): rows (v; ω) of
            the twist of C in T expressed in C (App. B eq. B.5).
        V_C: (6,) ḣ = 𝔍 q̇ (eq. 3.4.2); ``omega_C`` is its rotational part.
        Jdotv_C: (6,) 𝔍̇ q̇ = λ J̇ q̇ + λ̇ J q̇ (eq. B.6). λ̇ = diag(−R_TCᵀ[ω]×, −R_TCᵀ[ω]×)
            gives λ̇ J q̇ = (−R_TCᵀ(ω × v), 0) = (−ω_C × v_C, 0), and λ J̇ q̇ is
            Drake's bias acceleration expressed in C.
    """

    __slots__ = ("p_TC", "R_TC", "J_C", "V_C", "omega_C", "Jdotv_C")

    def __init__(self, p_TC, R_TC, J_C, Abias_C, v):
        self.p_TC, self.R_TC, self.J_C = p_TC, R_TC, J_C
        self.V_C = J_C @ v
        self.omega_C = self.V_C[3:]
        self.Jdotv_C = Abias_C
        Abias_C[:3] -= cross3(self.omega_C, self.V_C[:3])


class ControllerModel:
    """A controller's own robot model (robot-only plant and context).

    Built from the robot model file and the task-frame placement only: it has no
    access to the simulation's plant or to any surface (docs/surfaces.md). The
    per-step terms come from the compiled kernel (:mod:`drake_hfp.kernel`),
    whose constant model is read from this plant and context at construction
    (mass errors included): the plant stays the single source of truth.

    Args:
        X_ST: task frame placement in the arm's placement frame (the PUMA's shoulder, a user
            arm's base; :func:`drake_hfp.robots.loading.add_arm`).
        model_error: deliberate mass errors of the model (default: exact).
        robot: the ``robot:`` section (default: the PUMA 560).
        source_dir: the folder a user arm's relative paths are relative to.
        q_nominal: the posture a redundant arm's null-space task holds, rad (default: the middle of
            the joint limits; a run gives its start posture).
    """

    def __init__(
        self,
        X_ST: RigidTransform | None = None,
        model_error: ModelErrorConfig | None = None,
        *,
        robot: RobotConfig | None = None,
        source_dir=None,
        q_nominal=None,
    ):
        self.robot: Arm = make_arm_plant(robot if robot is not None else Puma560(), X_ST=X_ST, source_dir=source_dir)
        self.plant = self.robot.plant
        self.num_joints = self.robot.num_joints
        # The arm's reach against the PUMA's: the scale of the damped inverse's PUMA-sized threshold.
        self.size_scale = size_scale(self.robot)
        # The posture a redundant arm's null space holds: the run's start, else the middle of the limits.
        self.q_nominal = np.asarray(q_nominal if q_nominal is not None else sum(self.robot.position_limits()) / 2)
        self._context = self.plant.CreateDefaultContext()
        if model_error is not None:
            _scale_body_masses(self._context, model_error.scales(self.robot))
        self.effort_limits = self.robot.effort_limits()
        self.kernel_model = kernel_model_from_plant(
            self.plant, self._context, tool_frame=self.robot.tool_tip, task_frame=self.robot.task
        )
        self.kernel_data = make_data(self.kernel_model)
        self._terms = data_views(self.kernel_model, self.kernel_data)  # views of the kernel's results
        self._x = self.plant.GetPositionsAndVelocities(self._context)
        self._context_x = self._x.copy()
        self._update()

    @property
    def context(self) -> Context:
        """The plant's context at the last :meth:`set_state` (synchronised when read)."""
        if not np.array_equal(self._x, self._context_x):
            self.plant.SetPositionsAndVelocities(self._context, self._x)
            self._context_x[:] = self._x
        return self._context

    def set_state(self, x: np.ndarray) -> None:
        """Sets (q, q̇) and evaluates the kinematics at it, only when it changed."""
        x = np.asarray(x, dtype=float)
        if x.tobytes() != self._x.tobytes():  # a tenth of np.array_equal's cost
            self._x[:] = x
            self._update()

    def _update(self) -> None:
        update_tool_kinematics(
            self.kernel_model, self.kernel_data, self._x[: self.num_joints], self._x[self.num_joints :]
        )

    def mass_matrix(self) -> np.ndarray:
        """D(q), rotor inertia included (eq. 3.1.1)."""
        return mass_matrix(self.kernel_model, self.kernel_data).copy()

    def bias_term(self) -> np.ndarray:
        """C(q, q̇) q̇ (Coriolis and centripetal terms of eq. 3.1.1)."""
        return bias_term(self.kernel_model, self.kernel_data).copy()

    def gravity_forces(self) -> np.ndarray:
        """τ_g(q) = −G(q): generalised forces of gravity."""
        return gravity_forces(self.kernel_model, self.kernel_data).copy()

    def tool_kinematics(self) -> ToolKinematics:
        """Pose of C in T; Jacobian, twist and 𝔍̇q̇ expressed in C."""
        k = self._terms
        return ToolKinematics(k.p_TC.copy(), k.R_TC.copy(), k.J_C.copy(), k.Jdotv_C.copy(), self._x[self.num_joints :])

    def torque(self, qddot: np.ndarray, wrench: np.ndarray | None = None, J: np.ndarray | None = None) -> np.ndarray:
        """τ = D q̈ + C − τ_g − Jᵀ F (eqs. 3.2.1, 3.3.4, 3.4.5; see module docstring).

        F is the sensed environment wrench on the tool at C, (f, τ), expressed
        in the frame J's rows are expressed in (J_C with F_C, or J_T with F_T).

        D q̈ + C − τ_g comes from one recursive Newton–Euler pass (gravity and
        joint damping as the applied forces, reflected rotor inertia included),
        cheaper than forming D.
        """
        qddot = np.ascontiguousarray(qddot, dtype=float)
        tau = inverse_dynamics(self.kernel_model, self.kernel_data, qddot, True).copy()
        if wrench is not None:
            tau -= J.T @ wrench
        return tau
