"""The ToolHybrid options beyond the thesis: friction estimate, force axis, soft contact transition.

References are computed here independently: Coulomb forces built from a
normal and a sliding direction, rotations checked by their defining
properties, the impact peak by integrating the closed-loop ODE with RK4.
"""

import math

import numpy as np
import pytest
from controller_helpers import exp_so3

from drake_hfp.control.friction import (
    contact_point_velocity,
    contact_point_velocity_along,
    friction_belief,
    friction_split,
    normal_force_estimate,
    normal_within_cone,
    sliding_weight,
    update_friction,
)
from drake_hfp.control.tool_options import (
    ApproachConfig,
    ForceAxisConfig,
    FrictionEstimatorConfig,
    approach_speed,
    peak_factor,
    rotation_to_axis,
)

RNG = np.random.default_rng(7)


def WEIGHT_ARGS(config):
    """sliding_weight's parameters from a FrictionEstimatorConfig."""
    return config.half_speed, config.max_velocity_tilt_deg


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def random_normal_and_tangent():
    n = unit(RNG.normal(size=3))
    t = unit(np.cross(n, RNG.normal(size=3)))
    return n, t


@pytest.mark.parametrize("mu", [0.05, 0.3, 0.8])
def test_estimate_returns_the_normal_force_while_sliding(mu):
    """f = N n − μN ŝ with v = |v| ŝ ⟂ n: the estimate is N n (weight 1)."""
    for _ in range(5):
        n, s = random_normal_and_tangent()
        N = RNG.uniform(2.0, 20.0)
        f = N * n - mu * N * s
        estimate = normal_force_estimate(f, 0.05 * s, 1.0, max_friction=1.0)
        np.testing.assert_allclose(estimate, N * n, atol=1e-12)


def test_estimate_keeps_the_force_at_rest_and_against_an_impact():
    n, s = random_normal_and_tangent()
    f = 10.0 * n - 3.0 * s
    np.testing.assert_array_equal(normal_force_estimate(f, np.zeros(3), 1.0, 1.0), f)  # static friction: unknown
    np.testing.assert_array_equal(normal_force_estimate(f, 0.05 * s, 0.0, 1.0), f)  # weight 0
    g = 10.0 * n
    np.testing.assert_allclose(normal_force_estimate(g, -0.02 * n, 1.0, 1.0), g, atol=1e-12)  # moving into it
    # beyond the believed friction cone only μ_max |f_⊥| is removed
    h = 10.0 * n - 15.0 * s
    np.testing.assert_allclose(normal_force_estimate(h, 0.05 * s, 1.0, 1.0), 10.0 * n - 5.0 * s, atol=1e-12)
    # half weight removes half the friction
    np.testing.assert_allclose(normal_force_estimate(f, 0.05 * s, 0.5, 1.0), 10.0 * n - 1.5 * s, atol=1e-12)


def test_friction_split_reads_the_coulomb_coefficient():
    """f = N n − μN ŝ, v ∥ ŝ: a_f = −μN, |f_⊥| = N; a push along the motion or beyond μ_max is not friction."""
    n, s = random_normal_and_tangent()
    a, perp = friction_split(10.0 * n - 3.0 * s, 0.04 * s, 1.0)
    assert a == pytest.approx(-3.0, abs=1e-12) and perp == pytest.approx(10.0, abs=1e-12)
    assert friction_split(10.0 * n + 3.0 * s, 0.04 * s, 1.0)[0] == 0.0  # along the motion
    assert friction_split(10.0 * n - 15.0 * s, 0.04 * s, 1.0)[0] == pytest.approx(-10.0)  # clipped to μ_max |f_⊥|
    assert friction_split(10.0 * n - 3.0 * s, np.zeros(3), 1.0) == (0.0, pytest.approx(math.hypot(10.0, 3.0)))


def test_update_friction_converges_to_the_sliding_coefficient_and_holds_at_rest():
    """μ̂ ← μ̂ + w g (μ − μ̂): after k periods 1 − (1 − w g)^k of μ; weight 0 (rest) holds it; the reading is
    signed, so a push along the motion (a velocity a little out of the surface, no friction) reads negative."""
    n, s = random_normal_and_tangent()
    f, v = 10.0 * n - 4.0 * s, 0.03 * s
    mu, gain = 0.0, 1.0 - math.exp(-0.001 / 0.1)
    for _ in range(100):
        mu = update_friction(mu, f, v, 0.8, 1.0, gain)
    assert mu == pytest.approx(0.4 * (1.0 - (1.0 - 0.8 * gain) ** 100), rel=1e-12)
    assert update_friction(mu, f, v, 0.0, 1.0, gain) == mu
    assert update_friction(0.3, 10.0 * n, v, 1.0, 1.0, 1.0) == pytest.approx(0.0, abs=1e-15)  # frictionless
    out = unit(s + 0.1 * n)  # moving 5.7° out of the surface: f·v̂ > 0
    assert update_friction(0.0, 10.0 * n, 0.03 * out, 1.0, 1.0, 1.0) == pytest.approx(-0.1, rel=1e-12)
    assert update_friction(0.0, 10.0 * n - 30.0 * s, v, 1.0, 1.0, 1.0) == 1.0  # clipped to μ_max


