"""The surface normal from the whole wrench (drake_hfp.control.wrench_normal), against contacts built by hand."""

import math

import numpy as np
import pytest
from controller_helpers import hybrid_state, reevaluate, step_once
from test_controllers import GAINS, configuration, drive_to_contact, make, ref  # noqa: F401 (fixture)

from drake_hfp.control.wrench_normal import (
    contact_lever,
    inertial_moment_into,
    lean_gate,
    lean_into,
    lever_sample,
    push_direction_into,
    refined_lever,
    update_held_normal,
)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _contact_wrench(d, normal_force, friction, rho):
    """(f, τ) about the ball centre of a contact at ρ d: f = −N d + f_t (f_t ⟂ d), τ = ρ d × f."""
    f = -normal_force * d + friction
    return f, rho * np.cross(d, f)


@pytest.mark.parametrize("seed", range(5))
def test_the_push_direction_is_recovered_whatever_the_friction(seed):
    """A contact at a random d with friction inside the cone (μ up to 0.8, any direction in the tangent plane)
    gives back d from (f, τ) alone, while −f̂ is off by atan μ."""
    rng = np.random.default_rng(seed)
    d = _unit(rng.normal(size=3))
    tangent = _unit(np.cross(d, rng.normal(size=3)))
    mu, N, rho = rng.uniform(0.1, 0.8), rng.uniform(2.0, 20.0), 0.0082
    f, tau = _contact_wrench(d, N, mu * N * tangent, rho)
    lean, out = np.empty(3), np.empty(3)
    size = lean_into(f, tau, rho, lean)
    assert size == pytest.approx(math.sin(math.atan(mu)), rel=1e-12)
    push_direction_into(f, lean, 1.0, math.sin(math.radians(60.0)), out)
    np.testing.assert_allclose(out, d, atol=1e-12)
    off = math.degrees(math.acos(np.dot(-_unit(f), d)))
    assert off == pytest.approx(math.degrees(math.atan(mu)), rel=1e-9)


def test_a_spin_about_the_normal_does_not_lean_it():
    """A torsional friction moment along the force adds nothing to the lean (f × τ_∥ = 0)."""
    f = np.array([0.0, 0.0, 10.0])
    lean = np.empty(3)
    assert lean_into(f, np.array([0.0, 0.0, 0.02]), 0.008, lean) == 0.0


def test_the_gate_and_the_clip_shape_the_lean():
    """Gate 0 gives −f̂, gate 1/2 half the lean's sine; a lean past the clip is held at it; all unit."""
    d = _unit([0.3, 0.0, 1.0])
    f, tau = _contact_wrench(d, 10.0, np.array([0.0, 0.0, 0.0]), 0.008)
    f = f + np.array([2.0, 0.0, 0.0]) - np.dot([2.0, 0.0, 0.0], d) * d  # friction in the tangent plane
    tau = 0.008 * np.cross(d, f)
    lean, out = np.empty(3), np.empty(3)
    size = lean_into(f, tau, 0.008, lean)
    push_direction_into(f, lean, 0.0, 1.0, out)
    np.testing.assert_allclose(out, -_unit(f), atol=1e-12)
    assert push_direction_into(f, lean, 0.5, 1.0, out) == pytest.approx(0.5 * size)
    assert np.linalg.norm(out) == pytest.approx(1.0)
    assert push_direction_into(f, lean, 1.0, 0.5 * size, out) == pytest.approx(0.5 * size)
    assert np.linalg.norm(out) == pytest.approx(1.0)


def test_the_lever_is_the_radius_less_the_sink():
    """|f| = π E δ²: 10 N on a 1 MPa ball sinks it 1.784 mm; a rigid ball does not sink."""
    assert contact_lever(0.01, 1e6, 10.0) == pytest.approx(0.01 - math.sqrt(10.0 / (math.pi * 1e6)), rel=1e-12)
    assert contact_lever(0.01, 0.0, 10.0) == 0.01


def test_the_gate_by_force_share_and_time():
    """g_f a smooth step in |f|, g_i falls with |M_in| / (ρ |f|) to 0 at max_share, g_t the ramp."""
    assert lean_gate(0.3, 0.3, 2.0, 0.0, 0.08, 0.25, 1.0) == 0.0
    assert lean_gate(2.0, 0.3, 2.0, 0.0, 0.08, 0.25, 1.0) == 1.0
    assert lean_gate(1.15, 0.3, 2.0, 0.0, 0.08, 0.25, 1.0) == pytest.approx(0.5)
    assert lean_gate(5.0, 0.3, 2.0, 0.01, 0.08, 0.25, 1.0) == pytest.approx(0.5)  # share 1/8 of 1/4
    assert lean_gate(5.0, 0.3, 2.0, 0.02, 0.08, 0.25, 1.0) == 0.0  # share 1/4: dropped
    assert lean_gate(5.0, 0.3, 2.0, 0.0, 0.08, 0.25, 0.25) == pytest.approx(0.25)


