"""Making meshes: triangle meshes, the generated slabs and shells, mesh file reading and writing.

The parabolic cylinder (thesis §5.4), the hollow sphere (§5.5) and the
height fields are closed triangle meshes generated here
(:func:`parabolic_slab_mesh`, :func:`spherical_shell_mesh`,
:func:`heightfield_slab_mesh`); a :class:`~drake_hfp.surfaces.descriptions.UserMesh`
file is read here (:func:`read_mesh`) and mended or refused in
:mod:`~drake_hfp.surfaces.repairs` (closed, consistently oriented, faces
pointing out); :func:`~drake_hfp.surfaces.kinds.make_surface_mesh` picks a
kind's mesh. Generated meshes are handed to Drake in memory
(:mod:`~drake_hfp.surfaces.registration`); :func:`write_obj` exports one when
wanted.
"""

import dataclasses
import math
import os
import pathlib

import numpy as np
from pydrake.math import RigidTransform

from drake_hfp.common.resources import MODELS_DIR, PACKAGE_NAME, package_url_path
from drake_hfp.surfaces.descriptions import (
    SURFACE_MESH_SUFFIXES,
    HeightField,
    HollowSphere,
    ParabolicCylinder,
    SurfaceMeshError,
)

__all__ = [
    "TriangleMesh",
    "parabolic_slab_mesh",
    "spherical_shell_mesh",
    "heightfield_slab_mesh",
    "grid_slab_mesh",
    "obj_text",
    "write_obj",
    "read_obj",
    "read_mesh",
    "check_closed_outward",
    "resolve_mesh_path",
]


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
        if np.any(self.face_areas() <= 1e-300) or np.any(
            (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
        ):
            return "it has degenerate (zero-area) triangles"
        n = np.int64(self.vertices.shape[0])
        u = f.reshape(-1).astype(np.int64)
        v = np.roll(f, -1, axis=1).reshape(-1).astype(np.int64)
        directed = u * n + v
        uniq, counts = np.unique(directed, return_counts=True)
        if np.any(counts > 1):
            return (
                f"{int(np.sum(counts > 1))} edges are traversed twice in the same direction "
                "(inconsistent face orientation or a non-manifold edge)"
            )
        reverse = v * n + u
        missing = ~np.isin(reverse, uniq)
        if np.any(missing):
            return f"{int(missing.sum())} edges belong to one face only (the mesh has holes: it is not closed)"
        return None

    def transformed(self, X: RigidTransform, scale: float = 1.0) -> "TriangleMesh":
        """The mesh with vertices X · (scale · v)."""
        R = X.rotation().matrix()
        return TriangleMesh(vertices=(scale * self.vertices) @ R.T + X.translation(), faces=self.faces)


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
        np.array(
            [
                [top(0, 0), bot(0, 1), bot(0, 0)],
                [top(0, 0), top(0, 1), bot(0, 1)],
                [top(n, 0), bot(n, 0), bot(n, 1)],
                [top(n, 0), bot(n, 1), top(n, 1)],
            ]
        ),
    ]
    return TriangleMesh(vertices=vertices, faces=np.concatenate(faces).astype(np.int64))


