"""The predicted poses of a run: the desired path, and in contact the ball on the surface with the tool on its normal."""

import math

import numpy as np
import pytest

from drake_hfp.control.surface_config import SurfaceFollowingConfig
from drake_hfp.control.tool_options import ForceAxisConfig
from drake_hfp.math.oat import R_from_oat
from drake_hfp.planning.predicted_path import crossing_along, predict_poses, sample_times
from drake_hfp.surfaces.descriptions import Box, HollowSphere, Plane
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.systems.controllers.task_ct import TaskComputedTorqueConfig
from drake_hfp.systems.controllers.task_hybrid import TaskHybridConfig
from drake_hfp.systems.controllers.tool_hybrid import ToolHybridConfig
from drake_hfp.trajectories.segments import Hold, Line
from drake_hfp.trajectories.trajectory import TaskTrajectory

R_BALL = 0.01
TILT = math.radians(20.0)
# a plane through (0.5, 0.4, 0.18) tilted 20° about task y
PLANE = Plane(point=[0.5, 0.4, 0.18], normal=[math.sin(TILT), 0.0, math.cos(TILT)])
N_PLANE = np.array([math.sin(TILT), 0.0, math.cos(TILT)])


def test_crossing_along_a_ray_meets_the_offset_plane_where_geometry_says():
    """Ray p + s·d against n·(x − x0) = r: s = (r − n·(p − x0)) / (n·d), from either side, NaN past max_distance."""
    geometry = make_surface_geometry(PLANE)
    p = np.array([[0.5, 0.4, 0.25], [0.6, 0.3, 0.10], [0.4, 0.4, 0.19]])
    for direction in (np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])):
        s = crossing_along(geometry, p, direction, R_BALL, 0.3)
        expected = (R_BALL - (p - PLANE.point) @ N_PLANE) / (N_PLANE @ direction)
        expected[expected < 0] = np.nan  # behind the ray
        assert np.allclose(s, expected, atol=1e-6, equal_nan=True)
    assert np.isnan(crossing_along(geometry, p[:1], np.array([0.0, 0.0, -1.0]), R_BALL, 0.05)).all()


def test_crossing_inside_a_hollow_sphere_reaches_the_inner_face():
    """From inside the §5.5 sphere straight down: |p + s·d| = R − r."""
    geometry = make_surface_geometry(HollowSphere(center=[0.0, 0.0, 0.0], radius=0.5, thickness=0.05))
    p = np.array([[0.2, 0.325, -0.233]])
    s = crossing_along(geometry, p, np.array([0.0, 0.0, -1.0]), R_BALL, 0.3)
    z = -math.sqrt((0.5 - R_BALL) ** 2 - 0.2**2 - 0.325**2)
    assert s[0] == pytest.approx(-0.233 - z, abs=1e-6)


def _slide(start, over, *, duration_each=1.0):
    """A path: hold, down to the surface, slide across."""
    y0 = np.asarray(start, dtype=float)
    down = y0.copy()
    down[2] -= 0.06
    across = down.copy()
    across[:2] = over
    return TaskTrajectory(
        y0,
        [
            Hold(duration=0.2),
            Line(target=list(down), duration=duration_each),
            Line(target=list(across), duration=duration_each),
        ],
    )


def test_free_motion_controllers_keep_the_desired_path():
    trajectory = _slide([0.5, 0.4, 0.25, -1.6, 0.1, -0.1], [0.7, 0.4])
    (chain,) = predict_poses(
        trajectory, TaskComputedTorqueConfig(), [make_surface_geometry(PLANE)], R_BALL, duration=5.0, step=0.1
    )
    assert chain.name == "path" and set(chain.kinds) == {"free"}
    assert np.allclose(chain.times, sample_times(2.2, 5.0, 0.1))
    for t, X in zip(chain.times, chain.X_TC):
        y = trajectory.eval(t)[0]
        assert np.allclose(X[:3, 3], y[:3]) and np.allclose(X[:3, :3], R_from_oat(y[3:]))


