"""The surface kinds' one registry: for each description class, its mesh, its metrics geometry and its Drake shapes.

:data:`SURFACE_KINDS` maps each kind of :data:`~drake_hfp.surfaces.descriptions.Surface`
to a :class:`SurfaceKind`, and every module that treats the kinds differently
asks it (:func:`surface_kind`) instead of switching on the type:

* :func:`make_surface_mesh` — the triangle mesh in S (:mod:`~drake_hfp.surfaces.meshes`,
  :mod:`~drake_hfp.surfaces.repairs`), None for the box and the plane;
* :func:`make_surface_geometry` — the metrics geometry in T (:mod:`~drake_hfp.surfaces.queries`);
* :attr:`SurfaceKind.shapes` — the collision and visual shapes, their poses in
  the world and proximity properties (:func:`~drake_hfp.surfaces.registration.add_surface`).

A new kind is one description class (:mod:`~drake_hfp.surfaces.descriptions`)
and one entry here.
"""

import dataclasses
import typing

from pydrake.geometry import Box as _DrakeBox
from pydrake.geometry import HalfSpace as _DrakeHalfSpace
from pydrake.geometry import Mesh as _DrakeMesh
from pydrake.geometry import ProximityProperties
from pydrake.math import RigidTransform

from drake_hfp.surfaces.descriptions import (
    Box,
    HeightField,
    HollowSphere,
    ParabolicCylinder,
    Plane,
    Surface,
    SurfaceError,
    UserMesh,
    X_TS_from_pose,
)
from drake_hfp.surfaces.drake_shapes import in_memory_mesh, proximity_properties
from drake_hfp.surfaces.meshes import TriangleMesh, heightfield_slab_mesh, parabolic_slab_mesh, spherical_shell_mesh
from drake_hfp.surfaces.queries import (
    BoxGeometry,
    CreaseGeometry,
    HeightFieldGeometry,
    HollowSphereGeometry,
    MeshGeometry,
    ParabolicCylinderGeometry,
    PlaneGeometry,
    SurfaceGeometry,
)
from drake_hfp.surfaces.reliefs import Crease
from drake_hfp.surfaces.repairs import load_user_mesh

__all__ = [
    "SurfaceKind",
    "SurfaceShapes",
    "SURFACE_KINDS",
    "surface_kind",
    "make_surface_mesh",
    "make_surface_geometry",
]


@dataclasses.dataclass(frozen=True)
class SurfaceShapes:
    """A surface's Drake shapes: collision geometry G and visual geometry V, posed in the world.

    ``mesh`` is the triangle mesh given to Drake (in G), or None; ``repairs`` the
    notes of a user mesh's repairs.
    """

    shape: object
    properties: ProximityProperties
    X_WG: RigidTransform
    visual_shape: object
    X_WV: RigidTransform
    mesh: TriangleMesh | None = None
    repairs: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class SurfaceKind:
    """What differs between the surface kinds.

    Attributes:
        mesh: (surface, base_dir) → its triangle mesh in S, or None.
        geometry: (surface, base_dir, mesh or None) → its metrics geometry in T.
        shapes: (surface, name, X_WT, base_dir) → its :class:`SurfaceShapes`.
        from_file: the kind is read from the user's file (its field ``file``).
    """

    mesh: typing.Callable
    geometry: typing.Callable
    shapes: typing.Callable
    from_file: bool = False


def _no_mesh(surface, base_dir=None) -> None:
    return None


def _box_shapes(surface: Box, name: str, X_WT: RigidTransform, base_dir) -> SurfaceShapes:
    X_WG = X_WT @ X_TS_from_pose(surface.pose)
    shape = _DrakeBox(*surface.size)
    return SurfaceShapes(shape, proximity_properties(surface.material, tessellated=True), X_WG, shape, X_WG)


def _plane_shapes(surface: Plane, name: str, X_WT: RigidTransform, base_dir) -> SurfaceShapes:
    """A half space for contact; a thin square of side ``visual_size`` (its top on the plane) to see."""
    geometry = PlaneGeometry(surface)
    X_WG = X_WT @ _DrakeHalfSpace.MakePose(geometry.unit_normal, geometry.point)
    visual_thickness = 1e-3
    visual_shape = _DrakeBox(surface.visual_size, surface.visual_size, visual_thickness)
    X_WV = X_WG @ RigidTransform([0.0, 0.0, -0.5 * visual_thickness])
    return SurfaceShapes(
        _DrakeHalfSpace(), proximity_properties(surface.material, tessellated=False), X_WG, visual_shape, X_WV
    )


def _generated_mesh_shapes(X_TS_of: typing.Callable, make_mesh: typing.Callable) -> typing.Callable:
    """The shapes of a generated mesh kind: its mesh (``make_mesh``) in memory, at X_WT·``X_TS_of(surface)``."""

    def shapes(surface, name: str, X_WT: RigidTransform, base_dir) -> SurfaceShapes:
        mesh = make_mesh(surface)
        X_WG = X_WT @ X_TS_of(surface)
        shape = in_memory_mesh(mesh, f"{name}-{type(surface).__name__}")
        return SurfaceShapes(
            shape, proximity_properties(surface.material, tessellated=False), X_WG, shape, X_WG, mesh=mesh
        )

    return shapes


def _posed(surface) -> RigidTransform:
    return X_TS_from_pose(surface.pose)


