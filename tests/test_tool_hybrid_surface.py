"""Surface following and the alignment feed-forward of ToolHybrid (drake_hfp.control.surface_config).

The references are computed here in the task frame, from the definitions: the target of surface
following is the point of the tangent plane (through the tool, normal to the force axis m) whose
task-plane position is the path's, e* = e_T − (m·e_T / m·u) u; its rates are differentiated by finite
differences along a rotating frame; the filter is checked against the closed-form response of the
continuous critically damped filter; the controller's commanded acceleration against the thesis law
with those references.
"""

import math

import numpy as np
import pytest
from controller_helpers import (
    PI,
    T_CONTROL,
    RobotReference,
    actuation,
    d_dt,
    exp_so3,
    hybrid_state,
    oat_of,
    reevaluate,
    start,
    step_once,
)

from drake_hfp.control.gains import PDGains
from drake_hfp.control.hybrid import HybridState
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.surface import (
    follow_surface,
    force_weight,
    normal_filter_coefficients,
    normal_rate,
    roll_keep,
    scaled_roll,
    update_normal_filter,
    without_roll,
)
from drake_hfp.control.surface_config import SurfaceFollowingConfig
from drake_hfp.control.tool_options import FrictionEstimatorConfig
from drake_hfp.systems.controllers.tool_hybrid import AlignmentConfig, ToolHybrid, ToolHybridConfig

RNG = np.random.default_rng(11)
GAINS = PDGains(kp=[400.0, 300.0, 500.0, 350.0, 450.0, 250.0], kv=[40.0, 35.0, 45.0, 38.0, 42.0, 30.0])


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def random_rotation():
    return exp_so3(RNG.normal(size=3))


def target_error_T(e_T, m, u):
    """e* in T: e_T moved along u onto the plane through the tool normal to m."""
    return e_T - (m @ e_T) / (m @ u) * u


# --- the projection ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("trial", range(5))
def test_follow_surface_error_is_the_tangent_plane_target(trial):
    """e* (in F) = R_TFᵀ (e_T − (m·e_T / m·u) u): no part along the force axis, the task-plane part of e_T."""
    R = random_rotation()
    u_T = unit([0.0, 0.0, 1.0]) if trial < 3 else unit(RNG.normal(size=3))
    if abs(R[:, 2] @ u_T) < 0.3:  # keep within the followed tilt
        R = R @ exp_so3([0.5 * PI, 0.0, 0.0])
    e_T = RNG.normal(scale=0.02, size=3)
    e = np.concatenate((R.T @ e_T, RNG.normal(size=3)))
    rot_part = e[3:].copy()
    follow_surface(e, np.zeros(6), np.zeros(6), R.T @ u_T, np.zeros(3), math.cos(math.radians(80.0)))
    expected = target_error_T(e_T, R[:, 2], u_T)
    np.testing.assert_allclose(R @ e[:3], expected, atol=1e-15)
    assert abs(e[2]) < 1e-15
    np.testing.assert_array_equal(e[3:], rot_part)  # orientation untouched
    if trial < 3:  # u = task z: the task-plane (x, y) error is kept exactly
        np.testing.assert_allclose((R @ e[:3])[:2], e_T[:2], atol=1e-15)


def test_follow_surface_ignores_the_paths_height():
    """Moving the path along the approach axis changes neither e* nor the desired rates."""
    R = random_rotation()
    u_T = np.array([0.0, 0.0, 1.0])
    if abs(R[2, 2]) < 0.3:
        R = R @ exp_so3([0.5 * PI, 0.0, 0.0])
    e_T, v_T, a_T = (RNG.normal(scale=s, size=3) for s in (0.02, 0.05, 0.1))
    omega = RNG.normal(size=3)
    out = []
    for dz, dvz, daz in ((0.0, 0.0, 0.0), (0.03, -0.2, 0.7), (-0.03, 0.1, -1.3)):
        shift = np.array([0.0, 0.0, 1.0])
        e = np.concatenate((R.T @ (e_T + dz * shift), np.zeros(3)))
        w = R.T @ (v_T + dvz * shift)
        hd = np.concatenate((w, np.zeros(3)))
        hdd = np.concatenate((R.T @ (a_T + daz * shift) - np.cross(omega, w), np.zeros(3)))
        follow_surface(e, hd, hdd, R.T @ u_T, omega, math.cos(math.radians(80.0)))
        out.append(np.concatenate((e[:3], hd[:3], hdd[:3])))
    np.testing.assert_allclose(out[1], out[0], atol=1e-14)
    np.testing.assert_allclose(out[2], out[0], atol=1e-14)


