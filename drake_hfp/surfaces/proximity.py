"""Exact closest point, signed distance and outward normal of a closed triangle mesh, for many points at once.

The metrics ask, for every logged sample, how far a point is from a user's
mesh and which way the surface faces there. Brute force over every triangle
costs points × triangles; here a mesh's query structures are built once and
each query is vectorised over the points:

1. Samples. Each triangle is covered by search samples: its centroid, with
   ρ the largest centroid-to-vertex distance; or, for a triangle larger than
   twice the median, a grid of cells, each with its centre and covering
   radius (so a few large faces — a flat bottom, a long side, a CAD
   export's slivers — do not weaken the bound below for every point). Every
   point of a triangle lies within ρ of one of its samples. The samples are
   put in size classes (ρ varies by at most 2× within one), each with a k-d
   tree (``scipy.spatial.cKDTree``).
2. Candidates: the triangles of each point's k nearest samples in each
   class, and their exact closest points (Ericson, *Real-Time Collision
   Detection*, §5.1.5, vectorised by Voronoi regions), which also name the
   closest feature: the face, one of its edges or one of its vertices.
3. Exactness. A triangle of class c none of whose samples is among the k
   nearest is at least d_k − ρ_c away, with d_k the distance to the k-th
   nearest sample of that class. The result is exact when d_k − ρ_c ≥ d_best
   for every class. For the points where it is not, every triangle with a
   sample within d_best + ρ_c (``query_ball_point``) is tested too, unless
   its sample's finer bound √(h² + max(r − ρ_s, 0)²) (h: distance to the
   triangle's plane, r: in-plane distance to the sample) already exceeds
   d_best.
4. Sign from the angle-weighted pseudo-normal of the closest feature
   (Bærentzen & Aanæs, "Signed distance computation using the angle weighted
   pseudonormal", IEEE TVCG 11(3), 2005): the face normal for a face, the sum
   of the two face normals for an edge, the sum of the face normals weighted
   by the face angles at a vertex. (p − c) · n ≥ 0 outside. Exact for a
   closed, consistently oriented manifold mesh (what
   :meth:`~drake_hfp.surfaces.meshes.TriangleMesh.closedness_problem` checks),
   with no winding number per point.

The outward normal reported is the gradient of the signed distance,
sign · (p − c) / |p − c|: continuous wherever the closest point is unique, and
equal to the face normal wherever the closest point is inside a face. On the
surface itself (|d| < 1e-9 m), where the gradient is undefined, it is the
feature's unit pseudo-normal.
"""

import dataclasses

import numpy as np

__all__ = ["MeshDistance", "MeshQuery", "closest_point_on_triangles"]

# Features of a triangle (a, b, c) named by closest_point_on_triangles.
FACE, VERTEX_A, VERTEX_B, VERTEX_C, EDGE_AB, EDGE_BC, EDGE_CA = range(7)

# Candidates per point and size class (the k nearest samples).
_K_NEAREST = 16

# Points per chunk of a query (memory ∝ chunk × k).
_CHUNK = 4096

# Below this |distance| (m) the normal is the feature's pseudo-normal, not the distance gradient.
_ON_SURFACE = 1e-9

# Size classes: ρ within a class varies by at most 2×; triangles smaller than 2^-_MAX_CLASSES ρ_max share one.
_MAX_CLASSES = 12

# At most about this many search samples: factor × triangles + extra (see _samples).
_SAMPLE_BUDGET_FACTOR = 3
_SAMPLE_BUDGET_EXTRA = 100_000


