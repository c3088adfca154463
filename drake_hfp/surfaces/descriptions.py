"""What the user writes: the surface descriptions (YAML dataclasses) and their checks.

Every surface is described in the task frame T (docs/conventions.md) by a plain
dataclass that ``pydrake.common.yaml.yaml_load_typed`` can load; a YAML tag
picks the kind (``!Box {...}``, ``!ParabolicCylinder {...}``; see
:data:`Surface`):

* :class:`Box` — a table, or a plane as a large thin box (Drake ``Box``).
* :class:`Plane` — an infinite plane through a point (Drake ``HalfSpace``).
* :class:`ParabolicCylinder` — z = a x² + b x in its own frame, axis along y
  (thesis §5.4: z = 6x² − 3x); the material is *below* the curve. A closed
  triangle-mesh slab made in :mod:`~drake_hfp.surfaces.meshes`.
* :class:`HollowSphere` — a spherical shell; the contact face is the inner
  one (thesis §5.5, the robot inside). A closed triangle mesh made there too.
* :class:`UserMesh` — an OBJ, STL or PLY file with a pose and a scale: a closed
  mesh, or an open height-field sheet (a scan of a part's top) closed into a
  slab below it; defects are mended or refused in
  :mod:`~drake_hfp.surfaces.repairs`.
* :class:`HeightField` — z = h(x, y) over a rectangle of its own frame, the
  relief h picked by a tag (:mod:`~drake_hfp.surfaces.reliefs`: waves, an
  egg-crate, a ridge, a saddle, a dome, a tilted plane), optionally with
  seeded noise (a "scanned" surface); material below. A closed slab mesh.

Poses. ``pose = [x, y, z, roll, pitch, yaw]`` is the pose X_TS of the
surface's own frame S in T: position in metres, then the roll-pitch-yaw angles
of Drake's ``RollPitchYaw`` (R = Rz(yaw) Ry(pitch) Rx(roll)), in radians
(:func:`X_TS_from_pose`).

Compliance. Rigid (default) surfaces get Drake's rigid hydroelastic
representation. ``compliance: "compliant"`` is available for :class:`Box`
only (Drake tessellates it with ``resolution_hint``; checked to give
hydroelastic contact with the compliant ball). Not for :class:`Plane`: a
compliant HalfSpace against the compliant ball falls back to *point* contact
in Drake 1.51 (measured) — use a large compliant Box. Not for the mesh kinds:
Drake 1.51 makes the compliant representation of a *surface* (OBJ) mesh from
its convex hull, the wrong shape for the parabola, the sphere's cavity and
most user meshes. A :class:`UserMesh` whose file is a tetrahedral ``.vtk``
volume mesh may be compliant (Drake's own volume-mesh pressure field;
untested here). Each refusal is a :class:`SurfaceError` saying what to use
instead.
"""

import dataclasses
import math
import pathlib
import typing

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_hfp.common.errors import DrakeHfpError, ModelError
from drake_hfp.surfaces.reliefs import Dome, Relief, ReliefError, Waves, graph_curvatures

__all__ = [
    "SurfaceError",
    "SurfaceMeshError",
    "SurfaceMaterial",
    "Box",
    "Plane",
    "ParabolicCylinder",
    "HollowSphere",
    "UserMesh",
    "HeightField",
    "Surface",
    "X_TS_from_pose",
    "SURFACE_MESH_SUFFIXES",
    "MAX_HEIGHTFIELD_TRIANGLES",
]


class SurfaceError(DrakeHfpError, ValueError):
    """A surface description is invalid; the message names the field."""


class SurfaceMeshError(ModelError):
    """A surface mesh file is missing, unreadable, or not a closed surface."""


def _zeros6() -> list[float]:
    return [0.0] * 6


def _grey() -> list[float]:
    return [0.55, 0.55, 0.6, 1.0]


