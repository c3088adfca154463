"""The one handle of an arm in a plant (Arm, JointData), its reach and size, and the bodies a weld carries."""

import collections
import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex

__all__ = ["JointData", "Arm", "shoulder_and_reach", "bodies_beyond"]


@dataclasses.dataclass(frozen=True)
class JointData:
    """What the model gives for one arm joint; None where it gives nothing.

    Attributes:
        name: the joint's name in the model.
        lower, upper: position limits, rad (+-inf when the model has none).
        velocity: speed limit, rad/s (inf when none).
        effort: torque limit, N m (None: none in the model).
        effort_source: where ``effort`` came from ("actuator", "URDF <limit effort>").
        rotor_inertia, gear_ratio: the actuator's (None: no rotor inertia in the model).
        damping: viscous damping, N m s/rad.
    """

    name: str
    lower: float
    upper: float
    velocity: float
    effort: float | None
    effort_source: str | None
    rotor_inertia: float | None
    gear_ratio: float | None
    damping: float


@dataclasses.dataclass(frozen=True)
class Arm:
    """Handles to an arm inside a plant (finalised or not).

    Attributes:
        plant: the plant holding it.
        name: a readable name (the model file's, or "PUMA 560").
        instance: the arm's model instance.
        tool_instance: the sensor body's and tool's (the arm's own for the PUMA).
        base: the base body's frame, welded to the world.
        flange: the frame the sensor mounts on.
        ft_sensor: the sensor's measuring point, the frame of ``ft_sensor_weld``.
        tool_tip: the ball centre, z out of the tool.
        task: the task frame T in use, fixed to the base (the scenario's placement).
        ft_sensor_weld: the weld the sensor reads.
        joints: the arm's joints, base to flange.
        locked: the names of the model's other movable joints, now welds.
        joint_data: what the model gives for each of ``joints``.
        is_puma: the project's PUMA 560 (its closed-form IK and DH kinematics apply).
    """

    plant: MultibodyPlant
    name: str
    instance: ModelInstanceIndex
    tool_instance: ModelInstanceIndex
    base: Frame
    flange: Frame
    ft_sensor: Frame
    tool_tip: Frame
    task: Frame
    ft_sensor_weld: Joint
    joints: tuple[Joint, ...]
    locked: tuple[str, ...]
    joint_data: tuple[JointData, ...]
    # The PUMA 560 of models/puma560/, whose closed-form kinematics are its fast path.
    is_puma: bool = False

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    @property
    def instances(self) -> tuple[ModelInstanceIndex, ...]:
        """The arm's model instance and, when it is another, the tool's."""
        return (self.instance,) if self.tool_instance == self.instance else (self.instance, self.tool_instance)

    def effort_limits(self) -> np.ndarray:
        """The arm joints' torque limits, N m (inf where the model gives none), base to flange."""
        return np.array([d.effort if d.effort is not None else math.inf for d in self.joint_data])

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm joints' (lower, upper) position limits, rad, base to flange."""
        return np.array([d.lower for d in self.joint_data]), np.array([d.upper for d in self.joint_data])

    def velocity_limits(self) -> np.ndarray:
        """The arm joints' speed limits, rad/s, base to flange."""
        return np.array([d.velocity for d in self.joint_data])

    def q_indices(self) -> np.ndarray:
        """Indices of the arm's joint angles in the plant's positions (the plant must be finalised)."""
        return np.array([j.position_start() for j in self.joints])


def shoulder_and_reach(arm: Arm) -> tuple[np.ndarray, float]:
    """(the shoulder in the base frame, the arm's reach from it to the tool tip, m) at the default posture.

    The shoulder is the origin of the second joint's frames; the reach is the length of the chain of
    joint origins from there to the tool tip (no posture is longer).
    """
    plant = arm.plant
    context = plant.CreateDefaultContext()
    points = [plant.CalcRelativeTransform(context, arm.base, j.frame_on_child()).translation() for j in arm.joints[1:]]
    points.append(plant.CalcRelativeTransform(context, arm.base, arm.tool_tip).translation())
    return points[0], float(sum(np.linalg.norm(b - a) for a, b in zip(points, points[1:])))


def bodies_beyond(plant: MultibodyPlant, weld: Joint) -> list:
    """The bodies connected to ``weld``'s child body without passing through ``weld``.

    Raises:
        ValueError: if that side is not one rigid load (a non-weld joint, or a
            path back to the parent side or the world).
    """
    adjacent = collections.defaultdict(list)
    for index in plant.GetJointIndices():
        if index == weld.index():
            continue
        joint = plant.get_joint(index)
        a, b = joint.parent_body().index(), joint.child_body().index()
        adjacent[a].append((b, joint))
        adjacent[b].append((a, joint))
    start = weld.child_body().index()
    forbidden = {weld.parent_body().index(), plant.world_body().index()}
    seen, todo = {start}, [start]
    while todo:
        for other, joint in adjacent[todo.pop()]:
            if joint.type_name() != "weld":
                raise ValueError(
                    f"the bodies beyond the sensor weld '{weld.name()}' must be welded together; "
                    f"joint '{joint.name()}' is a {joint.type_name()} joint"
                )
            if other in forbidden:
                raise ValueError(
                    f"the bodies beyond the sensor weld '{weld.name()}' are connected back to "
                    f"'{plant.get_body(other).name()}' through '{joint.name()}'; the load on the "
                    "sensor is not defined"
                )
            if other not in seen:
                seen.add(other)
                todo.append(other)
    return [plant.get_body(index) for index in sorted(seen)]
