"""Queries: the metrics geometry of each surface kind (signed distance and outward normal in T).

:func:`~drake_hfp.surfaces.kinds.make_surface_geometry` (or
:attr:`~drake_hfp.surfaces.registration.SurfaceHandle.geometry`) gives an
object with ``signed_distance(p_T)`` (m, positive outside the material, i.e.
on the tool's side) and ``normal(p_T)`` (unit outward normal of the surface
nearest p, pointing from the material toward the tool), both in T, for one
point (3,) or many (N, 3); ``signed_distance_and_normal(p_T)`` gives both
from one closest-point query. They are exact for the box, plane, parabola,
sphere and height field (its analytic relief), and for a user mesh or a noisy
height field's mesh through the vectorised closest-point queries of
:mod:`~drake_hfp.surfaces.proximity`. They are for metrics and tests only; no
controller may use them.
"""

import functools
import math

import numpy as np
from pydrake.math import RigidTransform

from drake_hfp.surfaces.descriptions import (
    Box,
    HeightField,
    HollowSphere,
    ParabolicCylinder,
    Plane,
    X_TS_from_pose,
)
from drake_hfp.surfaces.meshes import TriangleMesh
from drake_hfp.surfaces.proximity import MeshDistance
from drake_hfp.surfaces.reliefs import Dome

__all__ = [
    "SurfaceGeometry",
    "BoxGeometry",
    "PlaneGeometry",
    "ParabolicCylinderGeometry",
    "HollowSphereGeometry",
    "HeightFieldGeometry",
    "CreaseGeometry",
    "MeshGeometry",
]