def _sphere_grid(radius: float, n_lon: int, n_lat: int, center) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward faces of a latitude–longitude sphere (poles on z)."""
    theta = np.pi * np.arange(1, n_lat) / n_lat  # polar angles of the rings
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
    vo, fo = _sphere_grid(surface.radius + surface.thickness, surface.n_longitude, surface.n_latitude, surface.center)
    vi, fi = _sphere_grid(surface.radius, surface.n_longitude, surface.n_latitude, surface.center)
    faces = np.concatenate([fo, fi[:, ::-1] + vo.shape[0]])
    return TriangleMesh(vertices=np.concatenate([vo, vi]), faces=faces)


def heightfield_slab_mesh(surface: HeightField) -> TriangleMesh:
    """The closed slab of a :class:`HeightField`, in its own frame S (:func:`grid_slab_mesh`).

    The top's vertices are the relief h on :meth:`HeightField.grid`, plus,
    when ``noise_std`` > 0, a normal draw N(0, noise_std²) along z for each
    (``numpy.random.default_rng(noise_seed)``, the same for the same seed).
    The bottom is ``thickness`` below the lowest top vertex.
    """
    surface.validate()
    xs, ys = surface.grid()
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    z = surface.relief.h(X, Y)
    if surface.noise_std > 0:
        z = z + np.random.default_rng(int(surface.noise_seed)).normal(0.0, surface.noise_std, z.shape)
    return grid_slab_mesh(xs, ys, z, float(z.min()) - surface.thickness)


def grid_slab_mesh(xs: np.ndarray, ys: np.ndarray, z_top: np.ndarray, z_bottom: float) -> TriangleMesh:
    """A closed slab whose top is the grid z_top[i, j] over (xs[i], ys[j]) and whose bottom is flat at z_bottom.

    The top has two triangles per grid cell; each side is a strip of two
    triangles per top edge down to the bottom's boundary vertices; the bottom
    is a fan about its centre over the same boundary vertices (no
    T-junctions, every edge shared by two faces). Triangles:
    2 nx ny + 6 (nx + ny) for nx = len(xs) − 1 cells along x, ny along y.

    Args:
        xs, ys: increasing grid coordinates, m.
        z_top: (len(xs), len(ys)) heights of the top, m, all > z_bottom.
        z_bottom: height of the flat bottom, m.
    """
    nx, ny = len(xs) - 1, len(ys) - 1
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    top = np.stack([X, Y, z_top], axis=-1).reshape(-1, 3)
    t = lambda i, j: i * (ny + 1) + j  # noqa: E731  (top vertex index)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    i, j = i.ravel(), j.ravel()
    faces = [
        np.stack([t(i, j), t(i + 1, j), t(i + 1, j + 1)], axis=1),
        np.stack([t(i, j), t(i + 1, j + 1), t(i, j + 1)], axis=1),
    ]
    # The boundary of the top, counter-clockwise seen from above: y = y0, x = x1, y = y1, x = x0.
    ring = np.concatenate(
        [t(np.arange(nx), 0), t(nx, np.arange(ny)), t(np.arange(nx, 0, -1), ny), t(0, np.arange(ny, 0, -1))]
    )
    m = ring.size
    bottom = top[ring] * [1.0, 1.0, 0.0] + [0.0, 0.0, z_bottom]
    b = top.shape[0] + np.arange(m)  # bottom vertex under each ring vertex
    centre = top.shape[0] + m
    k, k1 = np.arange(m), (np.arange(m) + 1) % m
    faces += [
        np.stack([ring[k], b[k], b[k1]], axis=1),  # sides, outward
        np.stack([ring[k], b[k1], ring[k1]], axis=1),
        np.stack([np.full(m, centre), b[k1], b[k]], axis=1),
    ]  # bottom, facing down
    centre_xyz = [[0.5 * (xs[0] + xs[-1]), 0.5 * (ys[0] + ys[-1]), z_bottom]]
    return TriangleMesh(
        vertices=np.concatenate([top, bottom, centre_xyz]), faces=np.concatenate(faces).astype(np.int64)
    )


def obj_text(mesh: TriangleMesh, *, comment: str = "") -> str:
    """The mesh as Wavefront OBJ text (1-based indices, 9 significant digits)."""
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    vertices = ("v %.9g %.9g %.9g\n" * len(mesh.vertices)) % tuple(np.asarray(mesh.vertices, float).ravel().tolist())
    faces = ("f %d %d %d\n" * len(mesh.faces)) % tuple((np.asarray(mesh.faces) + 1).ravel().tolist())
    return header + vertices + faces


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
        SurfaceMeshError: the file is missing, unreadable, or has no faces, a
            bad index or a non-finite coordinate; the message names the file
            (and the line).
    """
    path = pathlib.Path(path)
    _check_mesh_file(path, f"mesh file {path}")
    try:
        text = path.read_text(errors="strict")
    except OSError as e:
        raise SurfaceMeshError(f"mesh file {path} is unreadable: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SurfaceMeshError(
            f"mesh file {path} is not a text OBJ file (byte {e.start} is not UTF-8 text; a binary file?)"
        ) from None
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
                if not all(math.isfinite(x) for x in vertices[-1]):
                    raise ValueError(f"vertex {len(vertices)} has a non-finite coordinate (NaN or infinity)")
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


