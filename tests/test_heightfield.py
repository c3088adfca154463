"""HeightField surfaces: reliefs (h, ∇h, ∇²h), the slab mesh, the analytic metrics, YAML, and a press on each."""

import math
import pathlib

import numpy as np
import pytest
from mesh_reference import signed_distance as mesh_signed_distance
from pydrake.math import RigidTransform, RollPitchYaw
from test_surfaces import assert_watertight_outward

from drake_hfp.common.errors import ScenarioError
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.surfaces.descriptions import HeightField, SurfaceError
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.surfaces.meshes import heightfield_slab_mesh
from drake_hfp.surfaces.queries import HeightFieldGeometry, MeshGeometry
from drake_hfp.surfaces.reliefs import Dome, Ridge, Saddle, TiltedPlane, Waves, graph_curvatures

RELIEFS = {
    "waves": Waves(amplitude=0.01, wavelength=0.12, phase=0.4),
    "egg_crate": Waves(amplitude=0.006, wavelength=0.1, wavelength_y=0.15),
    "ridge": Ridge(height=0.02, width=0.04),
    "saddle": Saddle(radius_x=0.15, radius_y=0.25),
    "dome": Dome(radius=0.3),
    "tilted_plane": TiltedPlane(slope_deg=25.0),
}
POSE = [0.1, -0.05, 0.2, 0.1, -0.15, 0.6]


def field(name, **kwargs) -> HeightField:
    return HeightField(relief=RELIEFS[name], x_range=[-0.1, 0.12], y_range=[-0.08, 0.1], **kwargs)


@pytest.mark.parametrize("name", list(RELIEFS))
def test_gradient_and_hessian_match_finite_differences(name):
    """∇h and ∇²h of every relief equal central differences of h and ∇h (1e-6 m steps)."""
    relief = RELIEFS[name]
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.1, 0.1, 50), rng.uniform(-0.1, 0.1, 50)
    step = 1e-6
    fd_grad = np.stack(
        [
            (relief.h(x + step, y) - relief.h(x - step, y)) / (2 * step),
            (relief.h(x, y + step) - relief.h(x, y - step)) / (2 * step),
        ],
        axis=-1,
    )
    np.testing.assert_allclose(relief.gradient(x, y), fd_grad, atol=1e-7)
    fd_hess = np.stack(
        [
            (relief.gradient(x + step, y) - relief.gradient(x - step, y)) / (2 * step),
            (relief.gradient(x, y + step) - relief.gradient(x, y - step)) / (2 * step),
        ],
        axis=-2,
    )
    np.testing.assert_allclose(relief.hessian(x, y), fd_hess, atol=1e-5)
    np.testing.assert_allclose(relief.hessian(x, y), np.swapaxes(relief.hessian(x, y), -1, -2))


def test_relief_hand_values():
    """Heights at chosen points: the sine, the Gaussian crest, the saddle, the cap's rim, the slope."""
    assert Waves(amplitude=0.01, wavelength=0.2).h(0.05, 0.3) == pytest.approx(0.01)
    assert Waves(amplitude=0.01, wavelength=0.2, wavelength_y=0.4).h(0.05, 0.1) == pytest.approx(0.01)
    assert Ridge(height=0.02, width=0.05).h(0.05, 1.0) == pytest.approx(0.02 * math.exp(-0.5))
    assert Saddle(radius_x=0.2, radius_y=0.1).h(0.1, 0.1) == pytest.approx(0.025 - 0.05)
    assert Dome(radius=0.3).h(0.3 * math.sin(0.5), 0.0) == pytest.approx(0.3 * (math.cos(0.5) - 1.0))
    assert TiltedPlane(slope_deg=30.0).h(0.2, -1.0) == pytest.approx(0.2 * math.tan(math.radians(30.0)))


