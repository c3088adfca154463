"""Tests of drake_hfp.robots.puma560.kinematics: PUMA 560 FK, Jacobian, closed-form IK, branch choice."""

import math

import numpy as np
import pytest
from rotations import random_rotation, rot_x, rot_y, rot_z

from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.robots.puma560.ik import IkSolution, inverse_kinematics_all, select_solution, solve_ik
from drake_hfp.robots.puma560.kinematics import (
    DH_TABLE,
    Q_NOMINAL,
    QLIM_DEG,
    dh_transform,
    forward_kinematics,
    frame_poses,
    geometric_jacobian,
    qlim,
)

PI = math.pi

# Published values, typed in again so that a typo in the module shows up.
D1, A2, D3, A3, D4 = 0.6718, 0.4318, 0.15005, 0.0203, 0.4318
PUMA_DH = [  # (d, a, alpha)
    (D1, 0.0, PI / 2),
    (0.0, A2, 0.0),
    (D3, A3, -PI / 2),
    (D4, 0.0, PI / 2),
    (0.0, 0.0, -PI / 2),
    (0.0, 0.0, 0.0),
]
LIMITS_DEG = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
X_0T = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, D1], [0, 0, 0, 1.0]])


# --- independent helpers (do not use the module's) -------------------------


def homogeneous(R=np.eye(3), p=(0.0, 0.0, 0.0)):
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = p
    return X


def reference_fk(q, X_6C=np.eye(4)):
    """FK as the product of elementary Rz, Tz, Tx, Rx matrices."""
    X = np.eye(4)
    for theta, (d, a, alpha) in zip(q, PUMA_DH):
        X = (
            X
            @ homogeneous(rot_z(theta))
            @ homogeneous(p=(0, 0, d))
            @ homogeneous(p=(a, 0, 0))
            @ homogeneous(rot_x(alpha))
        )
    return X @ X_6C


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def angle_distance(q1, q2):
    """Norm of the joint-wise difference modulo 2 pi."""
    return float(np.linalg.norm(np.angle(np.exp(1j * (np.asarray(q1) - np.asarray(q2))))))


def pose_error(X, Y):
    """(position error in m, rotation error in rad) between two poses."""
    R = X[:3, :3].T @ Y[:3, :3]
    angle = math.atan2(np.linalg.norm(vee(R - R.T)) / 2.0, (np.trace(R) - 1.0) / 2.0)
    return float(np.linalg.norm(X[:3, 3] - Y[:3, 3])), angle


def task_pose(x, y, z, o, a, t):
    """X_0C for a tool pose (x, y, z, O, A, T) in the task frame T at the shoulder."""
    R_TC = rot_z(o) @ rot_x(-a) @ rot_y(t) @ rot_x(PI)
    return X_0T @ homogeneous(R_TC, (x, y, z))


def expected_labels(q):
    """Branch labels of q from the geometry of the arm (independent definitions)."""
    X = [np.eye(4)]
    for theta, (d, a, alpha) in zip(q, PUMA_DH):
        X.append(X[-1] @ reference_fk_single(theta, d, a, alpha))
    lateral = X[1][:3, 2]  # z1, horizontal: the shoulder offset direction
    shoulder = np.array([0.0, 0.0, D1]) + D3 * lateral  # in the plane of the arm
    elbow = X[2][:3, 3] + D3 * lateral  # joint-3 axis, in the plane of the arm
    wrist = X[4][:3, 3]
    forward = np.array([math.cos(q[0]), math.sin(q[0]), 0.0])
    u_elbow, u_wrist = (elbow - shoulder) @ forward, (wrist - shoulder) @ forward
    line_height = shoulder[2] + (wrist[2] - shoulder[2]) * u_elbow / u_wrist
    return (
        "right" if u_wrist > 0 else "left",
        "up" if elbow[2] > line_height else "down",
        "noflip" if math.sin(q[4]) <= 0 else "flip",
    )