@pytest.mark.parametrize("trial", range(4))
def test_follow_surface_rates_are_the_derivatives_of_the_target(trial):
    """ḣ* = projection of the desired velocity; ḧ* = d/dt ḣ* while F turns at ω (finite differences)."""
    R0 = random_rotation()
    if abs(R0[2, 2]) < 0.4:
        R0 = R0 @ exp_so3([0.5 * PI, 0.0, 0.0])
    u_T = np.array([0.0, 0.0, 1.0])
    omega = RNG.normal(scale=0.8, size=3)  # angular velocity of F, in F
    v0, a0 = RNG.normal(scale=0.05, size=3), RNG.normal(scale=0.2, size=3)  # path velocity / acceleration in T

    def R(t):
        return R0 @ exp_so3(omega * t)

    def hdot_target(t):  # the desired velocity's target, expressed in F(t)
        v = v0 + a0 * t
        return R(t).T @ target_error_T(v, R(t)[:, 2], u_T)

    w = R0.T @ v0
    hd = np.concatenate((w, np.zeros(3)))
    hdd = np.concatenate((R0.T @ a0 - np.cross(omega, w), np.zeros(3)))  # ḧ_d = Λÿ + Λ̇ẏ (eq. 3.5.6)
    follow_surface(np.zeros(6), hd, hdd, R0.T @ u_T, omega, math.cos(math.radians(80.0)))
    np.testing.assert_allclose(hd[:3], hdot_target(0.0), atol=1e-14)
    np.testing.assert_allclose(hdd[:3], d_dt(hdot_target), atol=1e-8)


def test_follow_surface_regularises_the_division_beyond_the_largest_tilt():
    """Beyond the largest tilt (80°) 1/u_z is u_z / cos² 80°: e* continuous at the bound and across u_z = 0."""
    cos_min = math.cos(math.radians(80.0))
    e_F = np.array([0.01, -0.02, 0.03])
    results = []
    for tilt in (80.0 - 1e-6, 80.0 + 1e-6, 85.0):
        u = np.array([math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt))])
        e = np.concatenate((e_F, np.zeros(3)))
        follow_surface(e, np.zeros(6), np.zeros(6), u, np.zeros(3), cos_min)
        results.append(e[:3].copy())
        inv = 1.0 / u[2] if u[2] >= cos_min else u[2] / cos_min**2
        np.testing.assert_allclose(e[:3], e_F - e_F[2] * inv * u, atol=1e-15)
    np.testing.assert_allclose(results[0], results[1], atol=1e-7)
    assert np.all(np.isfinite(results[2]))


def test_follow_surface_is_continuous_on_a_wall_parallel_to_the_approach():
    """e_F = (0, 0, 5 mm), force axis 89.9° and 90.1° from u: e*_x ∓0.29 mm, through 0 (the held 1/u_z jumped ±28.8 mm).

    e*_x = −e_z (u_z / c²) u_x is Lipschitz in the tilt, slope e_z / c² (0.17 m/rad here).
    """
    cos_min = math.cos(math.radians(80.0))
    out = []
    for tilt in (89.9, 90.0, 90.1):
        u = np.array([math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt))])
        e = np.array([0.0, 0.0, 0.005, 0.0, 0.0, 0.0])
        follow_surface(e, np.zeros(6), np.zeros(6), u, np.zeros(3), cos_min)
        out.append(e[0])
    assert abs(out[0] - out[2]) < 6e-4
    assert abs(out[1]) < 1e-15  # u_z = cos 90° ≈ 6e-17: nothing to project along


