"""A user's mesh file as it comes: each defect mended with a note, or refused with one error naming the file.

:func:`load_user_mesh` reads a :class:`~drake_hfp.surfaces.descriptions.UserMesh`
file (:func:`~drake_hfp.surfaces.meshes.read_mesh`) and prepares it
(:func:`prepare_mesh`, with trimesh's own repairs where it has them), in this
order:

=========================  ==========================================================================
defect                     what happens
=========================  ==========================================================================
non-finite vertex          refused by the reader (OBJ: the line; STL, PLY: the vertex)
bounding box > 10 m        refused: a file in millimetres without ``scale`` (the PUMA reaches 0.9 m);
                           so is one reaching over 10 m from the mesh's own origin
bounding box < 1 mm        refused: a file in metres with ``scale: 0.001``
duplicate vertices         merged (``merge_vertices``); noted, except for STL, which repeats every
                           vertex by design
degenerate triangles       removed (``nondegenerate_faces``: height ≤ 1e-8 file units); noted
duplicate triangles        removed (``unique_faces``); noted
non-manifold edges         refused: an edge shared by more than two triangles (parts touching along
                           an edge, faces inside the part) has no inside and outside
inconsistent winding       the minority of triangles reversed (``trimesh.repair.fix_winding``); noted
inside out (whole mesh)    refused: its faces point inward (it might be meant as a cavity)
open height-field sheet    closed into a slab below it (:func:`close_open_sheet`); noted
pinched sheet              refused: its boundary touches itself at a vertex (pieces meeting at a corner)
other open meshes          refused: not a closed surface
=========================  ==========================================================================

Open sheets. Drake 1.51 would take an open triangle sheet as a rigid
hydroelastic mesh as it is (its hydroelastic guide: "rigid meshes need not be
closed"), but the metrics' signed distance takes its sign from the
pseudo-normals of a closed mesh (:mod:`~drake_hfp.surfaces.proximity`), and
a ball that runs past the sheet's edge would meet no side. So a sheet is
closed into the part it is the top of: its boundary is extruded along −n
(n: the sheet's area-weighted mean normal) down to a base plane
``UserMesh.thickness`` below its lowest point, and the base is the sheet
projected onto that plane, faces reversed. Drake and the metrics get the same
closed mesh, whose top is the sheet's triangles unchanged: on the sheet's top
side, distances and normals are those of the closed part of that shape. The
projection is one-to-one when the sheet is a height field along n, checked
as every triangle facing within 89° of n (a sheet that folds over itself is
not detected).

Each note is one sentence naming the file; the caller shows them as warnings
(``drake-hfp run`` prints them and puts them in ``metrics.json``'s
``warnings``, naming ``surfaces[i].file``).
"""

import dataclasses
import math
import pathlib

import numpy as np

from drake_hfp.surfaces.descriptions import SurfaceMeshError, UserMesh
from drake_hfp.surfaces.meshes import (
    TriangleMesh,
    check_closed_outward,
    read_mesh,
    resolve_mesh_path,
)

__all__ = [
    "UserMeshFile",
    "load_user_mesh",
    "prepare_mesh",
    "close_open_sheet",
    "MAX_EXTENT",
    "MIN_EXTENT",
]

#: Largest bounding-box side of a surface, and farthest its vertices may lie from its own origin, m: the
#: PUMA 560 reaches about 0.9 m, so a larger mesh is taken for a unit mistake (a file in millimetres read
#: without ``scale``).
MAX_EXTENT = 10.0

#: Smallest bounding-box side of a surface's largest extent, m (a file in metres read with ``scale: 0.001``).
MIN_EXTENT = 1e-3

# A sheet is a height field along its mean normal n when every triangle faces within this of n.
_SHEET_MAX_TILT_DEG = 89.0


@dataclasses.dataclass(frozen=True)
class UserMeshFile:
    """A user's mesh file as read and prepared.

    Attributes:
        path: the file, resolved.
        mesh: the mesh in the surface's frame S, m (scale applied), closed with
            outward faces; None for a tetrahedral ``.vtk`` file (read by Drake).
        repairs: one note per repair made, each naming the file; empty when
            the file was used as it is.
    """

    path: pathlib.Path
    mesh: TriangleMesh | None
    repairs: tuple[str, ...] = ()


def load_user_mesh(surface: UserMesh, *, base_dir=None) -> UserMeshFile:
    """Reads, checks and mends a :class:`UserMesh` file (see the module docstring).

    Raises:
        SurfaceError: the description is invalid (naming the field).
        SurfaceMeshError: the file is missing, unreadable or refused (naming the file).
    """
    surface.validate()
    path = resolve_mesh_path(surface.file, base_dir)
    if path.suffix.lower() == ".vtk":
        return UserMeshFile(path, None)
    mesh, repairs = prepare_mesh(
        read_mesh(path),
        f"mesh file {path}",
        scale=surface.scale,
        thickness=surface.thickness,
        note_merges=path.suffix.lower() != ".stl",
    )
    return UserMeshFile(path, mesh, tuple(repairs))


