"""An arm's chain in the plant: its joints from the base to the flange, the joints off it locked, the world
joints removed, and its actuators with their effort limits."""

import math
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import Frame, Joint, WeldJoint

from drake_hfp.common.errors import ModelError
from drake_hfp.robots.arm import JointData
from drake_hfp.robots.config import UserArm

__all__ = [
    "base_body",
    "flange_frame",
    "arm_chain",
    "MIN_JOINTS",
    "check_joint_count",
    "lock_off_chain",
    "remove_world_joints",
    "actuate",
    "joint_data",
]


def _named_list(names, limit: int = 12) -> str:
    names = list(names)
    more = f", ... ({len(names)} in all)" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def _movable_joints(plant, instance) -> list[Joint]:
    return [plant.get_joint(i) for i in plant.GetJointIndices(instance) if plant.get_joint(i).num_positions() > 0]


def base_body(plant, instance, name: str, file_name: str):
    if not plant.HasBodyNamed(name, instance):
        bodies = [plant.get_body(i).name() for i in plant.GetBodyIndices(instance)]
        raise ModelError(f"robot.base: no body {name!r} in {file_name}; its bodies: {_named_list(bodies)}")
    body = plant.GetBodyByName(name, instance)
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.child_body().index() == body.index() and joint.parent_body().index() != plant.world_body().index():
            raise ModelError(
                f"robot.base: {name!r} hangs on the joint {joint.name()!r} from "
                f"{joint.parent_body().name()!r}; name the model's root body"
            )
    return body


def flange_frame(plant, instance, name: str, file_name: str) -> Frame:
    if not plant.HasFrameNamed(name, instance):
        frames = [
            plant.get_frame(i).name()
            for i in plant.GetFrameIndices(instance)
            if not plant.get_frame(i).name().endswith("_parent")
        ]
        raise ModelError(
            f"robot.flange: no body or frame {name!r} in {file_name}; its bodies and frames: {_named_list(frames, 20)}"
        )
    return plant.GetFrameByName(name, instance)


def arm_chain(plant, instance, base, flange: Frame, config: UserArm) -> list[Joint]:
    """The joints from ``base`` out to the flange's body (welds included), base first."""
    inboard = {plant.get_joint(i).child_body().index(): plant.get_joint(i) for i in plant.GetJointIndices(instance)}
    body, chain = flange.body(), []
    while body.index() != base.index():
        joint = inboard.get(body.index())
        if joint is None or joint.parent_body().index() == plant.world_body().index():
            raise ModelError(
                f"robot.flange: {config.flange!r} is not outboard of the base {config.base!r} "
                f"(no chain of joints leads from the base to it)"
            )
        chain.append(joint)
        body = joint.parent_body()
    chain.reverse()
    if not any(j.num_positions() for j in chain):
        raise ModelError(f"robot.flange: {config.flange!r} is welded to the base {config.base!r}: no joints between")
    for joint in chain:
        if joint.num_positions() and joint.type_name() != "revolute":
            raise ModelError(
                f"robot.flange: the chain from {config.base!r} to {config.flange!r} has the "
                f"{joint.type_name()} joint {joint.name()!r}; an arm's chain is revolute joints (and welds)"
            )
    return [j for j in chain if j.num_positions()]


#: The fewest joints an arm needs: the tool's pose has 6 degrees of freedom.
MIN_JOINTS = 6


def check_joint_count(chain: list[Joint], config: UserArm) -> None:
    """At least :data:`MIN_JOINTS` revolute joints, each with finite position limits (no continuous joint)."""
    moving = [j for j in chain if j.num_positions()]
    for joint in moving:
        lower, upper = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not (math.isfinite(lower) and math.isfinite(upper)):
            raise ModelError(
                f"robot.flange: the arm joint {joint.name()!r} has no position limits (a continuous joint); "
                f"give it <limit lower upper> in the model: the controllers keep every joint within its limits"
            )
    if len(moving) < MIN_JOINTS:
        raise ModelError(
            f"robot.flange: the chain from {config.base!r} to {config.flange!r} has {len(moving)} joints "
            f"({', '.join(j.name() for j in moving)}); the tool's pose needs at least {MIN_JOINTS}"
        )


def _mimic_pairs(root: ET.Element) -> list[tuple[str, str]]:
    """(joint, joint it mimics) of the file's ``<mimic>`` elements (URDF and SDFormat)."""
    pairs = []
    for joint in root.iter("joint"):
        for mimic in joint.iter("mimic"):
            pairs.append((joint.get("name"), mimic.get("joint")))
    return pairs