def closest_point_on_triangles(p, a, b, c) -> tuple[np.ndarray, np.ndarray]:
    """Closest point of triangle (a, b, c) to p, and its feature, for arrays that broadcast.

    Ericson, *Real-Time Collision Detection*, §5.1.5, with the region tests
    vectorised: the first region that holds in Ericson's order (vertex a,
    vertex b, edge ab, vertex c, edge ca, edge bc, face) wins. Each region
    gives the barycentric weights (v, w) of b and c; the point is
    a + v (b − a) + w (c − a).

    Args:
        p, a, b, c: points, (..., 3), broadcast against each other.

    Returns:
        The closest points (..., 3) and the feature (...,) each lies on:
        FACE, VERTEX_A/B/C or EDGE_AB/BC/CA.
    """
    ab, ac, ap = b - a, c - a, p - a
    dot = lambda x, y: x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]  # noqa: E731
    ab_ab, ab_ac, ac_ac = dot(ab, ab), dot(ab, ac), dot(ac, ac)
    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = d1 - ab_ab, d2 - ab_ac  # ab·(p − b), ac·(p − b)
    d5, d6 = d1 - ab_ac, d2 - ac_ac  # ab·(p − c), ac·(p − c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        regions = [  # (feature, holds, v, w), in Ericson's order
            (VERTEX_A, (d1 <= 0) & (d2 <= 0), zero, zero),
            (VERTEX_B, (d3 >= 0) & (d4 <= d3), one, zero),
            (EDGE_AB, (vc <= 0) & (d1 >= 0) & (d3 <= 0), d1 / (d1 - d3), zero),
            (VERTEX_C, (d6 >= 0) & (d5 <= d6), zero, one),
            (EDGE_CA, (vb <= 0) & (d2 >= 0) & (d6 <= 0), zero, d2 / (d2 - d6)),
            (
                EDGE_BC,
                (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
                1.0 - (d4 - d3) / ((d4 - d3) + (d5 - d6)),
                (d4 - d3) / ((d4 - d3) + (d5 - d6)),
            ),
        ]
        v, w = vb * denom, vc * denom
    feature = np.full(d1.shape, FACE, dtype=np.int8)
    for code, holds, v_region, w_region in reversed(regions):
        v = np.where(holds, v_region, v)
        w = np.where(holds, w_region, w)
        feature[holds] = code
    return a + ab * v[..., None] + ac * w[..., None], feature


@dataclasses.dataclass(frozen=True)
class MeshQuery:
    """The answer of :meth:`MeshDistance.query` for N points.

    Attributes:
        closest: (N, 3) closest point on the mesh, m.
        signed_distance: (N,) m, > 0 outside the material.
        normal: (N, 3) unit outward normal (the distance gradient; see the module docstring).
        triangle: (N,) index of the triangle the closest point lies on.
    """

    closest: np.ndarray
    signed_distance: np.ndarray
    normal: np.ndarray
    triangle: np.ndarray


@dataclasses.dataclass(frozen=True)
class _SizeClass:
    triangles: np.ndarray  # (m,) the mesh triangle of each search sample
    tree: object  # scipy.spatial.cKDTree over the samples' centres
    rho: float  # the largest covering radius among the samples, m
    centre: np.ndarray  # (m, 3) the samples' centres, m
    radius: np.ndarray  # (m,) each sample's covering radius, m


