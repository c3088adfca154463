"""drake_hfp.robots: the robot section, user arms in a plant (Panda, UR5, the PUMA's own SDF), the general IK, model-info.

The Panda and the UR5 come from the ``example-robot-data`` wheel (the ``arms``
extra, part of ``test``). Their limits and kinematics are checked against the
URDF text read here with ElementTree, independently of Drake's parser.
"""

import os
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_hfp.cli import main
from drake_hfp.common.errors import ModelError, ScenarioError, UnreachablePoseError
from drake_hfp.common.resources import DIAGRAMS_DIR
from drake_hfp.robots.config import Puma560, UserArm, load_robot_section
from drake_hfp.robots.ik import ArmIK
from drake_hfp.robots.info import arm_info
from drake_hfp.robots.loading import add_user_arm, make_arm_plant
from drake_hfp.robots.model_file import example_robot_data_dir
from drake_hfp.robots.puma560 import kinematics as puma_kinematics
from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant, model_info, y_to_pose
from drake_hfp.robots.tool import BallToolConfig, FtSensorBodyConfig

PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
UR5 = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
PUMA_SDF = "package://drake_hfp/models/puma560/puma560.sdf"
# Flange to ball centre of the default (the PUMA's) tool: sensor 25 mm + tool 38.75 mm.
FLANGE_TO_TIP = 0.025 + 0.03875


@pytest.fixture(scope="module")
def share() -> pathlib.Path:
    folder = example_robot_data_dir()
    assert folder is not None, "example-robot-data is not installed: pip install -e '.[test]'"
    return folder


@pytest.fixture(scope="module")
def panda(share):
    return make_arm_plant(UserArm(file=PANDA, base="panda_link0", flange="panda_link8"))


@pytest.fixture(scope="module")
def ur5(share):
    return make_arm_plant(UserArm(file=UR5, base="base_link", flange="tool0"))


# ----------------------------------------------------------------------------
# An independent reading of a URDF: joints, limits, forward kinematics.


def urdf_joints(path: pathlib.Path) -> dict[str, ET.Element]:
    return {j.get("name"): j for j in ET.parse(path).getroot().findall("joint")}


