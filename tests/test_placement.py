"""Task-frame placement: the batched IK, the IK walk and its margin, the search, the aligned orientations."""

import math

import numpy as np
import pytest
from rotations import random_rotation

from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.planning.search import (
    PoseChain,
    X_0T_of,
    aligned_rotations,
    reach_along,
    reach_warning,
    search_task_frame,
)
from drake_hfp.robots.puma560 import ik as puma_ik
from drake_hfp.robots.puma560 import kinematics as pk

X_6C = np.eye(4)
X_6C[2, 3] = 0.12
LOWER, UPPER = pk.qlim().T


def _wrapped(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def test_batch_ik_gives_the_scalar_solutions_in_the_same_order():
    """For random configurations: the 8 branches of inverse_kinematics_all, and the configuration among them."""
    rng = np.random.default_rng(3)
    Q = rng.uniform(-np.pi, np.pi, (300, 6))
    X = np.array([pk.forward_kinematics(q, X_6C) for q in Q])
    batch = puma_ik.inverse_kinematics_batch(X.reshape(10, 30, 4, 4), X_6C).reshape(300, 8, 6)
    for k in range(len(Q)):
        scalar = np.array([s.q for s in puma_ik.inverse_kinematics_all(X[k], X_6C)])
        assert np.max(np.abs(_wrapped(batch[k] - scalar))) < 1e-9
        assert np.min(np.max(np.abs(_wrapped(batch[k] - Q[k])), axis=1)) < 1e-9


def test_batch_ik_marks_poses_out_of_reach_with_nan():
    X = np.eye(4)
    X[:3, 3] = [2.0, 0.0, 0.7]  # 2 m from the shoulder: beyond the arm's reach
    assert np.all(np.isnan(puma_ik.inverse_kinematics_batch(X, X_6C)))


def test_select_batch_matches_select_solution():
    """The vectorised choice is the scalar one, bit for bit, with and without limits."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        solutions = puma_ik.inverse_kinematics_all(pk.forward_kinematics(q, X_6C), X_6C)
        Q = np.array([s.q for s in solutions])
        nominal = rng.uniform(-3, 3, 6)
        for limits in ((LOWER, UPPER), (np.full(6, -np.inf), np.full(6, np.inf))):
            chosen, index = puma_ik.select_batch(Q, nominal, *limits)
            try:
                expected = puma_ik.select_solution(solutions, nominal, *limits)
            except UnreachablePoseError:
                assert index == -1 and np.all(np.isnan(chosen))
                continue
            assert np.array_equal(chosen, expected)


def _chain_from_joint_path(Q: np.ndarray, X_0T: np.ndarray) -> PoseChain:
    """Poses in T of a joint path (FK), so the walk's answer is known."""
    X_T0 = np.linalg.inv(X_0T)
    X = np.array([X_T0 @ pk.forward_kinematics(q, X_6C) for q in Q])
    return PoseChain("path", np.arange(len(Q)) * 0.1, X, np.full(len(Q), "free", dtype=object))


def _wrist_sweep(q5_end: float) -> np.ndarray:
    """Q_NOMINAL with q5 moved from -45° to q5_end and q1 turning 40°, in 21 steps."""
    s = np.linspace(0, 1, 21)[:, None]
    return pk.Q_NOMINAL + s * np.array([math.radians(40), 0, 0, 0, q5_end - pk.Q_NOMINAL[4], 0])


def test_walk_follows_the_branch_and_gives_the_margin():
    """The walk recovers the joint path; margin, tightest joint and time are those of the path itself."""
    X_0T = X_0T_of((0.05, -0.1, 0.02), 0.3)
    Q = _wrist_sweep(math.radians(-96.0))
    report = reach_along([_chain_from_joint_path(Q, X_0T)], X_0T, X_6C, LOWER, UPPER, band=math.radians(5))
    distance = np.minimum(Q - LOWER, UPPER - Q)
    assert report.margin == pytest.approx(distance.min(), abs=1e-9)
    assert (report.joint, report.t) == (5, pytest.approx(2.0))
    assert report.q == pytest.approx(math.radians(-96.0), abs=1e-9) and report.limit == LOWER[4]
    first = np.flatnonzero(distance.min(axis=1) < math.radians(5))[0]
    assert (report.first_t, report.first_joint) == (pytest.approx(first * 0.1), 5)


def test_walk_does_not_jump_branches_at_a_limit():
    """Past q5's limit the walk stays on its branch (negative margin) instead of taking the flipped wrist."""
    X_0T = X_0T_of((0.0, 0.0, 0.0), 0.0)
    report = reach_along(
        [_chain_from_joint_path(_wrist_sweep(math.radians(-106.0)), X_0T)],
        X_0T,
        X_6C,
        LOWER,
        UPPER,
        band=math.radians(1),
    )
    assert report.margin == pytest.approx(math.radians(-6.0), abs=1e-9)
    warning = reach_warning(report, math.radians(1))
    assert warning.startswith(
        "reach: on the start's IK branch the predicted poses bring joint 5 within 1° of its limit at t = "
    )
    assert "6.0° beyond its limit -100.0°" in warning


def test_walk_reports_a_pose_out_of_reach():
    X_0T = X_0T_of((0.0, 0.0, 0.0), 0.0)
    chain = _chain_from_joint_path(_wrist_sweep(math.radians(-60.0)), X_0T)
    chain.X_TC[7, :3, 3] = [2.0, 0.0, 0.0]
    report = reach_along([chain], X_0T, X_6C, LOWER, UPPER)
    assert report.margin == -math.inf and report.t == pytest.approx(0.7)
    assert "out of reach" in report.message and "out of reach" in reach_warning(report, 0.0)


def test_search_margin_is_the_walks_margin_at_the_placement_found():
    """The yaw shortcut (walks at yaw 0, q1 shifted) gives the margin reach_along finds at that placement."""
    X_0T = X_0T_of((0.0, 0.0, 0.0), 0.0)
    chain = _chain_from_joint_path(_wrist_sweep(math.radians(-98.0)), X_0T)
    best = search_task_frame([chain], X_6C, LOWER, UPPER, steps=5, refinements=1)
    at_best = reach_along([chain], X_0T_of(best.offset, best.yaw), X_6C, LOWER, UPPER)
    assert best.margin == pytest.approx(at_best.margin, abs=1e-9)
    start_margin = reach_along([chain], X_0T, X_6C, LOWER, UPPER).margin
    assert start_margin == pytest.approx(math.radians(2.0), abs=1e-9)
    assert best.margin > start_margin + 0.2  # the search moves the frame to ease the wrist


def test_search_beats_every_grid_placement_it_scanned():
    """No placement on a random sample of the coarse grid has a larger margin than the one returned."""
    X_0T = X_0T_of((0.0, 0.0, 0.0), 0.0)
    chain = _chain_from_joint_path(_wrist_sweep(math.radians(-70.0)), X_0T)
    best = search_task_frame([chain], X_6C, LOWER, UPPER, steps=5, refinements=0, yaw_step=math.radians(10))
    rng = np.random.default_rng(2)
    for _ in range(20):
        offset = rng.choice(np.linspace(-0.3, 0.3, 5), 2).tolist() + [rng.choice(np.linspace(-0.2, 0.2, 3))]
        yaw = rng.choice(np.arange(-np.pi, np.pi, math.radians(10)))
        try:
            margin = reach_along([chain], X_0T_of(offset, yaw), X_6C, LOWER, UPPER).margin
        except UnreachablePoseError:
            continue
        assert margin <= best.margin + 1e-9


@pytest.mark.parametrize("d_C", [(0.0, 0.0, 1.0), (math.sin(0.3), 0.0, math.cos(0.3))])
def test_aligned_rotation_takes_the_force_axis_onto_the_target_by_the_smallest_turn(d_C):
    rng = np.random.default_rng(7)
    R = np.array([random_rotation(rng) for _ in range(50)])
    a = rng.normal(size=(50, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    a[0] = -R[0] @ d_C  # the half turn
    a[1] = R[1] @ d_C  # no turn
    out = aligned_rotations(R, a, d_C)
    assert np.allclose(out @ d_C, a, atol=1e-12)
    assert np.allclose(out @ np.swapaxes(out, 1, 2), np.eye(3), atol=1e-12)
    turn = np.degrees(np.arccos(np.clip((np.trace(out @ np.swapaxes(R, 1, 2), axis1=1, axis2=2) - 1) / 2, -1, 1)))
    between = np.degrees(np.arccos(np.clip(np.einsum("nij,j,ni->n", R, np.asarray(d_C), a), -1, 1)))
    assert np.allclose(turn, between, atol=1e-6)  # the turn is the angle between the axis and the target
    assert np.allclose(out[1], R[1])
