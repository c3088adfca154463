"""An open scan (the top sheet of the shipped waves part, its sides and bottom removed) is the closed part.

The sheet is closed into a slab below it (drake_hfp.surfaces.repairs): its distances and normals on the
top side are the closed part's, and a short closed-loop slide gives the closed part's metrics.
"""

import textwrap

import numpy as np
import pytest
import trimesh

from drake_hfp.common.resources import MODELS_DIR
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.surfaces.descriptions import UserMesh
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.surfaces.repairs import load_user_mesh

WAVES = MODELS_DIR / "surfaces" / "waves_200mm.stl"  # closed, mm, 30 mm thick under its lowest point
POSE = [0.5, 0.4, 0.174, 0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def scan(tmp_path_factory):
    """waves_200mm.stl without its sides and bottom (the triangles facing less than 60° from up): a binary STL."""
    part = trimesh.load_mesh(WAVES, process=False)
    part.merge_vertices()
    top = part.face_normals[:, 2] > 0.5
    sheet = trimesh.Trimesh(part.vertices, part.faces[top], process=False)
    sheet.remove_unreferenced_vertices()
    path = tmp_path_factory.mktemp("scan") / "waves_scan.stl"
    path.write_bytes(sheet.export(file_type="stl"))
    return path


def test_scan_is_the_open_top_sheet(scan):
    """The scan is open (its 320 boundary edges), and is closed with the part's 12 800 top triangles."""
    loaded = load_user_mesh(UserMesh(file=str(scan), scale=0.001, thickness=0.03))
    (note,) = loaded.repairs
    assert "an open sheet (320 boundary edges)" in note and "flat base is 30 mm" in note
    assert loaded.mesh.num_triangles == 2 * 12800 + 2 * 320
    part = load_user_mesh(UserMesh(file=str(WAVES), scale=0.001)).mesh
    assert loaded.mesh.signed_volume() == pytest.approx(part.signed_volume(), rel=1e-9)


def test_scan_distances_and_normals_are_the_closed_parts(scan):
    """Above, on and just under the top, and beside the part: the scan's distance and normal are the part's."""
    rng = np.random.default_rng(7)
    p_T = np.column_stack(
        [
            0.5 + rng.uniform(-0.12, 0.12, 3000),
            0.4 + rng.uniform(-0.12, 0.12, 3000),
            0.174 + rng.uniform(-0.01, 0.03, 3000),
        ]
    )
    closed = make_surface_geometry(UserMesh(file=str(WAVES), scale=0.001, pose=POSE))
    opened = make_surface_geometry(UserMesh(file=str(scan), scale=0.001, pose=POSE, thickness=0.03))
    d_closed, n_closed = closed.signed_distance_and_normal(p_T)
    d_scan, n_scan = opened.signed_distance_and_normal(p_T)
    assert (d_closed > 0).sum() > 1000 and (d_closed < 0).sum() > 300  # both sides of the top are tried
    np.testing.assert_allclose(d_scan, d_closed, atol=1e-12)
    np.testing.assert_allclose(n_scan, n_closed, atol=1e-9)


# diagrams/user_mesh.yaml, shortened: the approach, then a 3 cm diagonal over the egg-crate at 4 cm/s.
SLIDE = textwrap.dedent("""\
    description: "waves part: closed or open scan"
    duration: 3.9
    task_frame: {offset: [0.4065, -0.3256, -0.4222], yaw: -3.2289}
    start: {pose: [0.42, 0.33, 0.21, -1.6, 0.0, 0.0]}
    surfaces:
      - !UserMesh {file: FILE, scale: 0.001, thickness: 0.03, pose: [0.5, 0.4, 0.174, 0.0, 0.0, 0.0]}
    controller: !ToolHybridConfig {}
    trajectory:
      - !Hold {duration: 0.3}
      - !Line {target: [0.42, 0.33, 0.17, -1.6, 0.0, 0.0], duration: 1.2}
      - !Hold {duration: 0.8}
      - !Line {target: [0.441, 0.351, 0.175, -1.6, 0.0, 0.0], max_speed: 0.04}
      - !Hold {duration: 0.2}
    force: !Constant {value_N: 10.0}
    sensor: {gravity_compensation: true}
    outputs: {figures: false, meshcat: false, progress: false, metrics: {settle_time: 1.0, segments: [3]}}
    """)

COMPARED = [
    "force_error_rms_N",
    "normal_force_error_rms_N",
    "misalignment_rms_deg",
    "misalignment_max_deg",
    "path_error_rms_m",
]


def test_closed_loop_slide_on_the_scan_gives_the_closed_parts_metrics(tmp_path, scan):
    """The same slide on the part and on its scan: each slide metric within 10 % (the issue's bar), no loss."""
    metrics = {}
    for name, file in (("closed", WAVES), ("scan", scan)):
        path = tmp_path / f"{name}.yaml"
        path.write_text(SLIDE.replace("FILE", str(file)))
        result = simulate(load_scenario(path), tmp_path / name)
        assert result.status == "completed", result.reason
        metrics[name] = result.metrics
    assert metrics["scan"]["contact_losses"] == metrics["closed"]["contact_losses"] == 0
    assert any("an open sheet" in w for w in metrics["scan"]["warnings"])
    for key in COMPARED:
        closed, opened = (
            metrics["closed"]["segment_3"][key],
            metrics["scan"]["segment_3"][key],
        )
        assert closed > 0 and opened == pytest.approx(closed, rel=0.10), key


# --- past the scan's rim ------------------------------------------------------------------------------

# plate_edge's placement (tests/test_contact_loss.py): a flat open sheet, its rim at x = 0.55 m, 0.175 m high in T;
# the tool presses 10 N and slides at up to 3 cm/s to 4 cm past the rim, on friction 0.2.
RIM_X, RIM_Z = 0.55, 0.175
RIM = textwrap.dedent("""\
    description: "past an open scan's rim"
    duration: 5.45
    task_frame: {offset: [-0.0745, -0.0315, -0.4222], yaw: 1.693}
    start: {pose: [0.53, 0.45, 0.195, -1.6, 0.1, -0.1]}
    surfaces:
      - !UserMesh {file: FILE, thickness: 0.05, material: {friction: 0.2}}
    controller: !ToolHybridConfig {}
    trajectory:
      - !Hold {duration: 0.2}
      - !Line {target: [0.53, 0.45, 0.17, -1.6, 0.1, -0.1], duration: 0.6}
      - !Hold {duration: 0.4}
      - !Line {target: [0.59, 0.45, 0.17, -1.6, 0.1, -0.1], max_speed: 0.03}
      - !Hold {duration: 0.5}
    force: !Constant {value_N: 10.0}
    sensor: {gravity_compensation: true}
    outputs: {figures: false, meshcat: false, progress: false, metrics: {settle_time: 0.5}}
    """)


def flat_sheet(path, n=11):
    """An open n×n grid sheet, 20 × 30 cm, its rim edge at x = RIM_X, at RIM_Z (PLY, m)."""
    x, y = np.meshgrid(np.linspace(RIM_X - 0.2, RIM_X, n), np.linspace(0.3, 0.6, n), indexing="ij")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.full(n * n, RIM_Z)])
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a, b = (i * n + j).ravel(), ((i + 1) * n + j).ravel()
    faces = np.concatenate([np.column_stack([a, b, b + 1]), np.column_stack([a, b + 1, a + 1])])
    path.write_bytes(trimesh.Trimesh(vertices, faces, process=False).export(file_type="ply"))
    return path


def test_a_slide_past_the_scans_rim_holds_near_the_rim(tmp_path):
    """Over the rim the ball meets the slab's side face: no walk down it (≤ 3.5 cm below the rim), ≤ 2 loss
    episodes, no joint over 0.8 of its speed limit."""
    from pydrake.multibody.plant import MultibodyPlant

    from drake_hfp.robots.puma560.model import add_puma560

    path = tmp_path / "rim.yaml"
    path.write_text(RIM.replace("FILE", str(flat_sheet(tmp_path / "sheet.ply"))))
    result = simulate(load_scenario(path), tmp_path / "run", quiet=True)
    assert result.status == "completed", result.reason
    with np.load(tmp_path / "run" / "log.npz") as log:
        z, v, mode = log["p_TC"][:, 2].astype(float), log["v"].astype(float), log["mode"]
    plant = MultibodyPlant(0.001)
    add_puma560(plant)
    plant.Finalize()
    assert RIM_Z - z.min() <= 0.035
    assert 1 <= len(result.metrics["contact_loss_events"]) <= 2 and (mode == 2).any()
    assert np.max(np.abs(v) / plant.GetVelocityUpperLimits()[:6]) < 0.8
