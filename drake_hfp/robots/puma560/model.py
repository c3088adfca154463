"""The PUMA 560 in a Drake MultibodyPlant: loading, named frames, FK and IK.

Frames (all named in ``models/puma560/puma560.sdf``):

* ``base_link``: DH frame 0, on the floor, z up along the joint-1 axis.
* ``link1`` ... ``link6``: the standard DH frames of the links.
* ``task`` (T): fixed, at the shoulder (on the joint-1 axis at the height of the
  joint-2 axis, d1 above the base), axes parallel to the base. A scenario may
  place its task frame elsewhere with ``X_ST`` (pose of the scenario's task
  frame in the shoulder frame ``task``).
* ``flange``: the tool flange, 56.25 mm beyond the wrist centre along z6.
* ``ft_sensor`` (S): measuring point of the wrist force/torque sensor; it is
  also the frame of the weld joint ``ft_sensor_weld`` whose reaction force the
  sensor reads.
* ``tool_tip`` (C): centre of the ball tip; z is the approach direction, out of
  the tool.

The tool pose in the task frame is y = (x, y, z, O, A, T) with the project's
OAT convention (:mod:`drake_hfp.math.oat`).
"""

import dataclasses
import math
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, ModelInstanceIndex

from drake_hfp.common.checks import require_nonnegative, require_positive
from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.common.resources import PUMA560_URL, model_path, register_package
from drake_hfp.math.oat import R_from_oat, oat_from_R
from drake_hfp.robots.arm import Arm
from drake_hfp.robots.chain import joint_data
from drake_hfp.robots.puma560 import ik as puma_ik
from drake_hfp.robots.puma560 import kinematics as puma_kinematics

JOINT_NAMES = tuple(f"joint{i}" for i in range(1, 7))
NUM_JOINTS = 6


@dataclasses.dataclass
class ToolBallConfig:
    """The compliant hydroelastic ball at the tool tip (the model's defaults).

    The ball's centre stays at ``tool_tip`` whatever its radius.
    """

    # Ball radius, m (> 0).
    radius: float = 0.01
    # Hydroelastic modulus of the compliant ball, Pa (> 0).
    hydroelastic_modulus: float = 1.0e6
    # Hunt-Crossley dissipation, s/m (>= 0).
    hunt_crossley_dissipation: float = 1.0
    # Resolution hint of the ball's tetrahedral mesh, m (> 0); None = radius.
    resolution_hint: float | None = None
    # Coulomb friction of the ball (static = dynamic, >= 0); 0 = roller ball.
    friction: float = 0.0
    # SAP's linear dissipation: the relaxation time τ of the ball's material, s (>= 0; Drake adds the
    # surface's to it for the pair, and gives c = τ k); None = Drake's default (0.1 s). The other discrete
    # approximations (tamsi, similar, lagged) read hunt_crossley_dissipation instead (docs/contact_physics.md).
    relaxation_time: float | None = None

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        require_positive(self, ("radius", "hydroelastic_modulus"))
        if self.resolution_hint is not None and not self.resolution_hint > 0:
            raise ValueError(f"resolution_hint must be > 0 m; got {self.resolution_hint}")
        require_nonnegative(self, ("hunt_crossley_dissipation", "friction"))
        if self.relaxation_time is not None and not (math.isfinite(self.relaxation_time) and self.relaxation_time >= 0):
            raise ValueError(f"relaxation_time must be >= 0 s; got {self.relaxation_time}")


def _sdf_with_ball(ball: ToolBallConfig) -> str:
    """The model's SDFormat text with the ball's geometry and contact properties replaced."""
    ball.validate()
    root = ET.fromstring(model_path("puma560/puma560.sdf").read_text())
    ns = {"drake": "http://drake.mit.edu"}
    tool = root.find("./model/link[@name='tool']")
    for kind in ("visual", "collision"):
        tool.find(f"./{kind}[@name='ball']/geometry/sphere/radius").text = repr(float(ball.radius))
    props = tool.find("./collision[@name='ball']/drake:proximity_properties", ns)
    values = {
        "hydroelastic_modulus": ball.hydroelastic_modulus,
        "hunt_crossley_dissipation": ball.hunt_crossley_dissipation,
        "mesh_resolution_hint": ball.resolution_hint if ball.resolution_hint is not None else ball.radius,
        "mu_dynamic": ball.friction,
        "mu_static": ball.friction,
    }
    for tag, value in values.items():
        props.find(f"drake:{tag}", ns).text = repr(float(value))
    if ball.relaxation_time is not None:
        ET.SubElement(props, f"{{{ns['drake']}}}relaxation_time").text = repr(float(ball.relaxation_time))
    ET.register_namespace("drake", ns["drake"])
    return ET.tostring(root, encoding="unicode")