def test_slope_and_radius_of_curvature_hand_values():
    """max_slope_deg and min_radius_of_curvature against the closed forms of each relief."""
    wave = HeightField(relief=Waves(amplitude=0.01, wavelength=0.2), x_range=[-0.1, 0.1], y_range=[0, 0.1])
    assert wave.max_slope_deg() == pytest.approx(math.degrees(math.atan(2 * math.pi * 0.01 / 0.2)), rel=1e-4)
    assert wave.min_radius_of_curvature() == pytest.approx(0.2**2 / (4 * math.pi**2 * 0.01), rel=1e-3)
    ridge = HeightField(relief=Ridge(height=0.02, width=0.05), x_range=[-0.1, 0.1], y_range=[0, 0.1])
    assert ridge.min_radius_of_curvature() == pytest.approx(0.05**2 / 0.02, rel=1e-3)
    saddle = HeightField(relief=Saddle(radius_x=0.2, radius_y=0.3), x_range=[-0.01, 0.01], y_range=[-0.01, 0.01])
    assert saddle.min_radius_of_curvature() == pytest.approx(0.2, rel=2e-3)
    dome = HeightField(relief=Dome(radius=0.3), x_range=[-0.1, 0.1], y_range=[-0.1, 0.1])
    assert dome.min_radius_of_curvature() == pytest.approx(0.3, rel=1e-9)
    assert dome.max_slope_deg() == pytest.approx(math.degrees(math.asin(math.hypot(0.1, 0.1) / 0.3)), rel=1e-9)
    plane = HeightField(relief=TiltedPlane(slope_deg=25.0))
    assert plane.max_slope_deg() == pytest.approx(25.0) and plane.min_radius_of_curvature() == math.inf


def test_graph_curvatures_of_a_sphere_and_a_cylinder():
    """A sphere of radius R has both principal curvatures 1/R at every point; a cylinder 1/R and 0."""
    dome = Dome(radius=0.5)
    x, y = np.array([0.0, 0.2, -0.1]), np.array([0.0, 0.1, 0.3])
    np.testing.assert_allclose(graph_curvatures(dome.gradient(x, y), dome.hessian(x, y)), 2.0, rtol=1e-12)
    R = 0.4
    h = lambda x: np.sqrt(R**2 - x**2)  # noqa: E731  (cylinder along y)
    g = np.stack([-x / h(x), 0 * x], axis=-1)
    H = np.zeros((3, 2, 2))
    H[:, 0, 0] = -(R**2) / h(x) ** 3
    np.testing.assert_allclose(graph_curvatures(g, H), np.stack([0 * x, 0 * x + 1 / R], axis=-1), atol=1e-12)


@pytest.mark.parametrize("name", list(RELIEFS))
def test_slab_mesh_is_closed_outward_and_its_top_is_on_h(name):
    """The slab is watertight with outward faces, has 2 n_x n_y + 6 (n_x + n_y) triangles, top vertices on h."""
    surface = field(name, facet=0.01)
    mesh = heightfield_slab_mesh(surface)
    assert_watertight_outward(mesh)
    xs, ys = surface.grid()
    nx, ny = len(xs) - 1, len(ys) - 1
    assert mesh.num_triangles == 2 * nx * ny + 6 * (nx + ny) == surface.num_triangles()
    assert np.max(np.diff(xs)) <= surface.facet + 1e-12 and np.max(np.diff(ys)) <= surface.facet + 1e-12
    top = mesh.vertices[: len(xs) * len(ys)]
    np.testing.assert_allclose(top[:, 2], surface.relief.h(top[:, 0], top[:, 1]), atol=1e-15)
    assert mesh.vertices[:, 2].min() == pytest.approx(top[:, 2].min() - surface.thickness)


def test_noise_is_seeded_and_the_metrics_use_the_noisy_mesh():
    """noise_std moves the top by the seeded draws (std ≈ noise_std); same seed, same mesh; metrics from the mesh."""
    clean = heightfield_slab_mesh(field("waves", facet=0.005))
    noisy = heightfield_slab_mesh(field("waves", facet=0.005, noise_std=2e-4, noise_seed=7))
    again = heightfield_slab_mesh(field("waves", facet=0.005, noise_std=2e-4, noise_seed=7))
    other = heightfield_slab_mesh(field("waves", facet=0.005, noise_std=2e-4, noise_seed=8))
    n_top = len(field("waves", facet=0.005).grid()[0]) * len(field("waves", facet=0.005).grid()[1])
    dz = noisy.vertices[:n_top, 2] - clean.vertices[:n_top, 2]
    assert np.std(dz) == pytest.approx(2e-4, rel=0.1) and abs(np.mean(dz)) < 3e-5
    np.testing.assert_array_equal(noisy.vertices, again.vertices)
    assert not np.array_equal(noisy.vertices, other.vertices)
    assert_watertight_outward(noisy)
    surface = field("waves", facet=0.005, noise_std=2e-4, noise_seed=7, pose=POSE)
    geometry = make_surface_geometry(surface)
    assert isinstance(geometry, MeshGeometry)
    X_TS = RigidTransform(RollPitchYaw(POSE[3:]), POSE[:3])
    p_S = noisy.vertices[:200:7] + [0.0, 0.0, 0.003]
    d_ref, _ = mesh_signed_distance(noisy.vertices, noisy.faces, p_S)
    np.testing.assert_allclose(
        geometry.signed_distance(p_S @ X_TS.rotation().matrix().T + X_TS.translation()), d_ref, atol=1e-12
    )