class SurfaceGeometry:
    """Signed distance and outward normal of a surface in T (metrics and tests only).

    Both accept one point (3,) or many (N, 3) in T, m, and return a float /
    (3,) or (N,) / (N, 3).
    """

    def signed_distance(self, p_T):
        """Signed distance to the surface, m: > 0 outside the material (the tool's side)."""
        p, single = _points(p_T)
        d = self._signed_distance(p)
        return float(d[0]) if single else d

    def normal(self, p_T):
        """Unit outward normal of the surface at the point nearest p (from the material toward the tool)."""
        p, single = _points(p_T)
        n = self._normal(p)
        return n[0] if single else n

    def signed_distance_and_normal(self, p_T):
        """Both at once (one closest-point query where the kind needs one): (float, (3,)) or ((N,), (N, 3))."""
        p, single = _points(p_T)
        d, n = self._signed_distance_and_normal(p)
        return (float(d[0]), n[0]) if single else (d, n)

    def _signed_distance_and_normal(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._signed_distance(p), self._normal(p)

    def _signed_distance(self, p: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _normal(self, p: np.ndarray) -> np.ndarray:
        raise NotImplementedError


def _points(p_T) -> tuple[np.ndarray, bool]:
    p = np.asarray(p_T, dtype=float)
    if p.shape == (3,):
        return p[None, :], True
    if p.ndim == 2 and p.shape[1] == 3:
        return p, False
    raise ValueError(f"points must have shape (3,) or (N, 3), got {p.shape}")


class _PosedGeometry(SurfaceGeometry):
    """Geometry defined in its own frame S, posed by X_TS."""

    def __init__(self, X_TS: RigidTransform):
        self.X_TS = X_TS
        self._R = X_TS.rotation().matrix()
        self._p = X_TS.translation()

    def _to_S(self, p_T: np.ndarray) -> np.ndarray:
        return (p_T - self._p) @ self._R

    def _signed_distance(self, p):
        return self._sd_S(self._to_S(p))

    def _normal(self, p):
        return self._n_S(self._to_S(p)) @ self._R.T


class BoxGeometry(_PosedGeometry):
    """Exact signed distance of a box (negative inside); normal = gradient of it."""

    def __init__(self, surface: Box):
        super().__init__(X_TS_from_pose(surface.pose))
        self.half = 0.5 * np.asarray(surface.size, dtype=float)

    def _sd_S(self, p):
        q = np.abs(p) - self.half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        return outside + inside

    def _n_S(self, p):
        q = np.abs(p) - self.half
        s = np.where(p >= 0, 1.0, -1.0)
        out = np.maximum(q, 0.0)
        norm = np.linalg.norm(out, axis=1, keepdims=True)
        n_out = s * out / np.where(norm > 0, norm, 1.0)
        k = np.argmax(q, axis=1)
        n_in = np.zeros_like(p)
        n_in[np.arange(p.shape[0]), k] = s[np.arange(p.shape[0]), k]
        return np.where(norm > 0, n_out, n_in)


class PlaneGeometry(SurfaceGeometry):
    """Signed distance n · (p − point) to a plane; constant normal."""

    def __init__(self, surface: Plane):
        self.point = np.asarray(surface.point, dtype=float)
        n = np.asarray(surface.normal, dtype=float)
        self.unit_normal = n / np.linalg.norm(n)

    def _signed_distance(self, p):
        return (p - self.point) @ self.unit_normal

    def _normal(self, p):
        return np.broadcast_to(self.unit_normal, p.shape).copy()


class ParabolicCylinderGeometry(_PosedGeometry):
    """Exact distance to the (infinite) parabolic cylinder z = a x² + b x of frame S.

    The closest point on the curve solves the cubic
    2a² x³ + 3ab x² + (b² − 2a z_p + 1) x − (b z_p + x_p) = 0 (all real roots
    tried, the nearest kept, then two Newton steps). Positive above the curve
    (outside the material). The slab's extent (x_range, y_range, bottom) is
    ignored: this is the distance to the contact face.
    """

    def __init__(self, surface: ParabolicCylinder):
        super().__init__(X_TS_from_pose(surface.pose))
        self.a = float(surface.a)
        self.b = float(surface.b)

    def closest_x(self, p_S: np.ndarray) -> np.ndarray:
        """Abscissa of the point of the curve nearest each p (in S), (N,)."""
        a, b = self.a, self.b
        px, pz = p_S[:, 0], p_S[:, 2]
        if abs(a) < 1e-12:
            return (px + b * pz) / (1.0 + b * b)
        # Monic cubic x³ + c2 x² + c1 x + c0, roots = eigenvalues of its companion matrix.
        c2 = np.full_like(px, 3.0 * b / (2.0 * a))
        c1 = (b * b - 2.0 * a * pz + 1.0) / (2.0 * a * a)
        c0 = -(b * pz + px) / (2.0 * a * a)
        comp = np.zeros((px.shape[0], 3, 3))
        comp[:, 0, :] = np.stack([-c2, -c1, -c0], axis=1)
        comp[:, 1, 0] = 1.0
        comp[:, 2, 1] = 1.0
        roots = np.linalg.eigvals(comp)
        xr = roots.real
        real = np.abs(roots.imag) <= 1e-6 * (1.0 + np.abs(xr))
        f = a * xr**2 + b * xr
        d2 = (xr - px[:, None]) ** 2 + (f - pz[:, None]) ** 2
        d2 = np.where(real, d2, np.inf)
        # A cubic always has a real root; guard against all-flagged-complex by tolerance.
        best = np.where(np.isfinite(d2).any(axis=1), np.argmin(d2, axis=1), np.argmin(np.abs(roots.imag), axis=1))
        x = xr[np.arange(px.shape[0]), best]
        for _ in range(2):  # Newton polish of g(x) = (x − px) + (f − pz) f'
            f, fp = a * x**2 + b * x, 2.0 * a * x + b
            g = (x - px) + (f - pz) * fp
            dg = 1.0 + fp * fp + (f - pz) * 2.0 * a
            x = x - np.where(np.abs(dg) > 1e-12, g / np.where(np.abs(dg) > 1e-12, dg, 1.0), 0.0)
        return x

    def _sd_S(self, p):
        x = self.closest_x(p)
        z = self.a * x**2 + self.b * x
        dist = np.hypot(p[:, 0] - x, p[:, 2] - z)
        above = p[:, 2] >= self.a * p[:, 0] ** 2 + self.b * p[:, 0]
        return np.where(above, dist, -dist)

    def _n_S(self, p):
        x = self.closest_x(p)
        n = np.stack([-(2.0 * self.a * x + self.b), np.zeros_like(x), np.ones_like(x)], axis=1)
        return n / np.linalg.norm(n, axis=1, keepdims=True)


class _JointlyComputedGeometry(_PosedGeometry):
    """A posed geometry whose distance and normal come out of one computation, ``_sd_n_S`` (in S)."""

    def _sd_n_S(self, p):
        raise NotImplementedError

    def _sd_S(self, p):
        return self._sd_n_S(p)[0]

    def _n_S(self, p):
        return self._sd_n_S(p)[1]

    def _signed_distance_and_normal(self, p):
        d, n_S = self._sd_n_S(self._to_S(p))
        return d, n_S @ self._R.T


class HeightFieldGeometry(_JointlyComputedGeometry):
    """Exact distance to the graph z = h(x, y) of a HeightField's frame S (its relief, not its facets).

    The closest point (u, h(u)) minimises F(u) = ½ |(u, h(u)) − p|² over
    u = (x, y), by damped Newton from the vertical projection u = (p_x, p_y):
    ∇F = u − p_xy + (h − p_z) ∇h, ∇²F = 1 + ∇h ∇hᵀ + (h − p_z) ∇²h, shifted
    by μ 1 where it is not positive definite (Levenberg–Marquardt), with a
    backtracking line search on F. The outward normal there is
    (−h_x, −h_y, 1) / ‖·‖ (analytic: the metrics do not see the facets);
    the distance is positive above the graph (outside the material). The
    slab's extent is ignored, as for the parabolic cylinder. A noisy height
    field is measured against its mesh instead (:class:`MeshGeometry`).
    """

    def __init__(self, surface: HeightField):
        super().__init__(X_TS_from_pose(surface.pose))
        self.relief = surface.relief

    def closest_xy(self, p_S: np.ndarray) -> np.ndarray:
        """(x, y) of the point of the graph nearest each p (in S), (N, 2)."""
        target, z = p_S[:, :2], p_S[:, 2]
        u = self._into_domain(target.copy())
        f = self._cost(u, target, z)
        active = np.arange(len(u))
        for _ in range(_NEWTON_ITERATIONS):
            ua, ta, za, fa = u[active], target[active], z[active], f[active]
            step, slope = self._newton_step(ua, ta, za)
            t = np.ones(len(ua))
            for _ in range(_LINE_SEARCH_HALVINGS):  # Armijo backtracking on F, inside the relief's domain
                trial = ua + t[:, None] * step
                ok = self._in_domain(trial)
                f_new = np.where(ok, self._cost(np.where(ok[:, None], trial, ua), ta, za), np.inf)
                fail = f_new > fa + 1e-4 * t * slope
                if not fail.any():
                    break
                t = np.where(fail, 0.5 * t, t)
            # Near the minimum F is flat to rounding: there the full Newton step is taken as it is.
            polish = np.linalg.norm(step, axis=1) <= 1e-9 * (1.0 + np.linalg.norm(ua, axis=1))
            t = np.where(polish, 1.0, t)
            moved = (f_new <= fa) | polish
            u[active[moved]] = ua[moved] + t[moved, None] * step[moved]
            f[active[moved]] = self._cost(u[active[moved]], ta[moved], za[moved])
            small = np.linalg.norm(t[:, None] * step, axis=1) <= 1e-15 * (1.0 + np.linalg.norm(ua, axis=1))
            active = active[moved & ~small]
            if active.size == 0:
                break
        return u

    def _cost(self, u, target, z):
        """F(u) = ½ |(u, h(u)) − p|²."""
        return 0.5 * (np.sum((u - target) ** 2, axis=1) + (self.relief.h(u[:, 0], u[:, 1]) - z) ** 2)

    def _newton_step(self, u, target, z):
        """The (shifted) Newton step of F at u and the directional derivative ∇F · step."""
        h = self.relief.h(u[:, 0], u[:, 1])
        g = self.relief.gradient(u[:, 0], u[:, 1])
        r = h - z
        grad = u - target + r[:, None] * g
        A = np.eye(2) + g[:, :, None] * g[:, None, :] + r[:, None, None] * self.relief.hessian(u[:, 0], u[:, 1])
        tr, det = A[:, 0, 0] + A[:, 1, 1], A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        lam_min = 0.5 * tr - np.sqrt(np.maximum(0.25 * tr * tr - det, 0.0))
        mu = np.where(lam_min < 1e-3, 1e-3 - lam_min, 0.0)
        A = A + mu[:, None, None] * np.eye(2)
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        step = (
            -np.stack(
                [A[:, 1, 1] * grad[:, 0] - A[:, 0, 1] * grad[:, 1], A[:, 0, 0] * grad[:, 1] - A[:, 1, 0] * grad[:, 0]],
                axis=1,
            )
            / det[:, None]
        )
        return step, np.einsum("ij,ij->i", grad, step)

    def _in_domain(self, u):
        inside = getattr(self.relief, "inside", None)
        return np.ones(len(u), dtype=bool) if inside is None else inside(u[:, 0], u[:, 1])

    def _into_domain(self, u):
        """Starting points moved into the relief's domain (the dome's disc) where they are not."""
        if isinstance(self.relief, Dome):
            r = np.linalg.norm(u, axis=1, keepdims=True)
            limit = 0.999 * self.relief.radius
            u = np.where(r > limit, u * limit / np.maximum(r, 1e-300), u)
        return u

    def _sd_n_S(self, p):
        u = self.closest_xy(p)
        g = self.relief.gradient(u[:, 0], u[:, 1])
        n = np.column_stack([-g, np.ones(len(u))])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        offset = p - np.column_stack([u, self.relief.h(u[:, 0], u[:, 1])])
        dist = np.linalg.norm(offset, axis=1)
        return np.where(np.einsum("ij,ij->i", offset, n) >= 0.0, dist, -dist), n


class CreaseGeometry(_JointlyComputedGeometry):
    """Exact distance to a HeightField's :class:`~drake_hfp.surfaces.reliefs.Crease` (two half-planes meeting at x = 0).

    In the x–z plane of S the surface is two rays from the crease line: the
    flat face along (−1, 0) with normal (0, 1), and the second face along
    t = (cos α, ±sin α) with normal (∓sin α, cos α) (+ concave, − convex).
    The distance is the smaller of the distances to the two rays (the nearest
    point on a ray clamped to the crease line); positive above the graph.
    The normal is the gradient of the signed distance: a face's normal where
    the nearest point is inside a face, the direction from the crease line
    otherwise. The slab's extent is ignored, as for the other height fields.

    :meth:`ball_normal` is the metrics' true normal for the ball (docs/surfaces.md, "Creases and edges").
    """

    def __init__(self, surface: HeightField):
        super().__init__(X_TS_from_pose(surface.pose))
        crease = surface.relief
        a = math.radians(crease.angle_deg)
        sign = 1.0 if crease.concave else -1.0
        self.concave = bool(crease.concave)
        self.directions = np.array([[-1.0, 0.0], [math.cos(a), sign * math.sin(a)]])  # in (x, z) of S
        self.face_normals = np.array([[0.0, 1.0], [-sign * math.sin(a), math.cos(a)]])
        self.relief = crease

    def _ray_offsets(self, p_S: np.ndarray) -> np.ndarray:
        """p − (its nearest point on each face's ray), in (x, z): (N, 2 faces, 2)."""
        xz = p_S[:, [0, 2]]
        along = np.maximum(xz @ self.directions.T, 0.0)  # (N, 2)
        return xz[:, None, :] - along[:, :, None] * self.directions[None, :, :]

    def _sd_n_S(self, p):
        offsets = self._ray_offsets(p)
        dist = np.linalg.norm(offsets, axis=2)
        face = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        d = dist[rows, face]
        above = p[:, 2] >= self.relief.h(p[:, 0], p[:, 1])
        sign = np.where(above, 1.0, -1.0)
        on_surface = d <= 1e-12
        n_xz = np.where(
            on_surface[:, None],
            self.face_normals[face],
            sign[:, None] * offsets[rows, face] / np.where(on_surface, 1.0, d)[:, None],
        )
        return sign * d, _xz_to_xyz(n_xz)

    def ball_normal(self, centres_T, radius: float) -> np.ndarray:
        """The true normal under a ball of ``radius`` centred at each point (N, 3) in T: (N, 3).

        Convex crease: the normal of the offset surface at the centre (the
        direction from the nearest point, on a face or on the crease line,
        to the centre), which turns about the crease line as the ball rolls
        over it. Concave crease: where the ball reaches both faces (both
        distances d_i < r: two contacts at once) the resultant of two
        frictionless contacts, each along its face's normal with a force
        growing as its depth squared, Σ (r − d_i)² n_i normalised (a
        hydroelastic ball on a plane pushes 2πE δ² for a small depth δ);
        elsewhere the one face's normal.
        """
        c = self._to_S(np.asarray(centres_T, dtype=float).reshape(-1, 3))
        if not self.concave:
            return self._n_S(c) @ self._R.T
        dist = np.linalg.norm(self._ray_offsets(c), axis=2)
        depth = np.maximum(radius - dist, 0.0)
        both = np.all(depth > 0.0, axis=1)
        weighted = (depth**2) @ self.face_normals
        n = _xz_to_xyz(weighted / np.maximum(np.linalg.norm(weighted, axis=1, keepdims=True), 1e-300))
        n[~both] = self._n_S(c[~both])
        return n @ self._R.T


def _xz_to_xyz(n_xz: np.ndarray) -> np.ndarray:
    return np.column_stack([n_xz[:, 0], np.zeros(len(n_xz)), n_xz[:, 1]])


# Damped Newton of HeightFieldGeometry: iterations, and halvings of a step in its line search.
_NEWTON_ITERATIONS = 60
_LINE_SEARCH_HALVINGS = 40


class HollowSphereGeometry(SurfaceGeometry):
    """The inner face of the shell: distance r − |p − c|, normal (c − p)/|c − p| (toward the centre)."""

    def __init__(self, surface: HollowSphere):
        self.center = np.asarray(surface.center, dtype=float)
        self.radius = float(surface.radius)

    def _signed_distance(self, p):
        return self.radius - np.linalg.norm(p - self.center, axis=1)

    def _normal(self, p):
        d = self.center - p
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return d / norm  # NaN at the centre, where the nearest point is undefined


class MeshGeometry(SurfaceGeometry):
    """Exact signed distance and outward normal of a closed triangle mesh posed in T.

    Through :class:`~drake_hfp.surfaces.proximity.MeshDistance` (k-d tree
    candidates with an exactness bound, sign from the angle-weighted
    pseudo-normal), vectorised over the points; its structures are built on
    the first query. The normal is the gradient of the signed distance: the
    face normal wherever the closest point is inside a face, the direction
    from the closest edge or vertex otherwise (the pseudo-normal on the
    surface itself).
    """

    def __init__(self, mesh_T: TriangleMesh):
        self.mesh_T = mesh_T

    @functools.cached_property
    def _distance(self) -> MeshDistance:
        return MeshDistance(self.mesh_T.vertices, self.mesh_T.faces)

    def _signed_distance(self, p):
        return self._distance.query(p).signed_distance

    def _normal(self, p):
        return self._distance.query(p).normal

    def _signed_distance_and_normal(self, p):
        answer = self._distance.query(p)
        return answer.signed_distance, answer.normal
