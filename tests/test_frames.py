"""Tests of drake_hfp.math.frames: Γ, Λ, Λ̇, task -> tool rate conversion, pose error."""

import math

import numpy as np
import pytest
from rotations import random_rotation

from drake_hfp.math.frames import (
    Gamma,
    Lambda,
    Lambda_dot,
    pose_error_in_tool_frame,
    rotation_vector_from_R,
    skew,
    tool_accel_from_task_rates,
    tool_rates_from_task_rates,
)
from drake_hfp.math.oat import Phi, R_from_oat

PI = math.pi
H = 1e-5  # central-difference step, s


# --- independent helpers -------------------------------------------------------


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def rodrigues(r):
    """exp([r]x), written out here independently of the module."""
    theta = float(np.linalg.norm(r))
    if theta == 0.0:
        return np.eye(3)
    k = r / theta
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * (K @ K)


def blockdiag(A, B):
    M = np.zeros((6, 6))
    M[:3, :3] = A
    M[3:, 3:] = B
    return M


class SineTrajectory:
    """y(t) = c + sum_k amp_k sin(w_k t + phase_k), per component, with exact derivatives."""

    def __init__(self, rng, n_terms=3):
        self.c = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(-PI, PI, 3)])
        self.c[4] = rng.uniform(-0.5, 0.5)  # A stays within |A| < 0.5 + 0.6 < 1.2
        self.amp = rng.uniform(-0.2, 0.2, size=(n_terms, 6))
        self.w = rng.uniform(0.3, 3.0, size=(n_terms, 6))
        self.phase = rng.uniform(-PI, PI, size=(n_terms, 6))

    def y(self, t):
        return self.c + (self.amp * np.sin(self.w * t + self.phase)).sum(axis=0)

    def ydot(self, t):
        return (self.amp * self.w * np.cos(self.w * t + self.phase)).sum(axis=0)

    def yddot(self, t):
        return (-self.amp * self.w**2 * np.sin(self.w * t + self.phase)).sum(axis=0)


def R_of(traj, t):
    return R_from_oat(traj.y(t)[3:])


def omega_fd(R_fun, t):
    """Angular velocity in T of R_fun(t), from central differences: [w]x = R_dot R^T."""
    R_dot = (R_fun(t + H) - R_fun(t - H)) / (2 * H)
    return vee(R_dot @ R_fun(t).T)


@pytest.fixture
def rng():
    return np.random.default_rng(7)


SAMPLE_TIMES = np.linspace(0.0, 6.0, 13)


# --- Λ ẏ is the tool-frame twist ----------------------------------------------------


def test_Lambda_ydot_is_tool_frame_twist_from_finite_differences(rng):
    """Λ(t)ẏ(t) equals (Rᵀ dp/dt, Rᵀ ω) computed from finite differences of the pose (< 1e-7)."""
    for _ in range(5):
        traj = SineTrajectory(rng)
        for t in SAMPLE_TIMES:
            y, yd = traj.y(t), traj.ydot(t)
            assert abs(y[4]) < 1.2
            R = R_of(traj, t)
            p_dot = (traj.y(t + H)[:3] - traj.y(t - H)[:3]) / (2 * H)
            w = omega_fd(lambda s: R_of(traj, s), t)
            expected = np.concatenate([R.T @ p_dot, R.T @ w])
            assert np.abs(Lambda(R, y[3:]) @ yd - expected).max() < 1e-7
            assert np.abs(tool_rates_from_task_rates(R, y[3:], yd) - expected).max() < 1e-7


def test_tool_acceleration_own_frame_matches_finite_differences(rng):
    """With E = the pose's own frame, Λ̇ẏ + Λÿ is the time derivative of Λ(t)ẏ(t) (< 1e-6)."""
    for _ in range(5):
        traj = SineTrajectory(rng)

        def h_dot(s):
            return Lambda(R_of(traj, s), traj.y(s)[3:]) @ traj.ydot(s)

        for t in SAMPLE_TIMES:
            y, yd, ydd = traj.y(t), traj.ydot(t), traj.yddot(t)
            R = R_of(traj, t)
            w = Phi(y[3:]) @ yd[3:]
            fd = (h_dot(t + H) - h_dot(t - H)) / (2 * H)
            exact = Lambda_dot(R, w, y[3:], yd[3:]) @ yd + Lambda(R, y[3:]) @ ydd
            assert np.abs(exact - fd).max() < 1e-6
            fast = tool_accel_from_task_rates(R, w, y[3:], yd, ydd)
            assert np.abs(fast - exact).max() < 1e-12