def brute_force_distance(relief, p, lo=-0.16, hi=0.16, n=801, m=81):
    """Distance from points p (N, 3) to the graph by search: the nearest of an n × n sample over [lo, hi]², then
    the nearest of an m × m sample of ±2 steps around it (steps 0.4 mm, then 10 µm)."""
    from scipy.spatial import cKDTree

    inside = getattr(relief, "inside", lambda x, y: np.ones_like(x, dtype=bool))
    xs = np.linspace(lo, hi, n)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    keep = inside(X, Y)
    coarse = np.stack([X[keep], Y[keep], relief.h(X[keep], Y[keep])], axis=1)
    _, k = cKDTree(coarse).query(p)
    step = xs[1] - xs[0]
    local = np.linspace(-2 * step, 2 * step, m)
    dx, dy = np.meshgrid(local, local, indexing="ij")
    x = coarse[k, 0, None] + dx.ravel()
    y = coarse[k, 1, None] + dy.ravel()
    ok = inside(x, y)
    z = relief.h(np.where(ok, x, 0.0), np.where(ok, y, 0.0))
    d = np.sqrt((x - p[:, 0, None]) ** 2 + (y - p[:, 1, None]) ** 2 + (z - p[:, 2, None]) ** 2)
    return np.min(np.where(ok, d, np.inf), axis=1)


@pytest.mark.parametrize("name", list(RELIEFS))
def test_closest_point_matches_a_brute_force_search_on_the_graph(name):
    """Points within 3 cm above and below the posed surface: distance, sign, normal as a fine brute-force search."""
    surface = field(name, pose=POSE)
    geometry = make_surface_geometry(surface)
    assert isinstance(geometry, HeightFieldGeometry)
    relief = surface.relief
    rng = np.random.default_rng(11)
    x, y = rng.uniform(-0.09, 0.11, 300), rng.uniform(-0.07, 0.09, 300)
    offset = rng.uniform(-0.03, 0.03, 300)
    g = relief.gradient(x, y)
    n = np.column_stack([-g, np.ones(300)]) / np.sqrt(1 + np.sum(g * g, axis=1))[:, None]
    p_S = np.column_stack([x, y, relief.h(x, y)]) + offset[:, None] * n
    X_TS = RigidTransform(RollPitchYaw(POSE[3:]), POSE[:3])
    R, t = X_TS.rotation().matrix(), X_TS.translation()
    d, normal_T = geometry.signed_distance_and_normal(p_S @ R.T + t)
    d_brute = brute_force_distance(relief, p_S)
    assert np.all(np.abs(d) <= d_brute + 1e-12)  # never farther than a sample of the graph
    np.testing.assert_allclose(np.abs(d), d_brute, atol=1e-6)  # the search's sampling error
    above = p_S[:, 2] > relief.h(p_S[:, 0], p_S[:, 1])
    assert np.all((d > 0) == above)
    # The normal is the graph's at the closest point, and p lies along it.
    u = geometry.closest_xy(p_S)
    gu = relief.gradient(u[:, 0], u[:, 1])
    n_u = np.column_stack([-gu, np.ones(300)]) / np.sqrt(1 + np.sum(gu * gu, axis=1))[:, None]
    np.testing.assert_allclose(normal_T @ R, n_u, atol=1e-12)
    c = np.column_stack([u, relief.h(u[:, 0], u[:, 1])])
    np.testing.assert_allclose(p_S - c, d[:, None] * n_u, atol=1e-10)


def test_closest_point_on_a_crest_from_beyond_its_centre_of_curvature():
    """Above the ridge's crest, closer than its 8 cm radius of curvature: the crest; points far off it too."""
    g = make_surface_geometry(HeightField(relief=Ridge(height=0.02, width=0.04)))
    np.testing.assert_allclose(g.signed_distance([[0.0, 0.0, 0.05], [0.0, 0.03, -0.01]]), [0.03, -0.03], atol=1e-12)
    np.testing.assert_allclose(g.normal([0.0, 0.0, 0.05]), [0.0, 0.0, 1.0], atol=1e-12)


