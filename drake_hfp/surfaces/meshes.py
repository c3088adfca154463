"""Making meshes: triangle meshes, the generated slabs and shells, mesh file reading and writing.

The parabolic cylinder (thesis §5.4) and the hollow sphere (§5.5) are closed
triangle meshes generated here (:func:`parabolic_slab_mesh`,
:func:`spherical_shell_mesh`); a :class:`~drake_hfp.surfaces.descriptions.UserMesh`
file is read and checked here (:func:`make_surface_mesh`: closed, consistently
oriented, faces pointing out). Generated meshes are handed to Drake in memory
(:mod:`~drake_hfp.surfaces.registration`); :func:`write_obj` exports one when
wanted.
"""


import dataclasses
import math
import os
import pathlib

import numpy as np
from pydrake.math import RigidTransform

from drake_hfp.resources import PACKAGE_DIR, PACKAGE_NAME
from drake_hfp.surfaces.descriptions import (
    Box,
    HollowSphere,
    ParabolicCylinder,
    Plane,
    Surface,
    SurfaceError,
    SurfaceMeshError,
    UserMesh,
)

__all__ = ["TriangleMesh", "parabolic_slab_mesh", "spherical_shell_mesh", "obj_text", "write_obj", "read_obj",
           "resolve_mesh_path", "make_surface_mesh"]