@dataclasses.dataclass
class SurfaceMaterial:
    """Contact and visual properties shared by every surface kind."""

    # "rigid" (Drake rigid hydroelastic, the default) or "compliant".
    compliance: str = "rigid"

    # Hydroelastic modulus, Pa (> 0); used only when compliant.
    hydroelastic_modulus: float = 1.0e7

    # Hunt–Crossley dissipation, s/m (>= 0). Drake combines it with the
    # ball's; for a rigid surface the ball's value governs.
    hunt_crossley_dissipation: float = 1.0

    # Coulomb friction coefficient, static = dynamic (>= 0; the thesis's
    # roller ball makes contact frictionless).
    friction: float = 0.0

    # Mesh resolution hint, m (> 0), for shapes Drake tessellates (a box;
    # it sets the compliant box's tetrahedra).
    resolution_hint: float = 0.01

    # SAP's linear dissipation: the relaxation time of this material, s (>= 0;
    # Drake adds the ball's to it for the pair); None = Drake's default (0.1 s).
    relaxation_time: float | None = None

    # Visual colour, RGBA in [0, 1].
    rgba: list[float] = dataclasses.field(default_factory=_grey)

    def validate(self, where: str) -> None:
        """Raises SurfaceError naming ``where`` + the bad field."""
        if self.compliance not in ("rigid", "compliant"):
            raise SurfaceError(f"{where}.compliance must be 'rigid' or 'compliant', got {self.compliance!r}")
        _check_positive(f"{where}.hydroelastic_modulus", self.hydroelastic_modulus)
        _check_nonnegative(f"{where}.hunt_crossley_dissipation", self.hunt_crossley_dissipation)
        _check_nonnegative(f"{where}.friction", self.friction)
        _check_positive(f"{where}.resolution_hint", self.resolution_hint)
        if self.relaxation_time is not None:
            _check_nonnegative(f"{where}.relaxation_time", self.relaxation_time)
        rgba = _check_vector(f"{where}.rgba", self.rgba, 4)
        if np.any(rgba < 0) or np.any(rgba > 1):
            raise SurfaceError(f"{where}.rgba entries must be in [0, 1], got {list(self.rgba)}")


@dataclasses.dataclass
class Box:
    """A box welded to the world: a table, or a plane as a large thin box."""

    # Edge lengths along the box's own x, y, z axes, m (> 0).
    size: list[float] = dataclasses.field(default_factory=lambda: [1.0, 1.0, 0.1])

    # Pose of the box's centre and axes in T: x, y, z (m), roll, pitch, yaw
    # (rad). A table top at height h: z = h - size[2] / 2.
    pose: list[float] = dataclasses.field(default_factory=_zeros6)

    # Contact and visual properties.
    material: SurfaceMaterial = dataclasses.field(default_factory=SurfaceMaterial)

    def validate(self, where: str = "Box") -> None:
        """Raises SurfaceError naming the bad field."""
        size = _check_vector(f"{where}.size", self.size, 3)
        if np.any(size <= 0):
            raise SurfaceError(f"{where}.size entries must be > 0 m, got {list(self.size)}")
        _check_vector(f"{where}.pose", self.pose, 6)
        self.material.validate(f"{where}.material")


@dataclasses.dataclass
class Plane:
    """An infinite plane (Drake HalfSpace); the material is on the side opposite the normal."""

    # A point on the plane, in T, m.
    point: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])

    # Normal of the plane in T, pointing out of the material toward the
    # robot; need not be unit length.
    normal: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])

    # Edge length of the square drawn for it (a HalfSpace has no extent), m.
    visual_size: float = 2.0

    # Contact and visual properties (rigid only).
    material: SurfaceMaterial = dataclasses.field(default_factory=SurfaceMaterial)

    def validate(self, where: str = "Plane") -> None:
        """Raises SurfaceError naming the bad field."""
        _check_vector(f"{where}.point", self.point, 3)
        n = _check_vector(f"{where}.normal", self.normal, 3)
        if np.linalg.norm(n) < 1e-9:
            raise SurfaceError(f"{where}.normal must be a non-zero vector, got {list(self.normal)}")
        _check_positive(f"{where}.visual_size", self.visual_size)
        self.material.validate(f"{where}.material")
        if self.material.compliance != "rigid":
            raise SurfaceError(
                f"{where}.material.compliance = {self.material.compliance!r} is not supported: a compliant "
                "HalfSpace against the compliant ball tip falls back to point contact in Drake 1.51. "
                "Use 'rigid', or a large thin compliant Box"
            )