@pytest.mark.parametrize("tilt_deg", [84.0, 89.5, 90.4])
def test_follow_surface_rates_are_the_derivatives_beyond_the_largest_tilt(tilt_deg):
    """In the regularised band too, ḧ* is d/dt ḣ* while F turns at ω (finite differences)."""
    cos_min = math.cos(math.radians(80.0))
    R0 = exp_so3([0.0, math.radians(tilt_deg), 0.0])  # force axis tilt_deg from task z
    u_T = np.array([0.0, 0.0, 1.0])
    omega = np.array([0.3, -0.5, 0.2])
    v0, a0 = np.array([0.02, -0.01, 0.04]), np.array([0.1, 0.05, -0.2])

    def R(t):
        return R0 @ exp_so3(omega * t)

    def hdot_target(t):
        Rt, v = R(t), v0 + a0 * t
        w = Rt.T @ v
        uz = (Rt.T @ u_T)[2]
        inv = 1.0 / uz if abs(uz) >= cos_min else uz / cos_min**2
        return w - w[2] * inv * (Rt.T @ u_T)

    w = R0.T @ v0
    hd = np.concatenate((w, np.zeros(3)))
    hdd = np.concatenate((R0.T @ a0 - np.cross(omega, w), np.zeros(3)))
    follow_surface(np.zeros(6), hd, hdd, R0.T @ u_T, omega, cos_min)
    np.testing.assert_allclose(hd[:3], hdot_target(0.0), atol=1e-14)
    np.testing.assert_allclose(hdd[:3], d_dt(hdot_target), atol=1e-7)


def test_surface_following_config_checks():
    with pytest.raises(ValueError, match="axis"):
        SurfaceFollowingConfig(axis=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="max_tilt_deg"):
        SurfaceFollowingConfig(max_tilt_deg=90.0)
    np.testing.assert_allclose(SurfaceFollowingConfig(axis=[0.0, 0.0, 2.0]).unit_axis(), [0.0, 0.0, 1.0])


# --- the direction filter -----------------------------------------------------------------------------------


@pytest.mark.parametrize("bandwidth", [10.0, 30.0, 80.0])
def test_normal_filter_is_the_exact_step_response(bandwidth):
    """Unit step: d_f(t) = 1 − (1 + ω t) e^(−ω t), ḋ_f(t) = ω² t e^(−ω t), exactly at every sample."""
    coefficients = normal_filter_coefficients(bandwidth, T_CONTROL)
    d_f, d_rate = np.zeros(3), np.zeros(3)
    step = np.array([1.0, -2.0, 0.5])
    for k in range(1, 301):
        update_normal_filter(d_f, d_rate, step, coefficients)
        t = k * T_CONTROL
        np.testing.assert_allclose(d_f, step * (1.0 - (1.0 + bandwidth * t) * math.exp(-bandwidth * t)), atol=1e-12)
        np.testing.assert_allclose(d_rate, step * bandwidth**2 * t * math.exp(-bandwidth * t), atol=1e-10)


def test_normal_rate_is_the_angular_velocity_of_a_turning_direction():
    """d = (cos θ, sin θ, 0) turning at θ̇: ω_n = θ̇ z; a rate over the bound is scaled to it."""
    theta, rate = 0.3, 0.7
    d = np.array([math.cos(theta), math.sin(theta), 0.0])
    dd = rate * np.array([-math.sin(theta), math.cos(theta), 0.0])
    np.testing.assert_allclose(normal_rate(d, dd, 3.0), [0.0, 0.0, rate], atol=1e-15)
    np.testing.assert_allclose(normal_rate(2.0 * d, 2.0 * dd, 3.0), [0.0, 0.0, rate], atol=1e-15)  # |d_f| ≠ 1
    np.testing.assert_allclose(normal_rate(d, 10.0 * dd, 3.0), [0.0, 0.0, 3.0], atol=1e-15)


def test_filter_tracks_a_direction_turning_at_constant_rate():
    """Input turning at 0.5 rad/s about a fixed axis: after 0.5 s the estimated rate is within 0.1 %."""
    axis, rate = unit([0.2, -0.5, 0.8]), 0.5
    d0 = unit(np.cross(axis, [1.0, 0.0, 0.0]))
    coefficients = normal_filter_coefficients(30.0, T_CONTROL)
    d_f, d_rate = d0.copy(), np.zeros(3)
    for k in range(1, 501):
        update_normal_filter(d_f, d_rate, exp_so3(axis * rate * k * T_CONTROL) @ d0, coefficients)
    np.testing.assert_allclose(normal_rate(d_f, d_rate, 3.0), rate * axis, atol=5e-4)