def _default_pose(joint: Joint) -> RigidTransform:
    """X_FM of a revolute or prismatic joint at its default position (Drake 1.51's GetDefaultPose has no prismatic)."""
    (q,) = joint.default_positions()
    if joint.type_name() == "revolute":
        return RigidTransform(RotationMatrix(AngleAxis(q, joint.revolute_axis())), np.zeros(3))
    if joint.type_name() == "prismatic":
        return RigidTransform(q * joint.translation_axis())
    raise ModelError(
        f"robot.flange: the joint {joint.name()!r} off the arm's chain is {joint.type_name()}; "
        f"only revolute and prismatic joints off the chain can be locked"
    )


def _lock(plant, joint: Joint) -> None:
    """Replaces a movable joint by a weld of the same frames at its default position."""
    frame_F, frame_M, name = joint.frame_on_parent(), joint.frame_on_child(), joint.name()
    X_FM = _default_pose(joint)
    actuator = _actuator_of(plant, joint)
    if actuator is not None:
        plant.RemoveJointActuator(actuator)
    plant.RemoveJoint(joint)
    plant.AddJoint(WeldJoint(name, frame_F, frame_M, X_FM))


def lock_off_chain(plant, instance, chain: list[Joint], root: ET.Element, new_constraints) -> tuple[str, ...]:
    on_chain = {j.name() for j in chain}
    for joint, leader in _mimic_pairs(root):
        if joint in on_chain or leader in on_chain:
            arm_joint, other = (joint, leader) if joint in on_chain else (leader, joint)
            raise ModelError(
                f"robot.flange: the arm joint {arm_joint!r} is coupled by <mimic> to {other!r}; "
                f"the arm's joints must be independent"
            )
    others = [j for j in _movable_joints(plant, instance) if j.name() not in on_chain]
    if not others:
        return ()
    for constraint in new_constraints:  # the <mimic> couplers of the locked joints
        plant.RemoveConstraint(constraint)
    names = tuple(j.name() for j in others)
    for joint in others:
        _lock(plant, joint)
    return names


def remove_world_joints(plant, instance, config: UserArm) -> None:
    """Removes the model's own joint to the world (the UR5's world_joint); the base weld replaces it."""
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.parent_body().index() == plant.world_body().index():
            try:
                plant.RemoveJoint(joint)
            except RuntimeError as error:  # Drake refuses while the plant holds constraints
                raise ModelError(
                    f"robot.base: the model joins {config.base!r} to the world by {joint.name()!r}, "
                    f"which cannot be replaced by the base weld: {error}".replace("\n", " ")
                ) from None


def _urdf_efforts(root: ET.Element) -> dict[str, float]:
    """{joint: effort} of a URDF's ``<limit effort>`` (> 0 only)."""
    if root.tag != "robot":
        return {}
    efforts = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            try:
                value = float(limit.get("effort"))
            except ValueError:
                continue
            if math.isfinite(value) and value > 0:
                efforts[joint.get("name")] = value
    return efforts


def _actuator_of(plant, joint: Joint):
    # All of the plant's: before Finalize, Drake 1.51 lists none per model instance.
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        if actuator.joint().index() == joint.index():
            return actuator
    return None


def actuate(plant, chain: list[Joint], root: ET.Element) -> tuple[JointData, ...]:
    """An actuator on every arm joint (added where the model has none); what the model gives per joint."""
    efforts = _urdf_efforts(root)
    data = []
    for joint in chain:
        actuator, source = _actuator_of(plant, joint), None
        if actuator is not None and math.isfinite(actuator.effort_limit()):
            source = "actuator"
        elif actuator is None:
            effort = efforts.get(joint.name(), math.inf)
            actuator = plant.AddJointActuator(joint.name(), joint, effort)
            source = "URDF <limit effort>" if math.isfinite(effort) else None
        data.append(joint_data(joint, actuator, source))
    return tuple(data)


def joint_data(joint: Joint, actuator, effort_source: str | None) -> JointData:
    """The limits and actuator data of one joint (rotor inertia None when the model gives 0)."""
    rotor = actuator.default_rotor_inertia() if actuator is not None else 0.0
    effort = actuator.effort_limit() if actuator is not None else math.inf
    return JointData(
        name=joint.name(),
        lower=float(joint.position_lower_limits()[0]),
        upper=float(joint.position_upper_limits()[0]),
        velocity=float(joint.velocity_upper_limits()[0]),
        effort=effort if math.isfinite(effort) else None,
        effort_source=effort_source if math.isfinite(effort) else None,
        rotor_inertia=rotor if rotor > 0 else None,
        gear_ratio=actuator.default_gear_ratio() if rotor > 0 else None,
        damping=float(joint.default_damping_vector()[0]),
    )