def prepare_mesh(
    mesh: TriangleMesh,
    what: str,
    *,
    scale: float = 1.0,
    thickness: float = 0.05,
    note_merges: bool = True,
) -> tuple[TriangleMesh, list[str]]:
    """The mesh mended and checked, scaled to metres, and the notes of what was repaired.

    Args:
        mesh: as read, in the file's units (finite vertices).
        what: how the messages name it (``mesh file PATH``).
        scale: multiplies the file's coordinates (to m).
        thickness: for an open sheet, how far below its lowest point the
            slab's base is, m.
        note_merges: whether merged duplicate vertices are a repair worth a
            note (not for STL, which repeats every vertex by design).

    Returns:
        The closed, consistently oriented mesh with outward faces, in m, and
        one note per repair (each naming ``what``).

    Raises:
        SurfaceMeshError: a defect that is not mended (see the module docstring), naming ``what``.
    """
    import trimesh  # imported here: it takes a while

    _check_extent(mesh, what, scale)
    tm = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=False)
    tm.remove_unreferenced_vertices()
    notes = []
    n_vertices = len(tm.vertices)
    tm.merge_vertices()
    if note_merges and len(tm.vertices) < n_vertices:
        notes.append(
            f"{what}: merged {_count(n_vertices - len(tm.vertices), 'duplicate vertex', 'duplicate vertices')}"
            " (coincident with another)"
        )
    for find, kind in (
        (tm.nondegenerate_faces, "degenerate (zero-area)"),
        (tm.unique_faces, "duplicate"),
    ):
        mask = find()  # on the faces left by the previous step
        if not mask.all():
            notes.append(f"{what}: removed {_count(int((~mask).sum()), f'{kind} triangle')} of {len(mask)}")
            tm.update_faces(mask)
    tm.remove_unreferenced_vertices()
    if len(tm.faces) == 0:
        raise SurfaceMeshError(f"{what} has no faces once its degenerate triangles are removed")
    _check_manifold_edges(tm, what, scale)
    if not tm.is_winding_consistent:
        notes.append(
            f"{what}: {_count(_fix_winding(tm), 'triangle')} of {len(tm.faces)} ran against their neighbours; reversed"
        )
    vertices, faces = (
        scale * np.asarray(tm.vertices, dtype=float),
        np.asarray(tm.faces, dtype=np.int64),
    )
    boundary = _boundary_edge_count(faces)
    if boundary:
        closed, note = close_open_sheet(TriangleMesh(vertices, faces), what, thickness)
        notes.append(note)
    else:
        closed = TriangleMesh(vertices, faces)
    return check_closed_outward(closed, what), notes


def close_open_sheet(sheet: TriangleMesh, what: str, thickness: float) -> tuple[TriangleMesh, str]:
    """The closed slab an open height-field sheet is the top of, and the note that says so.

    n is the sheet's area-weighted mean normal; the base plane is
    ``thickness`` below the sheet's lowest point along n. Every vertex v has
    a twin v − (v·n − b) n on the base plane (b: the plane's offset along n);
    the base is the sheet's triangles on the twins, reversed; each boundary
    edge u → v (as its one triangle runs it) gets the side triangles
    (v, u, u′) and (v, u′, v′). Every edge is then shared by two triangles
    that run it in opposite directions, when every boundary vertex starts one
    boundary edge only. Triangles: 2 M + 2 B for M triangles and B boundary
    edges.

    Raises:
        SurfaceMeshError: the sheet is not a height field along n (``is not a
            closed surface ...``), or its boundary touches itself at a vertex,
            naming ``what``.
    """
    v, f = sheet.vertices, sheet.faces
    area_normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    total = area_normals.sum(axis=0)
    u_edge, v_edge = _boundary_edges(f)
    norm = float(np.linalg.norm(total))
    n = total / max(norm, 1e-300)
    cos = area_normals @ n / np.linalg.norm(area_normals, axis=1)
    off = int(np.sum(cos <= math.cos(math.radians(_SHEET_MAX_TILT_DEG))))
    if off or norm == 0:
        why = (
            f"{_count(off, 'triangle')} of its {f.shape[0]} face more than {_SHEET_MAX_TILT_DEG:.0f}° away from "
            "its mean normal"
            if norm > 0
            else "its triangles face every way: their mean normal is zero"
        )
        raise SurfaceMeshError(
            f"{what} is not a closed surface: {_count(u_edge.size, 'edge')} belong to one face only (the mesh has "
            f"holes), and it is not an open height-field sheet either ({why}). A rigid hydroelastic surface needs "
            "a closed, consistently oriented (watertight) mesh, or an open sheet that is a height field (a scan "
            "of the top of a part)"
        )
    pinched = int(np.sum(np.bincount(u_edge) > 1))
    if pinched:
        raise SurfaceMeshError(
            f"{what} is an open sheet whose boundary touches itself at {_count(pinched, 'vertex', 'vertices')} "
            "(pieces of the sheet that meet at a corner only): it cannot be closed into a slab. Join the pieces "
            "along an edge or move them apart"
        )
    height = v @ n
    base = float(height.min()) - thickness
    twins = v - (height - base)[:, None] * n
    m = v.shape[0]
    faces = np.concatenate(
        [
            f,
            f[:, ::-1] + m,
            np.stack([v_edge, u_edge, u_edge + m], axis=1),
            np.stack([v_edge, u_edge + m, v_edge + m], axis=1),
        ]
    )
    shown = np.round(n, 3) + 0.0  # no "-0.000"
    note = (
        f"{what}: an open sheet ({_count(u_edge.size, 'boundary edge')}), taken for the top of a part: closed "
        f"into a slab whose flat base is {1000 * thickness:.4g} mm (UserMesh.thickness) below its lowest point, "
        f"along −n with n = ({shown[0]:.3f}, {shown[1]:.3f}, {shown[2]:.3f}) (the sheet's mean normal, in the "
        "file's frame)"
    )
    return TriangleMesh(np.concatenate([v, twins]), faces.astype(np.int64)), note