def test_the_held_normal_moves_by_the_gated_step_and_stays_unit():
    held = np.array([0.0, 0.0, 1.0])
    update_held_normal(held, _unit([1.0, 0.0, 1.0]), 0.0)
    np.testing.assert_array_equal(held, [0.0, 0.0, 1.0])
    update_held_normal(held, _unit([1.0, 0.0, 1.0]), 1.0)
    np.testing.assert_allclose(held, _unit([1.0, 0.0, 1.0]), atol=1e-15)
    held = np.array([0.0, 0.0, 1.0])
    update_held_normal(held, np.array([1.0, 0.0, 0.0]), 0.5)
    np.testing.assert_allclose(held, _unit([0.5, 0.0, 0.5]), atol=1e-15)


def test_the_lever_sample_solves_n_dot_v_zero():
    """A ball sliding tangent to the surface (v ⟂ d) with friction against the motion: e = A − ρ₀ B vanishes at
    the true lever, and the least-squares correction over samples recovers it from a wrong ρ₀."""
    rng = np.random.default_rng(7)
    rho_true, rho0 = 0.00707, 0.0082
    sums = np.zeros(2)
    for _ in range(50):
        d = _unit(rng.normal(size=3) * [0.2, 0.2, 0.0] + [0, 0, 1])
        v = np.cross(d, rng.normal(size=3))
        v *= 0.03 / np.linalg.norm(v)
        f = -10.0 * d - 3.0 * v / np.linalg.norm(v)  # μ 0.3 against the slide
        tau = rho_true * np.cross(d, f)
        e, b = lever_sample(v, f, tau, rho_true)
        assert abs(e) < 1e-9 * abs(b) + 1e-15
        e, b = lever_sample(v, f, tau, rho0)
        sums += [e * b, b * b]
    assert refined_lever(rho0, sums / 50, 0.0, 0.01) == pytest.approx(rho_true, rel=0.02)
    assert refined_lever(rho0, np.array([-1.0, 1.0]), 0.0, 0.01) == pytest.approx(2 * rho0 - 0.01)  # the clip
    assert refined_lever(rho0, np.zeros(2), 1e-7, 0.01) == rho0  # nothing slid: the prior


def test_the_inertial_moment_is_euler_shifted_to_the_ball_centre():
    """r × m a + I α + ω × I ω against a rigid body's moment summed over point masses."""
    rng = np.random.default_rng(3)
    points = rng.normal(scale=0.02, size=(6, 3)) + np.array([0.0, 0.0, 0.04])
    masses = rng.uniform(0.01, 0.1, size=6)
    omega, alpha, a_C = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    # Each point's acceleration a_C + α × p + ω × (ω × p); the moment about C of m a over the points.
    expected = sum(
        m * np.cross(p, a_C + np.cross(alpha, p) + np.cross(omega, np.cross(omega, p))) for m, p in zip(masses, points)
    )
    mass = masses.sum()
    r = (masses[:, None] * points).sum(0) / mass
    inertia = sum(m * (np.dot(p - r, p - r) * np.eye(3) - np.outer(p - r, p - r)) for m, p in zip(masses, points))
    a_cm = a_C + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    out = np.empty(3)
    inertial_moment_into(mass * a_cm, r, inertia, omega, alpha, out)
    np.testing.assert_allclose(out, expected, rtol=1e-10, atol=1e-14)


