"""User meshes as they come: every file of the malformed-mesh corpus is repaired with a note or refused naming it.

The corpus is tests/data/meshes/ (written by its make_corpus.py). Open height-field sheets are closed
into slabs whose top is the sheet itself (drake_hfp.surfaces.repairs).
"""

import importlib.util
import json
import math
import pathlib

import numpy as np
import pytest
from test_errors import HYBRID
from test_mesh_formats import user_mesh_run_error

from drake_hfp.cli import main
from drake_hfp.surfaces.descriptions import SurfaceMeshError, UserMesh
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.surfaces.meshes import TriangleMesh
from drake_hfp.surfaces.repairs import close_open_sheet, load_user_mesh, prepare_mesh

CORPUS = pathlib.Path(__file__).parent / "data" / "meshes"

# File → (outcome, what the message says). Every file of the corpus is listed here, and only those.
EXPECTED = {
    "nan_vertex.obj": (
        "refused",
        "line 4: vertex 3 has a non-finite coordinate (NaN or infinity)",
    ),
    "inf_vertex.stl": (
        "refused",
        (
            "1 of its 36 vertices have a non-finite coordinate (NaN or infinity); the first, "
            "corner 1 of triangle 1, is (inf, -0.05, -0.05)"
        ),
    ),
    "nan_vertex.ply": ("refused", "the first, vertex 3, is (nan, 0.05, -0.05)"),
    "degenerate_triangles.obj": (
        "repaired",
        "removed 2 degenerate (zero-area) triangles of 14",
    ),
    "duplicate_vertices.obj": ("repaired", "merged 28 duplicate vertices"),
    "duplicate_triangles.ply": ("repaired", "removed 1 duplicate triangle of 13"),
    "flipped_triangles.obj": (
        "repaired",
        "3 triangles of 12 ran against their neighbours; reversed",
    ),
    "non_manifold_edge.obj": (
        "refused",
        (
            "has 1 non-manifold edge, shared by more than two triangles (e.g. from "
            "(0.05, 0.05, -0.05) to (0.05, 0.05, 0.05) m)"
        ),
    ),
    "inner_wall.stl": ("refused", "has 4 non-manifold edges"),
    "inside_out.stl": ("refused", "its faces point inward"),
    "millimetres.stl": (
        "refused",
        (
            "is 200 m across at scale 1 (bounding box 200 × 200 × 200 m, from (-100, -100, -100) to "
            "(100, 100, 100) m), far beyond the robot's reach: is the file in millimetres? Set the UserMesh's "
            "scale: 0.001"
        ),
    ),
    "open_sheet.obj": (
        "repaired",
        (
            "an open sheet (24 boundary edges), taken for the top of a part: closed into a "
            "slab whose flat base is 50 mm (UserMesh.thickness) below its lowest point, along "
            "−n with n = (0.000, 0.000, 1.000)"
        ),
    ),
    "open_sheet_mixed_winding.ply": (
        "repaired",
        "3 triangles of 72 ran against their neighbours; reversed",
    ),
    "open_sheet_with_hole.obj": ("repaired", "an open sheet (28 boundary edges)"),
    "open_sheet_pinched.obj": (
        "refused",
        "is an open sheet whose boundary touches itself at 1 vertex",
    ),
    "open_box.obj": (
        "refused",
        (
            "is not a closed surface: 4 edges belong to one face only (the mesh has holes), and "
            "it is not an open height-field sheet either (8 triangles of its 10 face more than "
            "89° away from its mean normal)"
        ),
    ),
    "vertices_only.obj": ("refused", "has no faces (is it an OBJ file?)"),
    "bad_index.obj": ("refused", "line 22: vertex index 9 is out of range: 'f 1 2 9'"),
    "garbage.stl": ("refused", "is not a readable STL file"),
    "truncated.stl": ("refused", "is not a readable STL file"),
    "empty.ply": ("refused", "has no faces (the file is empty)"),
}