@pytest.mark.parametrize(
    "surface, field_path",
    [
        (HeightField(relief=Waves(wavelength=0.0)), "HeightField.relief.wavelength"),
        (HeightField(relief=Waves(amplitude=-0.01)), "HeightField.relief.amplitude"),
        (HeightField(relief=Ridge(width=-1.0)), "HeightField.relief.width"),
        (HeightField(relief=Saddle(radius_y=0.0)), "HeightField.relief.radius_y"),
        (HeightField(relief=Dome(radius=0.2)), "HeightField.x_range, y_range: the rectangle reaches 0.2121 m"),
        (HeightField(relief=TiltedPlane(slope_deg=90.0)), "HeightField.relief.slope_deg"),
        (HeightField(x_range=[0.1, 0.1]), "HeightField.x_range"),
        (HeightField(thickness=0.0), "HeightField.thickness"),
        (HeightField(facet=0.1), "HeightField.facet = 0.1 m is more than a quarter"),
        (HeightField(facet=0.0002), "HeightField.facet = 0.0002 m gives 4,518,000 triangles"),
        (HeightField(noise_std=-1e-4), "HeightField.noise_std"),
        (HeightField(noise_seed=-1), "HeightField.noise_seed"),
        (HeightField(pose=[0.0, 0.0]), "HeightField.pose"),
    ],
)
def test_invalid_height_field_names_the_field(surface, field_path):
    """A bad value is a SurfaceError whose message names the field (and the triangle count)."""
    with pytest.raises(SurfaceError, match=field_path.replace(".", r"\.").replace("(", r"\(")):
        surface.validate()


SCENARIO = """\
duration: 4.0
task_frame: {{offset: [0.1, 0.1, -0.2], yaw: 2.1363}}
start: {{pose: [0.4, 0.5, 0.2, -1.6, 0.1, -0.1]}}
surfaces:
  - !HeightField
    relief: {relief}
    x_range: [-0.08, 0.08]
    y_range: [-0.08, 0.08]
    facet: 0.004
    noise_std: {noise}
    pose: [0.4, 0.5, {z}, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {{}}
trajectory:
  - !Hold {{duration: 0.5}}
  - !Line {{target: [0.4, 0.5, 0.16, -1.6, 0.1, -0.1], duration: 2.0}}
  - !Hold {{duration: 1.5}}
force: !Constant {{value_N: 10.0}}
sensor: {{gravity_compensation: true}}
outputs: {{figures: false, meshcat: false, progress: false, metrics: {{settle_time: 1.0}}}}
"""
PRESS = {  # relief YAML, h(0, 0): the press point is S's origin, its top 1 cm under the start's ball bottom
    "waves": ("!Waves {amplitude: 0.005, wavelength: 0.1, phase: 0.3}", 0.005 * math.sin(0.3)),
    "ridge": ("!Ridge {height: 0.01, width: 0.04}", 0.01),
    "saddle": ("!Saddle {radius_x: 0.15, radius_y: 0.3}", 0.0),
    "dome": ("!Dome {radius: 0.2}", 0.0),
    "tilted_plane": ("!TiltedPlane {slope_deg: 10.0}", 0.0),
    "scanned_waves": ("!Waves {amplitude: 0.005, wavelength: 0.1, phase: 0.3}", 0.005 * math.sin(0.3)),
}


@pytest.mark.parametrize("name", list(PRESS))
def test_press_on_each_kind(tmp_path, name):
    """Approach and press 10 N on each kind (a noisy scan too): contact, force held (RMS < 0.5 N), tool on the normal."""
    relief, h0 = PRESS[name]
    noise = 1e-4 if name.startswith("scanned") else 0.0
    path = tmp_path / "press.yaml"
    path.write_text(SCENARIO.format(relief=relief, noise=noise, z=0.18 - h0))
    result = simulate(load_scenario(path), tmp_path / "run", quiet=True)
    m = result.metrics
    assert result.status == "completed", result.reason
    assert m["t_switch_s"] is not None and m["contact_losses"] == 0
    assert m["force_error_rms_N"] < 0.5, m
    # On the scan the truth is the noisy mesh: its facets (4 mm) tilt by ≈ atan(√2 · 0.1 mm / 4 mm) ≈ 2° about
    # the smooth relief the tool aligns with over its contact patch.
    assert m["misalignment_rms_deg"] < (4.0 if noise else 1.0), m
    log = np.load(tmp_path / "run" / "log.npz")
    assert np.all(np.isfinite(log["surface_normal_T"][log["in_contact"] & (log["t"] > 3.0)]))


