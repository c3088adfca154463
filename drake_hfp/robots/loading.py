"""Any arm in a MultibodyPlant: the user's URDF or SDFormat file, its chain, the F/T sensor and the tool.

:func:`add_user_arm` loads a :class:`drake_hfp.robots.config.UserArm` (docs/arms.md):

* the file through Drake's Parser, with a PackageMap holding ``drake_hfp``, the
  section's ``packages:`` and, when the ``example-robot-data`` wheel is
  installed, its share folder as the package ``example-robot-data``;
* ``base`` welded to the world (a weld to the world in the model itself, as in
  the UR5's URDF, is replaced by this one);
* the arm's joints: the revolute joints on the chain from ``base`` to
  ``flange``; every other movable joint (a gripper's fingers) is replaced by a
  weld at its default position, so the plant's positions are the arm's alone;
* an actuator on each arm joint: the model's, or one added with the effort
  limit of the URDF's ``<limit effort>`` (Drake makes actuators only from
  ``<transmission>`` elements), or none given (unlimited, reported as missing);
* the model's collision geometry left out: the tool's ball is the arm's only
  one, as on the PUMA (Drake 1.51 also cannot make convex hulls of the STL
  collision meshes some models ship, the Panda's among them);
* the F/T sensor body and the ball tool of :mod:`drake_hfp.robots.tool`, the
  sensor welded to the flange along its +z by the joint ``ft_sensor_weld``.

:func:`drake_hfp.robots.puma560.model.add_puma560` gives the same handles for the PUMA's model, so the IK,
the controllers, the sensor and the run are one code for every arm (:func:`add_arm` picks).
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import importlib.metadata
import logging
import math
import pathlib
import re
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, Joint, ModelInstanceIndex, WeldJoint

from drake_hfp.common.errors import ModelError
from drake_hfp.common.resources import register_package
from drake_hfp.robots.config import Puma560 as Puma560Config
from drake_hfp.robots.config import UserArm
from drake_hfp.robots.tool import tool_model_sdf

__all__ = [
    "Arm",
    "JointData",
    "add_arm",
    "add_user_arm",
    "make_arm_plant",
    "placement_frame_in_base",
    "shoulder_and_reach",
    "size_scale",
    "example_robot_data_dir",
    "bodies_beyond",
]

EXAMPLE_ROBOT_DATA = "example-robot-data"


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


# ----------------------------------------------------------------------------
# Files and packages.


def example_robot_data_dir() -> pathlib.Path | None:
    """The share folder of the installed ``example-robot-data`` wheel (its package:// root), or None."""
    try:
        dist = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = pathlib.Path(str(dist.locate_file(f"cmeel.prefix/share/{EXAMPLE_ROBOT_DATA}")))
    return folder if (folder / "robots").is_dir() else None


def _fill_package_map(package_map, config: UserArm, source_dir: pathlib.Path) -> None:
    register_package(package_map)
    for name, folder in config.packages.items():
        path = (source_dir / folder).resolve()
        if not path.is_dir():
            raise ModelError(f"robot.packages.{name}: no folder {path}")
        if package_map.Contains(name):
            package_map.Remove(name)
        package_map.Add(name, str(path))
    found = example_robot_data_dir()
    if found is not None and not package_map.Contains(EXAMPLE_ROBOT_DATA):
        package_map.Add(EXAMPLE_ROBOT_DATA, str(found))


def _model_file(package_map, config: UserArm, source_dir: pathlib.Path) -> pathlib.Path:
    """The file ``robot.file`` names (checked to exist and to be URDF or SDFormat)."""
    url = config.file.strip()
    if url.startswith("package://"):
        name = url.removeprefix("package://").split("/", 1)[0]
        if not package_map.Contains(name):
            hint = " (pip install 'drake_hfp[arms]' installs it)" if name == EXAMPLE_ROBOT_DATA else ""
            raise ModelError(
                f"robot.file: {url}: unknown package {name!r}{hint}; give its folder in robot.packages "
                f"(known: {', '.join(sorted(package_map.GetPackageNames()))})"
            )
        path = pathlib.Path(package_map.ResolveUrl(url))
    elif "://" in url:
        raise ModelError(f"robot.file: {url}: give a path or a package:// URL")
    else:
        path = (source_dir / url).resolve()
    if not path.is_file():
        raise ModelError(f"robot.file: no file {path}" + (f" ({url})" if url != str(path) else ""))
    if path.suffix.lower() not in (".urdf", ".sdf"):
        raise ModelError(f"robot.file: {path.name}: a model file is URDF (.urdf) or SDFormat (.sdf)")
    return path


def model_file_path(config: UserArm, source_dir: pathlib.Path) -> pathlib.Path:
    """The model file ``robot.file`` names, resolved as the arm's loading resolves it.

    Raises:
        ModelError: naming ``robot.file`` or ``robot.packages.NAME``.
    """
    parser = Parser(MultibodyPlant(0.0))
    _fill_package_map(parser.package_map(), config, pathlib.Path(source_dir))
    return _model_file(parser.package_map(), config, pathlib.Path(source_dir))


DRAKE_NS = "http://drake.mit.edu"


def _read_xml(path: pathlib.Path) -> ET.Element:
    """The file's XML tree; ``drake:`` elements keep their prefix (Drake reads them by it)."""
    text = path.read_text()
    if "xmlns:drake" not in text:  # Drake's parser takes drake: tags without the declaration
        text = re.sub(r"<(robot|sdf)\b", rf'<\1 xmlns:drake="{DRAKE_NS}"', text, count=1)
    try:
        return ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelError(f"robot.file: {path} is not readable XML ({error})") from None


_COLLISION = re.compile(r"<collision\b(?:[^>]*/>|.*?</collision\s*>)", re.S)
# A real controller's soft limits (ROS's <safety_controller>), which Drake's parser ignores with a warning.
_SAFETY_CONTROLLER = re.compile(r"<safety_controller\b(?:[^>]*/>|.*?</safety_controller\s*>)", re.S)
_URDF_MESH_FILE = re.compile(r"""(<mesh\b[^>]*?\bfilename\s*=\s*)(["'])(.*?)\2""", re.S)
_SDF_URI = re.compile(r"(<uri>\s*)(.*?)(\s*</uri>)", re.S)


def _without_collisions(text: str, path: pathlib.Path) -> str:
    """The model's text without its collision geometry (and ROS's ``<safety_controller>`` soft limits, which
    Drake ignores with a warning), its relative mesh paths made file:// URLs.

    The ball is the only collision geometry, as on the PUMA (and Drake 1.51
    cannot make the convex hulls of STL collision meshes such as the Panda's).
    Each removed element leaves its line breaks, so Drake's messages give the
    file's own line numbers.
    """

    def absolute(name: str) -> str:
        # file:// (Drake takes no plain paths in a model given as text)
        return name if "://" in name or not name.strip() else (path.parent / name.strip()).resolve().as_uri()

    text = _COLLISION.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    text = _SAFETY_CONTROLLER.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    text = _URDF_MESH_FILE.sub(lambda m: f"{m.group(1)}{m.group(2)}{absolute(m.group(3))}{m.group(2)}", text)
    return _SDF_URI.sub(lambda m: f"{m.group(1)}{absolute(m.group(2))}{m.group(3)}", text)


class _NameTheFile(logging.Filter):
    """Puts the file's path into Drake's parser messages about the text it was given, and passes each
    kind of warning once (a model repeats one per joint); :attr:`repeats` counts the ones held back."""

    _LOCATION = re.compile(r"^.*?:\d+: ")

    def __init__(self, path: pathlib.Path):
        super().__init__()
        self._literal, self._path = f"<literal-string>{path.suffix.lower()}", str(path)
        self.repeats: dict[str, int] = {}

    def filter(self, record: logging.LogRecord) -> bool:
        if not isinstance(record.msg, str):
            return True
        record.msg = record.msg.replace(self._literal, self._path)
        kind = self._LOCATION.sub("", record.msg)
        if kind in self.repeats:
            self.repeats[kind] += 1
            return False
        self.repeats[kind] = 0
        return True

    def summary(self) -> list[str]:
        """One line per kind of warning that was held back: how many more times the model gave it."""
        return [f"{self._path}: {n} more like: {kind}" for kind, n in self.repeats.items() if n]


def _parse(parser: Parser, path: pathlib.Path) -> ModelInstanceIndex:
    text = _without_collisions(path.read_text(), path)
    drake_log, name_the_file = logging.getLogger("drake"), _NameTheFile(path)
    drake_log.addFilter(name_the_file)
    try:
        instances = parser.AddModelsFromString(text, path.suffix.lower().lstrip("."))
    except RuntimeError as error:
        message = str(error).replace(name_the_file._literal, str(path)).replace("\n", " ")
        raise ModelError(f"robot.file: Drake cannot load {path}: {message}") from None
    finally:
        drake_log.removeFilter(name_the_file)
    for line in name_the_file.summary():
        drake_log.warning(line)
    if len(instances) != 1:
        raise ModelError(f"robot.file: {path.name} holds {len(instances)} models; an arm file holds one")
    return instances[0]


# ----------------------------------------------------------------------------
# The chain, the locked joints.


def _named_list(names, limit: int = 12) -> str:
    names = list(names)
    more = f", ... ({len(names)} in all)" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def _movable_joints(plant, instance) -> list[Joint]:
    return [plant.get_joint(i) for i in plant.GetJointIndices(instance) if plant.get_joint(i).num_positions() > 0]


def _base_body(plant, instance, name: str, file_name: str):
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


def _flange_frame(plant, instance, name: str, file_name: str) -> Frame:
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


def _chain(plant, instance, base, flange: Frame, config: UserArm) -> list[Joint]:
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


def _check_joint_count(chain: list[Joint], config: UserArm) -> None:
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


def _lock_off_chain(plant, instance, chain: list[Joint], root: ET.Element, new_constraints) -> tuple[str, ...]:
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


def _remove_world_joints(plant, instance, config: UserArm) -> None:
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


# ----------------------------------------------------------------------------
# Limits, efforts, rotor inertia.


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


def _actuate(plant, chain: list[Joint], root: ET.Element) -> tuple[JointData, ...]:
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


# ----------------------------------------------------------------------------
# The tool.


def _add_tool(plant, flange: Frame, config: UserArm, ball):
    from drake_hfp.robots.puma560.model import ToolBallConfig

    parser = Parser(plant)
    (instance,) = parser.AddModelsFromString(
        tool_model_sdf(config.ft_sensor_body, config.tool, ball if ball is not None else ToolBallConfig()), "sdf"
    )
    ft_sensor = plant.GetFrameByName("ft_sensor", instance)
    X_FS = RigidTransform([0.0, 0.0, config.ft_sensor_body.length / 2])
    weld = plant.AddJoint(WeldJoint("ft_sensor_weld", flange, ft_sensor, X_FS))
    return instance, ft_sensor, plant.GetFrameByName("tool_tip", instance), weld


# ----------------------------------------------------------------------------


def add_user_arm(
    plant: MultibodyPlant,
    config: UserArm,
    *,
    ball=None,
    X_WB: RigidTransform | None = None,
    X_BT: RigidTransform | None = None,
    source_dir: pathlib.Path | None = None,
) -> Arm:
    """Adds a user's arm, its F/T sensor body and its ball tool to ``plant`` (not finalised).

    Args:
        plant: a plant that is not finalised yet.
        config: the ``robot: !UserArm`` section.
        ball: the contact ball (:class:`drake_hfp.robots.puma560.model.ToolBallConfig`); None = the PUMA's.
        X_WB: pose of ``base`` in the world; None = the origin.
        X_BT: pose of the task frame in ``base``; None = the base frame itself.
        source_dir: the folder relative paths are relative to; None = the
            section's file's folder (``config.source_dir``), else the working folder.

    Raises:
        ModelError: naming the field (``robot.file``, ``robot.packages.NAME``,
            ``robot.base``, ``robot.flange``) and what to change.
    """
    try:
        config.validate()
    except ValueError as error:
        raise ModelError(f"robot.{error}") from None
    source_dir = pathlib.Path(source_dir or getattr(config, "source_dir", None) or pathlib.Path.cwd())
    parser = Parser(plant)
    _fill_package_map(parser.package_map(), config, source_dir)
    path = _model_file(parser.package_map(), config, source_dir)
    constraints_before = set(plant.GetConstraintIds())
    root = _read_xml(path)
    instance = _parse(parser, path)
    new_constraints = [c for c in plant.GetConstraintIds() if c not in constraints_before]
    base = _base_body(plant, instance, config.base, path.name)
    flange = _flange_frame(plant, instance, config.flange, path.name)
    chain = _chain(plant, instance, base, flange, config)
    locked = _lock_off_chain(plant, instance, chain, root, new_constraints)
    _remove_world_joints(plant, instance, config)
    plant.WeldFrames(plant.world_frame(), base.body_frame(), X_WB if X_WB is not None else RigidTransform())
    joint_data_ = _actuate(plant, chain, root)
    _check_joint_count(chain, config)
    tool_instance, ft_sensor, tool_tip, weld = _add_tool(plant, flange, config, ball)
    task = plant.AddFrame(
        FixedOffsetFrame("task", base.body_frame(), X_BT if X_BT is not None else RigidTransform(), tool_instance)
    )
    return Arm(
        plant=plant,
        name=path.name,
        instance=instance,
        tool_instance=tool_instance,
        base=base.body_frame(),
        flange=flange,
        ft_sensor=ft_sensor,
        tool_tip=tool_tip,
        task=task,
        ft_sensor_weld=weld,
        joints=tuple(chain),
        locked=locked,
        joint_data=joint_data_,
    )


def add_arm(
    plant: MultibodyPlant,
    config: Puma560Config | UserArm,
    *,
    X_ST: RigidTransform | None = None,
    ball=None,
    source_dir: pathlib.Path | None = None,
) -> Arm:
    """Adds the ``robot:`` section's arm, with its sensor and ball tool, to ``plant`` (not finalised).

    Args:
        plant: a plant that is not finalised yet.
        config: ``!Puma560`` or ``!UserArm``.
        X_ST: the task frame in the arm's placement frame S (:func:`placement_frame_in_base`:
            the PUMA's shoulder, a user arm's base); None = S itself.
        ball: the contact ball (:class:`drake_hfp.robots.puma560.model.ToolBallConfig`); None = the model's.
        source_dir: the folder a user arm's relative paths are relative to.
    """
    if isinstance(config, Puma560Config):
        from drake_hfp.robots.puma560.model import add_puma560

        return add_puma560(plant, X_ST=X_ST, ball=ball)
    X_BT = placement_frame_in_base(config) @ (X_ST if X_ST is not None else RigidTransform())
    return add_user_arm(plant, config, ball=ball, X_BT=X_BT, source_dir=source_dir)


def placement_frame_in_base(config: Puma560Config | UserArm) -> RigidTransform:
    """X_BS: the frame S a scenario's ``task_frame`` is placed in, in the arm's base frame B.

    The PUMA's S is its shoulder (on the joint-1 axis at the height of the joint-2 axis, d1 above
    the base, axes parallel to the base); a user arm's is its base frame.
    """
    if isinstance(config, Puma560Config):
        from drake_hfp.robots.puma560.kinematics import DH_TABLE

        return RigidTransform([0.0, 0.0, DH_TABLE[0][0]])
    return RigidTransform()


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


@functools.cache
def _puma_reach() -> float:
    return shoulder_and_reach(make_arm_plant(Puma560Config()))[1]


def size_scale(arm: Arm) -> float:
    """s = the arm's reach / the PUMA's (1 for the PUMA): the scale of the controllers' PUMA-sized defaults.

    A geometrically similar arm s times the size has Jacobian translational rows s times the PUMA's,
    so its manipulability |det J| (√det(J Jᵀ)) is s³ times, its singular values about s times.
    """
    return 1.0 if arm.is_puma else shoulder_and_reach(arm)[1] / _puma_reach()


def make_arm_plant(
    config: Puma560Config | UserArm,
    *,
    time_step: float = 0.0,
    X_ST: RigidTransform | None = None,
    ball=None,
    source_dir: pathlib.Path | None = None,
) -> Arm:
    """A finalised plant holding the arm alone (a controller's own model, model-info, the IK)."""
    plant = MultibodyPlant(time_step)
    arm = add_arm(plant, config, X_ST=X_ST, ball=ball, source_dir=source_dir)
    plant.Finalize()
    return arm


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