def add_puma560(
    plant: MultibodyPlant,
    *,
    X_WB: RigidTransform | None = None,
    X_ST: RigidTransform | None = None,
    ball: ToolBallConfig | None = None,
) -> Arm:
    """Adds the PUMA 560 (with F/T sensor and ball-tipped tool) to ``plant``.

    Parsing is strict: any warning of Drake's parser is an error.

    Args:
        plant: a plant that is not finalised yet.
        X_WB: pose of the base (DH frame 0) in the world; identity puts the
            base on the floor at the world origin.
        X_ST: pose of the task frame in the shoulder frame ``task``; None keeps
            the task frame at the shoulder.
        ball: the tool ball's radius and contact properties; None keeps the
            model's (1 cm, 1 MPa, frictionless).

    Returns:
        The arm's handles (``is_puma``), valid for the plant's lifetime.
    """
    parser = Parser(plant)
    register_package(parser.package_map())
    parser.SetStrictParsing()
    if ball is None:
        (instance,) = parser.AddModelsFromUrl(PUMA560_URL)
    else:
        (instance,) = parser.AddModelsFromString(_sdf_with_ball(ball), "sdf")
    base = plant.GetFrameByName("base_link", instance)
    plant.WeldFrames(plant.world_frame(), base, X_WB if X_WB is not None else RigidTransform())
    task = plant.GetFrameByName("task", instance)
    if X_ST is not None:
        task = plant.AddFrame(FixedOffsetFrame("task_placed", task, X_ST, instance))
    return _puma_arm(plant, instance, task)


def _puma_arm(plant: MultibodyPlant, instance: ModelInstanceIndex, task: Frame) -> Arm:
    """The :class:`~drake_hfp.robots.loading.Arm` handles of the PUMA's model instance (named frames above)."""
    joints = tuple(plant.GetJointByName(name, instance) for name in JOINT_NAMES)
    return Arm(
        plant=plant,
        name="PUMA 560",
        instance=instance,
        tool_instance=instance,
        base=plant.GetFrameByName("base_link", instance),
        flange=plant.GetFrameByName("flange", instance),
        ft_sensor=plant.GetFrameByName("ft_sensor", instance),
        tool_tip=plant.GetFrameByName("tool_tip", instance),
        task=task,
        ft_sensor_weld=plant.GetJointByName("ft_sensor_weld", instance),
        joints=joints,
        locked=(),
        joint_data=tuple(joint_data(j, plant.GetJointActuatorByName(j.name(), instance), "actuator") for j in joints),
        is_puma=True,
    )


def make_robot_plant(*, time_step: float = 0.0, X_ST: RigidTransform | None = None) -> Arm:
    """A finalised plant holding the robot alone, as a controller's own model.

    Args:
        time_step: 0 for a continuous plant (the controllers only evaluate
            kinematics and dynamics, so this is the default).
        X_ST: task frame placement, as in :func:`add_puma560`.
    """
    plant = MultibodyPlant(time_step)
    robot = add_puma560(plant, X_ST=X_ST)
    plant.Finalize()
    return robot


def pose_to_y(X_TC: RigidTransform, *, near=None) -> np.ndarray:
    """y = (x, y, z, O, A, T) of a pose; ``near`` picks the OAT branch/shift."""
    return np.concatenate([X_TC.translation(), oat_from_R(X_TC.rotation().matrix(), near=near)])


def y_to_pose(y) -> RigidTransform:
    """The pose X_TC with position y[:3] and OAT angles y[3:]."""
    y = np.asarray(y, dtype=float)
    return RigidTransform(RotationMatrix(R_from_oat(y[3:6])), y[:3])


