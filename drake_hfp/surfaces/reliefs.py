"""Reliefs of a HeightField: the height z = h(x, y), its gradient and its Hessian, analytic and vectorised.

Each relief is a YAML dataclass (picked by its tag in ``relief: !Waves {...}``)
with ``h(x, y)``, ``gradient(x, y)`` → (..., 2) = (h_x, h_y) and
``hessian(x, y)`` → (..., 2, 2), for arrays x, y of one shape, in the
HeightField's own frame S (m). Pure numpy: the metrics' closest point, the
mesh and the curvature figures all use these.

:func:`graph_curvatures` gives the principal curvatures of the graph from the
gradient g and Hessian H: the eigenvalues of I⁻¹ II with the first
fundamental form I = 1 + g gᵀ and the second II = H / √(1 + |g|²).
"""

import dataclasses
import math

import numpy as np

__all__ = ["Waves", "Ridge", "Saddle", "Dome", "TiltedPlane", "Crease", "Relief", "graph_curvatures", "ReliefError"]


class ReliefError(ValueError):
    """A relief's parameter is out of range; the message starts with the field path."""


def _finite(where: str, value) -> float:
    x = float(value)
    if not math.isfinite(x):
        raise ReliefError(f"{where} must be finite, got {value!r}")
    return x


def _positive(where: str, value) -> float:
    if not _finite(where, value) > 0:
        raise ReliefError(f"{where} must be > 0, got {value!r}")
    return float(value)


def _nonnegative(where: str, value) -> float:
    if not _finite(where, value) >= 0:
        raise ReliefError(f"{where} must be >= 0, got {value!r}")
    return float(value)


def _hessian(hxx, hxy, hyy) -> np.ndarray:
    return np.stack([np.stack([hxx, hxy], axis=-1), np.stack([hxy, hyy], axis=-1)], axis=-2)


@dataclasses.dataclass
class Waves:
    """h = A sin(2πx/λ + φ), times sin(2πy/λ_y) when λ_y > 0 (an egg-crate).

    Slope at most atan(2πA/λ) along x alone; radius of curvature at the
    crests λ² / (4π² A) for the one-dimensional waves.
    """

    # Amplitude A, m (>= 0).
    amplitude: float = 0.01
    # Wavelength λ along x, m (> 0).
    wavelength: float = 0.2
    # Phase φ at x = 0, rad.
    phase: float = 0.0
    # Wavelength λ_y along y, m (>= 0; 0: no variation along y).
    wavelength_y: float = 0.0

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        _nonnegative(f"{where}.amplitude", self.amplitude)
        _positive(f"{where}.wavelength", self.wavelength)
        _finite(f"{where}.phase", self.phase)
        _nonnegative(f"{where}.wavelength_y", self.wavelength_y)

    def _parts(self, x, y):
        kx = 2.0 * math.pi / self.wavelength
        sx, cx = np.sin(kx * x + self.phase), np.cos(kx * x + self.phase)
        if self.wavelength_y > 0:
            ky = 2.0 * math.pi / self.wavelength_y
            sy, cy = np.sin(ky * y), np.cos(ky * y)
        else:
            ky, sy, cy = 0.0, np.ones_like(y), np.zeros_like(y)
        return kx, ky, sx, cx, sy, cy

    def h(self, x, y):
        _, _, sx, _, sy, _ = self._parts(x, y)
        return self.amplitude * sx * sy

    def gradient(self, x, y):
        kx, ky, sx, cx, sy, cy = self._parts(x, y)
        return self.amplitude * np.stack([kx * cx * sy, ky * sx * cy], axis=-1)

    def hessian(self, x, y):
        kx, ky, sx, cx, sy, cy = self._parts(x, y)
        a = self.amplitude
        return _hessian(-a * kx * kx * sx * sy, a * kx * ky * cx * cy, -a * ky * ky * sx * sy)


@dataclasses.dataclass
class Ridge:
    """h = H exp(−x² / (2 w²)), along y; the crest's radius of curvature is w² / H."""

    # Crest height H, m (> 0; the material is below).
    height: float = 0.02
    # Width w (the Gaussian's standard deviation), m (> 0).
    width: float = 0.05

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        _positive(f"{where}.height", self.height)
        _positive(f"{where}.width", self.width)

    def _e(self, x):
        return self.height * np.exp(-0.5 * (x / self.width) ** 2)

    def h(self, x, y):
        return self._e(x) + 0.0 * y

    def gradient(self, x, y):
        return np.stack([-x / self.width**2 * self._e(x), np.zeros_like(y + 0.0 * x)], axis=-1)

    def hessian(self, x, y):
        w2 = self.width**2
        zero = np.zeros_like(y + 0.0 * x)
        return _hessian((x * x / w2 - 1.0) / w2 * self._e(x), zero, zero)


@dataclasses.dataclass
class Saddle:
    """h = x² / (2 R_x) − y² / (2 R_y): curving up along x, down along y (radii at the origin)."""

    # Radius of curvature along x at the origin, m (> 0).
    radius_x: float = 0.2
    # Radius of curvature along y at the origin, m (> 0).
    radius_y: float = 0.2

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        _positive(f"{where}.radius_x", self.radius_x)
        _positive(f"{where}.radius_y", self.radius_y)

    def h(self, x, y):
        return x * x / (2.0 * self.radius_x) - y * y / (2.0 * self.radius_y)

    def gradient(self, x, y):
        return np.stack([x / self.radius_x + 0.0 * y, -y / self.radius_y + 0.0 * x], axis=-1)

    def hessian(self, x, y):
        one = np.ones_like(x + 0.0 * y)
        return _hessian(one / self.radius_x, 0.0 * one, -one / self.radius_y)