def test_friction_belief_ramps_from_min_friction_to_twice_it():
    assert friction_belief(0.01, 0.02) == 0.0 and friction_belief(0.02, 0.02) == 0.0
    assert friction_belief(0.03, 0.02) == pytest.approx(0.5) and friction_belief(0.3, 0.02) == 1.0
    assert friction_belief(0.0, 0.0) == 0.0 and friction_belief(1e-6, 0.0) == 1.0


def angle_deg(a, b):
    return math.degrees(math.acos(min(1.0, float(np.dot(a, b)))))


def test_normal_within_cone_keeps_an_estimate_the_sensed_force_fits():
    """Static friction μ = 0.3: a sensed direction within atan 0.3 = 16.7° of the estimate leaves it; one at 25°
    turns it toward the sensed one, in their plane, until the angle is 16.7°; μ = 0 gives the sensed one."""
    n = unit([0.1, -0.2, 1.0])
    axis = unit(np.cross(n, [1.0, 0.0, 0.0]))
    inside = exp_so3(axis * math.radians(12.0)) @ n
    np.testing.assert_array_equal(normal_within_cone(n, inside, 0.3), n)
    outside = exp_so3(axis * math.radians(25.0)) @ n
    turned = normal_within_cone(n, outside, 0.3)
    assert np.linalg.norm(turned) == pytest.approx(1.0, abs=1e-12)
    assert angle_deg(turned, outside) == pytest.approx(math.degrees(math.atan(0.3)), abs=1e-9)
    np.testing.assert_allclose(
        turned, exp_so3(axis * math.radians(25.0 - math.degrees(math.atan(0.3)))) @ n, atol=1e-12
    )
    np.testing.assert_array_equal(normal_within_cone(n, outside, 0.0), outside)


def test_friction_estimator_config_checks():
    assert FrictionEstimatorConfig().enabled  # on by default
    with pytest.raises(ValueError, match="friction_time_constant"):
        FrictionEstimatorConfig(friction_time_constant=0.0)
    with pytest.raises(ValueError, match="min_friction"):
        FrictionEstimatorConfig(min_friction=-0.1)


def test_sliding_weight_speed_and_tangency():
    config = FrictionEstimatorConfig(enabled=True, half_speed=0.002, max_velocity_tilt_deg=30.0)
    axis = np.array([0.0, 0.0, 1.0])
    assert sliding_weight(np.array([0.002, 0.0, 0.0]), axis, *WEIGHT_ARGS(config)) == pytest.approx(0.5)  # |v| = v_half
    assert sliding_weight(np.zeros(3), axis, *WEIGHT_ARGS(config)) == 0.0
    assert sliding_weight(np.array([0.0, 0.0, -0.05]), axis, *WEIGHT_ARGS(config)) == 0.0  # approach along the axis
    speed = 0.05
    speed_weight = speed**2 / (speed**2 + 0.002**2)
    for beta, ramp in ((10.0, 1.0), (15.0, 1.0), (22.5, 0.5), (30.0, 0.0), (45.0, 0.0)):
        b = math.radians(beta)
        v = speed * np.array([math.cos(b), 0.0, math.sin(b)])
        assert sliding_weight(v, axis, *WEIGHT_ARGS(config)) == pytest.approx(speed_weight * ramp, abs=1e-12), beta