def read_mesh(path: os.PathLike | str, *, scale: float = 1.0) -> TriangleMesh:
    """Reads a triangle surface mesh file: OBJ (:func:`read_obj`), STL (binary or ASCII) or PLY (with trimesh).

    STL stores every triangle with its own three vertices: its coincident
    vertices are merged (trimesh's ``merge_vertices``, in file units) so that
    closedness can be checked. Polygons are triangulated. The vertices are
    multiplied by ``scale``. Nothing else is mended here
    (:func:`~drake_hfp.surfaces.repairs.prepare_mesh` does that).

    Raises:
        SurfaceMeshError: the file is missing, a folder, unreadable, of an
            unknown format, has no faces or a non-finite vertex; the message
            names the file.
    """
    path = pathlib.Path(path)
    suffix = path.suffix.lower()
    if suffix == ".obj":
        return read_obj(path, scale=scale)
    if suffix not in SURFACE_MESH_SUFFIXES:
        raise SurfaceMeshError(
            f"mesh file {path}: unknown format {suffix!r}; use one of {', '.join(SURFACE_MESH_SUFFIXES)}"
        )
    _check_mesh_file(path, f"mesh file {path}")
    return _read_with_trimesh(path, suffix[1:], scale)


_FORMAT_HINT = {
    "stl": "neither a binary STL (an 80-byte header, a triangle count, 50 bytes per triangle) "
    "nor an ASCII STL ('solid ... facet normal ... endsolid')",
    "ply": "it does not start with a PLY header ('ply', 'format ...', 'element vertex N', ..., 'end_header')",
}


def _read_with_trimesh(path: pathlib.Path, kind: str, scale: float) -> TriangleMesh:
    import trimesh  # imported here: it takes a while, and only STL and PLY need it

    if path.stat().st_size == 0:
        raise SurfaceMeshError(f"mesh file {path} has no faces (the file is empty)")
    try:
        loaded = trimesh.load_mesh(path, file_type=kind, process=False)
    except Exception as error:  # trimesh's parsers raise many kinds (--debug shows it); the file is what is wrong
        raise SurfaceMeshError(
            f"mesh file {path} is not a readable {kind.upper()} file: {_FORMAT_HINT[kind]}"
        ) from error
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    if faces.shape[0] == 0:
        raise SurfaceMeshError(f"mesh file {path} has no faces (is it a surface mesh in {kind.upper()} format?)")
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        raise SurfaceMeshError(
            f"mesh file {path}: a face refers to vertex {int(faces.max())} (0-based) but the "
            f"file has {vertices.shape[0]} vertices"
        )
    bad = np.flatnonzero(~np.all(np.isfinite(vertices), axis=1))
    if bad.size:
        k = int(bad[0])
        where = f"corner {k % 3 + 1} of triangle {k // 3 + 1}" if kind == "stl" else f"vertex {k + 1}"
        raise SurfaceMeshError(
            f"mesh file {path}: {bad.size} of its {vertices.shape[0]} vertices have a non-finite "
            f"coordinate (NaN or infinity); the first, {where}, is "
            f"({', '.join(f'{x:.6g}' for x in vertices[k])})"
        )
    if kind == "stl":
        merged = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
        merged.merge_vertices()
        vertices, faces = merged.vertices, merged.faces
    return TriangleMesh(vertices=scale * np.asarray(vertices, dtype=float), faces=np.asarray(faces, dtype=np.int64))


def check_closed_outward(mesh: TriangleMesh, what: str) -> TriangleMesh:
    """The mesh, if closed, consistently oriented and with outward faces (signed volume > 0).

    Raises:
        SurfaceMeshError: ``<what> is not a closed surface: ...`` or
            ``<what>: its faces point inward ...``.
    """
    problem = mesh.closedness_problem()
    if problem is not None:
        raise SurfaceMeshError(
            f"{what} is not a closed surface: {problem}. A rigid hydroelastic surface "
            "needs a closed, consistently oriented (watertight) mesh"
        )
    if mesh.signed_volume() <= 0:
        raise SurfaceMeshError(
            f"{what}: its faces point inward (signed volume {mesh.signed_volume():.3g} m^3); "
            "reverse the vertex order of every face"
        )
    return mesh


def resolve_mesh_path(file: str, base_dir: os.PathLike | str | None = None) -> pathlib.Path:
    """Absolute path of a :class:`UserMesh` file.

    ``package://drake_hfp/models/...`` is resolved in the package's ``models/``; a relative
    path against ``base_dir`` (the scenario file's folder; default: the
    current directory).

    Raises:
        SurfaceMeshError: the file does not exist (the message names the path
            tried and, for a relative one, the folder it was resolved in).
    """
    if file.startswith("package://"):
        try:
            path = package_url_path(file)
        except ValueError as err:
            raise SurfaceMeshError(f"mesh file {err}") from None
        how = f", package {PACKAGE_NAME}'s models at {MODELS_DIR}"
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