def test_tool_acceleration_in_a_different_rotating_frame(rng):
    """With E rotating at its own rate (the controller's case), Λ̇ẏ + Λÿ = d/dt(Λẏ) (< 1e-6)."""
    for _ in range(5):
        traj = SineTrajectory(rng)
        other = SineTrajectory(rng)
        offset = random_rotation(rng)

        def R_TE(s):
            return R_from_oat(other.y(s)[3:]) @ offset

        def h_dot(s):
            return Lambda(R_TE(s), traj.y(s)[3:]) @ traj.ydot(s)

        for t in SAMPLE_TIMES:
            y, yd, ydd = traj.y(t), traj.ydot(t), traj.yddot(t)
            R = R_TE(t)
            w_E = omega_fd(R_TE, t)
            fd = (h_dot(t + H) - h_dot(t - H)) / (2 * H)
            exact = Lambda_dot(R, w_E, y[3:], yd[3:]) @ yd + Lambda(R, y[3:]) @ ydd
            assert np.abs(exact - fd).max() < 1e-6
            fast = tool_accel_from_task_rates(R, w_E, y[3:], yd, ydd)
            assert np.abs(fast - exact).max() < 1e-12
            # The frame's own rotation matters: ignoring it breaks the identity.
            wrong = Lambda_dot(R, np.zeros(3), y[3:], yd[3:]) @ yd + Lambda(R, y[3:]) @ ydd
            assert np.abs(wrong - fd).max() > 1e-3


# --- Γ and λ --------------------------------------------------------------------------


def test_Gamma_without_p_is_lambda(rng):
    """Gamma(R, None) = λ = blockdiag(Rᵀ, Rᵀ) (App. B; docs/conventions.md, tool-space rates)."""
    R = random_rotation(rng)
    np.testing.assert_array_equal(Gamma(R), blockdiag(R.T, R.T))
    np.testing.assert_array_equal(Gamma(R, None), blockdiag(R.T, R.T))


def test_Gamma_rows_are_the_thesis_p_cross_n_terms(rng):
    """The upper-right block of Gamma(R, p) has rows p×n, p×s, p×a as printed in eq. (B.3)."""
    R, p = random_rotation(rng), rng.normal(size=3)
    G = Gamma(R, p)
    expected = np.vstack([np.cross(p, R[:, 0]), np.cross(p, R[:, 1]), np.cross(p, R[:, 2])])
    np.testing.assert_allclose(G[:3, 3:], expected, atol=1e-14)
    np.testing.assert_allclose(G[:3, :3], R.T, atol=0)
    np.testing.assert_allclose(G[3:, 3:], R.T, atol=0)
    np.testing.assert_array_equal(G[3:, :3], np.zeros((3, 3)))


def test_Gamma_with_p_on_spatial_twist_equals_lambda_on_point_twist(rng):
    """Γ(R, p)·(ṗ − ω×p, ω) = λ·(ṗ, ω) for random R, p, ṗ, ω."""
    for _ in range(50):
        R, p = random_rotation(rng), rng.normal(size=3)
        p_dot, w = rng.normal(size=3), rng.normal(size=3)
        spatial = np.concatenate([p_dot - np.cross(w, p), w])
        point = np.concatenate([p_dot, w])
        np.testing.assert_allclose(Gamma(R, p) @ spatial, Gamma(R) @ point, atol=1e-13)