def test_tool_hybrid_turns_tool_z_to_the_wrench_normal_not_the_leaned_force(ref):
    """ToolHybrid at rest (inputs fixed, so the tool's predicted inertia is off), pressed at a contact whose normal is 12° off tool z with friction leaning the force a
    further 16° (μ 0.3, inside the cone), the moment ρ d × f about the ball centre: after the switch the held
    normal converges on the true push direction d (in T), the tilt command turns tool z toward d by
    Kp_al · angle (not toward −f̂), and the force loop regulates f · d."""
    from drake_hfp.control.hybrid import HybridState
    from drake_hfp.control.hybrid_config import ForceLoopConfig
    from drake_hfp.control.surface_config import SurfaceFollowingConfig
    from drake_hfp.control.tool_options import WrenchNormalConfig
    from drake_hfp.systems.controllers.tool_hybrid import AlignmentConfig, ContactLossConfig

    q = configuration(ref, "tilted")
    p, R = ref.pose(q)
    d = _unit([math.sin(math.radians(12.0)), 0.0, math.cos(math.radians(12.0))])  # in C
    tangent = _unit(np.cross(d, [0.0, 1.0, 0.0]))
    normal = WrenchNormalConfig(
        enabled=True, ball_radius=0.01, ball_modulus=0.0, settle_time=0.0, filter_time=0.0, max_inertial_share=1.0
    )
    rho = 0.01  # modulus 0: a rigid ball, ρ = r
    f, tau = _contact_wrench(d, 10.0, 3.0 * tangent, rho)
    assert math.degrees(math.acos(np.dot(-_unit(f), d))) == pytest.approx(math.degrees(math.atan(0.3)))
    align = AlignmentConfig(kp=150.0, kv=25.0, feedforward=False)
    force = ForceLoopConfig()
    controller = make(
        "tool_hybrid",
        GAINS,
        contact_loss=ContactLossConfig(inertia_compensation=False),  # fixed inputs: the commanded ν is not done
        alignment=align,
        force=force,
        wrench_normal=normal,
        surface_following=SurfaceFollowingConfig(enabled=False),
    )
    simulator, ctx = drive_to_contact(
        controller,
        ref,
        q,
        np.zeros(6),
        np.concatenate((f, tau)),
        f_des=10.0,
        y_des=np.concatenate((p, [0.0, 0.0, 0.0])),
    )
    for _ in range(40):
        step_once(simulator)
    held = hybrid_state(controller, ctx)[HybridState.NORMAL_ESTIMATE]
    np.testing.assert_allclose(held, R @ d, atol=1e-9)
    tau_out, copy = reevaluate(controller, ctx)
    h_dd = ref.tool_accel(q, np.zeros(6), ref.implied_qddot(q, np.zeros(6), tau_out, np.concatenate((f, tau))))
    axis = np.cross([0.0, 0.0, 1.0], d)
    angle = math.atan2(np.linalg.norm(axis), d[2])
    axis /= np.linalg.norm(axis)
    np.testing.assert_allclose(h_dd[3:5], align.kp * angle * axis[:2], atol=1e-7)
    integral = hybrid_state(controller, copy)[HybridState.INTEGRAL][0]
    along = -np.dot(f, d)  # the normal force, 10 N
    assert along == pytest.approx(10.0)
    # f_c = (f · d) d: the loop's push −f_c,z = (−f · d) d_z
    assert h_dd[2] == pytest.approx(force.kpf * (10.0 - along * d[2]) + force.kif * integral, abs=1e-7)


def test_the_measured_inertia_is_that_of_the_twist_change():
    """measure_inertia: the first update only records ḣ; the next gives m a_cm and the moment of the
    acceleration (ḣ_k − ḣ_{k−1}) / T, against inertial_force_into / inertial_moment_into called directly."""
    from drake_hfp.control.contact_loss import inertial_force_into, measure_inertia
    from drake_hfp.control.hybrid import initial_hybrid_state
    from drake_hfp.control.vectors import P_SIZE, P, X

    p = np.zeros(P_SIZE)
    p[P.LOAD_M], p[P.LOAD_R] = 0.35, [0.001, -0.002, 0.042]
    inertia = np.diag([1.9e-4, 1.8e-4, 1.6e-4])
    p[P.LOAD_I] = inertia.ravel()
    x = initial_hybrid_state()
    h0 = np.array([0.01, -0.02, 0.003, 0.4, -0.3, 0.1])
    h1 = h0 + np.array([0.002, 0.001, -0.0005, 0.05, 0.02, -0.01])
    measure_inertia(p, x, h0, 0.001)
    assert np.all(x[X.MEASURED_INERTIA] == 0.0)
    measure_inertia(p, x, h1, 0.001)
    accel = (h1 - h0) / 0.001
    force, moment = np.empty(3), np.empty(3)
    inertial_force_into(0.35, p[P.LOAD_R], h1[:3], h1[3:], accel[:3], accel[3:], force)
    inertial_moment_into(force, p[P.LOAD_R], inertia, h1[3:], accel[3:], moment)
    np.testing.assert_allclose(x[X.MEASURED_INERTIA], np.concatenate((force, moment)), rtol=1e-12)
    assert np.abs(moment).max() > 1e-4  # an angular acceleration of 50 rad/s² is felt
