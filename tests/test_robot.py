"""robot.py: named frames, task-frame FK and IK, the CLI's model-info."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_hfp.cli import main
from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant, pose_to_y, y_to_pose

# Thesis start poses (x, y, z, O, A, T) in the task frame: §5.3 (task and tool
# hybrid tables), §5.4 parabola, §5.5 sphere.
THESIS_STARTS = {
    "table_task_hybrid": (0.4, 0.5, 0.2, 0.0, 0.0, 0.0),
    "table_tool_hybrid": (0.4, 0.5, 0.2, -1.6, 0.1, -0.1),
    "parabola": (0.0, 0.2, 0.0, -np.pi / 2, 0.0, 0.0),
    "sphere": (0.0, 0.4, -0.3, -np.pi / 2, -0.321751, 0.901832),
}


def circle_point(t, R=0.25, w=np.pi / 8):
    """§5.2: the desired circle and sinusoidal orientation at time t."""
    s = -0.5 * np.sin(w * t) + 0.5
    return (0.707 * R * np.cos(w * t) + 0.4, R * np.sin(w * t) + 0.3, 0.707 * R * np.cos(w * t) + 0.1, s, s, s)


CIRCLE = {f"circle_t{t:04.1f}": circle_point(t) for t in np.arange(0.0, 16.0, 1.0)}


@pytest.fixture(scope="module")
def kin():
    return RobotKinematics(make_robot_plant())


def assert_round_trip(kin, y, q):
    """FK(q) reproduces y to 1e-8 (position m, rotation matrix entries)."""
    X = kin.X_TC(q)
    X_des = y_to_pose(y)
    assert np.abs(X.translation() - X_des.translation()).max() < 1e-8
    assert np.abs(X.rotation().matrix() - X_des.rotation().matrix()).max() < 1e-8


@pytest.mark.parametrize("name", ["table_task_hybrid", "table_tool_hybrid", "sphere"])
def test_ik_round_trip_within_limits(kin, name):
    """Thesis start poses that this model reaches within its joint limits: FK(IK(y)) = y."""
    q = kin.ik(THESIS_STARTS[name])
    assert np.all(q >= kin.q_lower) and np.all(q <= kin.q_upper)
    assert_round_trip(kin, THESIS_STARTS[name], q)


@pytest.mark.parametrize("name,y", list(CIRCLE.items()) + [("parabola", THESIS_STARTS["parabola"])])
def test_ik_round_trip_or_joint_limit_error(kin, name, y):
    """Every §5.2 circle point and the §5.4 start: solved within limits, or a joint-limit error.

    With the task frame at the shoulder some of these poses need a joint beyond
    its limit (the scenarios move the task frame); the error must say so, and
    the purely kinematic solution must still round-trip.
    """
    try:
        q = kin.ik(y)
    except UnreachablePoseError as error:
        assert "joint limits" in str(error)
        q = kin.ik(y, respect_joint_limits=False)
    else:
        assert np.all(q >= kin.q_lower) and np.all(q <= kin.q_upper)
    assert_round_trip(kin, y, q)


def test_some_circle_points_are_within_limits(kin):
    """The reach problem is partial: the inner half of the circle fits the limits."""
    solved = 0
    for y in CIRCLE.values():
        try:
            kin.ik(y)
            solved += 1
        except UnreachablePoseError:
            pass
    assert 0 < solved < len(CIRCLE)


def test_out_of_reach_pose_names_the_pose(kin):
    """A pose 2 m away is 'out of reach', and the message names the pose."""
    with pytest.raises(UnreachablePoseError, match="out of reach") as info:
        kin.ik((2.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert "2.0000" in str(info.value)


def test_y_pose_conversions_round_trip():
    """pose_to_y(y_to_pose(y)) = y on the principal OAT branch."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        y = np.concatenate(
            [rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 1), rng.uniform(-1.4, 1.4, 1), rng.uniform(-3, 3, 1)]
        )
        assert np.allclose(pose_to_y(y_to_pose(y)), y, atol=1e-12)


def test_task_frame_placement_moves_fk():
    """A task frame moved by X_ST changes FK by exactly X_ST^-1."""
    X_ST = RigidTransform(RollPitchYaw(0, 0, 0.3), [0.1, -0.2, 0.05])
    moved = RobotKinematics(make_robot_plant(X_ST=X_ST))
    plain = RobotKinematics(make_robot_plant())
    q = np.array([0.2, 0.9, -2.5, 0.3, -1.0, 0.4])
    expected = X_ST.inverse() @ plain.X_TC(q)
    assert np.allclose(moved.X_TC(q).GetAsMatrix4(), expected.GetAsMatrix4(), atol=1e-12)


def test_named_frames(kin):
    """tool_tip is 0.12 m beyond the wrist centre along z6; ft_sensor between flange and tip."""
    plant = kin.plant
    context = plant.CreateDefaultContext()
    for name, z in (("flange", 0.05625), ("ft_sensor", 0.06875), ("tool_tip", 0.12)):
        X = plant.CalcRelativeTransform(context, plant.GetFrameByName("link6"), plant.GetFrameByName(name))
        assert np.allclose(X.GetAsMatrix4()[:3, :3], np.eye(3), atol=1e-15)
        assert np.allclose(X.translation(), [0, 0, z], atol=1e-15)


def test_model_info_command(capsys):
    """`drake-hfp model-info` lists the joints, limits, masses and tool frames."""
    assert main(["model-info"]) == 0
    out = capsys.readouterr().out
    for word in (
        "joint1",
        "joint6",
        "tool_tip",
        "ft_sensor",
        "ft_sensor_body",
        "186.4",
        "1.92",
        "total",
        "rpy",
        "approach",
    ):
        assert word in out


def test_console_script_help():
    """The installed console script answers --help with exit status 0."""
    exe = pathlib.Path(sys.executable).with_name("drake-hfp")
    command = [str(exe)] if exe.exists() else [sys.executable, "-m", "drake_hfp.cli"]
    result = subprocess.run(command + ["--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "model-info" in result.stdout


def test_out_of_reach_is_told_in_the_task_frame_with_the_distance(kin):
    """The message gives the pose as written in T, how far it is out of reach and toward which point to move it.

    Checked against the IK itself: moving the pose toward the point named, the
    first reachable pose (bisection) is at least the distance told away, and not
    much farther.
    """
    import re

    y = np.array([1.2, 0.3, 0.25, -1.6, 0.1, -0.1])
    with pytest.raises(UnreachablePoseError) as info:
        kin.ik(y)
    message = str(info.value)
    assert "(x, y, z) = (1.2000, 0.3000, 0.2500) m" in message and "in the task frame T" in message
    assert "drake-hfp place" in message and "toward the shoulder" in message
    distance = float(re.search(r"would be ([\d.]+) m too far", message).group(1))
    toward = np.array([float(v) for v in re.search(r"at \(([-\d., ]+)\) m in T", message).group(1).split(",")])
    u = (toward - y[:3]) / np.linalg.norm(toward - y[:3])

    def reachable(s):
        try:
            kin.ik(np.concatenate([y[:3] + s * u, y[3:]]), respect_joint_limits=False)
            return True
        except UnreachablePoseError:
            return False

    lo, hi = 0.0, 1.0
    assert reachable(hi) and not reachable(lo)
    for _ in range(30):
        lo, hi = (lo, (lo + hi) / 2) if reachable((lo + hi) / 2) else ((lo + hi) / 2, hi)
    assert distance - 1e-4 <= hi <= 1.1 * distance