@pytest.mark.parametrize("d", [[0.258819, 0.0, 0.965926], [0.1, -0.3, 0.9], [-0.5, 0.5, 0.3]])
def test_rotation_to_axis_takes_z_to_d_about_their_common_normal(d):
    d = unit(d)
    R = rotation_to_axis(d)
    np.testing.assert_allclose(R @ [0.0, 0.0, 1.0], d, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    k = unit(np.cross([0.0, 0.0, 1.0], d))
    np.testing.assert_allclose(R @ k, k, atol=1e-12)  # the smallest rotation: about z × d
    assert math.degrees(math.acos((np.trace(R) - 1) / 2)) == pytest.approx(math.degrees(math.acos(d[2])))
    assert rotation_to_axis([0.0, 0.0, 2.0]) is None


def test_force_axis_config_checks_the_direction():
    assert ForceAxisConfig(direction=[0.258819, 0.0, 0.965926]).angle_deg() == pytest.approx(15.0, abs=1e-4)
    for bad in ([0.0, 0.0, 0.0], [1.0, 0.0, 0.05], [0.0, 0.0, -1.0], [1.0, 0.0]):
        with pytest.raises(ValueError, match="direction"):
            ForceAxisConfig(direction=bad)


def rk4_peak(zeta, omega=1.0, v0=1.0, dt=2e-3, t_end=10.0):
    """max x(t) of x'' + 2ζω x' + ω² x = 0, x(0) = 0, x'(0) = v0, by RK4."""

    def f(s):
        return np.array([s[1], -2 * zeta * omega * s[1] - omega**2 * s[0]])

    s, peak = np.array([0.0, v0]), 0.0
    for _ in range(int(t_end / dt)):
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        peak = max(peak, s[0])
    return peak


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0, 1.8])
def test_peak_factor_matches_the_integrated_impact(zeta):
    assert peak_factor(zeta) == pytest.approx(rk4_peak(zeta), rel=1e-4)


def test_approach_speed_from_stiffness():
    """K v/ω · peak(ζ) = max_overshoot with ω = √(Kpf K), 2ζω = D_imp; the cap and a given speed win."""
    config = ApproachConfig(enabled=True, expected_stiffness=2e4, max_overshoot=0.5, max_speed=1.0)
    kpf, damping = 0.3, 120.0
    v = approach_speed(config, kpf, damping)
    omega = math.sqrt(kpf * 2e4)
    overshoot = 2e4 * v / omega * rk4_peak(damping / (2 * omega))
    assert overshoot == pytest.approx(0.5, rel=1e-3)
    assert approach_speed(ApproachConfig(enabled=True, max_speed=0.001), kpf, damping) == 0.001
    assert approach_speed(ApproachConfig(enabled=True, speed=0.007), kpf, damping) == 0.007
    # stiffer surface, slower approach
    assert approach_speed(ApproachConfig(enabled=True, expected_stiffness=2e5), kpf, damping) < v
    with pytest.raises(ValueError, match="expected_stiffness"):
        ApproachConfig(expected_stiffness=0.0)


def test_contact_point_velocity_adds_the_slip_of_a_turning_ball():
    """v + ω × (0, 0, r): a tool turning about the ball centre slides its contact point."""
    v, omega, r = np.array([0.01, -0.02, 0.003]), np.array([0.5, -0.3, 2.0]), 0.01
    np.testing.assert_allclose(contact_point_velocity(v, omega, r), v + np.cross(omega, [0.0, 0.0, r]), atol=1e-15)


def _turned(omega: np.ndarray, dt: float) -> np.ndarray:
    """The rotation by ω dt (Drake's angle-axis), rad/s and s."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    speed = np.linalg.norm(omega)
    return RotationMatrix(AngleAxis(speed * dt, omega / speed)).matrix()


@pytest.mark.parametrize("seed", range(5))
def test_contact_point_velocity_along_is_the_rigid_motion_of_the_contact_point(seed):
    """What the control step calls: the point r·d off the ball centre, carried by the tool turning at ω
    about the centre while the centre moves at v, has the velocity of the finite-difference motion
    c + v t + R(ω t) r d (central difference, Drake's rotations). d is off the tool axis and ω turns about
    every axis, so the ω × r part is large (checked: ≥ 5 mm/s against a 1e-9 m/s tolerance)."""
    rng = np.random.default_rng(seed)
    v, omega = rng.normal(scale=0.02, size=3), rng.normal(scale=2.0, size=3)
    d, r, h = unit(rng.normal(size=3) + [0.0, 0.0, 2.0]), 0.01, 1e-6
    offset = r * d
    finite_difference = v + (_turned(omega, h) @ offset - _turned(omega, -h) @ offset) / (2 * h)
    got = contact_point_velocity_along(v, omega, r, d)
    assert np.linalg.norm(got - v) > 5e-3
    np.testing.assert_allclose(got, finite_difference, rtol=0, atol=1e-9)


def test_a_rolling_ball_does_not_slip():
    """A ball rolling without slipping on a surface of outward normal n has v = ω × (r n): its contact
    point, toward the surface (d = −n), stands still; a ball turning in place slips by ω × (r d)."""
    n = unit([0.3, -0.2, 1.0])
    omega, r = np.array([1.5, 2.0, -0.4]), 0.01
    rolling = np.cross(omega, r * n)
    np.testing.assert_allclose(contact_point_velocity_along(rolling, omega, r, -n), 0.0, atol=1e-15)
    in_place = contact_point_velocity_along(np.zeros(3), omega, r, -n)
    np.testing.assert_allclose(in_place, -rolling, atol=1e-15)
    assert np.linalg.norm(in_place) > 0.02