class MeshDistance:
    """Query structures of a closed triangle mesh, built once (see the module docstring).

    Args:
        vertices: (V, 3) m.
        faces: (M, 3) vertex indices, counter-clockwise seen from outside.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        self._vertices = np.asarray(vertices, dtype=float)
        self._faces = np.asarray(faces, dtype=np.int64)
        self._tri = self._vertices[self._faces]  # (M, 3, 3)
        self._face_normal, self._edge_normal, self._face_edges, self._vertex_normal = _pseudo_normals(
            self._vertices, self._faces
        )
        self._classes = _size_classes(self._tri)

    @property
    def num_triangles(self) -> int:
        return int(self._faces.shape[0])

    def query(self, points) -> MeshQuery:
        """Exact closest point, signed distance and outward normal for points (N, 3) m."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        parts = [self._query_chunk(p[k : k + _CHUNK]) for k in range(0, p.shape[0], _CHUNK)]
        if not parts:
            return MeshQuery(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros(0, dtype=np.int64))
        return MeshQuery(*(np.concatenate(arrays) for arrays in zip(*parts)))

    def _query_chunk(self, p: np.ndarray):
        n = p.shape[0]
        best = _Best(n)
        unresolved = []
        for size_class in self._classes:
            k = min(_K_NEAREST, size_class.triangles.size)
            dist, idx = size_class.tree.query(p, k=k)
            dist, idx = dist.reshape(n, k), idx.reshape(n, k)
            best.update_rows(p, size_class.triangles[idx], *self._closest(p[:, None, :], size_class.triangles[idx]))
            if k < size_class.triangles.size:
                unresolved.append((size_class, dist[:, -1]))
        for size_class, d_k in unresolved:  # the exactness test, with the best over every class
            self._fall_back(p, best, size_class, d_k)
        q, triangle, feature = best.point, best.triangle, best.feature
        n_pseudo = self._pseudo_normal(triangle, feature)
        offset = p - q
        sign = np.where(np.einsum("ij,ij->i", offset, n_pseudo) >= 0.0, 1.0, -1.0)
        dist = np.sqrt(best.d2)
        with np.errstate(invalid="ignore", divide="ignore"):
            gradient = sign[:, None] * offset / dist[:, None]
        normal = np.where((dist < _ON_SURFACE)[:, None], n_pseudo, gradient)
        return q, sign * dist, normal, triangle

    def _fall_back(self, p, best: "_Best", size_class: _SizeClass, d_k: np.ndarray) -> None:
        """Tests every triangle of the class that may be nearer than the best found, where the k nearest may miss it.

        The ball query returns the samples within d_best + ρ; a sample's
        triangle is tested only if its lower bound is below d_best: with h
        the distance from p to the triangle's plane and r the in-plane
        distance from p's projection to the sample centre, every point of
        the triangle within the sample's radius ρ_s is at least
        √(h² + max(r − ρ_s, 0)²) from p.
        """
        need = np.flatnonzero(d_k - size_class.rho < np.sqrt(best.d2))
        if need.size == 0:
            return
        d_best = np.sqrt(best.d2[need])
        lists = size_class.tree.query_ball_point(p[need], (d_best + size_class.rho) * (1.0 + 1e-12) + 1e-15)
        counts = np.fromiter((len(item) for item in lists), dtype=np.int64, count=need.size)
        if counts.sum() == 0:
            return
        sample = np.concatenate([np.asarray(item, dtype=np.int64) for item in lists])
        point_of = np.repeat(need, counts)
        offset = p[point_of] - size_class.centre[sample]
        triangle = size_class.triangles[sample]
        h = np.abs(np.einsum("ij,ij->i", offset, self._face_normal[triangle]))
        r = np.sqrt(np.maximum(np.einsum("ij,ij->i", offset, offset) - h * h, 0.0))
        bound2 = h * h + np.maximum(r - size_class.radius[sample], 0.0) ** 2
        keep = bound2 < np.repeat(d_best * d_best, counts) * (1.0 + 1e-9)
        key = np.unique(point_of[keep] * np.int64(self.num_triangles) + triangle[keep])
        point_of, triangle = key // self.num_triangles, key % self.num_triangles
        if point_of.size == 0:
            return
        q, feature = self._closest(p[point_of], triangle)
        d2 = np.sum((q - p[point_of]) ** 2, axis=1)
        order = np.lexsort((d2, point_of))
        first = order[np.r_[True, point_of[order][1:] != point_of[order][:-1]]]
        best.update_pairs(point_of[first], triangle[first], q[first], feature[first], d2[first])

    def _closest(self, p, triangle):
        tri = self._tri[triangle]
        return closest_point_on_triangles(p, tri[..., 0, :], tri[..., 1, :], tri[..., 2, :])

    def _pseudo_normal(self, triangle: np.ndarray, feature: np.ndarray) -> np.ndarray:
        """The unit angle-weighted pseudo-normal of each (triangle, feature)."""
        normal = self._face_normal[triangle].copy()
        for code, corner in ((VERTEX_A, 0), (VERTEX_B, 1), (VERTEX_C, 2)):
            sel = feature == code
            normal[sel] = self._vertex_normal[self._faces[triangle[sel], corner]]
        for code, side in ((EDGE_AB, 0), (EDGE_BC, 1), (EDGE_CA, 2)):
            sel = feature == code
            normal[sel] = self._edge_normal[self._face_edges[triangle[sel], side]]
        return normal


class _Best:
    """The nearest candidate found so far for each of n points."""

    def __init__(self, n: int):
        self.d2 = np.full(n, np.inf)
        self.point = np.full((n, 3), np.nan)
        self.triangle = np.zeros(n, dtype=np.int64)
        self.feature = np.zeros(n, dtype=np.int8)

    def update_pairs(self, rows, triangle, q, feature, d2) -> None:
        """One candidate per row: kept where it is nearer than the best so far."""
        better = d2 < self.d2[rows]
        rows = rows[better]
        self.d2[rows] = d2[better]
        self.point[rows] = q[better]
        self.triangle[rows] = triangle[better]
        self.feature[rows] = feature[better]

    def update_rows(self, p, triangle, q, feature) -> None:
        """k candidates per point, laid out (n, k): the nearest of each row competes."""
        d2 = np.sum((q - p[:, None, :]) ** 2, axis=2)
        j = np.argmin(d2, axis=1)
        rows = np.arange(p.shape[0])
        self.update_pairs(rows, triangle[rows, j], q[rows, j], feature[rows, j], d2[rows, j])


