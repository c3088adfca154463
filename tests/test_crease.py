"""The Crease relief: its h, its exact metrics geometry (distance, normal, the ball's normal) and its mesh."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_hfp.common.errors import ScenarioError
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.surfaces.descriptions import HeightField
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.surfaces.meshes import heightfield_slab_mesh
from drake_hfp.surfaces.queries import CreaseGeometry
from drake_hfp.surfaces.reliefs import Crease

POSE = [0.1, -0.05, 0.2, 0.1, -0.15, 0.6]


def crease_field(angle_deg=25.0, concave=False, pose=POSE) -> HeightField:
    return HeightField(
        relief=Crease(angle_deg=angle_deg, concave=concave), x_range=[-0.06, 0.06], y_range=[-0.05, 0.05], pose=pose
    )


def X_TS(pose) -> RigidTransform:
    return RigidTransform(RollPitchYaw(pose[3:]), pose[:3])


def polyline_distance(p_S: np.ndarray, angle_deg: float, concave: bool) -> np.ndarray:
    """Brute force: distance in x–z to the profile sampled every 2 µm over x in [−0.2, 0.2] (the crease a sample)."""
    slope = math.tan(math.radians(angle_deg)) * (1.0 if concave else -1.0)
    xs = np.concatenate(
        [np.linspace(-0.2, 0.0, 100_001), np.linspace(0.0, 0.2 * math.cos(math.radians(angle_deg)), 100_001)]
    )
    zs = np.where(xs > 0, slope * xs, 0.0)
    return np.array([np.min(np.hypot(xs - p[0], zs - p[2])) for p in p_S])


@pytest.mark.parametrize("concave", [False, True])
@pytest.mark.parametrize("angle_deg", [15.0, 25.0, 45.0])
def test_distance_and_sign_match_a_brute_force_search(angle_deg, concave):
    """|d| equals the distance to the densely sampled profile (to 2 µm); d > 0 exactly above the graph."""
    surface = crease_field(angle_deg, concave)
    geometry = make_surface_geometry(surface)
    assert isinstance(geometry, CreaseGeometry)
    rng = np.random.default_rng(3)
    p_S = rng.uniform([-0.03, -0.04, -0.03], [0.03, 0.04, 0.03], (300, 3))
    p_T = np.array([X_TS(POSE) @ p for p in p_S])
    d = geometry.signed_distance(p_T)
    np.testing.assert_allclose(np.abs(d), polyline_distance(p_S, angle_deg, concave), atol=2e-6)
    slope = math.tan(math.radians(angle_deg)) * (1.0 if concave else -1.0)
    above = p_S[:, 2] > np.where(p_S[:, 0] > 0, slope * p_S[:, 0], 0.0)
    np.testing.assert_array_equal(d > 0, above)


@pytest.mark.parametrize("concave", [False, True])
def test_normal_is_the_gradient_of_the_signed_distance(concave):
    """Central differences of d (away from the ridge lines where it has a kink) give the normal, in T."""
    geometry = make_surface_geometry(crease_field(30.0, concave))
    rng = np.random.default_rng(5)
    p_T = np.array([X_TS(POSE) @ p for p in rng.uniform([-0.03, -0.04, -0.03], [0.03, 0.04, 0.03], (200, 3))])
    h = 1e-7
    grad = np.stack(
        [(geometry.signed_distance(p_T + h * e) - geometry.signed_distance(p_T - h * e)) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    smooth = np.linalg.norm(grad, axis=1) > 1.0 - 1e-4  # off the medial lines (a kink there: |∇d| < 1 by differences)
    assert smooth.sum() > 150
    np.testing.assert_allclose(geometry.normal(p_T)[smooth], grad[smooth], atol=1e-5)


def test_hand_values_of_the_convex_crease_and_its_rounded_ball_normal():
    """Convex 25° crease in S (identity pose): a point over the flat face, over the crease line, beyond the falling face."""
    g = make_surface_geometry(crease_field(25.0, False, pose=[0.0] * 6))
    a = math.radians(25.0)
    d, n = g.signed_distance_and_normal([-0.01, 0.0, 0.004])
    assert d == pytest.approx(0.004) and n == pytest.approx([0.0, 0.0, 1.0])
    # on the arc of radius r about the crease, between the faces' normals: d = r, normal radial
    phi = 0.4 * a
    p = 0.01 * np.array([math.sin(phi), 0.0, math.cos(phi)])
    d, n = g.signed_distance_and_normal(p)
    assert d == pytest.approx(0.01) and n == pytest.approx(p / 0.01)
    np.testing.assert_allclose(g.ball_normal(p[None], 0.01)[0], p / 0.01)
    # over the falling face, 3 mm out along its normal
    foot = 0.02 * np.array([math.cos(a), 0.0, -math.sin(a)])
    normal = np.array([math.sin(a), 0.0, math.cos(a)])
    d, n = g.signed_distance_and_normal(foot + 0.003 * normal)
    assert d == pytest.approx(0.003) and n == pytest.approx(normal)
    # inside the material 2 mm under the crease line: nearest the falling face, 2 cos a mm away
    assert g.signed_distance([0.0, 0.0, -0.002]) == pytest.approx(-0.002 * math.cos(a))


def test_concave_ball_normal_weights_the_two_contacts_by_their_depths():
    """A ball of r = 1 cm in a 30° groove: on the bisector it touches both faces equally (the bisector's normal);
    off it the deeper contact weighs more (depth²); where it reaches one face only, that face's normal; past the
    crease line, over the rising face, the flat face's contact at the corner still counts along the flat's normal."""
    a = math.radians(30.0)
    g = make_surface_geometry(crease_field(30.0, True, pose=[0.0] * 6))
    n_flat, n_rise = np.array([0.0, 0.0, 1.0]), np.array([-math.sin(a), 0.0, math.cos(a)])
    bisector = (n_flat + n_rise) / np.linalg.norm(n_flat + n_rise)
    # a centre 9 mm from both faces' planes, on the groove's bisector: n_i · c = |c| cos(a/2)
    c = 0.009 / math.cos(a / 2) * bisector
    assert c[2] == pytest.approx(0.009) and float(n_rise @ c) == pytest.approx(0.009)
    np.testing.assert_allclose(g.ball_normal(c[None], 0.01)[0], bisector, atol=1e-12)
    # 1 mm further into the flat face: depths 2 mm and 1 + cos a mm, by hand, the forces as depth²
    c2 = c - 0.001 * n_flat
    w = (0.01 - c2[2]) ** 2 * n_flat + (0.01 - float(n_rise @ c2)) ** 2 * n_rise
    np.testing.assert_allclose(g.ball_normal(c2[None], 0.01)[0], w / np.linalg.norm(w), atol=1e-12)
    # over the rising face, 8 mm from it, just past the crease line: the flat face reached at its corner (r − |c|)
    c3 = 0.0052 * np.array([math.cos(a), 0.0, math.sin(a)]) + 0.008 * n_rise
    assert c3[0] > 0 and np.linalg.norm(c3) < 0.01
    w = (0.01 - np.linalg.norm(c3)) ** 2 * n_flat + (0.01 - 0.008) ** 2 * n_rise
    np.testing.assert_allclose(g.ball_normal(c3[None], 0.01)[0], w / np.linalg.norm(w), atol=1e-12)
    # far over the flat face: that face's normal
    np.testing.assert_allclose(g.ball_normal(np.array([[-0.05, 0.0, 0.009]]), 0.01)[0], n_flat, atol=1e-12)


def test_concave_ball_normal_turns_continuously_across_the_groove():
    """A ball pressed 0.3 mm into a 25° groove, moved across it: the largest turn per step shrinks with the step
    (continuous; the nearest face's normal jumps by the full 25°), and the whole turn is 25°."""
    a = math.radians(25.0)
    g = make_surface_geometry(crease_field(25.0, True, pose=[0.0] * 6))
    for dx, most in ((1e-5, 0.5), (1e-6, 0.05)):
        xs = np.arange(-0.01, 0.01, dx)
        # the centre 9.7 mm from the nearer face: on the offset surface of the groove
        z = np.maximum(0.0097, 0.0097 / math.cos(a) + math.tan(a) * xs)
        n = g.ball_normal(np.column_stack([xs, 0 * xs, z]), 0.01)
        step = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n[1:], n[:-1]), -1, 1)))
        assert step.max() < most
        assert np.degrees(np.arccos(n[0] @ n[-1])) == pytest.approx(25.0, abs=1e-6)