def reference_fk_single(theta, d, a, alpha):
    return homogeneous(rot_z(theta)) @ homogeneous(p=(a * 1.0, 0, d)) @ homogeneous(rot_x(alpha))


def is_generic(q, margin=0.05):
    """False near the wrist, elbow or shoulder singularities."""
    elbow = math.sin(q[2] + math.atan2(D4, A3))
    reach = A2 * math.cos(q[1]) + A3 * math.cos(q[1] + q[2]) - D4 * math.sin(q[1] + q[2])
    return abs(math.sin(q[4])) > margin and abs(elbow) > margin and abs(reach) > margin


def random_limited_q(rng, count):
    lower, upper = np.radians(np.array(LIMITS_DEG, dtype=float)).T
    out = []
    while len(out) < count:
        q = rng.uniform(lower, upper)
        if is_generic(q):
            out.append(q)
    return out


TOOL = homogeneous(p=(0.0, 0.0, 0.12))


# --- tables --------------------------------------------------------------------


def test_tables_match_published_values():
    """DH_TABLE, QLIM_DEG and qlim() hold the published PUMA 560 numbers."""
    np.testing.assert_array_equal(DH_TABLE, np.array(PUMA_DH))
    np.testing.assert_array_equal(QLIM_DEG, np.array(LIMITS_DEG, dtype=float))
    np.testing.assert_allclose(qlim(), np.radians(np.array(LIMITS_DEG, dtype=float)), atol=1e-15)
    assert qlim().shape == (6, 2)


# --- forward kinematics ----------------------------------------------------


def test_dh_transform_matches_elementary_product():
    """dh_transform equals Rz(theta) Tz(d) Tx(a) Rx(alpha) built from elementary matrices."""
    rng = np.random.default_rng(1)
    for theta, d, a, alpha in rng.uniform(-3, 3, size=(20, 4)):
        np.testing.assert_allclose(
            dh_transform(theta, d, a, alpha), reference_fk_single(theta, d, a, alpha), atol=1e-15
        )


@pytest.mark.parametrize("with_tool", [False, True])
def test_forward_kinematics_matches_independent_dh_product(with_tool):
    """forward_kinematics equals an independently written DH product for 25 random q."""
    rng = np.random.default_rng(2)
    X_6C = homogeneous(random_rotation(rng), rng.normal(size=3) * 0.2) if with_tool else None
    for q in rng.uniform(-PI, PI, size=(25, 6)):
        expected = reference_fk(q, np.eye(4) if X_6C is None else X_6C)
        np.testing.assert_allclose(forward_kinematics(q, X_6C), expected, rtol=0, atol=1e-12)


def test_frame_poses_are_the_partial_products():
    """frame_poses returns X_00 = I, ..., X_06 = forward_kinematics(q)."""
    q = np.array([0.3, -0.2, 0.5, 1.0, -0.7, 2.0])
    poses = frame_poses(q)
    assert len(poses) == 7
    np.testing.assert_array_equal(poses[0], np.eye(4))
    for i in range(1, 7):
        np.testing.assert_allclose(poses[i], _partial(q, i), atol=1e-12)
    np.testing.assert_allclose(poses[-1], forward_kinematics(q), atol=0)


def _partial(q, i):
    X = np.eye(4)
    for theta, (d, a, alpha) in zip(q[:i], PUMA_DH[:i]):
        X = X @ reference_fk_single(theta, d, a, alpha)
    return X


def test_zero_configuration():
    """At q = 0 the wrist centre is at (a2 + a3, -d3, d1 + d4) and R_06 = I."""
    X = forward_kinematics(np.zeros(6))
    # Upper arm along +x (a2), elbow offset a3 along +x, forearm up (d4),
    # shoulder offset d3 along z1 = -y0, shoulder d1 above the floor.
    np.testing.assert_allclose(X[:3, 3], [A2 + A3, -D3, D1 + D4], atol=1e-12)
    np.testing.assert_allclose(X[:3, 3], [0.4521, -0.15005, 1.1036], atol=1e-12)
    np.testing.assert_allclose(X[:3, :3], np.eye(3), atol=1e-12)