@dataclasses.dataclass
class ParabolicCylinder:
    """The surface z = a x² + b x of its own frame S (axis along y), material below (thesis §5.4).

    Made as a closed slab: the top face samples the parabola every ``facet``
    metres in x (flat strips along y), the bottom face is flat,
    ``thickness`` below the lowest point of the top face, and the four sides
    close it.
    """

    # Curvature coefficient a of z = a x² + b x, 1/m.
    a: float = 6.0

    # Slope coefficient b of z = a x² + b x (dimensionless).
    b: float = -3.0

    # Extent of the slab along x of S, [lo, hi], m (lo < hi).
    x_range: list[float] = dataclasses.field(default_factory=lambda: [-0.05, 0.55])

    # Extent of the slab along y of S (the cylinder's axis), [lo, hi], m.
    y_range: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.4])

    # Thickness of the slab below the lowest point of the top face, m (> 0).
    thickness: float = 0.05

    # Sampling step of the parabola along x (facet width), m (> 0).
    facet: float = 0.0025

    # Pose of S in T: x, y, z (m), roll, pitch, yaw (rad).
    pose: list[float] = dataclasses.field(default_factory=_zeros6)

    # Contact and visual properties (rigid only).
    material: SurfaceMaterial = dataclasses.field(default_factory=SurfaceMaterial)

    def validate(self, where: str = "ParabolicCylinder") -> None:
        """Raises SurfaceError naming the bad field."""
        _check_finite(f"{where}.a", self.a)
        _check_finite(f"{where}.b", self.b)
        for field in ("x_range", "y_range"):
            _check_range(f"{where}.{field}", getattr(self, field))
        _check_positive(f"{where}.thickness", self.thickness)
        _check_positive(f"{where}.facet", self.facet)
        n = (self.x_range[1] - self.x_range[0]) / self.facet
        if n > 200_000:
            raise SurfaceError(f"{where}.facet = {self.facet} m gives {n:.0f} facets over x_range; use a larger facet")
        _check_vector(f"{where}.pose", self.pose, 6)
        self.material.validate(f"{where}.material")
        _require_rigid(where, self.material)


@dataclasses.dataclass
class HollowSphere:
    """A closed spherical shell; the contact face is the inner one (thesis §5.5).

    The material lies between ``radius`` and ``radius + thickness`` from the
    centre; the robot works inside. Outer faces point out, inner faces point
    to the centre. Made as a latitude–longitude mesh with poles on the z axis
    of T; both faces share the grid (``2 n_longitude (n_latitude - 1)``
    triangles each).
    """

    # Centre of the sphere in T, m.
    center: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])

    # Inner radius (the contact face), m (> 0).
    radius: float = 0.5

    # Shell thickness, m (> 0).
    thickness: float = 0.05

    # Number of vertices around each parallel (>= 3).
    n_longitude: int = 120

    # Number of bands from pole to pole (>= 2).
    n_latitude: int = 60

    # Contact and visual properties (rigid only). Translucent by default: the
    # robot is inside.
    material: SurfaceMaterial = dataclasses.field(default_factory=lambda: SurfaceMaterial(rgba=[0.55, 0.6, 0.75, 0.25]))

    def validate(self, where: str = "HollowSphere") -> None:
        """Raises SurfaceError naming the bad field."""
        _check_vector(f"{where}.center", self.center, 3)
        _check_positive(f"{where}.radius", self.radius)
        _check_positive(f"{where}.thickness", self.thickness)
        if int(self.n_longitude) != self.n_longitude or self.n_longitude < 3:
            raise SurfaceError(f"{where}.n_longitude must be an integer >= 3, got {self.n_longitude}")
        if int(self.n_latitude) != self.n_latitude or self.n_latitude < 2:
            raise SurfaceError(f"{where}.n_latitude must be an integer >= 2, got {self.n_latitude}")
        self.material.validate(f"{where}.material")
        _require_rigid(where, self.material)


#: Surface mesh formats a UserMesh may name (read by drake_hfp.surfaces.meshes.read_mesh).
SURFACE_MESH_SUFFIXES = (".obj", ".stl", ".ply")


@dataclasses.dataclass
class UserMesh:
    """A mesh file (OBJ, STL or PLY; or a tetrahedral VTK for a compliant surface) with a pose.

    Closed, or an open height-field sheet (closed into a slab ``thickness``
    below it); see :mod:`~drake_hfp.surfaces.repairs` for what is mended and
    what is refused.
    """

    # The mesh file: absolute, relative to the scenario file's folder
    # (``base_dir``), or ``package://drake_hfp/models/...``.
    file: str = ""

    # Pose of the mesh's own frame S in T: x, y, z (m), roll, pitch, yaw
    # (rad).
    pose: list[float] = dataclasses.field(default_factory=_zeros6)

    # Uniform scale applied to the file's coordinates (> 0; e.g. 0.001 for
    # a file in millimetres).
    scale: float = 1.0

    # For an open sheet only (a scan of a part's top surface): the slab it is
    # closed into has its flat base this far below the sheet's lowest point,
    # m (> 0; after scale). Unused for a closed mesh.
    thickness: float = 0.05

    # Contact and visual properties.
    material: SurfaceMaterial = dataclasses.field(default_factory=SurfaceMaterial)

    def validate(self, where: str = "UserMesh") -> None:
        """Raises SurfaceError naming the bad field (the file itself is checked when read)."""
        if not isinstance(self.file, str) or not self.file:
            raise SurfaceError(f"{where}.file must name a mesh file (.obj, .stl, .ply), got {self.file!r}")
        suffix = pathlib.PurePath(self.file).suffix.lower()
        if suffix not in SURFACE_MESH_SUFFIXES + (".vtk",):
            raise SurfaceError(
                f"{where}.file must be an .obj, .stl or .ply surface mesh (or a tetrahedral .vtk) "
                f"file, got {self.file!r}"
            )
        _check_vector(f"{where}.pose", self.pose, 6)
        _check_positive(f"{where}.scale", self.scale)
        _check_positive(f"{where}.thickness", self.thickness)
        self.material.validate(f"{where}.material")
        if self.material.compliance == "compliant" and suffix != ".vtk":
            raise SurfaceError(
                f"{where}.material.compliance = 'compliant' needs a tetrahedral .vtk volume mesh; "
                f"Drake 1.51 would replace the surface mesh {self.file!r} by its convex hull. "
                "Use 'rigid', or supply a .vtk file"
            )


