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

import functools
import pathlib

from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, WeldJoint

from drake_hfp.common.errors import ModelError
from drake_hfp.robots.arm import Arm, shoulder_and_reach
from drake_hfp.robots.chain import (
    actuate,
    arm_chain,
    base_body,
    check_joint_count,
    flange_frame,
    lock_off_chain,
    remove_world_joints,
)
from drake_hfp.robots.config import Puma560 as Puma560Config
from drake_hfp.robots.config import UserArm
from drake_hfp.robots.model_file import fill_package_map, find_model_file, parse_model, read_xml
from drake_hfp.robots.tool import tool_model_sdf

__all__ = ["add_user_arm", "add_arm", "placement_frame_in_base", "make_arm_plant", "size_scale"]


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
    fill_package_map(parser.package_map(), config, source_dir)
    path = find_model_file(parser.package_map(), config, source_dir)
    constraints_before = set(plant.GetConstraintIds())
    root = read_xml(path)
    instance = parse_model(parser, path)
    new_constraints = [c for c in plant.GetConstraintIds() if c not in constraints_before]
    base = base_body(plant, instance, config.base, path.name)
    flange = flange_frame(plant, instance, config.flange, path.name)
    chain = arm_chain(plant, instance, base, flange, config)
    locked = lock_off_chain(plant, instance, chain, root, new_constraints)
    remove_world_joints(plant, instance, config)
    plant.WeldFrames(plant.world_frame(), base.body_frame(), X_WB if X_WB is not None else RigidTransform())
    joint_data_ = actuate(plant, chain, root)
    check_joint_count(chain, config)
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


@functools.cache
def _puma_reach() -> float:
    return shoulder_and_reach(make_arm_plant(Puma560Config()))[1]


def size_scale(arm: Arm) -> float:
    """s = the arm's reach / the PUMA's (1 for the PUMA): the scale of the controllers' PUMA-sized defaults.

    A geometrically similar arm s times the size has Jacobian translational rows s times the PUMA's,
    so its manipulability |det J| (√det(J Jᵀ)) is s³ times, its singular values about s times.
    """
    return 1.0 if arm.is_puma else shoulder_and_reach(arm)[1] / _puma_reach()
