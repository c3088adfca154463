"""Registration with the plant: surfaces as hydroelastic collision and visual geometry of the world body.

The surfaces are what the robot touches and the controller never sees
(docs/surfaces.md): :func:`add_surface` adds them to the *simulation* plant only, as
collision and visual geometry of the world body, and returns a
:class:`SurfaceHandle` with their metrics geometry.

Contact. Rigid (default) surfaces get Drake's rigid hydroelastic
representation; the robot's ball tip is compliant hydroelastic, so with the
plant's ``hydroelastic_with_fallback`` model the ball–surface contact is
hydroelastic. Generated meshes (parabola, sphere, height fields), STL or PLY user
meshes and user meshes that were mended (:mod:`~drake_hfp.surfaces.repairs`:
an open sheet closed into a slab, merged vertices, ...) are handed to Drake in
memory as OBJ text (``InMemoryMesh``; nothing is written to disk): Drake 1.51
makes rigid hydroelastic geometry from OBJ (or VTK) meshes, which it reads
from the user's file itself when the file is used as it is. Which kinds may be
compliant is said in :mod:`~drake_hfp.surfaces.descriptions`.

Forces. :meth:`SurfaceHandle.contact_force_W` sums, from the plant's
``ContactResults``, the force this surface exerts on a given geometry (the
ball), minding which side of each contact the geometry is on (Drake's
``F_Ac_W`` acts on the body of ``id_M``; :mod:`drake_hfp.surfaces.contact`).
"""

import dataclasses

import numpy as np
from pydrake.geometry import GeometryId
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults, MultibodyPlant

from drake_hfp.surfaces.contact import contacts_on
from drake_hfp.surfaces.descriptions import Surface, SurfaceError
from drake_hfp.surfaces.kinds import make_surface_geometry, surface_kind
from drake_hfp.surfaces.meshes import TriangleMesh
from drake_hfp.surfaces.queries import SurfaceGeometry

__all__ = ["SurfaceHandle", "PreparedSurface", "prepare_surface", "register_surface", "add_surface"]


@dataclasses.dataclass(frozen=True)
class SurfaceHandle:
    """What :func:`add_surface` registered, and the surface's metrics geometry.

    Attributes:
        name: the name given to :func:`add_surface` (geometry names derive from it).
        surface: the description.
        X_WT: pose of the task frame in the world used to place it.
        collision_ids: the collision geometry (one).
        visual_ids: the illustration/perception geometry (one).
        geometry: signed distance and normal in T (:class:`SurfaceGeometry`).
        mesh: the triangle mesh given to Drake, in its geometry frame, or None
            (Box, Plane, VTK user mesh).
        repairs: for a user mesh, one note per repair made to its file (each
            naming the file; :mod:`~drake_hfp.surfaces.repairs`), to be shown
            as warnings; empty otherwise.
    """

    name: str
    surface: Surface
    X_WT: RigidTransform
    collision_ids: tuple[GeometryId, ...]
    visual_ids: tuple[GeometryId, ...]
    geometry: SurfaceGeometry
    mesh: TriangleMesh | None = None
    repairs: tuple[str, ...] = ()

    def signed_distance_W(self, p_W):
        """Signed distance (m) of world points, see :meth:`SurfaceGeometry.signed_distance`."""
        return self.geometry.signed_distance(self._to_T(p_W))

    def _to_T(self, p_W):
        p = np.asarray(p_W, dtype=float)
        R = self.X_WT.rotation().matrix()
        return (p - self.X_WT.translation()) @ R

    def contact_force_W(self, contact_results: ContactResults, geometry_id: GeometryId) -> np.ndarray:
        """Total contact force (N, in W) this surface exerts on the geometry ``geometry_id``.

        Sums the hydroelastic contacts between this surface's collision
        geometry and ``geometry_id`` (``F_Ac_W`` acts on the body of
        ``id_M``: negated when the geometry is N) and any point-pair
        (fallback) contacts between them (``contact_force`` acts on body B).

        Note: a discrete plant's output ports are *sampled* by default
        (``MultibodyPlantConfig.use_sampled_output_ports``): the results are
        those of the last step, and empty in a fresh context. Call
        ``plant.SetUseSampledOutputPorts(False)`` before Finalize for results
        of the context's current state (as the tests do).
        """
        mine = set(self.collision_ids)
        return sum((f for f, _ in contacts_on(contact_results, geometry_id, mine)), np.zeros(3))


