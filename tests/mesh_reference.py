"""Brute-force triangle-mesh queries: the tests' independent reference for drake_hfp.surfaces.proximity.

Every point against every triangle, by a different construction from the
fast path's: the distance to a triangle is the distance to its plane when the
projection falls inside it (barycentric test), else the nearest of its three
edges as segments; the sign is the generalised winding number (Jacobson et
al. 2013, via van Oosterom & Strackee's solid angle), not a pseudo-normal.
Cost ∝ points × triangles: for small meshes only.
"""

import numpy as np

_CHUNK = 64


def _segment_closest(p, a, b):
    """Closest points of segments ab to points p: p (n, 1, 3), a, b (1, M, 3) -> (n, M, 3)."""
    ab = b - a
    t = np.einsum("nmk,nmk->nm", *np.broadcast_arrays(p - a, ab)) / np.maximum(np.einsum("nmk,nmk->nm", ab, ab), 1e-300)
    return a + np.clip(t, 0.0, 1.0)[..., None] * ab


def closest_points(vertices, faces, points):
    """Closest point on the mesh to each point (N, 3), its distance (N,) and triangle (N,)."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    out_q, out_d, out_j = [], [], []
    a, b, c = tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n, axis=2, keepdims=True)
    for k in range(0, pts.shape[0], _CHUNK):
        p = pts[k : k + _CHUNK, None, :]
        proj = p - np.einsum("nmk,nmk->nm", *np.broadcast_arrays(p - a, n))[..., None] * n
        inside = np.ones(proj.shape[:2], dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):  # the projection is on the inner side of every edge
            inside &= np.einsum("nmk,nmk->nm", *np.broadcast_arrays(np.cross(v - u, proj - u), n)) >= 0
        candidates = [np.where(inside[..., None], proj, np.inf)]
        candidates += [_segment_closest(p, u, v) for u, v in ((a, b), (b, c), (c, a))]
        d = np.stack([np.linalg.norm(q - p, axis=2) for q in candidates])  # (4, n, M)
        which = np.argmin(d, axis=0)
        dmin = np.min(d, axis=0)
        j = np.argmin(dmin, axis=1)
        rows = np.arange(p.shape[0])
        q = np.stack(candidates)[which[rows, j], rows, j]
        out_q.append(q)
        out_d.append(dmin[rows, j])
        out_j.append(j)
    return np.concatenate(out_q), np.concatenate(out_d), np.concatenate(out_j)


def winding_number(vertices, faces, points):
    """Generalised winding number of the mesh around points (N, 3): ≈ 1 inside, ≈ 0 outside."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    out = np.empty(pts.shape[0])
    for k in range(0, pts.shape[0], _CHUNK):
        pc = pts[k : k + _CHUNK]
        a, b, c = (tri[None, :, i, :] - pc[:, None, :] for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        num = np.einsum("ijk,ijk->ij", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ijk,ijk->ij", a, b) * lc
            + np.einsum("ijk,ijk->ij", b, c) * la
            + np.einsum("ijk,ijk->ij", c, a) * lb
        )
        out[k : k + _CHUNK] = 2.0 * np.arctan2(num, den).sum(axis=1) / (4.0 * np.pi)
    return out


def signed_distance(vertices, faces, points):
    """Signed distance (N,), > 0 outside, and the closest points (N, 3)."""
    q, d, _ = closest_points(vertices, faces, points)
    inside = winding_number(vertices, faces, points) > 0.5
    return np.where(inside, -d, d), q
