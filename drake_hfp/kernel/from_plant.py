"""The kernel's constant model, read from a finalised MultibodyPlant and a context of it.

The plant stays the single source of truth: joint frames and axes, the bodies'
spatial inertias (the context's, so a controller model's deliberate mass
errors are in), the actuators' reflected rotor inertia, joint damping, gravity,
and the poses of the tool frame C and the task frame T are all taken from it.
Bodies welded to a moving body are merged into its inertia; bodies welded to
the world are the fixed base.
"""

import numpy as np
from pydrake.multibody.tree import BodyIndex, RevoluteJoint, SpatialInertia, WeldJoint

from drake_hfp.kernel.model import pack_model

__all__ = ["kernel_model_from_plant"]


def kernel_model_from_plant(plant, context, *, tool_frame, task_frame) -> np.ndarray:
    """The flat kernel model of ``plant`` (revolute joints and welds only) at the parameters of ``context``.

    Args:
        plant: a finalised MultibodyPlant whose moving joints are all revolute,
            in kernel order = the plant's velocity order.
        context: a context of ``plant``; its parameters (masses, inertias,
            rotor inertias, damping, frame offsets) are read, its state is not.
        tool_frame: the frame C whose pose, Jacobian and bias the kernel computes.
        task_frame: the frame T they are measured in; fixed to the world.

    Raises:
        ValueError: naming the joint or frame the kernel cannot represent.
    """
    joints = _revolute_joints(plant)
    moving = {joint.child_body().index(): k for k, joint in enumerate(joints)}
    weld_parent = {j.child_body().index(): j.parent_body() for j in _all_joints(plant) if isinstance(j, WeldJoint)}

    def carrier(body):
        """The kernel index of the moving body ``body`` is welded to (itself if moving), −1 for the world."""
        while body.index() not in moving:
            if body.index() == plant.world_body().index():
                return -1
            if body.index() not in weld_parent:
                raise ValueError(f"kernel: body {body.name()} is neither moved by a revolute joint nor welded")
            body = weld_parent[body.index()]
        return moving[body.index()]

    bodies = [j.child_body() for j in joints]
    kernel_index = {j.index(): k for k, j in enumerate(joints)}

    def frame_of(k):
        return plant.world_frame() if k < 0 else bodies[k].body_frame()

    n = len(joints)
    arrays = {
        name: np.zeros(shape)
        for name, shape in (
            ("R_PF", (n, 3, 3)),
            ("p_PF", (n, 3)),
            ("axis_F", (n, 3)),
            ("R_MB", (n, 3, 3)),
            ("p_MB", (n, 3)),
            ("mass", (n,)),
            ("com_B", (n, 3)),
            ("I_com_B", (n, 3, 3)),
            ("reflected_inertia", (n,)),
            ("damping", (n,)),
        )
    }
    parent = np.zeros(n, dtype=np.int64)
    for k, joint in enumerate(joints):
        parent[k] = carrier(joint.parent_body())
        if parent[k] >= k:
            raise ValueError(f"kernel: joint {joint.name()} comes before its parent in the velocity order")
        X_AP = plant.CalcRelativeTransform(context, frame_of(parent[k]), joint.parent_body().body_frame())
        X_AF = X_AP @ joint.frame_on_parent().CalcPoseInBodyFrame(context)
        X_MB = joint.frame_on_child().CalcPoseInBodyFrame(context).inverse()
        arrays["R_PF"][k], arrays["p_PF"][k] = X_AF.rotation().matrix(), X_AF.translation()
        arrays["R_MB"][k], arrays["p_MB"][k] = X_MB.rotation().matrix(), X_MB.translation()
        arrays["axis_F"][k] = joint.revolute_axis()
        arrays["damping"][k] = joint.GetDamping(context)
    _merge_inertias(plant, context, bodies, carrier, arrays)
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        arrays["reflected_inertia"][kernel_index[actuator.joint().index()]] += actuator.calc_reflected_inertia(context)
    tool_body = carrier(tool_frame.body())
    if tool_body < 0:
        raise ValueError(f"kernel: the tool frame {tool_frame.name()} is fixed to the world")
    if carrier(task_frame.body()) >= 0:
        raise ValueError(
            f"kernel: the task frame {task_frame.name()} moves with body {bodies[carrier(task_frame.body())].name()}"
        )
    X_BC = plant.CalcRelativeTransform(context, frame_of(tool_body), tool_frame)
    X_WT = plant.CalcRelativeTransform(context, plant.world_frame(), task_frame)
    return pack_model(
        tool_body,
        parent=parent,
        **arrays,
        gravity_W=_gravity(plant, bodies),
        R_BC=X_BC.rotation().matrix(),
        p_BC=X_BC.translation(),
        R_WT=X_WT.rotation().matrix(),
        p_WT=X_WT.translation(),
    )


def _all_joints(plant):
    return [plant.get_joint(index) for index in plant.GetJointIndices()]


def _revolute_joints(plant) -> list:
    """The plant's moving joints in velocity order; each must be a revolute joint."""
    joints = [j for j in _all_joints(plant) if j.num_velocities() > 0]
    for j in joints:
        if not isinstance(j, RevoluteJoint):
            raise ValueError(f"kernel: joint {j.name()} is a {j.type_name()} joint; only revolute joints and welds")
    joints.sort(key=lambda j: j.velocity_start())
    for k, j in enumerate(joints):
        if j.velocity_start() != k or j.position_start() != k:
            raise ValueError(
                f"kernel: joint {j.name()} has position {j.position_start()} / velocity "
                f"{j.velocity_start()}; expected {k}"
            )
    if plant.num_velocities() != len(joints) or plant.num_positions() != len(joints):
        raise ValueError("kernel: the plant has states that are not revolute joint angles")
    return joints


def _merge_inertias(plant, context, bodies, carrier, arrays) -> None:
    """Mass, centre of mass and central inertia of each moving body with the bodies welded to it."""
    totals = [SpatialInertia.Zero() for _ in bodies]
    for index in range(1, plant.num_bodies()):  # body 0 is the world
        body = plant.get_body(BodyIndex(index))
        if (k := carrier(body)) < 0:
            continue
        X_KB = plant.CalcRelativeTransform(context, bodies[k].body_frame(), body.body_frame())
        M_BBo_B = body.CalcSpatialInertiaInBodyFrame(context)
        totals[k] += M_BBo_B.ReExpress(X_KB.rotation()).Shift(-X_KB.translation())  # about Ko, in K
    for k, M_KKo_K in enumerate(totals):
        com = M_KKo_K.get_com()
        arrays["mass"][k] = M_KKo_K.get_mass()
        arrays["com_B"][k] = com
        arrays["I_com_B"][k] = M_KKo_K.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()


def _gravity(plant, bodies) -> np.ndarray:
    """The gravity vector in W, zeros when gravity is off for the bodies' model instances."""
    field = plant.gravity_field()
    enabled = {field.is_enabled(body.model_instance()) for body in bodies}
    if len(enabled) > 1:
        raise ValueError("kernel: gravity is enabled for some of the robot's model instances only")
    return np.array(field.gravity_vector(), dtype=float) if enabled == {True} else np.zeros(3)