@dataclasses.dataclass(frozen=True)
class TriangleMesh:
    """A triangle surface mesh: ``vertices`` (N, 3) in m, ``faces`` (M, 3) vertex indices.

    Faces are counter-clockwise seen from outside (right-hand normal points
    out of the material).
    """

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def num_triangles(self) -> int:
        return int(self.faces.shape[0])

    def face_normals(self) -> np.ndarray:
        """Unit right-hand normals of the faces, (M, 3)."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def face_areas(self) -> np.ndarray:
        v = self.vertices[self.faces]
        return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)

    def signed_volume(self) -> float:
        """Volume by the divergence theorem, m³: > 0 for a closed mesh with outward faces."""
        v = self.vertices[self.faces]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)

    def closedness_problem(self) -> str | None:
        """None if closed and consistently oriented, else what is wrong (one sentence).

        Closed here means: no degenerate face, and every directed edge (u, v)
        occurs exactly once with its reverse (v, u) occurring exactly once, so
        every edge is shared by exactly two faces that traverse it in opposite
        directions.
        """
        f = self.faces
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 4:
            return "it has fewer than 4 triangles"
        if np.any(self.face_areas() <= 1e-300) or np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])):
            return "it has degenerate (zero-area) triangles"
        n = np.int64(self.vertices.shape[0])
        u = f.reshape(-1).astype(np.int64)
        v = np.roll(f, -1, axis=1).reshape(-1).astype(np.int64)
        directed = u * n + v
        uniq, counts = np.unique(directed, return_counts=True)
        if np.any(counts > 1):
            return (f"{int(np.sum(counts > 1))} edges are traversed twice in the same direction "
                    "(inconsistent face orientation or a non-manifold edge)")
        reverse = v * n + u
        missing = ~np.isin(reverse, uniq)
        if np.any(missing):
            return f"{int(missing.sum())} edges belong to one face only (the mesh has holes: it is not closed)"
        return None

    def winding_number(self, points) -> np.ndarray:
        """Generalised winding number of the mesh around points (N, 3): ≈1 inside, ≈0 outside."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        tri = self.vertices[self.faces]
        out = np.empty(p.shape[0])
        for k0 in range(0, p.shape[0], _POINT_CHUNK):
            pc = p[k0:k0 + _POINT_CHUNK]
            a = tri[None, :, 0, :] - pc[:, None, :]
            b = tri[None, :, 1, :] - pc[:, None, :]
            c = tri[None, :, 2, :] - pc[:, None, :]
            la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
            num = np.einsum("ijk,ijk->ij", a, np.cross(b, c))
            den = (la * lb * lc + np.einsum("ijk,ijk->ij", a, b) * lc
                   + np.einsum("ijk,ijk->ij", b, c) * la + np.einsum("ijk,ijk->ij", c, a) * lb)
            out[k0:k0 + _POINT_CHUNK] = 2.0 * np.arctan2(num, den).sum(axis=1) / (4.0 * np.pi)
        return out

    def closest_points(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Closest point on the mesh to each point (N, 3), and the index of its triangle (N,)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        tri = self.vertices[self.faces]
        closest = np.empty_like(p)
        index = np.empty(p.shape[0], dtype=np.int64)
        for k0 in range(0, p.shape[0], _POINT_CHUNK):
            pc = p[k0:k0 + _POINT_CHUNK]
            q = _closest_point_on_triangles(pc, tri)  # (n, M, 3)
            d2 = np.sum((q - pc[:, None, :]) ** 2, axis=2)
            j = np.argmin(d2, axis=1)
            closest[k0:k0 + _POINT_CHUNK] = q[np.arange(pc.shape[0]), j]
            index[k0:k0 + _POINT_CHUNK] = j
        return closest, index

    def transformed(self, X: RigidTransform, scale: float = 1.0) -> "TriangleMesh":
        """The mesh with vertices X · (scale · v)."""
        R = X.rotation().matrix()
        return TriangleMesh(vertices=(scale * self.vertices) @ R.T + X.translation(), faces=self.faces)


# Points per chunk in the brute-force mesh queries (memory ~ chunk x triangles).
_POINT_CHUNK = 16


def _closest_point_on_triangles(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Closest points on each triangle to each point: p (n, 3), tri (M, 3, 3) -> (n, M, 3).

    Ericson, *Real-Time Collision Detection*, §5.1.5, vectorised by regions.
    """
    a, b, c = tri[None, :, 0, :], tri[None, :, 1, :], tri[None, :, 2, :]
    P = p[:, None, :]
    ab, ac, ap = b - a, c - a, P - a
    dot = lambda x, y: np.einsum("ijk,ijk->ij", *np.broadcast_arrays(x, y))  # noqa: E731
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp = P - b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    cp = P - c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v = vb * denom
        w = vc * denom
        result = a + ab * v[..., None] + ac * w[..., None]  # interior
        # Edge regions (later assignments take precedence over earlier ones).
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        on_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        result = np.where(on_bc[..., None], b + (c - b) * t_bc[..., None], result)
        t_ac = d2 / (d2 - d6)
        on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        result = np.where(on_ac[..., None], a + ac * t_ac[..., None], result)
        t_ab = d1 / (d1 - d3)
        on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        result = np.where(on_ab[..., None], a + ab * t_ab[..., None], result)
    # Vertex regions.
    result = np.where(((d6 >= 0) & (d5 <= d6))[..., None], np.broadcast_to(c, result.shape), result)
    result = np.where(((d3 >= 0) & (d4 <= d3))[..., None], np.broadcast_to(b, result.shape), result)
    result = np.where(((d1 <= 0) & (d2 <= 0))[..., None], np.broadcast_to(a, result.shape), result)
    return result


def parabolic_slab_mesh(surface: ParabolicCylinder) -> TriangleMesh:
    """The closed slab of a :class:`ParabolicCylinder`, in its own frame S.

    Vertices: the parabola sampled at ``n + 1`` abscissae (n = ⌈(hi − lo) /
    facet⌉, equal steps ≤ facet) at both ends of ``y_range`` (top), and the
    same abscissae at the flat bottom. Triangles: 2n top, 2n bottom, 2n on
    each y side, 2 on each x end: 8n + 4 in all.
    """
    surface.validate()
    lo, hi = surface.x_range
    y0, y1 = surface.y_range
    n = max(1, int(math.ceil((hi - lo) / surface.facet - 1e-9)))
    xs = np.linspace(lo, hi, n + 1)
    zt = surface.a * xs**2 + surface.b * xs
    zb = zt.min() - surface.thickness
    i = np.arange(n + 1)
    # Vertex index: top (i, j) = 2 i + j, bottom (i, j) = 2 (n + 1) + 2 i + j; j = 0 at y0, 1 at y1.
    top = lambda i, j: 2 * i + j  # noqa: E731
    bot = lambda i, j: 2 * (n + 1) + 2 * i + j  # noqa: E731
    vertices = np.zeros((4 * (n + 1), 3))
    for j, y in enumerate((y0, y1)):
        vertices[top(i, j)] = np.stack([xs, np.full_like(xs, y), zt], axis=1)
        vertices[bot(i, j)] = np.stack([xs, np.full_like(xs, y), np.full_like(xs, zb)], axis=1)
    k, k1 = i[:-1], i[1:]
    faces = [
        # Top (normal up-ish), bottom (down).
        np.stack([top(k, 0), top(k1, 0), top(k1, 1)], axis=1),
        np.stack([top(k, 0), top(k1, 1), top(k, 1)], axis=1),
        np.stack([bot(k, 0), bot(k1, 1), bot(k1, 0)], axis=1),
        np.stack([bot(k, 0), bot(k, 1), bot(k1, 1)], axis=1),
        # Side y = y0 (normal -y), side y = y1 (normal +y).
        np.stack([top(k, 0), bot(k, 0), bot(k1, 0)], axis=1),
        np.stack([top(k, 0), bot(k1, 0), top(k1, 0)], axis=1),
        np.stack([top(k, 1), bot(k1, 1), bot(k, 1)], axis=1),
        np.stack([top(k, 1), top(k1, 1), bot(k1, 1)], axis=1),
        # Ends x = lo (normal -x), x = hi (normal +x).
        np.array([[top(0, 0), bot(0, 1), bot(0, 0)], [top(0, 0), top(0, 1), bot(0, 1)],
                  [top(n, 0), bot(n, 0), bot(n, 1)], [top(n, 0), bot(n, 1), top(n, 1)]]),
    ]
    return TriangleMesh(vertices=vertices, faces=np.concatenate(faces).astype(np.int64))


def _sphere_grid(radius: float, n_lon: int, n_lat: int, center) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward faces of a latitude–longitude sphere (poles on z)."""
    theta = np.pi * np.arange(1, n_lat) / n_lat            # polar angles of the rings
    phi = 2.0 * np.pi * np.arange(n_lon) / n_lon
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.broadcast_to(ct, (n_lat - 1, n_lon))], axis=2)
    vertices = np.concatenate([[[0.0, 0.0, 1.0]], ring.reshape(-1, 3), [[0.0, 0.0, -1.0]]])
    vertices = radius * vertices + np.asarray(center, dtype=float)
    north, south = 0, 1 + (n_lat - 1) * n_lon
    r = lambda k, j: 1 + k * n_lon + (j % n_lon)  # noqa: E731  (ring k = 0 .. n_lat - 2)
    j = np.arange(n_lon)
    faces = [np.stack([np.full(n_lon, north), r(0, j), r(0, j + 1)], axis=1)]
    for k in range(n_lat - 2):
        faces.append(np.stack([r(k, j), r(k + 1, j), r(k + 1, j + 1)], axis=1))
        faces.append(np.stack([r(k, j), r(k + 1, j + 1), r(k, j + 1)], axis=1))
    faces.append(np.stack([np.full(n_lon, south), r(n_lat - 2, j + 1), r(n_lat - 2, j)], axis=1))
    return vertices, np.concatenate(faces).astype(np.int64)


