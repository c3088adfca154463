"""UserMesh files in STL (binary, ASCII) and PLY: read, checked like OBJ, handed to Drake, one-line errors."""

import dataclasses
import math

import numpy as np
import pytest
import trimesh
from test_errors import GOOD_START
from test_surfaces import CASES, SURFACE_MODELS, build_and_press

from drake_hfp.cli import main
from drake_hfp.surfaces.descriptions import SurfaceMeshError, UserMesh
from drake_hfp.surfaces.kinds import make_surface_mesh
from drake_hfp.surfaces.meshes import TriangleMesh, read_mesh, read_obj

WEDGE = read_obj(SURFACE_MODELS / "wedge.obj")
FORMATS = {  # suffix, trimesh export arguments
    "stl_binary": (".stl", {"file_type": "stl"}),
    "stl_ascii": (".stl", {"file_type": "stl_ascii"}),
    "ply_binary": (".ply", {"file_type": "ply", "encoding": "binary"}),
    "ply_ascii": (".ply", {"file_type": "ply", "encoding": "ascii"}),
}


def write_mesh(mesh: TriangleMesh, path, fmt: str, *, scale: float = 1.0):
    """Writes a mesh with trimesh in one of FORMATS (vertices × scale)."""
    suffix, kwargs = FORMATS[fmt]
    path = path.with_suffix(suffix)
    data = trimesh.Trimesh(vertices=scale * mesh.vertices, faces=mesh.faces, process=False).export(**kwargs)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_stl_and_ply_read_as_the_same_closed_mesh(tmp_path, fmt):
    """The wedge written in millimetres and read with scale 0.001: closed, outward, the OBJ's volume and faces."""
    path = write_mesh(WEDGE, tmp_path / "wedge", fmt, scale=1000.0)
    mesh = make_surface_mesh(UserMesh(file=path.name, scale=0.001), base_dir=tmp_path)
    assert mesh.num_triangles == WEDGE.num_triangles and mesh.vertices.shape == WEDGE.vertices.shape  # STL merged
    assert mesh.closedness_problem() is None
    assert mesh.signed_volume() == pytest.approx(WEDGE.signed_volume(), rel=1e-6)  # float32 in STL
    areas = lambda m: np.sort(m.face_areas())  # noqa: E731
    np.testing.assert_allclose(areas(mesh), areas(WEDGE), rtol=1e-5)


def test_stl_wedge_gives_the_same_hydroelastic_contact(tmp_path):
    """An STL wedge (mm, scale 0.001) registered with the plant: one hydroelastic contact along its slope normal."""
    path = write_mesh(WEDGE, tmp_path / "wedge", "stl_binary", scale=1000.0)
    case = CASES["user_mesh_wedge"]
    stl_case = dataclasses.replace(case, surface=dataclasses.replace(case.surface, file=str(path), scale=0.001))
    results, handle, ball_id, X_WT, X_TC = build_and_press(stl_case)
    assert results.num_hydroelastic_contacts() == 1 and results.num_point_pair_contacts() == 0
    f_T = X_WT.rotation().inverse().multiply(handle.contact_force_W(results, ball_id))
    angle = math.degrees(math.acos(np.dot(f_T, case.normal) / np.linalg.norm(f_T)))
    assert np.linalg.norm(f_T) > 1.0 and angle < 2.0
    assert handle.geometry.signed_distance(X_TC.translation()) == pytest.approx(0.007, abs=5e-4)


def open_wedge():
    return TriangleMesh(WEDGE.vertices, WEDGE.faces[1:])


def inverted_wedge():
    return TriangleMesh(WEDGE.vertices, WEDGE.faces[:, ::-1])


@pytest.mark.parametrize("fmt", ["stl_binary", "ply_ascii"])
@pytest.mark.parametrize(
    "make,expected",
    [
        (lambda path, fmt: path.with_suffix(FORMATS[fmt][0]).write_bytes(b""), "has no faces (the file is empty)"),
        (
            lambda path, fmt: path.with_suffix(FORMATS[fmt][0]).write_bytes(b"\x00\xff\xfe binary garbage" * 5),
            "is not a readable ",
        ),
        (lambda path, fmt: write_mesh(open_wedge(), path, fmt), "is not a closed surface"),
        (lambda path, fmt: write_mesh(inverted_wedge(), path, fmt), "its faces point inward"),
        (lambda path, fmt: path.with_suffix(FORMATS[fmt][0]).mkdir(), "is a folder, not a mesh file"),
        (lambda path, fmt: None, "not found: it does not exist"),
    ],
    ids=["empty", "garbage", "open", "inward", "folder", "missing"],
)
def test_bad_stl_or_ply_is_one_error_naming_the_field(tmp_path, capsys, fmt, make, expected):
    """Empty, garbage, open, inward, folder or missing STL/PLY: one line naming the file and surfaces[1].file."""
    make(tmp_path / "part", fmt)
    name = "part" + FORMATS[fmt][0]
    err = user_mesh_run_error(tmp_path, capsys, name)
    assert f"{tmp_path / 'scenario.yaml'}: surfaces[1].file: mesh file " in err and name in err and expected in err, err


def user_mesh_run_error(tmp_path, capsys, name: str) -> str:
    """The stderr of `drake-hfp run` on a scenario whose surfaces[1] is the mesh file tmp_path/name, which must be
    one error line without a traceback (exit status 1)."""
    path = tmp_path / "scenario.yaml"
    path.write_text(
        "duration: 0.2\n" + GOOD_START + f"surfaces: [!Plane {{point: [0, 0, -1.0]}}, !UserMesh {{file: {name}}}]\n"
    )
    status = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-meshcat"])
    err = capsys.readouterr().err
    assert status == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


def test_ply_face_with_a_bad_index_and_a_point_cloud(tmp_path):
    """A PLY face naming a vertex that is not there, and a PLY without faces, are named errors."""
    header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    (tmp_path / "bad.ply").write_text(
        header + "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"
    )
    with pytest.raises(SurfaceMeshError, match=r"bad\.ply: a face refers to vertex 7 .* 3 vertices"):
        read_mesh(tmp_path / "bad.ply")
    (tmp_path / "cloud.ply").write_text(header + "end_header\n0 0 0\n1 0 0\n0 1 0\n")
    with pytest.raises(SurfaceMeshError, match=r"cloud\.ply has no faces \(is it a surface mesh in PLY format\?\)"):
        read_mesh(tmp_path / "cloud.ply")


def test_unknown_suffix_is_refused_by_the_description():
    """A .step file is refused when the description is checked, naming the formats that are read."""
    from drake_hfp.surfaces.descriptions import SurfaceError

    with pytest.raises(SurfaceError, match=r"UserMesh\.file must be an \.obj, \.stl or \.ply"):
        UserMesh(file="part.step").validate()