@dataclasses.dataclass
class Dome:
    """A spherical cap h = √(R² − x² − y²) − R (top at the origin, h = 0), defined where x² + y² < R²."""

    # Sphere radius R, m (> 0).
    radius: float = 0.3

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        _positive(f"{where}.radius", self.radius)

    def inside(self, x, y):
        """True where the cap is defined (x² + y² < R²)."""
        return x * x + y * y < self.radius**2

    def _s(self, x, y):
        return np.sqrt(np.maximum(self.radius**2 - x * x - y * y, 0.0))

    def h(self, x, y):
        return self._s(x, y) - self.radius

    def gradient(self, x, y):
        s = self._s(x, y)
        return np.stack([-x / s, -y / s], axis=-1)

    def hessian(self, x, y):
        s = self._s(x, y)
        r2 = self.radius**2
        return _hessian(-(r2 - y * y) / s**3, -x * y / s**3, -(r2 - x * x) / s**3)


@dataclasses.dataclass
class TiltedPlane:
    """h = tan(slope) x: a plane rising along x."""

    # Slope angle, degrees (|slope| < 90).
    slope_deg: float = 20.0

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        if not abs(_finite(f"{where}.slope_deg", self.slope_deg)) < 90.0:
            raise ReliefError(f"{where}.slope_deg must be in (-90, 90) degrees, got {self.slope_deg!r}")

    def h(self, x, y):
        return math.tan(math.radians(self.slope_deg)) * x + 0.0 * y

    def gradient(self, x, y):
        zero = np.zeros_like(x + 0.0 * y)
        return np.stack([zero + math.tan(math.radians(self.slope_deg)), zero], axis=-1)

    def hessian(self, x, y):
        zero = np.zeros_like(x + 0.0 * y)
        return _hessian(zero, zero, zero)


@dataclasses.dataclass
class Crease:
    """A sharp crease along y at x = 0, no fillet: flat (h = 0) for x ≤ 0, then a face of slope ±angle.

    Convex (``concave: false``): the face falls, h = −tan(angle) x for x > 0;
    concave: it rises, h = +tan(angle) x. The gradient at x = 0 is the flat
    face's; the Hessian is zero (the kink is a line, not a curvature). Its
    mesh is exact when x = 0 is a grid line of the HeightField (x_range
    symmetric about 0 with an even number of facets, or any range whose grid
    falls on 0); the metrics use the exact
    :class:`~drake_hfp.surfaces.queries.CreaseGeometry` (docs/surfaces.md,
    "Creases and edges").
    """

    # Angle between the two faces' directions, degrees (0 < angle < 90): how far the normal turns.
    angle_deg: float = 25.0
    # False: the second face falls (a convex edge); true: it rises (a concave groove).
    concave: bool = False

    def validate(self, where: str) -> None:
        """Raises ReliefError naming ``where`` + the bad field."""
        if not 0.0 < _finite(f"{where}.angle_deg", self.angle_deg) < 90.0:
            raise ReliefError(f"{where}.angle_deg must be in (0, 90) degrees, got {self.angle_deg!r}")
        if not isinstance(self.concave, bool):
            raise ReliefError(f"{where}.concave must be true or false, got {self.concave!r}")

    @property
    def slope(self) -> float:
        """dh/dx of the second face: −tan(angle) convex, +tan(angle) concave."""
        k = math.tan(math.radians(self.angle_deg))
        return k if self.concave else -k

    def h(self, x, y):
        return self.slope * np.maximum(x, 0.0) + 0.0 * y

    def gradient(self, x, y):
        zero = np.zeros_like(x + 0.0 * y)
        return np.stack([np.where(x > 0, self.slope, 0.0) + zero, zero], axis=-1)

    def hessian(self, x, y):
        zero = np.zeros_like(x + 0.0 * y)
        return _hessian(zero, zero, zero)


#: Any relief; in YAML pick one with its tag, e.g. ``relief: !Ridge {height: 0.02, width: 0.05}``.
Relief = Waves | Ridge | Saddle | Dome | TiltedPlane | Crease


def graph_curvatures(gradient: np.ndarray, hessian: np.ndarray) -> np.ndarray:
    """Principal curvatures (..., 2) of the graph z = h(x, y), 1/m, > 0 where it curves down (a crest).

    The eigenvalues of I⁻¹ II (the shape operator), with I = 1 + g gᵀ and
    II = −H / √(1 + |g|²) for the upward normal (do Carmo, *Differential
    Geometry of Curves and Surfaces*, §3.3), ascending.
    """
    g = np.asarray(gradient, dtype=float)
    first = np.eye(2) + g[..., :, None] * g[..., None, :]
    second = -np.asarray(hessian, dtype=float) / np.sqrt(1.0 + np.sum(g * g, axis=-1))[..., None, None]
    # I = L Lᵀ: the eigenvalues of I⁻¹ II are those of the symmetric L⁻¹ II L⁻ᵀ.
    L_inv = np.linalg.inv(np.linalg.cholesky(first))
    return np.linalg.eigvalsh(L_inv @ second @ np.swapaxes(L_inv, -1, -2))