def corpus_script():
    spec = importlib.util.spec_from_file_location("make_corpus", CORPUS / "make_corpus.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_corpus_files_are_what_make_corpus_writes():
    """The committed files are make_corpus.py's output, at least ten, and each has an expected outcome here."""
    written = corpus_script().corpus()
    assert len(written) >= 10
    assert sorted(written) == sorted(EXPECTED)
    assert sorted(p.name for p in CORPUS.iterdir() if p.suffix != ".py" and p.name != "README.md") == sorted(EXPECTED)
    for name, data in written.items():
        assert (CORPUS / name).read_bytes() == data, f"{name}: run python tests/data/meshes/make_corpus.py"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_malformed_mesh_is_refused_or_repaired_naming_the_file(name):
    """Refused: one SurfaceMeshError naming the file; repaired: a note naming it and a closed mesh to measure."""
    outcome, message = EXPECTED[name]
    path = str(CORPUS / name)
    if outcome == "refused":
        with pytest.raises(SurfaceMeshError) as error:
            load_user_mesh(UserMesh(file=name), base_dir=CORPUS)
        text = str(error.value)
        assert f"mesh file {path}" in text and message in text, text
        assert "\n" not in text
        return
    loaded = load_user_mesh(UserMesh(file=name), base_dir=CORPUS)
    assert loaded.repairs and all(note.startswith(f"mesh file {path}: ") for note in loaded.repairs)
    assert any(message in note for note in loaded.repairs), loaded.repairs
    assert loaded.mesh.closedness_problem() is None and loaded.mesh.signed_volume() > 0
    d, n = make_surface_geometry(UserMesh(file=name), base_dir=CORPUS).signed_distance_and_normal([0.0, 0.0, 0.2])
    assert math.isfinite(d) and d > 0 and np.isfinite(n).all()


def test_a_repaired_cube_is_the_cube():
    """Each mended cube has the cube's 12 triangles, 8 vertices and volume (0.1 m)³."""
    for name in (
        "degenerate_triangles.obj",
        "duplicate_vertices.obj",
        "duplicate_triangles.ply",
        "flipped_triangles.obj",
    ):
        mesh = load_user_mesh(UserMesh(file=name), base_dir=CORPUS).mesh
        assert (mesh.num_triangles, mesh.vertices.shape[0]) == (12, 8), name
        assert mesh.signed_volume() == pytest.approx(1e-3, rel=1e-6), name


def test_millimetres_with_scale_and_a_clean_mesh_need_no_repair():
    """The millimetre cube with scale 0.001 is a 0.2 m cube; a clean closed mesh gets no note."""
    loaded = load_user_mesh(UserMesh(file="millimetres.stl", scale=0.001), base_dir=CORPUS)
    assert loaded.repairs == ()  # STL repeats every vertex by design: merging them is no repair
    assert np.ptp(loaded.mesh.vertices, axis=0) == pytest.approx([0.2, 0.2, 0.2], rel=1e-6)
    with pytest.raises(
        SurfaceMeshError,
        match=r"is 0\.2 mm across at scale 1e-06 .* is the file in metres already",
    ):
        load_user_mesh(UserMesh(file="millimetres.stl", scale=1e-6), base_dir=CORPUS)


def test_a_small_part_in_millimetres_far_from_its_origin_is_refused():
    """A 5 mm cube written in millimetres 300 mm from its origin: 5 m across without scale, but 300 m out."""
    script = corpus_script()
    with pytest.raises(SurfaceMeshError, match=r"is 5 m across .* to \(302\.5, 2\.5, 2\.5\) m\), far beyond"):
        prepare_mesh(TriangleMesh(50.0 * script.CUBE_V + [300.0, 0.0, 0.0], script.CUBE_F), "mesh file part.stl")


def test_a_winding_fix_keeps_the_majority():
    """With 7 of 12 cube triangles reversed, the 5 others are the ones turned, so the mesh is inside out: refused."""
    script = corpus_script()
    faces = script.CUBE_F.copy()
    faces[:7] = faces[:7, ::-1]
    with pytest.raises(SurfaceMeshError, match="its faces point inward"):
        prepare_mesh(TriangleMesh(script.CUBE_V, faces), "mesh file cube.obj")
    faces = script.CUBE_F.copy()
    faces[:5] = faces[:5, ::-1]
    mesh, notes = prepare_mesh(TriangleMesh(script.CUBE_V, faces), "mesh file cube.obj")
    assert notes == ["mesh file cube.obj: 5 triangles of 12 ran against their neighbours; reversed"]
    np.testing.assert_allclose(mesh.face_normals(), TriangleMesh(script.CUBE_V, script.CUBE_F).face_normals())


def test_closed_sheet_is_the_slab_under_it():
    """A tilted sheet's slab: base thickness below its lowest point along n, 2M + 2B triangles, prism volume."""
    vertices, faces = corpus_script().sheet(n=4)
    R = np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, math.cos(0.3), -math.sin(0.3)],
            [0.0, math.sin(0.3), math.cos(0.3)],
        ]
    )
    sheet = TriangleMesh(vertices @ R.T + [0.1, 0.2, 0.3], faces)  # tilted 0.3 rad about x, moved
    slab, note = close_open_sheet(sheet, "mesh file s.obj", 0.02)
    n = R[:, 2]
    assert "n = (0.000, -0.296, 0.955)" in note and "flat base is 20 mm" in note
    assert slab.num_triangles == 2 * 32 + 2 * 16 and slab.closedness_problem() is None
    heights = slab.vertices @ n
    base = (sheet.vertices @ n).min() - 0.02
    np.testing.assert_allclose(heights[sheet.vertices.shape[0] :], base, atol=1e-12)
    # Volume: every top triangle's prism down to the base, (projected area) × (mean height over the base).
    top = sheet.vertices[faces]
    projected = 0.5 * np.cross(top[:, 1] - top[:, 0], top[:, 2] - top[:, 0]) @ n
    assert slab.signed_volume() == pytest.approx(np.sum(projected * (top @ n - base).mean(axis=1)), rel=1e-12)