@pytest.mark.parametrize("axis", [None, [math.sin(0.26), 0.0, math.cos(0.26)]])
def test_tool_hybrid_on_a_tilted_plane(axis):
    """The thesis's law (surface following off): until the first touch the path; then the ball on the plane
    along task z and by the closest point, the force axis d on the inward normal, the roll kept."""
    thesis_law = SurfaceFollowingConfig(enabled=False)
    controller = (
        ToolHybridConfig(surface_following=thesis_law)
        if axis is None
        else ToolHybridConfig(force_axis=ForceAxisConfig(direction=axis), surface_following=thesis_law)
    )
    d_C = np.array([0.0, 0.0, 1.0]) if axis is None else np.asarray(axis)
    trajectory = _slide([0.5, 0.4, 0.25, -1.6, 0.1, -0.1], [0.65, 0.45])
    geometry = make_surface_geometry(PLANE)
    along, closest = predict_poses(trajectory, controller, [geometry], R_BALL, duration=5.0, step=0.05)
    assert (along.name, closest.name) == ("along task z", "closest point")
    y = np.array([trajectory.eval(t)[0] for t in along.times])
    gap = (y[:, :3] - PLANE.point) @ N_PLANE - R_BALL
    touched = np.flatnonzero(gap <= 0)[0]
    assert set(along.kinds[:touched]) == {"free"} and set(along.kinds[touched:]) == {"contact"}
    for k in range(touched, len(y)):
        p, R_des = y[k, :3], R_from_oat(y[k, 3:])
        for chain, centre in ((along, p - np.array([0, 0, gap[k] / N_PLANE[2]])), (closest, p - gap[k] * N_PLANE)):
            X = chain.X_TC[k]
            assert np.allclose(X[:3, 3], centre, atol=1e-6)
            assert np.allclose(X[:3, :3] @ d_C, -N_PLANE, atol=1e-9)
            turn = np.arccos(np.clip((np.trace(X[:3, :3] @ R_des.T) - 1) / 2, -1, 1))
            assert turn == pytest.approx(np.arccos(np.clip(-(R_des @ d_C) @ N_PLANE, -1, 1)), abs=1e-7)


def test_surface_following_has_the_projection_along_the_approach_axis_only():
    """With surface following (the default) the controller traces the path's projection along task z: one
    contact chain, the same as the thesis law's along-axis chain."""
    trajectory = _slide([0.5, 0.4, 0.25, -1.6, 0.1, -0.1], [0.65, 0.45])
    geometry = make_surface_geometry(PLANE)
    (following,) = predict_poses(trajectory, ToolHybridConfig(), [geometry], R_BALL, duration=5.0, step=0.05)
    thesis = predict_poses(
        trajectory,
        ToolHybridConfig(surface_following=SurfaceFollowingConfig(enabled=False)),
        [geometry],
        R_BALL,
        duration=5.0,
        step=0.05,
    )
    assert following.name == "along task z"
    np.testing.assert_array_equal(following.X_TC, thesis[0].X_TC)


def test_along_the_axis_keeps_the_ball_on_the_side_it_came_from():
    """A path 2 cm inside a slab, 5 mm from its side wall: the ball rests on the top (where it came down),
    not on the wall or the bottom that are nearer the path point."""
    slab = Box(size=[0.2, 0.2, 0.1], pose=[0.5, 0.4, 0.135, 0.0, 0.0, 0.0])  # top at 0.185, wall at x = 0.6
    trajectory = _slide([0.595, 0.4, 0.22, -1.6, 0.1, -0.1], [0.595, 0.45])  # down to z = 0.16
    (along,) = predict_poses(
        trajectory, ToolHybridConfig(), [make_surface_geometry(slab)], R_BALL, duration=5.0, step=0.05
    )
    contact = along.kinds == "contact"
    assert contact.any()
    np.testing.assert_allclose(along.X_TC[contact][:, 2, 3], 0.185 + R_BALL, atol=1e-6)  # on the top
    np.testing.assert_allclose(
        along.X_TC[contact][:, :3, 2], np.tile([0.0, 0.0, -1.0], (contact.sum(), 1)), atol=1e-9
    )  # tool z into the top


def test_task_hybrid_keeps_the_desired_orientation_and_leaves_the_table_free():
    """Task-space hybrid on a table: centre r above the top under the path, the tool as the path says;
    past the table's edge the free pose."""
    table = Box(size=[0.4, 0.4, 0.1], pose=[0.5, 0.4, 0.135, 0.0, 0.0, 0.0])  # top at 0.185, x up to 0.7
    trajectory = _slide([0.5, 0.4, 0.2, 0.0, 0.0, 0.0], [0.9, 0.4], duration_each=2.0)
    (chain,) = predict_poses(
        trajectory,
        TaskHybridConfig(selection=[0.0, 0.0, 1.0], push_direction=[0, 0, -1.0]),
        [make_surface_geometry(table)],
        R_BALL,
        duration=10.0,
        step=0.05,
        max_gap=0.1,
    )
    for t, X, kind in zip(chain.times, chain.X_TC, chain.kinds):
        y = trajectory.eval(t)[0]
        assert np.allclose(X[:3, :3], R_from_oat(y[3:]))
        if 0.2 < abs(y[0] - 0.5) < 0.2 + R_BALL:
            continue  # the ball over the edge: on the rounded rim
        on_table = abs(y[0] - 0.5) <= 0.2 and y[2] <= 0.185 + R_BALL
        assert (kind == "contact") == (on_table and t > 0.2), t
        expected = [y[0], y[1], 0.185 + R_BALL] if kind == "contact" else y[:3]
        assert np.allclose(X[:3, 3], expected, atol=1e-6), t


def test_sampling_stops_at_the_run_or_the_path_end():
    assert sample_times(2.0, 5.0, 0.5).tolist() == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert sample_times(2.0, 1.2, 0.5).tolist() == [0.0, 0.5, 1.0, 1.2]
