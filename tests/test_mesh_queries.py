"""drake_hfp.surfaces.proximity: exact closest point, signed distance and normal of closed meshes, vs brute force.

The reference (tests/mesh_reference.py) tests every point against every
triangle by another construction (plane projection or edge segments) and signs
by the winding number, so it shares no code with the fast path.
"""

import mesh_reference
import numpy as np
import pytest
from test_surfaces import SURFACE_MODELS

from drake_hfp.surfaces import proximity
from drake_hfp.surfaces.descriptions import HollowSphere, ParabolicCylinder, UserMesh
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.surfaces.meshes import grid_slab_mesh, parabolic_slab_mesh, read_obj, spherical_shell_mesh
from drake_hfp.surfaces.proximity import EDGE_AB, FACE, VERTEX_A, MeshDistance, closest_point_on_triangles


def bumpy_slab(n=14, size=0.3):
    """A grid slab with an egg-crate top (convex and concave edges), big bottom/side triangles."""
    xs = np.linspace(-size / 2, size / 2, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    return grid_slab_mesh(xs, xs, 0.02 * np.sin(2 * np.pi * X / 0.12) * np.sin(2 * np.pi * Y / 0.12), -0.05)


MESHES = {
    "wedge": lambda: read_obj(SURFACE_MODELS / "wedge.obj"),
    "parabolic_slab": lambda: parabolic_slab_mesh(ParabolicCylinder(facet=0.03)),
    "hollow_sphere_shell": lambda: spherical_shell_mesh(HollowSphere(n_longitude=16, n_latitude=8)),
    "bumpy_slab": bumpy_slab,
}


def probe_points(mesh, rng, n=150):
    """Random points around the mesh, and points near its vertices, on its edges and just inside its faces."""
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    span = float(np.max(hi - lo))
    box = rng.uniform(lo - 0.3 * span, hi + 0.3 * span, (n, 3))
    tri = mesh.vertices[mesh.faces[rng.integers(0, mesh.num_triangles, n)]]
    near_vertex = mesh.vertices[rng.integers(0, len(mesh.vertices), n)] + rng.normal(0, 1e-3 * span, (n, 3))
    t = rng.uniform(0, 1, (n, 1))
    near_edge = t * tri[:, 0] + (1 - t) * tri[:, 1] + rng.normal(0, 1e-4 * span, (n, 3))
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    inside = tri.mean(axis=1) - rng.uniform(1e-4, 1e-2, (n, 1)) * span * normal
    return np.concatenate([box, near_vertex, near_edge, inside])


@pytest.mark.parametrize("k", [16, 1], ids=["k16", "k1_forces_the_fallback"])
@pytest.mark.parametrize("name", list(MESHES))
def test_signed_distance_and_closest_point_equal_brute_force(name, k, monkeypatch):
    """Random, near-vertex, near-edge and inside points: distance to 1e-12 m, sign and closest point as brute force."""
    monkeypatch.setattr(proximity, "_K_NEAREST", k)
    mesh = MESHES[name]()
    p = probe_points(mesh, np.random.default_rng(3))
    fast = MeshDistance(mesh.vertices, mesh.faces).query(p)
    d_ref, q_ref = mesh_reference.signed_distance(mesh.vertices, mesh.faces, p)
    np.testing.assert_allclose(np.abs(fast.signed_distance), np.abs(d_ref), atol=1e-12)
    clear = np.abs(d_ref) > 1e-9
    assert np.all(np.sign(fast.signed_distance[clear]) == np.sign(d_ref[clear]))
    assert np.sum(d_ref < 0) > 100, "the probe must include points inside the material"
    np.testing.assert_allclose(np.linalg.norm(p - fast.closest, axis=1), np.abs(fast.signed_distance), atol=1e-12)
    unique = np.linalg.norm(fast.closest - q_ref, axis=1) < 1e-9  # elsewhere two triangles tie
    assert np.mean(unique) > 0.95


@pytest.mark.parametrize("name", list(MESHES))
def test_normal_is_the_outward_distance_gradient(name):
    """normal = sign · (p − closest) / |d| with the reference's closest point and sign, wherever it is unique; unit."""
    mesh = MESHES[name]()
    p = probe_points(mesh, np.random.default_rng(5))
    distance = MeshDistance(mesh.vertices, mesh.faces)
    fast = distance.query(p)
    d_ref, q_ref = mesh_reference.signed_distance(mesh.vertices, mesh.faces, p)
    unique = (np.linalg.norm(fast.closest - q_ref, axis=1) < 1e-9) & (np.abs(d_ref) > 1e-6)
    expected = np.sign(d_ref)[:, None] * (p - q_ref) / np.abs(d_ref)[:, None]
    np.testing.assert_allclose(fast.normal[unique], expected[unique], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(fast.normal, axis=1), 1.0, atol=1e-12)


def test_on_the_surface_the_normal_is_the_pseudo_normal():
    """Points on the wedge: the face normal inside a face; at a convex edge and vertex, between the faces' normals."""
    mesh = read_obj(SURFACE_MODELS / "wedge.obj")
    distance = MeshDistance(mesh.vertices, mesh.faces)
    tri = mesh.vertices[mesh.faces]
    face_normal = mesh.face_normals()
    at_centroid = distance.query(tri.mean(axis=1))
    np.testing.assert_allclose(at_centroid.signed_distance, 0.0, atol=1e-15)
    np.testing.assert_allclose(at_centroid.normal, face_normal, atol=1e-12)
    at_vertex = distance.query(mesh.vertices)
    for v, n in enumerate(at_vertex.normal):  # every face at a vertex of a convex solid sees its pseudo-normal in front
        around = np.any(mesh.faces == v, axis=1)
        assert np.all(face_normal[around] @ n > 0)


def test_concave_valley_and_convex_crest_signs():
    """Just above/below the egg-crate's crests and valleys (shared edges and vertices): signs and distances exact."""
    mesh = bumpy_slab(n=12)
    distance = MeshDistance(mesh.vertices, mesh.faces)
    top = mesh.vertices[: 13 * 13]  # the grid's top vertices come first
    for offset in (1e-6, -1e-6, 3e-3, -3e-3):
        p = top + [0.0, 0.0, offset]
        fast = distance.query(p)
        d_ref, _ = mesh_reference.signed_distance(mesh.vertices, mesh.faces, p)
        np.testing.assert_allclose(fast.signed_distance, d_ref, atol=1e-12)


def test_closest_point_features_hand_values():
    """Ericson regions on the unit right triangle: face, vertex a, edge ab, with the right points."""
    a, b, c = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    p = np.array([[0.2, 0.2, 0.5], [-1.0, -1.0, 0.0], [0.5, -2.0, 1.0]])
    q, feature = closest_point_on_triangles(p, a, b, c)
    np.testing.assert_allclose(q, [[0.2, 0.2, 0.0], [0, 0, 0], [0.5, 0, 0]])
    assert list(feature) == [FACE, VERTEX_A, EDGE_AB]


def test_query_shapes_and_mesh_geometry():
    """No points, one point and many through MeshGeometry (posed user mesh) give the same numbers."""
    mesh = read_obj(SURFACE_MODELS / "wedge.obj")
    assert MeshDistance(mesh.vertices, mesh.faces).query(np.zeros((0, 3))).signed_distance.shape == (0,)
    g = make_surface_geometry(UserMesh(file="wedge.obj", pose=[0.1, 0.0, 0.0, 0.0, 0.0, 0.3]), base_dir=SURFACE_MODELS)
    p = np.array([[0.2, 0.1, 0.05], [0.5, 0.5, 0.5]])
    d, n = g.signed_distance_and_normal(p)
    np.testing.assert_allclose(d, g.signed_distance(p))
    np.testing.assert_allclose(n, g.normal(p))
    assert g.signed_distance(p[0]) == pytest.approx(d[0])