def test_Gamma_maps_velocity_of_body_point_at_task_origin(rng):
    """Along a rigid motion, Γ(R, p_C) applied to (velocity of the body point at the origin, ω) gives (Rᵀ ṗ_C, Rᵀ ω)."""
    traj = SineTrajectory(rng)
    for t in SAMPLE_TIMES:
        R, p_C = R_of(traj, t), traj.y(t)[:3]
        r_body = R.T @ (-p_C)  # body-fixed point that is at the task origin at time t

        def q(s):
            return traj.y(s)[:3] + R_of(traj, s) @ r_body

        assert np.abs(q(t)).max() < 1e-15
        v_O = (q(t + H) - q(t - H)) / (2 * H)
        w = omega_fd(lambda s: R_of(traj, s), t)
        p_dot = (traj.y(t + H)[:3] - traj.y(t - H)[:3]) / (2 * H)
        got = Gamma(R, p_C) @ np.concatenate([v_O, w])
        np.testing.assert_allclose(got, np.concatenate([R.T @ p_dot, R.T @ w]), atol=1e-8)


def test_Lambda_is_the_thesis_product_form(rng):
    """Λ = diag(I, Φ_tool = I) · λ · diag(I, Phi(oat)) (§3.5 with Phi = Φ_task⁻¹)."""
    oat = rng.uniform(-1.0, 1.0, 3)
    R = random_rotation(rng)
    expected = blockdiag(np.eye(3), np.eye(3)) @ Gamma(R) @ blockdiag(np.eye(3), Phi(oat))
    np.testing.assert_allclose(Lambda(R, oat), expected, atol=1e-15)


def test_skew_is_the_cross_product(rng):
    """skew(v) @ u = v × u."""
    v, u = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(v) @ u, np.cross(v, u), atol=1e-15)


# --- pose error ------------------------------------------------------------------------


def test_pose_error_zero_for_equal_poses(rng):
    """pose_error_in_tool_frame is exactly zero when actual and desired poses coincide."""
    for _ in range(20):
        R, p = random_rotation(rng), rng.normal(size=3)
        np.testing.assert_allclose(pose_error_in_tool_frame(p, R, p, R), 0.0, atol=1e-15)


@pytest.mark.parametrize("theta", [1e-9, 0.3, 3.0, PI - 1e-7])
def test_pose_error_known_axis_angle(rng, theta):
    """A known rotation by theta about a known axis (in C) gives e_o = theta·axis."""
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R_TC = random_rotation(rng)
        R_des = R_TC @ rodrigues(theta * axis)
        e = pose_error_in_tool_frame(np.zeros(3), R_TC, np.zeros(3), R_des)
        np.testing.assert_allclose(e[3:], theta * axis, rtol=0, atol=1e-12)
        np.testing.assert_allclose(e[:3], 0.0, atol=0)


def test_pose_error_translation_is_expressed_in_tool_frame(rng):
    """The translational error is R_TCᵀ (p_des − p_TC)."""
    for _ in range(20):
        R_TC, R_des = random_rotation(rng), random_rotation(rng)
        p, p_des = rng.normal(size=3), rng.normal(size=3)
        e = pose_error_in_tool_frame(p, R_TC, p_des, R_des)
        np.testing.assert_allclose(e[:3], R_TC.T @ (p_des - p), atol=1e-15)


def test_pose_error_rotation_reproduces_desired_orientation(rng):
    """R_TC · exp([e_o]x) (Rodrigues written here) equals R_des, with |e_o| in [0, pi]."""
    for _ in range(200):
        R_TC, R_des = random_rotation(rng), random_rotation(rng)
        e = pose_error_in_tool_frame(np.zeros(3), R_TC, np.zeros(3), R_des)
        assert np.linalg.norm(e[3:]) <= PI + 1e-12
        np.testing.assert_allclose(R_TC @ rodrigues(e[3:]), R_des, atol=1e-12)


def test_rotation_vector_at_exactly_pi(rng):
    """A half-turn gives angle pi and an axis that reproduces the rotation."""
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = rodrigues(PI * axis)
        r = rotation_vector_from_R(R)
        assert np.linalg.norm(r) == pytest.approx(PI, abs=1e-12)
        np.testing.assert_allclose(rodrigues(r), R, atol=1e-12)
        assert abs(abs(r @ axis) - PI) < 1e-10