def test_ready_configuration_points_straight_up():
    """At q = (0, pi/2, -pi/2, 0, 0, 0) the arm is vertical: wrist at (a3, -d3, d1 + a2 + d4)."""
    X = forward_kinematics([0.0, PI / 2, -PI / 2, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(X[:3, 3], [A3, -D3, D1 + A2 + D4], atol=1e-12)


def test_joint_one_rotates_about_the_vertical():
    """q1 = pi/2 turns the q = 0 wrist centre to (d3, a2 + a3, d1 + d4)."""
    X = forward_kinematics([PI / 2, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(X[:3, 3], [D3, A2 + A3, D1 + D4], atol=1e-12)


# --- Jacobian ------------------------------------------------------------------


@pytest.mark.parametrize("with_tool", [False, True])
def test_geometric_jacobian_matches_finite_differences(with_tool):
    """J = (dp/dq; w) from central differences of forward_kinematics, [w]x = Rdot R^T."""
    rng = np.random.default_rng(3)
    X_6C = homogeneous(random_rotation(rng), (0.05, -0.03, 0.12)) if with_tool else None
    h = 1e-6
    for q in rng.uniform(-PI, PI, size=(10, 6)):
        J = geometric_jacobian(q, X_6C)
        assert J.shape == (6, 6)
        R = forward_kinematics(q, X_6C)[:3, :3]
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            X_plus, X_minus = forward_kinematics(q + dq, X_6C), forward_kinematics(q - dq, X_6C)
            v = (X_plus[:3, 3] - X_minus[:3, 3]) / (2 * h)
            R_dot = (X_plus[:3, :3] - X_minus[:3, :3]) / (2 * h)
            w = vee(R_dot @ R.T)
            np.testing.assert_allclose(J[:3, i], v, rtol=0, atol=1e-7)
            np.testing.assert_allclose(J[3:, i], w, rtol=0, atol=1e-7)


# --- inverse kinematics ----------------------------------------------------


@pytest.mark.parametrize("tool", ["translation", "random rotation"])
def test_ik_round_trip_random_configurations(tool):
    """For 200 generic q within limits, the 8 IK solutions reproduce the pose and include q."""
    rng = np.random.default_rng(4 if tool == "translation" else 5)
    X_6C = TOOL if tool == "translation" else homogeneous(random_rotation(rng), (0.02, -0.01, 0.12))
    for q in random_limited_q(rng, 200):
        X_0C = reference_fk(q, X_6C)
        solutions = inverse_kinematics_all(X_0C, X_6C)
        assert len(solutions) == 8
        labels = {(s.arm, s.elbow, s.wrist) for s in solutions}
        assert len(labels) == 8
        for s in solutions:
            assert s.q.shape == (6,)
            assert np.all(s.q > -PI) and np.all(s.q <= PI)
            dp, dr = pose_error(reference_fk(s.q, X_6C), X_0C)
            assert dp < 1e-10 and dr < 1e-10, (q, s)
            assert expected_labels(s.q) == (s.arm, s.elbow, s.wrist), (q, s)
        distances = [angle_distance(s.q, q) for s in solutions]
        assert min(distances) < 1e-9, (q, distances)


def test_ik_angles_are_wrapped_into_minus_pi_pi():
    """For axis-aligned q (where atan2 returns exactly +-pi) every angle lies in (-pi, pi]."""
    rng = np.random.default_rng(8)
    hit_pi = False
    for q in rng.choice([0.0, PI / 2, -PI / 2, PI], size=(150, 6)):
        X_0C = reference_fk(q, TOOL)
        for s in inverse_kinematics_all(X_0C, TOOL):
            assert np.all(s.q > -PI) and np.all(s.q <= PI), s
            hit_pi = hit_pi or bool(np.any(s.q == PI))
            dp, dr = pose_error(reference_fk(s.q, TOOL), X_0C)
            assert dp < 1e-10 and dr < 1e-10
    assert hit_pi


def test_ik_wrist_singularity_keeps_q4_hint():
    """With q5 = 0, q4 is set to q4_hint and q6 absorbs the rest; the pose is reproduced."""
    q = np.array([0.4, 0.7, -2.5, 0.9, 0.0, -0.6])
    X_0C = reference_fk(q, TOOL)
    solutions = inverse_kinematics_all(X_0C, TOOL, q4_hint=0.3)
    # Only the right/up branch has q5 = 0 (one wrist solution); the other
    # three arm/elbow branches have a bent wrist and two wrist solutions each.
    assert len(solutions) == 7
    for s in solutions:
        dp, dr = pose_error(reference_fk(s.q, TOOL), X_0C)
        assert dp < 1e-10 and dr < 1e-10
    right_up = [s for s in solutions if (s.arm, s.elbow) == ("right", "up")]
    assert len(right_up) == 1
    right_up = right_up[0]
    assert right_up.q[4] == pytest.approx(0.0, abs=1e-12)
    assert right_up.q[3] == pytest.approx(0.3, abs=1e-12)
    # q4 + q6 is what the pose fixes when q5 = 0.
    assert angle_distance([right_up.q[3] + right_up.q[5]], [q[3] + q[5]]) < 1e-9


def test_ik_near_wrist_singularity_is_accurate():
    """For 1e-12 < |q5| < 1e-3 the closed form reproduces the pose to < 1e-12 and keeps q."""
    rng = np.random.default_rng(6)
    for exponent in np.linspace(-3, -8, 30):
        q = rng.uniform(-PI, PI, size=6)
        q[4] = rng.choice([-1.0, 1.0]) * 10.0**exponent
        X_0C = reference_fk(q, TOOL)
        solutions = inverse_kinematics_all(X_0C, TOOL)
        assert len(solutions) == 8
        for s in solutions:
            dp, dr = pose_error(reference_fk(s.q, TOOL), X_0C)
            assert dp < 1e-12 and dr < 1e-12
        assert min(angle_distance(s.q, q) for s in solutions) < 1e-6


def test_newton_polish_recovers_a_perturbed_solution():
    """The Newton safety net brings a 1e-5 rad perturbation back to the pose to < 1e-13."""
    from drake_hfp.robots.puma560.ik import polish_solutions, pose_residuals

    rng = np.random.default_rng(7)
    for q in random_limited_q(rng, 20):
        X_0C = reference_fk(q, TOOL)
        q_bad = q + rng.normal(size=6) * 1e-5
        residual = pose_residuals(q_bad[np.newaxis], X_0C, TOOL)[0]
        assert np.max(np.abs(residual)) > 1e-7
        q_good = polish_solutions(q_bad, residual, X_0C, TOOL)
        dp, dr = pose_error(reference_fk(q_good, TOOL), X_0C)
        assert dp < 1e-13 and dr < 1e-13
        assert angle_distance(q_good, q) < 1e-10


def test_ik_unreachable_pose_has_no_solution():
    """A pose whose wrist centre is 2 m away returns no solution."""
    assert inverse_kinematics_all(task_pose(2, 0, 0, 0, 0, 0), TOOL) == []


# --- nominal posture -----------------------------------------------------------


def test_q_nominal_is_right_elbow_up_noflip_tool_down():
    """Q_NOMINAL is within limits, right/up/noflip, tool pointing down in front, non-singular."""
    lower, upper = np.radians(np.array(LIMITS_DEG, dtype=float)).T
    assert np.all(Q_NOMINAL > lower + 0.5) and np.all(Q_NOMINAL < upper - 0.5)
    assert expected_labels(Q_NOMINAL) == ("right", "up", "noflip")
    X_0C = reference_fk(Q_NOMINAL, TOOL)
    np.testing.assert_allclose(X_0C[:3, 2], [0, 0, -1], atol=1e-12)
    assert X_0C[0, 3] > 0.5  # in front of the robot
    assert is_generic(Q_NOMINAL, margin=0.5)
    assert np.linalg.cond(geometric_jacobian(Q_NOMINAL, TOOL)) < 20


# --- solve_ik: the thesis poses -------------------------------------------------

THESIS_POSES = [
    (0.4, 0.5, 0.2, 0.0, 0.0, 0.0),
    (0.4, 0.5, 0.2, -1.6, 0.1, -0.1),
    (0.0, 0.4, -0.3, -PI / 2, -0.321751, 0.901832),
]


@pytest.mark.parametrize("pose", THESIS_POSES)
def test_thesis_poses_solve_within_limits(pose):
    """solve_ik reaches each thesis task pose within the joint limits to < 1e-10."""
    X_0C = task_pose(*pose)
    q = solve_ik(X_0C, TOOL, Q_NOMINAL)
    lower, upper = np.radians(np.array(LIMITS_DEG, dtype=float)).T
    assert np.all(q >= lower) and np.all(q <= upper)
    dp, dr = pose_error(reference_fk(q, TOOL), X_0C)
    assert dp < 1e-10 and dr < 1e-10
    margin = np.degrees(np.minimum(q - lower, upper - q))
    print(f"pose {pose}: q = {np.round(np.degrees(q), 2)} deg, margins {np.round(margin, 1)} deg")


def test_thesis_pose_near_the_axis_is_refused_for_its_joint_limits():
    """(0, 0.2, 0, -pi/2, 0, 0) is within reach (8 exact IK solutions) but none fits the joint limits: solve_ik
    raises UnreachablePoseError naming the requested pose and the closest solution's joint beyond its limit."""
    X_0C = task_pose(0.0, 0.2, 0.0, -PI / 2, 0.0, 0.0)
    solutions = inverse_kinematics_all(X_0C, TOOL)
    assert len(solutions) == 8
    for solution in solutions:
        dp, dr = pose_error(reference_fk(solution.q, TOOL), X_0C)
        assert dp < 1e-10 and dr < 1e-10
    with pytest.raises(UnreachablePoseError, match="cannot be reached within the joint limits") as error:
        solve_ik(X_0C, TOOL, Q_NOMINAL)
    assert "the requested pose X_0C (p = (0.0000, 0.2000, 0.6718) m" in str(error.value)
    assert "q3 = -4.249 rad is below its lower limit -3.927 rad" in str(error.value)


def test_far_pose_is_out_of_reach():
    """(2, 0, 0, 0, 0, 0) raises UnreachablePoseError saying out of reach, with the numbers."""
    with pytest.raises(UnreachablePoseError, match="out of reach") as info:
        solve_ik(task_pose(2.0, 0.0, 0.0, 0.0, 0.0, 0.0), TOOL, Q_NOMINAL)
    message = str(info.value)
    assert "p = (2.0000, 0.0000, 0.6718) m" in message  # the requested pose
    assert "2.0036 m" in message and "0.8770 m" in message  # distance vs. reach
    assert isinstance(info.value, ValueError)


def test_wrist_inside_shoulder_offset_is_out_of_reach():
    """A wrist centre closer than d3 to the joint-1 axis is out of reach."""
    X_0C = homogeneous(p=(0.05, 0.0, 1.0))  # tool = frame 6
    with pytest.raises(UnreachablePoseError, match="out of reach.*joint-1 axis"):
        solve_ik(X_0C, None, Q_NOMINAL)


def test_solve_ik_round_trip_from_nominal():
    """solve_ik(forward_kinematics(Q_NOMINAL)) returns Q_NOMINAL itself (q3 shifted to -pi)."""
    q = solve_ik(reference_fk(Q_NOMINAL, TOOL), TOOL, Q_NOMINAL)
    np.testing.assert_allclose(q, Q_NOMINAL, atol=1e-9)


# --- select_solution --------------------------------------------------------


def _solution(q, labels=("right", "up", "noflip")):
    return IkSolution(np.array(q, dtype=float), *labels)


def test_select_solution_prefers_branch_nearest_nominal():
    """Among the IK branches select_solution returns the one nearest q_nominal."""
    lower, upper = qlim().T
    X_0C = task_pose(0.4, 0.5, 0.2, 0.0, 0.0, 0.0)
    solutions = inverse_kinematics_all(X_0C, TOOL)
    checked = 0
    for s in solutions:
        nominal = s.q + 0.05
        try:
            expected = select_solution([s], nominal, lower, upper)
        except UnreachablePoseError:
            continue  # this branch violates the limits
        if np.linalg.norm(expected - nominal) > 0.2:
            continue  # this branch only fits after a 2 pi shift away from its own q
        chosen = select_solution(solutions, nominal, lower, upper)
        np.testing.assert_allclose(chosen, expected, atol=1e-12)
        checked += 1
    assert checked >= 2
    # Without limits every branch is selectable; with them right/down/noflip
    # (q5 = -156 deg) is not, and the nearest one inside the limits wins.
    right_down = [s for s in solutions if s.label == "right/down/noflip"][0]
    nominal = right_down.q + 0.1
    unlimited = select_solution(solutions, nominal, -np.inf, np.inf)
    assert angle_distance(unlimited, right_down.q) < 1e-12
    chosen = select_solution(solutions, nominal, lower, upper)
    assert angle_distance(chosen, right_down.q) > 1.0
    assert np.all(chosen >= lower) and np.all(chosen <= upper)


def test_select_solution_shifts_q6_by_two_pi():
    """q6 (range +-266 deg) is shifted by 2 pi towards q_nominal when that stays in range."""
    lower, upper = qlim().T
    s = _solution([0.0, 0.8, -3.0, 0.0, -0.8, 3.0])
    assert select_solution([s], [0, 0.8, -3.0, 0, -0.8, -3.5], lower, upper)[5] == pytest.approx(3.0 - 2 * PI)
    assert select_solution([s], [0, 0.8, -3.0, 0, -0.8, 3.5], lower, upper)[5] == pytest.approx(3.0)
    s = _solution([0.0, 0.8, -3.0, 0.0, -0.8, -3.0])
    assert select_solution([s], [0, 0.8, -3.0, 0, -0.8, 4.0], lower, upper)[5] == pytest.approx(-3.0 + 2 * PI)


def test_select_solution_shifts_q2_and_q3_into_their_ranges():
    """q2 = -3.0 becomes 3.283 (range [-45, 225] deg) and q3 = 3.0 becomes -3.283."""
    lower, upper = qlim().T
    s = _solution([0.0, -3.0, 3.0, 0.0, -0.8, 0.0])
    q = select_solution([s], np.zeros(6), lower, upper)
    np.testing.assert_allclose(q, [0.0, -3.0 + 2 * PI, 3.0 - 2 * PI, 0.0, -0.8, 0.0])


def test_select_solution_reports_violated_joints():
    """With no candidate inside the limits the message lists the violated joint and amount."""
    lower, upper = qlim().T
    s = _solution([0.0, 3.97, -2.0, 0.0, -0.8, 0.0])
    with pytest.raises(UnreachablePoseError, match="joint limit") as info:
        select_solution([s], Q_NOMINAL, lower, upper)
    message = str(info.value)
    assert "q2 = 3.970 rad exceeds its upper limit 3.927 rad by 0.043 rad" in message
    assert "q1" not in message and "q3" not in message


def test_ik_solution_rejects_unknown_labels():
    """IkSolution accepts only the documented branch labels and freezes q."""
    s = _solution(np.zeros(6))
    with pytest.raises(ValueError):
        s.q[0] = 1.0
    with pytest.raises(ValueError):
        IkSolution(np.zeros(6), "lefty", "up", "noflip")


def test_select_solution_without_solutions_is_out_of_reach():
    """An empty solution list raises UnreachablePoseError saying out of reach."""
    lower, upper = qlim().T
    with pytest.raises(UnreachablePoseError, match="out of reach"):
        select_solution([], Q_NOMINAL, lower, upper)