def _user_mesh_shapes(surface: UserMesh, name: str, X_WT: RigidTransform, base_dir) -> SurfaceShapes:
    """The user's file as Drake reads it (VTK, an OBJ used as it is), or the mended mesh in memory."""
    loaded = load_user_mesh(surface, base_dir=base_dir)  # mended or refused (OBJ, STL, PLY)
    mesh, repairs, path = loaded.mesh, loaded.repairs, loaded.path
    X_WG = X_WT @ X_TS_from_pose(surface.pose)
    if path.suffix.lower() == ".vtk" or (path.suffix.lower() == ".obj" and not repairs):  # Drake reads these
        shape = _DrakeMesh(str(path), surface.scale)
    else:  # STL, PLY, a mended mesh: handed to Drake as OBJ text (scale applied), as rigid hydroelastic needs
        shape = in_memory_mesh(mesh, f"{name}-{path.stem}")
    return SurfaceShapes(
        shape, proximity_properties(surface.material, tessellated=False), X_WG, shape, X_WG, mesh=mesh, repairs=repairs
    )


def _user_mesh(surface: UserMesh, base_dir=None) -> TriangleMesh | None:
    """The file read, mended or refused; an open height-field sheet closed (None for a ``.vtk`` file)."""
    return load_user_mesh(surface, base_dir=base_dir).mesh


def _mesh_geometry(surface, base_dir, mesh: TriangleMesh | None) -> MeshGeometry:
    """The metrics geometry of a surface's mesh (a user mesh, a noisy height field: its mesh is the truth)."""
    mesh = make_surface_mesh(surface, base_dir=base_dir) if mesh is None else mesh
    if mesh is None:
        raise SurfaceError(f"UserMesh.file {surface.file!r}: distance metrics need a surface mesh (OBJ, STL, PLY)")
    return MeshGeometry(mesh.transformed(X_TS_from_pose(surface.pose)))


def _height_field_geometry(surface: HeightField, base_dir, mesh) -> SurfaceGeometry:
    """The analytic relief's (a crease's: exact, :class:`CreaseGeometry`), or without it (noise) the mesh's."""
    if surface.noise_std == 0 and isinstance(surface.relief, Crease):
        return CreaseGeometry(surface)
    if surface.noise_std == 0:
        return HeightFieldGeometry(surface)
    return _mesh_geometry(surface, base_dir, mesh)


def _exact(geometry_class: type) -> typing.Callable:
    return lambda surface, base_dir, mesh: geometry_class(surface)


SURFACE_KINDS: dict[type, SurfaceKind] = {
    Box: SurfaceKind(_no_mesh, _exact(BoxGeometry), _box_shapes),
    Plane: SurfaceKind(_no_mesh, _exact(PlaneGeometry), _plane_shapes),
    ParabolicCylinder: SurfaceKind(
        lambda surface, base_dir=None: parabolic_slab_mesh(surface),
        _exact(ParabolicCylinderGeometry),
        _generated_mesh_shapes(_posed, parabolic_slab_mesh),
    ),
    HollowSphere: SurfaceKind(
        lambda surface, base_dir=None: spherical_shell_mesh(surface),
        _exact(HollowSphereGeometry),
        _generated_mesh_shapes(lambda surface: RigidTransform(), spherical_shell_mesh),
    ),
    HeightField: SurfaceKind(
        lambda surface, base_dir=None: heightfield_slab_mesh(surface),
        _height_field_geometry,
        _generated_mesh_shapes(_posed, heightfield_slab_mesh),
    ),
    UserMesh: SurfaceKind(_user_mesh, _mesh_geometry, _user_mesh_shapes, from_file=True),
}


def surface_kind(surface: Surface) -> SurfaceKind:
    """The registry's entry for a surface description (a SurfaceError for an unknown kind)."""
    try:
        return SURFACE_KINDS[type(surface)]
    except KeyError:
        raise SurfaceError(f"unknown surface kind {type(surface).__name__}") from None


def make_surface_mesh(surface: Surface, *, base_dir=None) -> TriangleMesh | None:
    """The triangle mesh of a mesh kind in its own frame S (T for the sphere); None for Box/Plane.

    For a :class:`UserMesh` the file (OBJ, STL or PLY;
    :func:`~drake_hfp.surfaces.meshes.read_mesh`) is read, mended or refused,
    and an open height-field sheet closed into a slab
    (:func:`~drake_hfp.surfaces.repairs.load_user_mesh`, which also gives the
    notes of what was repaired): the mesh is closed and its faces point out.
    None for a ``.vtk`` file.

    Raises:
        SurfaceMeshError: a user mesh file is missing, unreadable or refused,
            naming the file.
    """
    return surface_kind(surface).mesh(surface, base_dir=base_dir)


def make_surface_geometry(surface: Surface, *, base_dir=None, mesh: TriangleMesh | None = None) -> SurfaceGeometry:
    """The metrics geometry of a surface, in T (see :class:`~drake_hfp.surfaces.queries.SurfaceGeometry`).

    ``mesh``: the surface's mesh in S when the caller has made it already
    (a user mesh, a noisy height field), so it is not made twice.

    Raises:
        SurfaceError: the description is invalid.
        SurfaceMeshError: a user mesh file is missing, unreadable or not closed.
    """
    surface.validate()
    return surface_kind(surface).geometry(surface, base_dir, mesh)