def spherical_shell_mesh(surface: HollowSphere) -> TriangleMesh:
    """The closed shell of a :class:`HollowSphere`, in T.

    Two latitude–longitude spheres, radius + thickness with faces pointing
    out and radius with faces pointing to the centre; 2 n_lon (n_lat − 1)
    triangles each. The inner sphere's vertices lie on the radius, so its
    flat facets are up to r (1 − cos(π / n_lat)) inside the true sphere
    (0.34 mm for r = 0.5 m, n_lat = 60).
    """
    surface.validate()
    vo, fo = _sphere_grid(surface.radius + surface.thickness, surface.n_longitude, surface.n_latitude,
                          surface.center)
    vi, fi = _sphere_grid(surface.radius, surface.n_longitude, surface.n_latitude, surface.center)
    faces = np.concatenate([fo, fi[:, ::-1] + vo.shape[0]])
    return TriangleMesh(vertices=np.concatenate([vo, vi]), faces=faces)


def obj_text(mesh: TriangleMesh, *, comment: str = "") -> str:
    """The mesh as Wavefront OBJ text (1-based indices, 9 significant digits)."""
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    return "\n".join(lines) + "\n"


def write_obj(mesh: TriangleMesh, path: os.PathLike | str, *, comment: str = "") -> pathlib.Path:
    """Writes the mesh as an OBJ file (atomically: a temporary file renamed into place)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(obj_text(mesh, comment=comment))
    os.replace(tmp, path)
    return path


def read_obj(path: os.PathLike | str, *, scale: float = 1.0) -> TriangleMesh:
    """Reads the vertices and faces of an OBJ file (polygons fan-triangulated).

    Texture coordinates, normals, groups and materials are ignored;
    ``f`` entries may be ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` and
    negative (relative) indices.

    Raises:
        SurfaceMeshError: the file is missing, unreadable, or has no faces or
            a bad index; the message names the file (and the line).
    """
    path = pathlib.Path(path)
    _check_mesh_file(path, f"mesh file {path}")
    try:
        text = path.read_text(errors="strict")
    except OSError as e:
        raise SurfaceMeshError(f"mesh file {path} is unreadable: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SurfaceMeshError(f"mesh file {path} is not a text OBJ file (byte {e.start} is not UTF-8 text; "
                               "a binary file?)") from None
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        try:
            if parts[0] == "v":
                vertices.append([float(s) for s in parts[1:4]])
                if len(vertices[-1]) != 3:
                    raise ValueError("a vertex needs 3 coordinates")
            elif parts[0] == "f":
                idx = []
                for s in parts[1:]:
                    k = int(s.split("/")[0])
                    k = k - 1 if k > 0 else len(vertices) + k
                    if not 0 <= k < len(vertices):
                        raise ValueError(f"vertex index {s} is out of range")
                    idx.append(k)
                if len(idx) < 3:
                    raise ValueError("a face needs at least 3 vertices")
                faces.extend([idx[0], idx[m], idx[m + 1]] for m in range(1, len(idx) - 1))
        except ValueError as e:
            raise SurfaceMeshError(f"mesh file {path}, line {lineno}: {e}: {line.strip()!r}") from None
    if not faces:
        hint = "the file is empty" if not text.strip() else "is it an OBJ file?"
        raise SurfaceMeshError(f"mesh file {path} has no faces ({hint})")
    return TriangleMesh(vertices=scale * np.asarray(vertices, dtype=float), faces=np.asarray(faces, dtype=np.int64))


def resolve_mesh_path(file: str, base_dir: os.PathLike | str | None = None) -> pathlib.Path:
    """Absolute path of a :class:`UserMesh` file.

    ``package://drake_hfp/...`` is resolved inside this package; a relative
    path against ``base_dir`` (the scenario file's folder; default: the
    current directory).

    Raises:
        SurfaceMeshError: the file does not exist (the message names the path
            tried and, for a relative one, the folder it was resolved in).
    """
    prefix = f"package://{PACKAGE_NAME}/"
    if file.startswith(prefix):
        path = PACKAGE_DIR / file[len(prefix):]
        how = f", package {PACKAGE_NAME} at {PACKAGE_DIR}"
    elif file.startswith("package://"):
        raise SurfaceMeshError(f"mesh file {file!r}: only package://{PACKAGE_NAME}/... URLs are supported")
    else:
        path = pathlib.Path(os.path.expanduser(file))
        how = ""
        if not path.is_absolute():
            base = pathlib.Path(base_dir) if base_dir is not None else pathlib.Path.cwd()
            path = base / path
            how = f", relative to {os.path.abspath(base)}"
    path = path.resolve()
    _check_mesh_file(path, f"mesh file {file!r} ({path}{how})")
    return path


def _check_mesh_file(path: pathlib.Path, what: str) -> None:
    """Raises SurfaceMeshError '<what> not found' / 'is a folder' / 'is not a regular file' unless path is a file."""
    if path.is_dir():
        raise SurfaceMeshError(f"{what} is a folder, not a mesh file")
    if not path.exists():
        raise SurfaceMeshError(f"{what} not found: it does not exist")
    if not path.is_file():
        raise SurfaceMeshError(f"{what} is not a regular file")


def make_surface_mesh(surface: Surface, *, base_dir=None) -> TriangleMesh | None:
    """The triangle mesh of a mesh kind in its own frame S (T for the sphere); None for Box/Plane.

    For a :class:`UserMesh` the file is read and checked: it must be closed
    and its faces must point out (signed volume > 0).

    Raises:
        SurfaceMeshError: a user mesh file is missing, unreadable or not
            closed, naming the file.
    """
    if isinstance(surface, ParabolicCylinder):
        return parabolic_slab_mesh(surface)
    if isinstance(surface, HollowSphere):
        return spherical_shell_mesh(surface)
    if isinstance(surface, UserMesh):
        surface.validate()
        path = resolve_mesh_path(surface.file, base_dir)
        if path.suffix.lower() == ".vtk":
            return None
        mesh = read_obj(path, scale=surface.scale)
        problem = mesh.closedness_problem()
        if problem is not None:
            raise SurfaceMeshError(
                f"mesh file {path} is not a closed surface: {problem}. A rigid hydroelastic surface "
                "needs a closed, consistently oriented (watertight) mesh")
        if mesh.signed_volume() <= 0:
            raise SurfaceMeshError(
                f"mesh file {path}: its faces point inward (signed volume {mesh.signed_volume():.3g} m^3); "
                "reverse the vertex order of every face")
        return mesh
    if isinstance(surface, (Box, Plane)):
        return None
    raise SurfaceError(f"unknown surface kind {type(surface).__name__}")