def _pseudo_normals(vertices: np.ndarray, faces: np.ndarray):
    """Unit face normals (M, 3), edge pseudo-normals (E, 3) with each face's edge ids (M, 3) for its sides
    ab, bc, ca, and angle-weighted vertex pseudo-normals (V, 3) (Bærentzen & Aanæs 2005)."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face_normal = n / np.linalg.norm(n, axis=1, keepdims=True)
    sides = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)  # (3M, 2): ab, bc, ca
    lo, hi = sides.min(axis=1), sides.max(axis=1)
    edges, face_edges = np.unique(lo * np.int64(vertices.shape[0]) + hi, return_inverse=True)
    edge_normal = np.zeros((edges.shape[0], 3))
    np.add.at(edge_normal, face_edges.reshape(-1), np.repeat(face_normal, 3, axis=0))
    vertex_normal = np.zeros_like(vertices)
    for corner in range(3):
        u = tri[:, (corner + 1) % 3] - tri[:, corner]
        w = tri[:, (corner + 2) % 3] - tri[:, corner]
        cos = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        np.add.at(vertex_normal, faces[:, corner], np.arccos(np.clip(cos, -1.0, 1.0))[:, None] * face_normal)
    unit = lambda v: v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)  # noqa: E731
    return face_normal, unit(edge_normal), face_edges.reshape(-1, 3), unit(vertex_normal)


def _size_classes(tri: np.ndarray) -> list[_SizeClass]:
    """The search samples grouped by ρ (their covering radius), each group with a k-d tree (see :func:`_samples`)."""
    from scipy.spatial import cKDTree  # imported here: only user meshes need it, and it takes a while

    centre, rho, parent = _samples(tri)
    rho_max = float(rho.max())
    level = np.minimum(np.floor(np.log2(rho_max / np.maximum(rho, 1e-300))), _MAX_CLASSES - 1).astype(int)
    classes = []
    for value in np.unique(level):
        members = np.flatnonzero(level == value)
        classes.append(
            _SizeClass(
                parent[members], cKDTree(centre[members]), float(rho[members].max()), centre[members], rho[members]
            )
        )
    return classes


def _samples(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Search samples of the triangles (M, 3, 3): centres (S, 3), covering radii ρ (S,), triangle of each (S,).

    Every point of a triangle lies within ρ of one of its samples. A triangle
    is one sample (its centroid, ρ the largest centroid-to-vertex distance)
    unless ρ exceeds twice the median: then it is covered by a grid of
    parallelogram cells spanned by (B − A) / n_u and (C − A) / n_v, with
    AC its shortest edge and cell edges ≤ that size, so that a few large
    faces (a flat bottom, a long side, a CAD export's slivers) do not weaken
    the bound d_k − ρ for every point. A sliver needs about length / size
    cells. The grid is coarsened where the samples would pass
    _SAMPLE_BUDGET_FACTOR × M + _SAMPLE_BUDGET_EXTRA.
    """
    centroid = tri.mean(axis=1)
    rho = np.linalg.norm(tri - centroid[:, None, :], axis=2).max(axis=1)
    size = 2.0 * float(np.median(rho))
    large = np.flatnonzero(rho > size)
    if large.size == 0:
        return centroid, rho, np.arange(tri.shape[0])
    v = tri[large]
    shortest = np.argmin(np.linalg.norm(v - np.roll(v, -1, axis=1), axis=2), axis=1)  # edge (k, k + 1)
    a = v[np.arange(large.size), shortest]
    c = v[np.arange(large.size), (shortest + 1) % 3]
    b = v[np.arange(large.size), (shortest + 2) % 3]
    ab, ac = b - a, c - a
    budget = _SAMPLE_BUDGET_FACTOR * tri.shape[0] + _SAMPLE_BUDGET_EXTRA - (tri.shape[0] - large.size)
    while True:
        n_u = np.ceil(np.linalg.norm(ab, axis=1) / size).astype(np.int64)
        n_v = np.ceil(np.linalg.norm(ac, axis=1) / size).astype(np.int64)
        if np.sum(n_u * n_v) <= budget:
            break
        size *= 1.5
    cells = n_u * n_v
    owner = np.repeat(np.arange(large.size), cells)
    k = np.arange(owner.size) - np.repeat(np.cumsum(cells) - cells, cells)
    i, j = k // n_v[owner], k % n_v[owner]
    inside = i * n_v[owner] + j * n_u[owner] < n_u[owner] * n_v[owner]  # the cell's corner (i/n_u, j/n_v) is in
    owner, i, j = owner[inside], i[inside], j[inside]
    e1, e2 = ab[owner] / n_u[owner, None], ac[owner] / n_v[owner, None]
    centre = a[owner] + (i + 0.5)[:, None] * e1 + (j + 0.5)[:, None] * e2
    radius = 0.5 * np.maximum(np.linalg.norm(e1 + e2, axis=1), np.linalg.norm(e1 - e2, axis=1))
    small = np.setdiff1d(np.arange(tri.shape[0]), large)
    return (
        np.concatenate([centroid[small], centre]),
        np.concatenate([rho[small], radius]),
        np.concatenate([small, large[owner]]),
    )