def _check_extent(mesh: TriangleMesh, what: str, scale: float) -> None:
    """Refuses a mesh, scaled, whose bounding box is over MAX_EXTENT across or reaches beyond MAX_EXTENT from the
    mesh's own origin, or whose largest side is under MIN_EXTENT."""
    used = scale * mesh.vertices[np.unique(mesh.faces)]
    lo, hi = used.min(axis=0), used.max(axis=0)
    largest, farthest = float((hi - lo).max()), float(np.abs(used).max())
    box = " × ".join(f"{s:.4g}" for s in hi - lo)
    if largest > MAX_EXTENT or farthest > MAX_EXTENT:
        corners = f"from ({', '.join(f'{x:.4g}' for x in lo)}) to ({', '.join(f'{x:.4g}' for x in hi)}) m"
        raise SurfaceMeshError(
            f"{what} is {largest:.4g} m across at scale {scale:g} (bounding box {box} m, {corners}), far beyond "
            f"the robot's reach: is the file in millimetres? Set the UserMesh's scale: {0.001 * scale:g} "
            f"(inches: {0.0254 * scale:g})"
        )
    if largest < MIN_EXTENT:
        raise SurfaceMeshError(
            f"{what} is {1000 * largest:.4g} mm across at scale {scale:g} (bounding box {box} m): is the file in "
            f"metres already? Check the UserMesh's scale"
        )


def _check_manifold_edges(tm, what: str, scale: float) -> None:
    """Refuses a mesh with an edge shared by more than two triangles, naming how many and one of them."""
    n = np.int64(len(tm.vertices))
    keys, counts = np.unique(_edge_keys(np.asarray(tm.faces, dtype=np.int64), n)[0], return_counts=True)
    bad = keys[counts > 2]
    if bad.size:
        a, b = (scale * np.asarray(tm.vertices[k]) for k in (bad[0] // n, bad[0] % n))
        raise SurfaceMeshError(
            f"{what} has {_count(bad.shape[0], 'non-manifold edge')}, shared by more than two triangles (e.g. from "
            f"({a[0]:.4g}, {a[1]:.4g}, {a[2]:.4g}) to ({b[0]:.4g}, {b[1]:.4g}, {b[2]:.4g}) m): parts that touch "
            "along an edge, or faces inside the part, leave no inside and outside. Separate the parts or "
            "remove the inner faces"
        )


def _fix_winding(tm) -> int:
    """Makes the winding consistent (trimesh), keeping the majority's; returns how many triangles were reversed."""
    import trimesh

    before = np.asarray(tm.face_normals).copy()
    trimesh.repair.fix_winding(tm)
    flipped = np.einsum("ij,ij->i", before, tm.face_normals) < 0
    if 2 * flipped.sum() > flipped.size:
        tm.invert()
        flipped = ~flipped
    return int(flipped.sum())


def _boundary_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The directed edges u → v (as their one triangle runs them) of the edges that belong to one triangle only."""
    keys, directed = _edge_keys(faces, np.int64(faces.max() + 1))
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    once = counts[inverse.reshape(-1)] == 1
    return directed[once, 0], directed[once, 1]


def _edge_keys(faces: np.ndarray, n: np.int64) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle side as an undirected key min · n + max (3M,), and as the directed edge it runs (3M, 2)."""
    directed = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    return directed.min(axis=1) * n + directed.max(axis=1), directed


def _boundary_edge_count(faces: np.ndarray) -> int:
    return int(_boundary_edges(faces)[0].size)


def _count(k: int, singular: str, plural: str | None = None) -> str:
    """'1 triangle', '3 triangles'."""
    return f"{k} {singular if k == 1 else plural or singular + 's'}"