@dataclasses.dataclass
class HeightField:
    """The surface z = h(x, y) of its own frame S over x_range × y_range, material below.

    The relief h is picked by its tag (:mod:`~drake_hfp.surfaces.reliefs`:
    ``!Waves``, ``!Ridge``, ``!Saddle``, ``!Dome``, ``!TiltedPlane``, ``!Crease``). Made
    as a closed slab (like the parabolic cylinder): the top samples h on a
    grid of step ≤ ``facet``, the bottom is flat ``thickness`` below the
    lowest top vertex. With ``noise_std`` > 0 every top vertex is moved by a
    seeded normal draw along z (a noisy "scanned" surface); the metrics then
    measure against that mesh, which is the truth, instead of the analytic h.
    """

    # The relief h(x, y), picked by its tag.
    relief: Relief = dataclasses.field(default_factory=Waves)

    # Extent along x of S, [lo, hi], m (lo < hi).
    x_range: list[float] = dataclasses.field(default_factory=lambda: [-0.15, 0.15])

    # Extent along y of S, [lo, hi], m (lo < hi).
    y_range: list[float] = dataclasses.field(default_factory=lambda: [-0.15, 0.15])

    # Thickness of the slab below the lowest point of the top, m (> 0).
    thickness: float = 0.05

    # Grid step of the top along x and y, m (> 0, at most a quarter of the shorter range).
    facet: float = 0.0025

    # Standard deviation of the noise added to each top vertex's z, m (>= 0; 0: none).
    noise_std: float = 0.0

    # Seed of that noise (an integer >= 0).
    noise_seed: int = 0

    # Pose of S in T: x, y, z (m), roll, pitch, yaw (rad).
    pose: list[float] = dataclasses.field(default_factory=_zeros6)

    # Contact and visual properties (rigid only).
    material: SurfaceMaterial = dataclasses.field(default_factory=SurfaceMaterial)

    def validate(self, where: str = "HeightField") -> None:
        """Raises SurfaceError naming the bad field."""
        try:
            self.relief.validate(f"{where}.relief")
        except ReliefError as error:
            raise SurfaceError(str(error)) from None
        spans = [_check_range(f"{where}.{field}", getattr(self, field)) for field in ("x_range", "y_range")]
        _check_positive(f"{where}.thickness", self.thickness)
        _check_positive(f"{where}.facet", self.facet)
        if self.facet > 0.25 * min(spans):
            raise SurfaceError(
                f"{where}.facet = {self.facet} m is more than a quarter of the shorter range "
                f"({min(spans):.4g} m); use at most {0.25 * min(spans):.4g} m"
            )
        triangles = self.num_triangles()
        if triangles > MAX_HEIGHTFIELD_TRIANGLES:
            raise SurfaceError(
                f"{where}.facet = {self.facet} m gives {triangles:,} triangles over x_range × "
                f"y_range (at most {MAX_HEIGHTFIELD_TRIANGLES:,}); use a larger facet"
            )
        _check_nonnegative(f"{where}.noise_std", self.noise_std)
        if isinstance(self.noise_seed, bool) or int(self.noise_seed) != self.noise_seed or self.noise_seed < 0:
            raise SurfaceError(f"{where}.noise_seed must be an integer >= 0, got {self.noise_seed!r}")
        if isinstance(self.relief, Dome):
            reach = math.hypot(max(map(abs, self.x_range)), max(map(abs, self.y_range)))
            if not reach < self.relief.radius:
                raise SurfaceError(
                    f"{where}.x_range, y_range: the rectangle reaches {reach:.4g} m from the dome's axis, but a "
                    f"!Dome of radius {self.relief.radius} m is defined only within it; shrink the ranges or "
                    "enlarge relief.radius"
                )
        _check_vector(f"{where}.pose", self.pose, 6)
        self.material.validate(f"{where}.material")
        _require_rigid(where, self.material)

    def grid(self) -> tuple[np.ndarray, np.ndarray]:
        """The top's grid coordinates along x and y (equal steps ≤ facet), m."""

        def axis(lo, hi):
            return np.linspace(lo, hi, max(1, int(math.ceil((hi - lo) / self.facet - 1e-9))) + 1)

        return axis(*self.x_range), axis(*self.y_range)

    def num_triangles(self) -> int:
        """Triangles of the slab mesh: 2 n_x n_y on top, 6 (n_x + n_y) on the sides and bottom."""
        n_x, n_y = (max(1, math.ceil((hi - lo) / self.facet - 1e-9)) for lo, hi in (self.x_range, self.y_range))
        return 2 * n_x * n_y + 6 * (n_x + n_y)

    def max_slope_deg(self) -> float:
        """The largest slope of the relief over the rectangle, degrees (atan |∇h|, on a 201 × 201 grid)."""
        X, Y = self._sample_grid()
        return float(np.degrees(np.arctan(np.max(np.linalg.norm(self.relief.gradient(X, Y), axis=-1)))))

    def min_radius_of_curvature(self) -> float:
        """The smallest radius of curvature of the relief over the rectangle, m (inf for a plane).

        1 / max |κ| over the principal curvatures κ of the graph
        (:func:`~drake_hfp.surfaces.reliefs.graph_curvatures`), on a
        201 × 201 grid.
        """
        X, Y = self._sample_grid()
        kappa = np.max(np.abs(graph_curvatures(self.relief.gradient(X, Y), self.relief.hessian(X, Y))))
        return math.inf if kappa == 0 else float(1.0 / kappa)

    def _sample_grid(self, n: int = 201):
        return np.meshgrid(np.linspace(*self.x_range, n), np.linspace(*self.y_range, n), indexing="ij")