@dataclasses.dataclass(frozen=True)
class PreparedSurface:
    """A surface made ready for a plant, before any plant exists: its Drake shapes and its metrics geometry.

    :func:`prepare_surface` makes it (a user mesh is read and mended once, here); :func:`register_surface`
    registers it with the simulation plant. Planning reads ``geometry`` (the start's clearance, the
    predicted contact poses) before the Diagram is built.

    Attributes:
        name: geometry names derive from it (``{name}_collision``, ``{name}_visual``).
        surface: the description.
        X_WT: pose of the task frame in the world used to place it.
        shapes: the kind's Drake shapes, poses and proximity properties.
        geometry: signed distance and normal in T, or None (a tetrahedral VTK user mesh).
    """

    name: str
    surface: Surface
    X_WT: RigidTransform
    shapes: object
    geometry: SurfaceGeometry | None

    @property
    def mesh(self) -> TriangleMesh | None:
        return self.shapes.mesh

    @property
    def repairs(self) -> tuple[str, ...]:
        return tuple(self.shapes.repairs)


def prepare_surface(surface: Surface, X_WT: RigidTransform, name: str, *, base_dir=None) -> PreparedSurface:
    """The surface's shapes and metrics geometry (see :func:`add_surface` for the arguments and errors)."""
    surface.validate(f"{type(surface).__name__} {name!r}")
    return _prepared(surface, X_WT, name, base_dir)


def _prepared(surface: Surface, X_WT: RigidTransform, name: str, base_dir) -> PreparedSurface:
    kind = surface_kind(surface)
    shapes = kind.shapes(surface, name, X_WT, base_dir)
    if kind.from_file and shapes.mesh is None:  # a tetrahedral VTK: no metrics geometry
        geometry = None
    else:
        geometry = make_surface_geometry(surface, base_dir=base_dir, mesh=shapes.mesh)
    return PreparedSurface(name, surface, X_WT, shapes, geometry)


def _check_plant(plant: MultibodyPlant, name: str) -> None:
    if plant.is_finalized():
        raise SurfaceError(f"add_surface({name!r}): the plant is already finalised; add surfaces before Finalize()")
    if not plant.geometry_source_is_registered():
        raise SurfaceError(f"add_surface({name!r}): the plant has no SceneGraph (use AddMultibodyPlantSceneGraph)")


def register_surface(plant: MultibodyPlant, prepared: PreparedSurface) -> SurfaceHandle:
    """Registers a prepared surface as collision and visual geometry of the world body (before Finalize)."""
    _check_plant(plant, prepared.name)
    return _registered(plant, prepared)


def _registered(plant: MultibodyPlant, prepared: PreparedSurface) -> SurfaceHandle:
    world, shapes, name = plant.world_body(), prepared.shapes, prepared.name
    rgba = np.asarray(prepared.surface.material.rgba, dtype=float)
    collision_id = plant.RegisterCollisionGeometry(
        world, shapes.X_WG, shapes.shape, f"{name}_collision", shapes.properties
    )
    visual_id = plant.RegisterVisualGeometry(world, shapes.X_WV, shapes.visual_shape, f"{name}_visual", rgba)
    return SurfaceHandle(
        name=name,
        surface=prepared.surface,
        X_WT=prepared.X_WT,
        collision_ids=(collision_id,),
        visual_ids=(visual_id,),
        geometry=prepared.geometry,
        mesh=prepared.mesh,
        repairs=prepared.repairs,
    )


def add_surface(
    plant: MultibodyPlant, surface: Surface, X_WT: RigidTransform, name: str, *, base_dir=None
) -> SurfaceHandle:
    """Registers a surface as collision and visual geometry of the world body.

    Call before ``plant.Finalize()`` on the *simulation* plant only (never
    on a controller's plant). The collision geometry is named
    ``{name}_collision`` and the visual ``{name}_visual``. The same as
    :func:`register_surface` of :func:`prepare_surface`.

    Args:
        plant: a plant registered with a SceneGraph, not finalised.
        surface: one of the :data:`Surface` kinds, described in T.
        X_WT: pose of the task frame T in the world.
        name: a name unique among the world's geometries, e.g. ``"table"``.
        base_dir: folder against which a relative :attr:`UserMesh.file` is
            resolved (the scenario file's folder); default: the current
            directory.

    Returns:
        The geometry ids and the metrics geometry.

    Raises:
        SurfaceError: the description is invalid (naming the field).
        SurfaceMeshError: a user mesh file is missing, unreadable or refused
            (naming the file).
    """
    surface.validate(f"{type(surface).__name__} {name!r}")
    _check_plant(plant, name)
    return _registered(plant, _prepared(surface, X_WT, name, base_dir))