def test_roll_share_keeps_the_friction_coupling_at_half_the_loop():
    """k = min(1, v / (2 Kv μ r)): k Kv μ r / v ≤ 1/2; 1 without friction; the roll part (along v) scaled by k."""
    kv, r = 20.0, 0.01
    assert roll_keep(0.05, 0.0, kv, r) == 1.0
    for v, mu in ((0.05, 0.3), (0.02, 0.5), (0.005, 1.0)):
        k = roll_keep(v, mu, kv, r)
        assert k * kv * mu * r / v == pytest.approx(0.5, rel=1e-12) if k < 1.0 else k == 1.0
    assert roll_keep(0.2, 0.3, kv, r) == 1.0  # fast: the coupling is small anyway
    w, vx, vy = np.array([0.3, -0.2, 0.1]), 0.03, 0.04
    along = (w[0] * vx + w[1] * vy) / (vx * vx + vy * vy) * np.array([vx, vy, 0.0])
    np.testing.assert_allclose(scaled_roll(w, vx, vy, vx * vx + vy * vy, 0.25), w - 0.75 * along, atol=1e-15)
    np.testing.assert_allclose(without_roll(w, vx, vy, vx * vx + vy * vy), w - along, atol=1e-15)


def test_force_weight_is_a_smooth_step_from_the_gate():
    """w_f = x²(3 − 2x), x = (|f| − 0.3)/(2 − 0.3): 0 at and under the gate, 1 from 2 N, C¹ at both ends."""
    assert force_weight(0.2, 0.3, 2.0) == 0.0 and force_weight(0.3, 0.3, 2.0) == 0.0
    assert force_weight(2.0, 0.3, 2.0) == 1.0 and force_weight(10.0, 0.3, 2.0) == 1.0
    assert force_weight(1.15, 0.3, 2.0) == pytest.approx(0.5, abs=1e-12)
    h = 1e-6
    assert (force_weight(0.3 + h, 0.3, 2.0) - 0.0) / h < 1e-4  # flat at the gate
    assert (1.0 - force_weight(2.0 - h, 0.3, 2.0)) / h < 1e-4  # and at full force


# --- the LeafSystem -------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ref():
    return RobotReference()


def tilted_q(ref):
    """A tool pose 28° off vertical, all OAT angles non-zero (as in test_controllers.py)."""
    return ref.kin.ik([0.5, -0.2, -0.2, 0.2, -0.4, 0.3])


PRESS = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])  # the surface pushes back along −tool z


def make(**options):
    return ToolHybrid(ControllerModel(), ToolHybridConfig(position=dict_position(), **options))


def dict_position():
    from drake_hfp.systems.controllers.tool_ct import ToolComputedTorqueConfig

    return ToolComputedTorqueConfig(gains=GAINS)


def inputs(ref, q, v, wrench, y_des, yd=None, ydd=None, f_des=10.0):
    return {
        "estimated_state": np.concatenate((q, v)),
        "y_des": y_des,
        "ydot_des": np.zeros(6) if yd is None else yd,
        "yddot_des": np.zeros(6) if ydd is None else ydd,
        "wrench_C": wrench,
        "f_des": [f_des],
        "f_des_dot": [0.0],
    }


def in_contact(controller, ref, q, v, wrench, y_des, **kw):
    simulator, ctx = start(controller, inputs(ref, q, v, wrench, y_des, **kw))
    for _ in range(controller.hybrid_config.impact.samples):
        step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 1.0
    return simulator, ctx


def commanded_h_dd(ref, q, v, tau, wrench):
    """𝔍q̈ + 𝔍̇q̇ that the torque gives on the reference plant."""
    return ref.tool_accel(q, v, ref.implied_qddot(q, v, tau, wrench))