#: Most triangles a HeightField may have (Drake's load and contact cost grow with them).
MAX_HEIGHTFIELD_TRIANGLES = 1_000_000


#: Any surface kind; in YAML pick one with its tag, e.g. ``!Box {size: [1, 1, 0.1]}``.
Surface = typing.Union[Box, Plane, ParabolicCylinder, HollowSphere, UserMesh, HeightField]  # noqa: UP007 (Drake's YAML reads typing.Union)


# ---------------------------------------------------------------------------
# Validation helpers
# ---------------------------------------------------------------------------


def _check_finite(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SurfaceError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise SurfaceError(f"{name} must be finite, got {value!r}")
    return x


def _check_positive(name: str, value) -> float:
    x = _check_finite(name, value)
    if x <= 0:
        raise SurfaceError(f"{name} must be > 0, got {value!r}")
    return x


def _check_nonnegative(name: str, value) -> float:
    x = _check_finite(name, value)
    if x < 0:
        raise SurfaceError(f"{name} must be >= 0, got {value!r}")
    return x


def _check_vector(name: str, value, n: int) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SurfaceError(f"{name} must be a list of {n} numbers, got {value!r}") from None
    if v.shape != (n,):
        raise SurfaceError(f"{name} must have {n} entries, got {list(np.atleast_1d(value))}")
    if not np.all(np.isfinite(v)):
        raise SurfaceError(f"{name} must be finite, got {list(value)}")
    return v


def _check_range(name: str, value) -> float:
    """hi − lo of a [lo, hi] range with lo < hi, or a SurfaceError naming it."""
    lo, hi = _check_vector(name, value, 2)
    if not lo < hi:
        raise SurfaceError(f"{name} must be [lo, hi] with lo < hi, got {list(value)}")
    return float(hi - lo)


def _require_rigid(where: str, material: SurfaceMaterial) -> None:
    if material.compliance != "rigid":
        raise SurfaceError(
            f"{where}.material.compliance = {material.compliance!r} is not supported for this kind: "
            "Drake 1.51 would make a compliant surface mesh from its convex hull (the wrong shape). "
            "Use 'rigid' and set the ball's hydroelastic modulus for the contact stiffness"
        )


def X_TS_from_pose(pose) -> RigidTransform:
    """The pose X_TS from ``[x, y, z, roll, pitch, yaw]`` (m, rad; Drake RollPitchYaw)."""
    pose = np.asarray(pose, dtype=float)
    return RigidTransform(RollPitchYaw(pose[3:6]), pose[0:3])