def test_set_reaches_the_relief(tmp_path):
    """--set surfaces[0].relief.amplitude and a whole relief by tag; a bad relief value names the field."""
    path = tmp_path / "press.yaml"
    path.write_text(SCENARIO.format(relief="!Waves {amplitude: 0.005, wavelength: 0.1}", noise=0.0, z=0.18))
    s = load_scenario(path, ["surfaces[0].relief.amplitude=0.01"])
    assert s.surfaces[0].relief == Waves(amplitude=0.01, wavelength=0.1)
    s = load_scenario(path, ["surfaces[0].relief=!Ridge {height: 0.01, width: 0.03}"])
    assert s.surfaces[0].relief == Ridge(height=0.01, width=0.03)
    with pytest.raises(ScenarioError, match=r"surfaces\[0\]: HeightField\.relief\.wavelength must be > 0"):
        load_scenario(path, ["surfaces[0].relief.wavelength=0"])
    (tmp_path / "bad.yaml").write_text(path.read_text().replace("!Waves", "!Bump"))
    with pytest.raises(
        ScenarioError, match=r"surfaces\[0\]\.relief: unknown kind !Bump; allowed: !Crease, !Dome, !Ridge"
    ):
        load_scenario(tmp_path / "bad.yaml")


EXAMPLE = "package://drake_hfp/models/surfaces/waves_200mm.stl"


def test_shipped_example_stl_is_what_the_tool_writes():
    """models/surfaces/waves_200mm.stl is tools/make_surface_example.py's output, byte for byte."""
    import runpy

    from drake_hfp.common.resources import MODELS_DIR

    tool = runpy.run_path(str(pathlib.Path(__file__).resolve().parents[1] / "tools" / "make_surface_example.py"))
    assert (MODELS_DIR / "surfaces" / "waves_200mm.stl").read_bytes() == tool["stl_bytes"]()
    assert tool["SURFACE"].max_slope_deg() < 30.0 and tool["SURFACE"].min_radius_of_curvature() > 0.06


def test_shipped_example_stl_in_millimetres_loads_with_scale():
    """The example STL read with scale 0.001: closed, outward, 0.2 m wide, its top on the waves it was made from."""
    from drake_hfp.surfaces.descriptions import UserMesh
    from drake_hfp.surfaces.kinds import make_surface_mesh

    mesh = make_surface_mesh(UserMesh(file=EXAMPLE, scale=0.001))
    assert_watertight_outward(mesh)
    np.testing.assert_allclose(np.ptp(mesh.vertices[:, :2], axis=0), [0.2, 0.2], atol=1e-7)
    waves = Waves(amplitude=0.006, wavelength=0.15, wavelength_y=0.2)
    top = mesh.vertices[mesh.vertices[:, 2] > -0.006 - 1e-6]
    np.testing.assert_allclose(top[:, 2], waves.h(top[:, 0], top[:, 1]), atol=1e-7)  # float32 in mm


def test_shipped_example_stl_gives_hydroelastic_contact_on_a_crest():
    """The ball pressed 3 mm into a crest of the example (normal straight up): one hydroelastic contact, force up."""
    import dataclasses

    from test_surfaces import CASES, build_and_press

    from drake_hfp.surfaces.descriptions import UserMesh

    crest = np.array([0.5, 0.35, -0.2])  # T; the crest (x, y) = (λ/4, λ_y/4) of the example's frame
    pose = [crest[0] - 0.0375, crest[1] - 0.05, crest[2] - 0.006, 0.0, 0.0, 0.0]
    case = dataclasses.replace(CASES["box_table"], surface=UserMesh(file=EXAMPLE, scale=0.001, pose=pose))
    results, handle, ball_id, X_WT, X_TC = build_and_press(case)
    assert results.num_hydroelastic_contacts() == 1 and results.num_point_pair_contacts() == 0
    f_T = X_WT.rotation().inverse().multiply(handle.contact_force_W(results, ball_id))
    assert np.linalg.norm(f_T) > 1.0 and math.degrees(math.acos(f_T[2] / np.linalg.norm(f_T))) < 2.0
    assert handle.geometry.signed_distance(X_TC.translation()) == pytest.approx(0.007, abs=5e-4)