def test_surface_following_commands_the_task_plane_target(ref):
    """In contact, at rest: ḧ_x,y = Kp (R_TCᵀ e*)_x,y with e* the tangent-plane target of the path (not R_TCᵀ e_T)."""
    q = tilted_q(ref)
    p, R = ref.pose(q)
    e_T = np.array([0.004, -0.003, -0.02])  # the path 2 cm under the tool, a few mm off in x, y
    y_des = np.concatenate((p + e_T, oat_of(R, np.zeros(3))))
    controller = make(surface_following=SurfaceFollowingConfig(enabled=True))
    _, ctx = in_contact(controller, ref, q, np.zeros(6), PRESS, y_des)
    tau, _ = reevaluate(controller, ctx)
    h_dd = commanded_h_dd(ref, q, np.zeros(6), tau, PRESS)
    e_star = R.T @ target_error_T(e_T, R[:, 2], np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(h_dd[:2], GAINS.kp_array[:2] * e_star[:2], atol=1e-8)
    plain = make(surface_following=SurfaceFollowingConfig(enabled=False))  # the thesis law: R_TCᵀ e_T
    _, ctx = in_contact(plain, ref, q, np.zeros(6), PRESS, y_des)
    h_dd = commanded_h_dd(ref, q, np.zeros(6), reevaluate(plain, ctx)[0], PRESS)
    np.testing.assert_allclose(h_dd[:2], GAINS.kp_array[:2] * (R.T @ e_T)[:2], atol=1e-8)
    assert np.abs(e_star[:2] - (R.T @ e_T)[:2]).max() > 2e-3  # the two laws differ here


def test_surface_following_with_motion_uses_the_projected_rates(ref):
    """Moving tool and path: ḧ_x,y = ḧ* + Kv (ḣ* − ḣ) + Kp e* with ḣ*, ḧ* differentiated along the motion."""
    q, v = tilted_q(ref), np.array([0.05, -0.04, 0.06, 0.1, -0.08, 0.07])
    p, R = ref.pose(q)
    u = np.array([0.0, 0.0, 1.0])
    e_T = np.array([0.002, 0.003, 0.015])
    y_des = np.concatenate((p + e_T, oat_of(R, np.zeros(3))))
    pd_dot, pd_ddot = np.array([0.03, -0.02, 0.05]), np.array([0.1, 0.2, -0.3])
    yd = np.concatenate((pd_dot, np.zeros(3)))
    ydd = np.concatenate((pd_ddot, np.zeros(3)))
    controller = make(surface_following=SurfaceFollowingConfig(enabled=True))
    _, ctx = in_contact(controller, ref, q, v, PRESS, y_des, yd=yd, ydd=ydd)
    tau, _ = reevaluate(controller, ctx)
    h_dd = commanded_h_dd(ref, q, v, tau, PRESS)

    def hdot_target(t):
        Rt = ref.pose(q + v * t)[1]
        return Rt.T @ target_error_T(pd_dot + pd_ddot * t, Rt[:, 2], u)

    e_star = R.T @ target_error_T(e_T, R[:, 2], u)
    h = ref.tool_twist(q, v)
    h_star = R.T @ target_error_T(R @ h[:3], R[:, 2], u)  # the damping acts on the rate of e*: P ḣ
    expected = d_dt(hdot_target) + GAINS.kv_array[:3] * (hdot_target(0.0) - h_star) + GAINS.kp_array[:3] * e_star
    np.testing.assert_allclose(h_dd[:2], expected[:2], atol=2e-7)


def test_surface_following_does_not_damp_motion_along_the_approach_axis(ref):
    """Tool tilted 28°, moving at 2 cm/s along the approach axis (task z) onto the path's projection: ḧ_x,y = 0.

    The rate of e* is 0 there (P u = 0); damping the unprojected ḣ gave −Kv s (R_TCᵀ u)_x,y, a steady lag of
    (Kv/Kp) s tan θ.
    """
    q = tilted_q(ref)
    p, R = ref.pose(q)
    J = ref.J_C(q)
    speed = 0.02
    v = np.linalg.solve(J, np.concatenate((R.T @ [0.0, 0.0, -speed], np.zeros(3))))
    e_T = np.array([0.0, 0.0, -0.02])  # the path straight under the tool: e* = 0
    y_des = np.concatenate((p + e_T, oat_of(R, np.zeros(3))))
    controller = make(surface_following=SurfaceFollowingConfig(enabled=True))
    _, ctx = in_contact(controller, ref, q, v, PRESS, y_des)
    h_dd = commanded_h_dd(ref, q, v, reevaluate(controller, ctx)[0], PRESS)
    np.testing.assert_allclose(h_dd[:2], 0.0, atol=1e-8)
    unprojected = -GAINS.kv_array[:2] * (R.T @ [0.0, 0.0, -speed])[:2]  # what the old damping commanded
    assert np.abs(unprojected).max() > 0.2


def test_surface_following_is_off_before_the_impact(ref):
    """Free motion: the tool-space position law of eq. 3.4.6 on every axis, with or without the option."""
    q = tilted_q(ref)
    p, R = ref.pose(q)
    y_des = np.concatenate((p + [0.004, -0.003, -0.02], oat_of(R, np.zeros(3))))
    taus = []
    for enabled in (False, True):
        controller = make(surface_following=SurfaceFollowingConfig(enabled=enabled))
        _, ctx = start(controller, inputs(ref, q, np.zeros(6), np.zeros(6), y_des))
        taus.append(actuation(controller, ctx))
    np.testing.assert_allclose(taus[1], taus[0], atol=1e-12)


def rotating_press(k, axis, rate, R, magnitude=10.0):
    """The sensed wrench in C at sample k when the push direction turns at ``rate`` about ``axis`` (in T)."""
    d_T = exp_so3(axis * rate * k * T_CONTROL) @ R[:, 2]
    return np.concatenate((-magnitude * R.T @ d_T, np.zeros(3)))


@pytest.mark.parametrize("magnitude", [10.0, 0.6])
def test_feedforward_adds_the_normal_rate_to_the_tilt_damping(ref, magnitude):
    """A push direction turning at 0.4 rad/s while the ball slides at 5 cm/s: after 0.5 s the tilt command is
    Kp e_align + Kv (w w_f ω_n − ω) with ω_n the true rate (in C), w = |v|⁴/(|v|⁴ + v_half⁴) and w_f the smooth
    step of |f| from the loss threshold (0.3 N) to feedforward_full_force (2 N): 1 at 10 N, 0.085 at 0.6 N."""
    q = tilted_q(ref)
    p, R = ref.pose(q)
    J = ref.J_C(q)
    v = np.linalg.solve(J, [0.04, -0.03, 0.0, 0.0, 0.0, 0.0])  # 5 cm/s in the tool's x-y plane, no rotation
    y_des = np.concatenate((p, oat_of(R, np.zeros(3))))
    axis, rate = unit(np.cross(R[:, 2], [1.0, 0.0, 0.0])), 0.4
    align = AlignmentConfig(kp=150.0, kv=25.0, feedforward=True, feedforward_bandwidth=30.0)
    # the estimator off: the fixed, unaligned tool sees the push turn 11° against its velocity, which it
    # would read as friction (tested in test_tool_hybrid_options.py)
    controller = make(alignment=align, friction_estimator=FrictionEstimatorConfig(enabled=False))
    impact = rotating_press(0, axis, rate, R)  # the impact detection needs 1 N
    simulator, ctx = in_contact(controller, ref, q, v, impact, y_des)
    x = hybrid_state(controller, ctx)
    np.testing.assert_allclose(x[HybridState.NORMAL], R[:, 2], atol=1e-12)  # reset at the switch
    np.testing.assert_array_equal(x[HybridState.NORMAL_RATE], 0.0)
    for k in range(1, 501):
        controller.GetInputPort("wrench_C").FixValue(ctx, rotating_press(k, axis, rate, R, magnitude))
        step_once(simulator)
    wrench = rotating_press(500, axis, rate, R, magnitude)
    tau, _ = reevaluate(controller, ctx, wrench_C=wrench)
    h_dd = commanded_h_dd(ref, q, v, tau, wrench)
    d = -wrench[:3] / np.linalg.norm(wrench[:3])  # the push direction in C
    tilt = np.cross([0.0, 0.0, 1.0], d)
    e_align = math.atan2(np.linalg.norm(tilt), d[2]) * unit(tilt)
    speed = 0.05  # (0.04, −0.03) m/s
    x_f = (magnitude - 0.3) / (align.feedforward_full_force - 0.3)
    force_weight = 1.0 if magnitude >= align.feedforward_full_force else x_f**2 * (3.0 - 2.0 * x_f)
    weight = speed**4 / (speed**4 + align.feedforward_half_speed**4) * force_weight
    omega = ref.tool_twist(q, v)[3:]
    expected = align.kp * e_align[:2] + align.kv * (weight * (R.T @ (rate * axis))[:2] - omega[:2])
    np.testing.assert_allclose(h_dd[3:5], expected, atol=0.02 * align.kv * rate * force_weight)
    no_ff = make(
        alignment=AlignmentConfig(kp=150.0, kv=25.0), friction_estimator=FrictionEstimatorConfig(enabled=False)
    )
    _, ctx2 = in_contact(no_ff, ref, q, v, impact, y_des)
    h_dd0 = commanded_h_dd(ref, q, v, reevaluate(no_ff, ctx2, wrench_C=wrench)[0], wrench)
    np.testing.assert_allclose(h_dd0[3:5], align.kp * e_align[:2] - align.kv * omega[:2], atol=1e-8)


def test_feedforward_is_off_at_rest(ref):
    """Ball at rest: a turning sensed force (static friction, noise) feeds nothing forward."""
    q = tilted_q(ref)
    p, R = ref.pose(q)
    y_des = np.concatenate((p, oat_of(R, np.zeros(3))))
    axis = unit(np.cross(R[:, 2], [1.0, 0.0, 0.0]))
    taus = []
    for feedforward in (False, True):
        controller = make(alignment=AlignmentConfig(feedforward=feedforward))
        simulator, ctx = in_contact(controller, ref, q, np.zeros(6), rotating_press(0, axis, 0.5, R), y_des)
        for k in range(1, 101):
            controller.GetInputPort("wrench_C").FixValue(ctx, rotating_press(k, axis, 0.5, R))
            step_once(simulator)
        taus.append(actuation(controller, ctx))
    np.testing.assert_allclose(taus[1], taus[0], atol=1e-12)


@pytest.mark.parametrize("bad", [[0.0, 0.0, 0.0], [1.0, 0.0], [float("nan"), 0.0, 1.0], [0.0, float("inf"), 1.0]])
def test_axis_and_force_direction_share_one_check(bad):
    """surface_following.axis and force_axis.direction: a 3-vector, finite, not zero, named in the error."""
    from drake_hfp.control.tool_options import ForceAxisConfig

    with pytest.raises(ValueError, match=r"^axis needs 3 finite entries, not all 0"):
        SurfaceFollowingConfig(axis=bad)
    with pytest.raises(ValueError, match=r"^direction needs 3 finite entries, not all 0"):
        ForceAxisConfig(direction=bad)
    np.testing.assert_allclose(ForceAxisConfig(direction=[0.0, 0.6, 0.8]).unit(), [0.0, 0.6, 0.8], atol=1e-15)


# --- the friction estimate in the loop (on by default) ------------------------------------------------------


def sliding_inputs(ref, q, speed_C):
    """q̇ for a tool velocity ``speed_C`` (3, in C) without rotation, and y_des at the tool's pose."""
    p, R = ref.pose(q)
    v = np.linalg.solve(ref.J_C(q), np.concatenate((speed_C, np.zeros(3))))
    return v, np.concatenate((p, oat_of(R, np.zeros(3))))


def alignment_command(kp, d):
    """Kp e_align for the push direction d (in C): the rotation vector from tool z to d, x and y."""
    tilt = np.cross([0.0, 0.0, 1.0], d)
    return kp * math.atan2(np.linalg.norm(tilt), d[2]) * unit(tilt)[:2]


def test_friction_estimate_removes_nothing_without_friction(ref):
    """Frictionless sliding (f ⟂ v, the push 4° off tool z): μ̂ stays 0 and the default controller (estimator on)
    commands exactly what the estimator off does, step after step."""
    q = tilted_q(ref)
    d = unit([0.05, -0.04, 1.0])  # the push direction in C (the surface normal)
    slide = 0.05 * unit(np.cross(d, [0.3, 1.0, 0.0]))  # tangent to the surface
    v, y_des = sliding_inputs(ref, q, slide)
    wrench = np.concatenate((-10.0 * d, np.zeros(3)))
    taus = []
    for enabled in (True, False):
        controller = make(friction_estimator=FrictionEstimatorConfig(enabled=enabled))
        simulator, ctx = in_contact(controller, ref, q, v, wrench, y_des)
        for _ in range(200):
            step_once(simulator)
        taus.append(actuation(controller, ctx))
        if enabled:
            assert hybrid_state(controller, ctx)[HybridState.FRICTION] < 1e-12
    np.testing.assert_array_equal(taus[0], taus[1])


def test_friction_estimate_aligns_with_the_normal_while_sliding_and_holds_it_at_rest(ref):
    """μ = 0.3: sliding at 5 cm/s the sensed push leans 16.7° back, yet the tilt command turns tool z onto the
    normal; μ̂ is learned (τ = 0.1 s here). At rest, static friction leaning 12° sideways (inside the cone) leaves the
    normal estimate where it was; leaning 26.6° (μ 0.5, outside) turns it toward the push until the push is on
    the cone (16.7° from it)."""
    q = tilted_q(ref)
    align = AlignmentConfig(feedforward=False)
    # sliding weight 1 − 4e-8 at 5 cm/s (half_speed 10 µm/s): the friction part is removed in full
    controller = make(
        alignment=align, friction_estimator=FrictionEstimatorConfig(half_speed=1e-5, friction_time_constant=0.1)
    )
    _, R = ref.pose(q)
    n = unit([0.05, -0.04, 1.0])  # the inward normal, in C
    s = unit(np.cross(n, [0.3, 1.0, 0.0]))  # the sliding direction
    side = np.cross(n, s)
    v, y_des = sliding_inputs(ref, q, 0.05 * s)
    sliding = np.concatenate((-10.0 * n - 3.0 * s, np.zeros(3)))  # friction opposes the motion
    simulator, ctx = in_contact(controller, ref, q, v, sliding, y_des)
    for _ in range(400):
        step_once(simulator)
    x = hybrid_state(controller, ctx)
    assert 0.28 < x[HybridState.FRICTION] < 0.3
    slid = R.T @ x[HybridState.NORMAL_ESTIMATE]
    np.testing.assert_allclose(slid, n, atol=1e-7)
    h_dd = commanded_h_dd(ref, q, v, reevaluate(controller, ctx)[0], sliding)
    omega = ref.tool_twist(q, v)[3:]
    np.testing.assert_allclose(h_dd[3:5], alignment_command(align.kp, n) - align.kv * omega[:2], atol=1e-4)

    rest = np.zeros(6)
    for lean, held in ((0.21, True), (0.5, False)):  # tan of the static friction's lean: 12°, 26.6°
        wrench = np.concatenate((-10.0 * n - 10.0 * lean * side, np.zeros(3)))
        controller.GetInputPort("estimated_state").FixValue(ctx, np.concatenate((q, rest)))
        controller.GetInputPort("wrench_C").FixValue(ctx, wrench)
        for _ in range(20):
            step_once(simulator)
        estimate = R.T @ hybrid_state(controller, ctx)[HybridState.NORMAL_ESTIMATE]
        push = -wrench[:3] / np.linalg.norm(wrench[:3])
        h_dd = commanded_h_dd(ref, q, rest, reevaluate(controller, ctx)[0], wrench)
        np.testing.assert_allclose(h_dd[3:5], alignment_command(align.kp, estimate), atol=1e-8)
        if held:
            np.testing.assert_allclose(estimate, slid, atol=1e-15)
        else:
            mu = hybrid_state(controller, ctx)[HybridState.FRICTION]
            cone = math.degrees(math.atan(mu))
            assert math.degrees(math.acos(min(1.0, estimate @ push))) == pytest.approx(cone, abs=1e-6)
            assert abs(estimate @ s) < 1e-9  # turned in the plane of n and the push