def test_relief_values_and_mesh_on_the_crease_line():
    """h and ∇h by hand; the slab's top vertices lie on h and the crease line x = 0 is a grid line."""
    k = math.tan(math.radians(20.0))
    convex, concave = Crease(angle_deg=20.0), Crease(angle_deg=20.0, concave=True)
    x = np.array([-0.01, 0.0, 0.01])
    np.testing.assert_allclose(convex.h(x, 0 * x), [0.0, 0.0, -0.01 * k])
    np.testing.assert_allclose(concave.h(x, 0 * x), [0.0, 0.0, 0.01 * k])
    np.testing.assert_allclose(convex.gradient(x, 0 * x)[:, 0], [0.0, 0.0, -k])
    surface = crease_field(20.0, False, pose=[0.0] * 6)
    xs, _ = surface.grid()
    assert np.min(np.abs(xs)) < 1e-15
    mesh = heightfield_slab_mesh(surface)
    top = mesh.vertices[mesh.vertices[:, 2] > -0.04]
    np.testing.assert_allclose(top[:, 2], convex.h(top[:, 0], top[:, 1]), atol=1e-15)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("surfaces[0].relief.angle_deg=90", r"surfaces\[0\]: HeightField\.relief\.angle_deg must be in \(0, 90\)"),
        ("surfaces[0].relief.angle_deg=0", r"surfaces\[0\]: HeightField\.relief\.angle_deg must be in \(0, 90\)"),
    ],
)
def test_invalid_crease_names_the_field(override, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario("crease_convex", [override])


def test_the_scenarios_load_as_creases():
    assert load_scenario("crease_convex").surfaces[0].relief == Crease(angle_deg=25.0, concave=False)
    assert load_scenario("crease_concave").surfaces[0].relief == Crease(angle_deg=25.0, concave=True)


# The crease scenarios shortened: start 2 cm before the crease line, 0.5 s hold after the impact,
# a 5 cm slide at 4 cm/s peak (3.0-5.34 s, the crease crossed at ≈ 3.9 cm/s), 0.3 s after it.
SHORT = [
    "duration=5.65",
    "start.pose=[0.50, 0.45, 0.22, -1.6, 0.1, -0.1]",
    "trajectory[1].target=[0.50, 0.45, 0.17, -1.6, 0.1, -0.1]",
    "trajectory[2].duration=0.5",
    "trajectory[3].target=[0.55, 0.45, 0.17, -1.6, 0.1, -0.1]",
]


def misalignment_deg(log) -> np.ndarray:
    """Angle between tool z and the inward true normal, °, NaN without contact."""
    n = -log["surface_normal_T"]
    cos = np.einsum("ij,ij->i", log["tool_z_T"], n) / np.linalg.norm(log["tool_z_T"], axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.fixture(scope="module")
def crease_runs(tmp_path_factory):
    from drake_hfp.run.simulate import simulate

    runs = {}
    for name in ("crease_convex", "crease_concave"):
        out = tmp_path_factory.mktemp(name)
        result = simulate(load_scenario(name, SHORT), out / "run", quiet=True)
        runs[name] = (result, np.load(out / "run" / "log.npz"))
    return runs


@pytest.mark.parametrize("name", ["crease_convex", "crease_concave"])
def test_a_25_degree_crease_at_4_cm_s_keeps_contact_and_the_force(crease_runs, name):
    """Both creases at the defaults: no contact lost, the true normal force within ±3 N of the 10 N set point."""
    result, log = crease_runs[name]
    m = result.metrics
    assert result.status == "completed", result.reason
    assert m["contact_losses"] == 0 and m["contact_loss_events"] == []
    slide = m["segment_3"]
    assert slide["force_error_max_N"] < 3.0, slide
    assert slide["normal_force_error_max_N"] < 3.0, slide
    sel = (log["t"] >= slide["t0_s"]) & (log["t"] <= slide["t1_s"])
    assert np.all(log["in_contact"][sel])


def test_the_convex_crease_turns_the_tool_the_whole_angle(crease_runs):
    """Convex: the true normal turns 25°; the tool follows it, back under 5° within 0.45 s of the peak, 1° at the end."""
    result, log = crease_runs["crease_convex"]
    slide = result.metrics["segment_3"]
    t = log["t"]
    sel = (t >= slide["t0_s"]) & (t <= slide["t1_s"])
    turn = np.degrees(np.arccos(np.clip(log["surface_normal_T"][sel] @ log["surface_normal_T"][sel][0], -1, 1)))
    assert turn.max() == pytest.approx(25.0, abs=0.1)
    error = misalignment_deg(log)
    peak = np.argmax(np.where(sel, error, -1.0))
    assert error[peak] == pytest.approx(slide["misalignment_max_deg"])
    after = sel & (t > t[peak])
    assert t[after & (error > 5.0)].max() - t[peak] < 0.45
    assert error[sel][-1] < 1.0


def test_the_log_takes_the_balls_normal_from_a_crease_and_the_contact_points_from_others():
    """run_log.true_surface_normals: the crease's ball_normal at the centres; a plane's normal at the contact point."""
    import types

    from drake_hfp.run.log import true_surface_normals
    from drake_hfp.surfaces.descriptions import Plane

    crease = make_surface_geometry(crease_field(25.0, False, pose=[0.0] * 6))
    plane = make_surface_geometry(Plane(point=[0.0, 0.0, -1.0], normal=[0.0, 1.0, 1.0]))
    surfaces = [types.SimpleNamespace(geometry=crease), types.SimpleNamespace(geometry=plane)]
    # a contact point on the crease line (nearest the crease), a centre 7 mm out at 10° from the vertical
    centre = 0.007 * np.array([math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0))])
    far = np.array([0.0, 0.0, -0.99 * math.sqrt(2.0)])  # nearer the plane than the crease
    normals = true_surface_normals(surfaces, np.array([[0.0, 0.0, -1e-4], far]), np.array([centre, far]), 0.01)
    np.testing.assert_allclose(normals[0], centre / 0.007, atol=1e-12)
    np.testing.assert_allclose(normals[1], np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0), atol=1e-12)