class RobotKinematics:
    """Forward and inverse kinematics of ``tool_tip`` in the task frame.

    Owns a context of the (finalised) plant, so it never touches a simulation's
    context.
    """

    num_joints = NUM_JOINTS

    def __init__(self, robot):
        """``robot``: the PUMA's handles (:func:`add_puma560`)."""
        self.robot = robot
        self.plant = robot.plant
        self._context = self.plant.CreateDefaultContext()
        self.q_lower = self.plant.GetPositionLowerLimits()[self._q_slice()]
        self.q_upper = self.plant.GetPositionUpperLimits()[self._q_slice()]
        self.X_BT = self.plant.CalcRelativeTransform(self._context, robot.base, robot.task)
        link6 = self.plant.GetFrameByName("link6", robot.instance)
        self.X_6C = self.plant.CalcRelativeTransform(self._context, link6, robot.tool_tip)

    def _q_slice(self) -> slice:
        start = self.plant.GetJointByName("joint1", self.robot.instance).position_start()
        return slice(start, start + NUM_JOINTS)

    def set_q(self, q) -> None:
        self.plant.SetPositions(self._context, self.robot.instance, np.asarray(q, dtype=float))

    def X_TC(self, q) -> RigidTransform:
        """Pose of ``tool_tip`` in the task frame at joint angles q (rad)."""
        self.set_q(q)
        return self.plant.CalcRelativeTransform(self._context, self.robot.task, self.robot.tool_tip)

    def y(self, q, *, near=None) -> np.ndarray:
        """Tool pose y = (x, y, z, O, A, T) in the task frame at q."""
        return pose_to_y(self.X_TC(q), near=near)

    def manipulability(self, q) -> float:
        """|det J| of the tool tip's 6×6 Jacobian at q (the closed-form DH Jacobian; Yoshikawa's measure)."""
        return abs(float(np.linalg.det(puma_kinematics.geometric_jacobian(q, self.X_6C.GetAsMatrix4()))))

    def ik(self, y, *, q_nominal=None, respect_joint_limits: bool = True) -> np.ndarray:
        """Joint angles that put ``tool_tip`` at y = (x, y, z, O, A, T) in T.

        Uses the closed-form PUMA solution (all 8 arm/elbow/wrist branches) and
        picks the solution inside the joint limits nearest ``q_nominal``
        (default :data:`drake_hfp.robots.puma560.kinematics.Q_NOMINAL`: right arm, elbow
        up, no wrist flip). ``respect_joint_limits=False`` gives the nearest
        purely kinematic solution (for reach studies).

        Raises:
            UnreachablePoseError: naming the pose and why (out of reach, or
                joint limits, with the violated joints).
        """
        y = np.asarray(y, dtype=float)
        if y.shape != (6,):
            raise ValueError(f"a tool pose y has 6 entries (x, y, z, O, A, T); got shape {y.shape}")
        X_0C, X_6C = (self.X_BT @ y_to_pose(y)).GetAsMatrix4(), self.X_6C.GetAsMatrix4()
        if q_nominal is None:
            q_nominal = puma_kinematics.Q_NOMINAL
        lower, upper = (
            (self.q_lower, self.q_upper)
            if respect_joint_limits
            else (np.full(NUM_JOINTS, -np.inf), np.full(NUM_JOINTS, np.inf))
        )
        solutions = puma_ik.inverse_kinematics_all(X_0C, X_6C)  # then select_solution, as solve_ik
        if not solutions:
            raise UnreachablePoseError(self._out_of_reach(y, X_0C, X_6C))
        try:
            q = puma_ik.select_solution(solutions, np.asarray(q_nominal, dtype=float), lower, upper)
        except UnreachablePoseError as error:
            raise UnreachablePoseError(f"{describe_y(y)} cannot be reached within the {error}") from error
        self._check_reached(q, y)
        return q

    def _out_of_reach(self, y, X_0C: np.ndarray, X_6C: np.ndarray) -> str:
        """Why the tool pose y (in T) is out of reach, in T: by how much, and what to change."""
        direction, distance, shoulder_0 = puma_ik.reach_shortfall(X_0C, X_6C)
        where = ", ".join(f"{v:.3f}" for v in self.X_BT.inverse() @ shoulder_0)
        fix = "or move the task frame (drake-hfp place FILE finds a task_frame that reaches the whole path)"
        if not direction:  # on the workspace's boundary, within rounding
            return (
                f"{describe_y(y)} is out of reach, just (at the edge of the arm's workspace); move it a little, {fix}"
            )
        how = {
            "toward the shoulder": "far from the shoulder",
            "away from the shoulder": "near the shoulder",
            "away from the joint-1 axis": "near the joint-1 axis through the shoulder",
        }[direction]
        return (
            f"{describe_y(y)} is out of reach: the arm's wrist centre would be {distance:.4f} m too {how} "
            f"at ({where}) m in T; move the pose at least {distance:.3f} m {direction}, {fix}"
        )

    def _check_reached(self, q, y) -> None:
        X = self.X_TC(q)
        X_des = y_to_pose(y)
        err_p = np.linalg.norm(X.translation() - X_des.translation())
        err_R = np.linalg.norm(X.rotation().matrix() - X_des.rotation().matrix())
        if err_p > 1e-8 or err_R > 1e-8:
            raise UnreachablePoseError(
                f"tool pose y = {np.array2string(y, precision=6)}: the IK solution misses it "
                f"by {err_p:.3g} m / {err_R:.3g} in rotation"
            )