def _rpy(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _axis_rotation(axis, angle) -> np.ndarray:
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def urdf_fk(path: pathlib.Path, base: str, tip: str, q: dict[str, float]) -> np.ndarray:
    """4x4 pose of link ``tip`` in link ``base``: origin * rotation about the axis, joint by joint (URDF spec)."""
    by_child = {j.find("child").get("link"): j for j in urdf_joints(path).values()}
    chain, link = [], tip
    while link != base:
        joint = by_child[link]
        chain.append(joint)
        link = joint.find("parent").get("link")
    X = np.eye(4)
    for joint in reversed(chain):
        origin = joint.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = _rpy(*rpy), xyz
        if joint.get("type") in ("revolute", "continuous"):
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            R = np.eye(4)
            R[:3, :3] = _axis_rotation(axis, q.get(joint.get("name"), 0.0))
            T = T @ R
        X = X @ T
    return X


def tool_tip_from_flange(X_BF: np.ndarray) -> np.ndarray:
    X_FC = np.eye(4)
    X_FC[2, 3] = FLANGE_TO_TIP
    return X_BF @ X_FC


# ----------------------------------------------------------------------------
# The robot: section.


def test_robot_section_defaults_to_the_puma(tmp_path):
    """A file without robot: (and robot: !Puma560 {}) is the PUMA; no named scenario names another robot yet."""
    (tmp_path / "none.yaml").write_text("")
    (tmp_path / "puma.yaml").write_text("robot: !Puma560 {}\n")
    assert isinstance(load_robot_section(tmp_path / "none.yaml"), Puma560)
    assert isinstance(load_robot_section(tmp_path / "puma.yaml"), Puma560)
    for path in sorted(DIAGRAMS_DIR.glob("*.yaml")):
        assert isinstance(load_robot_section(path, other_keys=True), Puma560), path


def test_user_arm_section_has_the_issues_keys(tmp_path):
    """The four keys of the issue load as written; the sensor body and the tool default to the PUMA's."""
    path = tmp_path / "robot.yaml"
    path.write_text(
        "robot: !UserArm\n  file: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf\n"
        "  packages: {example-robot-data: /opt/erd}\n  base: base_link\n  flange: tool0\n"
    )
    robot = load_robot_section(path)
    assert isinstance(robot, UserArm)
    assert (robot.file, robot.packages, robot.base, robot.flange) == (
        UR5,
        {"example-robot-data": "/opt/erd"},
        "base_link",
        "tool0",
    )
    assert robot.ft_sensor_body == FtSensorBodyConfig() and robot.tool == BallToolConfig()
    assert robot.source_dir == tmp_path.resolve()


@pytest.mark.parametrize(
    "text,expected",
    [
        ("robot: !UserArm {file: a.urdf, base: b, flange: f, flnage: g}\n", "robot.flnage: unknown field"),
        ("robot: !Kuka {}\n", "robot: unknown kind !Kuka"),
        ("robot: !UserArm {file: a.urdf, flange: f}\n", "robot.base: give the name"),
        ("robot: !UserArm {file: a.urdf, base: b, flange: f, tool: {length: 0.001}}\n", "robot.tool.length must be >"),
        (
            "robot: !UserArm {file: a.urdf, base: b, flange: f, ft_sensor_body: {mass: -1}}\n",
            "robot.ft_sensor_body.mass must be > 0",
        ),
        ("robot: !Puma560 {}\nduration: 2\n", "duration: unknown field"),
    ],
)
def test_bad_robot_section_names_the_field(tmp_path, text, expected):
    """Each mistake in the section is one ScenarioError naming the file and the field."""
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as error:
        load_robot_section(path)
    assert str(path) in str(error.value) and expected in str(error.value), error.value


# ----------------------------------------------------------------------------
# The F/T sensor body and the tool.


def _spatial_inertia(plant, name, instance) -> np.ndarray:
    body = plant.GetBodyByName(name, instance)
    return body.default_spatial_inertia().CopyToFullMatrix6()


@pytest.fixture(scope="module")
def puma_as_user_arm():
    """The PUMA's own SDFormat file loaded as a user arm (its flange frame), with a second, added tool."""
    return make_arm_plant(UserArm(file=PUMA_SDF, base="base_link", flange="flange"))


def test_default_tool_is_the_pumas(puma_as_user_arm):
    """The added sensor body and tool have the PUMA file's masses and inertias, and its tool tip at any q."""
    arm, puma = puma_as_user_arm, make_robot_plant()
    for name in ("ft_sensor_body", "tool"):
        np.testing.assert_array_equal(
            _spatial_inertia(arm.plant, name, arm.tool_instance), _spatial_inertia(puma.plant, name, puma.instance)
        )
    c_arm, c_puma = arm.plant.CreateDefaultContext(), puma.plant.CreateDefaultContext()
    q = np.array([0.3, 0.5, -2.5, 0.2, -0.6, 0.4])
    arm.plant.SetPositions(c_arm, q)
    puma.plant.SetPositions(c_puma, q)
    for frame_arm, frame_puma in ((arm.tool_tip, puma.tool_tip), (arm.ft_sensor, puma.ft_sensor)):
        X_a = arm.plant.CalcRelativeTransform(c_arm, arm.base, frame_arm).GetAsMatrix4()
        X_p = puma.plant.CalcRelativeTransform(c_puma, puma.base, frame_puma).GetAsMatrix4()
        np.testing.assert_allclose(X_a, X_p, atol=1e-15)
    weld = arm.ft_sensor_weld
    assert weld.name() == "ft_sensor_weld" and weld.frame_on_child().index() == arm.ft_sensor.index()


def test_sdf_model_gives_rotor_inertia_and_efforts(puma_as_user_arm):
    """An SDFormat arm's drake:rotor_inertia, gear ratio and effort come through (the PUMA's numbers)."""
    data = puma_as_user_arm.joint_data
    assert [d.name for d in data] == [f"joint{i}" for i in range(1, 7)]
    assert [d.effort for d in data] == [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]
    assert [d.rotor_inertia for d in data] == [200e-6] * 3 + [33e-6] * 3
    assert data[1].gear_ratio == 107.815 and {d.effort_source for d in data} == {"actuator"}


def test_tool_mass_and_length_are_configurable(share):
    """A given mass scales the tool's inertia; the lengths move the sensor point and the tool tip."""
    sensor, tool = FtSensorBodyConfig(length=0.04, mass=0.5), BallToolConfig(length=0.1, mass=0.3)
    arm = make_arm_plant(UserArm(file=UR5, base="base_link", flange="tool0", ft_sensor_body=sensor, tool=tool))
    default = make_arm_plant(UserArm(file=UR5, base="base_link", flange="tool0", tool=BallToolConfig(length=0.1)))
    body = arm.plant.GetBodyByName("tool", arm.tool_instance)
    body_default = default.plant.GetBodyByName("tool", default.tool_instance)
    assert body.default_mass() == 0.3
    M, M0 = body.default_spatial_inertia(), body_default.default_spatial_inertia()
    np.testing.assert_allclose(
        M.CalcRotationalInertia().CopyToFullMatrix3(),
        M0.CalcRotationalInertia().CopyToFullMatrix3() * 0.3 / M0.get_mass(),
        rtol=1e-12,
    )
    assert arm.plant.GetBodyByName("ft_sensor_body", arm.tool_instance).default_mass() == 0.5
    context = arm.plant.CreateDefaultContext()
    for frame, z in ((arm.ft_sensor, 0.02), (arm.tool_tip, 0.14)):
        X = arm.plant.CalcRelativeTransform(context, arm.flange, frame)
        np.testing.assert_allclose(X.translation(), [0, 0, z], atol=1e-15)


# ----------------------------------------------------------------------------
# The Panda and the UR5.


def _check_limits(arm, path: pathlib.Path):
    joints = urdf_joints(path)
    for d in arm.joint_data:
        limit = joints[d.name].find("limit")
        assert (d.lower, d.upper, d.velocity, d.effort) == tuple(
            float(limit.get(k)) for k in ("lower", "upper", "velocity", "effort")
        ), d.name
    lower, upper = arm.plant.GetPositionLowerLimits(), arm.plant.GetPositionUpperLimits()
    assert list(lower[arm.q_indices()]) == [d.lower for d in arm.joint_data]
    assert list(upper[arm.q_indices()]) == [d.upper for d in arm.joint_data]


def test_panda_chain_locked_fingers_and_limits(panda, share):
    """The Panda: 7 revolute joints to panda_link8, both fingers welded, limits and efforts as in its URDF."""
    assert [j.name() for j in panda.joints] == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda.locked == ("panda_finger_joint1", "panda_finger_joint2")
    assert panda.plant.num_positions() == 7 and panda.plant.num_actuators() == 7
    assert panda.plant.GetJointByName("panda_finger_joint1").type_name() == "weld"
    assert panda.flange.name() == "panda_link8"
    _check_limits(panda, share / "robots/panda_description/urdf/panda.urdf")
    assert {d.effort_source for d in panda.joint_data} == {"URDF <limit effort>"}
    assert all(d.rotor_inertia is None for d in panda.joint_data)


def test_panda_with_a_scene_graph_has_the_ball_as_only_collision_geometry(share):
    """With a SceneGraph (a simulation's plant) the Panda loads, its STL collision meshes left out: the ball alone."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    arm = add_user_arm(plant, UserArm(file=PANDA, base="panda_link0", flange="panda_link8"))
    plant.Finalize()
    assert len(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("tool", arm.tool_instance))) == 1
    assert plant.num_collision_geometries() == 1
    assert scene_graph.model_inspector().NumGeometriesWithRole(Role.kIllustration) > 10  # its own meshes are kept


def test_ur5_chain_and_limits(ur5, share):
    """The UR5: 6 revolute joints to tool0, nothing locked, its world_joint replaced by the base weld at the origin."""
    assert [j.name() for j in ur5.joints] == [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]
    assert ur5.locked == () and ur5.plant.num_positions() == 6 and ur5.plant.num_actuators() == 6
    _check_limits(ur5, share / "robots/ur_description/urdf/ur5_robot.urdf")
    context = ur5.plant.CreateDefaultContext()
    X_WB = ur5.plant.CalcRelativeTransform(context, ur5.plant.world_frame(), ur5.base)
    np.testing.assert_array_equal(X_WB.GetAsMatrix4(), np.eye(4))


@pytest.mark.parametrize(
    "which,file,base,flange",
    [
        ("panda", "robots/panda_description/urdf/panda.urdf", "panda_link0", "panda_link8"),
        ("ur5", "robots/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    ],
)
def test_tool_pose_matches_an_independent_fk(request, share, which, file, base, flange):
    """The tool tip at q = 0 and at 3 random q equals the URDF's joint origins and axes multiplied out here."""
    arm = request.getfixturevalue(which)
    context = arm.plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    for k in range(4):
        q = np.zeros(arm.num_joints) if k == 0 else rng.uniform(-1.5, 1.5, arm.num_joints)
        arm.plant.SetPositions(context, q)  # the arm's joints are the plant's positions, in chain order
        X = arm.plant.CalcRelativeTransform(context, arm.base, arm.tool_tip).GetAsMatrix4()
        expected = tool_tip_from_flange(
            urdf_fk(share / file, base, flange, {j.name(): v for j, v in zip(arm.joints, q)})
        )
        np.testing.assert_allclose(X, expected, atol=1e-12)


def test_relative_path_and_packages_map(tmp_path, share):
    """A file path relative to the robot file's folder, and a package named in packages:, load the same arm."""
    relative = os.path.relpath(share / "robots/ur_description/urdf/ur5_robot.urdf", tmp_path)
    (tmp_path / "a.yaml").write_text(f"robot: !UserArm {{file: {relative}, base: base_link, flange: tool0}}\n")
    (tmp_path / "b.yaml").write_text(
        f"robot: !UserArm {{file: 'package://erd/robots/ur_description/urdf/ur5_robot.urdf',\n"
        f"  packages: {{erd: {os.path.relpath(share, tmp_path)}, example-robot-data: {share}}},\n"
        f"  base: base_link, flange: tool0}}\n"
    )
    for name in ("a.yaml", "b.yaml"):
        arm = make_arm_plant(load_robot_section(tmp_path / name))
        assert arm.num_joints == 6 and arm.name == "ur5_robot.urdf"


@pytest.mark.parametrize(
    "fields,expected",
    [
        ({"file": "no_such.urdf"}, "robot.file: no file "),
        ({"file": "package://nope/robot.urdf"}, "robot.file: package://nope/robot.urdf: unknown package 'nope'"),
        ({"file": "http://example.com/a.urdf"}, "robot.file: http://example.com/a.urdf: give a path"),
        ({"packages": {"mine": "no_such_folder"}}, "robot.packages.mine: no folder "),
        ({"base": "panda_link99"}, "robot.base: no body 'panda_link99' in panda.urdf; its bodies: panda_link0"),
        ({"base": "panda_link3"}, "robot.base: 'panda_link3' hangs on the joint 'panda_joint3'"),
        ({"flange": "gripper"}, "robot.flange: no body or frame 'gripper' in panda.urdf"),
        (
            {"flange": "panda_leftfinger"},
            "robot.flange: the chain from 'panda_link0' to 'panda_leftfinger' has the "
            "prismatic joint 'panda_finger_joint1'",
        ),
    ],
)
def test_bad_names_are_one_clear_error(share, fields, expected):
    """A bad file, package, base or flange, or a chain that is not revolute: one ModelError naming the field."""
    config = UserArm(**({"file": PANDA, "base": "panda_link0", "flange": "panda_link8"} | fields))
    with pytest.raises(ModelError) as error:
        add_user_arm(MultibodyPlant(0.0), config, source_dir=pathlib.Path.cwd())
    assert expected in str(error.value), error.value


def test_flange_welded_to_base_is_an_error(share):
    """A flange with no joint between it and the base is refused."""
    with pytest.raises(ModelError, match="robot.flange: 'base' is welded to the base 'base_link'"):
        add_user_arm(MultibodyPlant(0.0), UserArm(file=UR5, base="base_link", flange="base"))


# ----------------------------------------------------------------------------
# Inverse kinematics.


def test_general_ik_equals_the_pumas_closed_form():
    """On 8 reachable poses near the nominal posture, the numerical IK gives the closed form's angles (< 1e-12 rad)."""
    robot = make_robot_plant()
    kin, ik = RobotKinematics(robot), ArmIK(robot, frame=robot.task)
    rng = np.random.default_rng(3)
    for _ in range(8):
        y = kin.y(puma_kinematics.Q_NOMINAL + rng.uniform(-0.6, 0.6, 6))
        q = ik.solve(y_to_pose(y), q_nominal=puma_kinematics.Q_NOMINAL)
        np.testing.assert_allclose(q, kin.ik(y), rtol=0, atol=1e-12)


@pytest.mark.parametrize("which", ["panda", "ur5"])
def test_general_ik_on_user_arms(request, which):
    """Poses of 4 random configurations are reached within 1e-10, inside the limits, the same answer twice."""
    arm = request.getfixturevalue(which)
    ik = ArmIK(arm)
    rng = np.random.default_rng(11)
    for _ in range(4):
        q_true = ik.q_lower + (ik.q_upper - ik.q_lower) * rng.uniform(0.25, 0.75, arm.num_joints)
        X = ik.X_FC(q_true)
        q = ik.solve(X)
        assert np.max(np.abs(ik.residual(q, X))) < 1e-10
        assert np.all(q >= ik.q_lower) and np.all(q <= ik.q_upper)
        np.testing.assert_array_equal(ik.solve(X), q)


def test_general_ik_out_of_reach(ur5):
    """A pose 3 m away is an UnreachablePoseError."""
    ik = ArmIK(ur5)
    X = ik.X_FC(np.zeros(6))
    X.set_translation([3.0, 0.0, 0.0])
    with pytest.raises(UnreachablePoseError, match="no IK solution within the joint limits from 3 starts"):
        ik.solve(X, starts=2)


# ----------------------------------------------------------------------------
# model-info.


def test_model_info_of_the_puma_is_unchanged(capsys):
    """model-info, with no argument or a scenario that names no robot, prints the PUMA's text of robot.model_info."""
    expected = model_info(make_robot_plant()) + "\n"
    for args in (["model-info"], ["model-info", "table_tool_hybrid"]):
        assert main(args) == 0
        assert capsys.readouterr().out == expected


def test_model_info_of_a_user_arm(tmp_path, capsys, share):
    """model-info --robot describes the Panda: its chain, limits, efforts, locked fingers, missing rotor inertia, frames."""
    path = tmp_path / "panda.yaml"
    path.write_text(f"robot: !UserArm {{file: '{PANDA}', base: panda_link0, flange: panda_link8}}\n")
    assert main(["model-info", "--robot", str(path)]) == 0
    out = capsys.readouterr().out
    for text in (
        "panda_joint7: [-2.8973, +2.8973]  v<=2.61  tau<=   12.0 (URDF <limit effort>)",
        "rotor inertia: none in the model",
        "locked joints (welded at their default position): panda_finger_joint1, panda_finger_joint2",
        "rotor inertia: all joints",
        "no mass or inertia in the model: panda_link8",
        "frame tool_tip   in the flange panda_link8: p = [0.      0.      0.06375] m",
    ):
        assert text in out, text


def test_model_info_bad_robot_file(tmp_path, capsys, share):
    """A bad name in a robot file is one error line naming the file and the field, exit status 1."""
    path = tmp_path / "panda.yaml"
    path.write_text(f"robot: !UserArm {{file: '{PANDA}', base: panda_link0, flange: nowhere}}\n")
    assert main(["model-info", "--robot", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("drake-hfp: error: ") and "Traceback" not in err
    assert f"{path}: robot.flange: no body or frame 'nowhere'" in err


def test_arm_info_names_the_sdf_arms_rotor_inertia(puma_as_user_arm):
    """arm_info of an arm whose model gives everything says nothing is missing."""
    text = arm_info(puma_as_user_arm)
    assert "not in the model: nothing" in text and "Jm*G^2 = 0.0002 x 107.8^2" in text


# ----------------------------------------------------------------------------
# A small URDF written here: relative mesh paths, collisions, <mimic>, a continuous joint.


def _link(name: str, mesh: str = "") -> str:
    visual = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>' if mesh else ""
    return (
        f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" '
        f'ixz="0" iyz="0"/></inertial>{visual}\n<collision>\n<geometry><box size="0.1 0.1 0.1"/></geometry>\n'
        f"</collision></link>\n"
    )


def _joint(name: str, kind: str, parent: str, child: str, extra: str = "", axis: str = "0 1 0") -> str:
    limit = '<limit lower="-1" upper="1" velocity="2" effort="5"/>' if kind != "continuous" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.3" rpy="0 0.2 0"/><axis xyz="{axis}"/>{limit}{extra}</joint>\n'
    )


CHAIN = ("a", "b", "c", "d", "e", "f")  # the small arm's links beyond its base, j1 ... j6


def write_small_urdf(
    folder: pathlib.Path, *, mimic_on_chain: bool = False, continuous: bool = False, links: int = 6
) -> pathlib.Path:
    """A small arm of its own: base, ``links`` revolute joints j1 ... (axes alternating y and z), a
    prismatic finger off the chain; link a carries a relative mesh; j2 continuous or <mimic> j1 on request."""
    (folder / "meshes").mkdir(exist_ok=True)
    (folder / "meshes" / "wedge.obj").write_bytes((DIAGRAMS_DIR.parent / "models/surfaces/wedge.obj").read_bytes())
    (folder / "urdf").mkdir(exist_ok=True)
    names = CHAIN[:links]
    text = '<?xml version="1.0"?>\n<robot name="small">\n' + _link("base")
    text += "".join(_link(name, "../meshes/wedge.obj" if name == "a" else "") for name in names) + _link("finger")
    for k, (parent, child) in enumerate(zip(("base", *names), names), start=1):
        kind = "continuous" if continuous and k == 2 else "revolute"
        extra = '<mimic joint="j1"/>' if mimic_on_chain and k == 2 else ""
        text += _joint(f"j{k}", kind, parent, child, extra, axis="0 1 0" if k % 2 else "0 0 1")
    text += _joint("slide", "prismatic", names[-1], "finger") + "</robot>\n"
    path = folder / "urdf" / "small.urdf"
    path.write_text(text)
    return path


def test_small_urdf_relative_mesh_collisions_and_locked_joints(tmp_path):
    """A relative mesh path loads, the collisions go, the six joints are the arm, the slide is locked."""
    path = write_small_urdf(tmp_path)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    arm = add_user_arm(plant, UserArm(file=str(path), base="base", flange="f"))
    plant.Finalize()
    assert [j.name() for j in arm.joints] == [f"j{k}" for k in range(1, 7)] and arm.locked == ("slide",)
    assert plant.num_collision_geometries() == 1
    assert scene_graph.model_inspector().NumGeometriesWithRole(Role.kIllustration) >= 2  # the mesh and the tool
    j1 = arm.joint_data[0]
    assert (j1.lower, j1.upper, j1.velocity, j1.effort) == (-1.0, 1.0, 2.0, 5.0)
    context = plant.CreateDefaultContext()
    q = {f"j{k}": v for k, v in enumerate((0.4, -0.7, 0.2, 0.9, -0.3, 0.5), start=1)}
    plant.SetPositions(context, list(q.values()))
    X = plant.CalcRelativeTransform(context, arm.base, arm.tool_tip).GetAsMatrix4()
    np.testing.assert_allclose(X, tool_tip_from_flange(urdf_fk(path, "base", "f", q)), atol=1e-14)


def test_a_continuous_joint_on_the_chain_is_refused(tmp_path):
    """A continuous arm joint (no position limits) is one robot.flange error naming it."""
    path = write_small_urdf(tmp_path, continuous=True)
    with pytest.raises(ModelError, match="robot.flange: the arm joint 'j2' has no position limits"):
        add_user_arm(MultibodyPlant(0.0), UserArm(file=str(path), base="base", flange="f"))


def test_fewer_than_six_joints_are_refused(tmp_path):
    """An arm of 5 joints is one robot.flange error: the tool's pose needs 6."""
    path = write_small_urdf(tmp_path, links=5)
    with pytest.raises(ModelError, match="robot.flange: the chain from 'base' to 'e' has 5 joints"):
        add_user_arm(MultibodyPlant(0.0), UserArm(file=str(path), base="base", flange="e"))


def test_mimic_on_the_chain_is_refused(tmp_path):
    """An arm joint coupled by <mimic> is one robot.flange error (the arm's joints must be independent)."""
    path = write_small_urdf(tmp_path, mimic_on_chain=True)
    with pytest.raises(ModelError, match="robot.flange: the arm joint 'j2' is coupled by <mimic> to 'j1'"):
        add_user_arm(MultibodyPlant(0.0), UserArm(file=str(path), base="base", flange="f"))