def test_cli_warns_of_a_repair_and_records_it(tmp_path, capsys):
    """A run on a mended mesh prints one warning naming surfaces[1].file and the file, and metrics.json keeps it."""
    (tmp_path / "part.obj").write_bytes((CORPUS / "duplicate_vertices.obj").read_bytes())
    path = tmp_path / "scenario.yaml"
    path.write_text(
        "duration: 0.05\n" + HYBRID + "surfaces: [!Plane {point: [0, 0, -1.0]}, "
        "!UserMesh {file: part.obj, pose: [0.0, 0.0, -0.5, 0.0, 0.0, 0.0]}]\n"
    )
    status = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-meshcat"])
    err = capsys.readouterr().err
    note = f"surfaces[1].file: mesh file {tmp_path / 'part.obj'}: merged 28 duplicate vertices"
    assert status == 0 and "Traceback" not in err, err
    assert sum(note in line for line in err.splitlines() if line.startswith("drake-hfp: warning: ")) == 1, err
    assert any(note in w for w in json.loads((tmp_path / "out" / "metrics.json").read_text())["warnings"])


@pytest.mark.parametrize(
    "name",
    ["nan_vertex.obj", "inf_vertex.stl", "non_manifold_edge.obj", "millimetres.stl"],
)
def test_cli_refuses_a_bad_mesh_in_one_line(tmp_path, capsys, name):
    """A refused mesh is one error line naming surfaces[1].file and the file, with no traceback."""
    (tmp_path / name).write_bytes((CORPUS / name).read_bytes())
    err = user_mesh_run_error(tmp_path, capsys, name)
    assert f"{tmp_path / 'scenario.yaml'}: surfaces[1].file: mesh file {tmp_path / name}" in err, err
    assert EXPECTED[name][1] in err, err


def test_sheet_thickness_is_checked():
    """UserMesh.thickness must be > 0, named in the error."""
    from drake_hfp.surfaces.descriptions import SurfaceError

    with pytest.raises(SurfaceError, match=r"UserMesh\.thickness must be > 0, got 0\.0"):
        UserMesh(file="scan.stl", thickness=0.0).validate()


def test_no_mangled_mesh_gives_a_traceback():
    """300 seeded manglings of the cube and the sheets (faces dropped, reversed, repeated or rewired; random soups):
    each is mended into a closed outward mesh or refused with a SurfaceMeshError, never anything else."""
    script = corpus_script()
    bases = [(script.CUBE_V, script.CUBE_F), script.sheet(), script.sheet(hole=True)]
    rng = np.random.default_rng(17)
    outcomes = {"mended": 0, "refused": 0}
    for k in range(300):
        vertices, faces = (a.copy() for a in bases[k % 3])
        how = k % 5
        if how == 0:  # a random soup
            vertices = 0.05 * rng.normal(size=(int(rng.integers(3, 12)), 3))
            faces = rng.integers(0, len(vertices), size=(int(rng.integers(1, 15)), 3))
        elif how == 1:  # some faces dropped
            faces = faces[rng.permutation(len(faces))[: rng.integers(1, len(faces) + 1)]]
        elif how == 2:  # some faces reversed
            flip = rng.random(len(faces)) < 0.3
            faces[flip] = faces[flip, ::-1]
        elif how == 3:  # some faces repeated
            faces = np.concatenate([faces, faces[rng.integers(0, len(faces), 3)]])
        else:  # one face rewired to random vertices
            faces[rng.integers(0, len(faces))] = rng.integers(0, len(vertices), 3)
        try:
            mesh, _ = prepare_mesh(TriangleMesh(vertices, faces), "mesh file mangled.obj")
        except SurfaceMeshError as error:
            assert str(error).startswith("mesh file mangled.obj"), error
            outcomes["refused"] += 1
            continue
        assert mesh.closedness_problem() is None and mesh.signed_volume() > 0
        outcomes["mended"] += 1
    assert min(outcomes.values()) > 30, outcomes