def describe_y(y) -> str:
    """'the tool pose (x, y, z) = (...) m, (O, A, T) = (...) rad in the task frame T' for messages."""
    y = np.asarray(y, dtype=float)
    return (
        f"the tool pose (x, y, z) = ({y[0]:.4f}, {y[1]:.4f}, {y[2]:.4f}) m, (O, A, T) = "
        f"({y[3]:.4f}, {y[4]:.4f}, {y[5]:.4f}) rad in the task frame T"
    )


def model_info(robot: Arm) -> str:
    """A readable summary of joints, limits, masses and tool frames."""
    plant = robot.plant
    context = plant.CreateDefaultContext()
    lines = [
        "PUMA 560 (drake_hfp model)",
        "",
        "joints (position limits rad, velocity rad/s, effort N m, rotor inertia kg m^2, gear ratio):",
    ]
    for name in JOINT_NAMES:
        j = plant.GetJointByName(name, robot.instance)
        act = (
            plant.GetJointActuatorByName(name, robot.instance)
            if plant.HasJointActuatorNamed(name, robot.instance)
            else None
        )
        eff = f"{act.effort_limit():7.1f}" if act else "    n/a"
        rot = f"{act.default_rotor_inertia():.3g} x {act.default_gear_ratio():.4g}^2" if act else "n/a"
        lines.append(
            f"  {name}: [{j.position_lower_limits()[0]:+.4f}, {j.position_upper_limits()[0]:+.4f}]"
            f"  v<={j.velocity_upper_limits()[0]:.2f}  tau<={eff}  Jm*G^2 = {rot}"
        )
    lines.append("")
    lines.append("bodies (mass kg):")
    total = 0.0
    for index in plant.GetBodyIndices(robot.instance):
        body = plant.get_body(index)
        m = body.default_mass()
        total += m
        lines.append(f"  {body.name():16s} {m:8.4f}")
    lines.append(f"  {'total':16s} {total:8.4f}")
    lines.append("")
    for frame in (robot.flange, robot.ft_sensor, robot.tool_tip):
        X = plant.CalcRelativeTransform(context, plant.GetFrameByName("link6", robot.instance), frame)
        rpy = np.degrees(RollPitchYaw(X.rotation()).vector())
        lines.append(
            f"frame {frame.name():10s} in link6 (wrist centre): p = "
            f"{np.array2string(np.round(X.translation(), 9) + 0.0, precision=5, suppress_small=True)} m, "
            f"rpy = {np.array2string(np.round(rpy, 6) + 0.0, precision=3, suppress_small=True)} deg"
        )
    lines.append("tool_tip: origin at the ball centre, z = approach direction out of the tool (= z6)")
    X_BT = plant.CalcRelativeTransform(context, robot.base, robot.task)
    lines.append(f"task frame in base: p = {np.array2string(X_BT.translation(), precision=5, suppress_small=True)}")
    return "\n".join(lines)
