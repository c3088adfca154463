"""The tool poses a run is expected to go through: the desired path, and in contact the poses on the surfaces.

For the experiment's planning only (``drake-hfp place``, the reach check
before a hybrid run): it uses the surfaces' metrics geometry
(:class:`drake_hfp.surfaces.SurfaceGeometry`, signed distance and normal in
T), which no controller sees.

Model of a run (:func:`predict_poses`), sampled every ``step`` seconds of the
desired path y_des(t):

* Free motion (every controller, and a hybrid one until the path first brings
  the ball within its radius r of a surface): the tool follows y_des.
* In contact (hybrid controllers, from that first touch on): the ball rests
  on the surface, its centre where the surface's signed distance is r.

  - *Along task z*: the desired position moved along the approach axis u
    (task z, or ``controller.surface_following.axis``) to where a ball coming
    from the start's side of the surface first touches it: the crossing
    sd = r met marching from ``reach`` beyond the path point on that side
    back along u (found by sphere tracing: from a point at level f = sd − r a
    step of |f| never passes the crossing, since sd is 1-Lipschitz). Marching
    from the free side keeps the ball on the side it came from where the path
    runs inside the material near an edge (the nearest crossing there can be
    the slab's bottom or a side wall).
  - *Closest point* (tool-space hybrid without surface following, the
    thesis's law): p − (sd(p) − r)·n(p), where that law tends to on a sphere
    (force along the normal, position on the tangent plane); for a path point
    inside the material the along-axis pose instead (its closest point is on
    whatever face is nearest, not where the ball rests). With surface
    following the controller traces the along-axis projection, the only chain.

  The tool-space hybrid turns its force axis d (tool z, or
  ``controller.force_axis``) onto the inward normal −n (§4.3: the orientation
  loop turns the force axis onto the sensed force): the desired
  orientation turned by the smallest rotation taking R_des·d onto −n. The
  task-space hybrid keeps the desired orientation (§4.2).
  A path sample with no crossing within ``max_gap`` (no surface under the
  path) keeps the free-motion pose.
"""

import numpy as np

from drake_hfp.control.hybrid_config import is_hybrid_config
from drake_hfp.control.tool_options import approach_axis_of, force_axis_of, surface_following_of
from drake_hfp.math.oat import R_from_oat
from drake_hfp.planning.search import PoseChain, aligned_rotations

__all__ = ["predict_poses", "crossing_along", "sample_times"]


def sample_times(end_time: float, duration: float, step: float) -> np.ndarray:
    """Times 0, step, … up to the end of the path or of the run (whichever is first), that end included."""
    end = min(end_time, duration)
    times = np.arange(0.0, end, step)
    return np.append(times, end) if len(times) == 0 or end - times[-1] > 1e-9 else times


def crossing_along(
    geometry,
    p: np.ndarray,
    direction: np.ndarray,
    level: float,
    max_distance: float,
    *,
    tol: float = 1e-7,
    max_iter: int = 100,
) -> np.ndarray:
    """Distance s ≥ 0 along ``direction`` from each point p to where sd(p + s·direction) = level (NaN: none).

    Sphere tracing: s ← s + |sd − level| (never passes the first crossing).
    A point whose march leaves ``max_distance`` or has not converged after
    ``max_iter`` steps (a ray grazing the level set) has no crossing.

    Args:
        geometry: a :class:`~drake_hfp.surfaces.SurfaceGeometry` (vectorised ``signed_distance``).
        p: (N, 3) points in T, m.
        direction: (3,) unit direction in T.
        level: the signed distance sought, m (the ball radius).
        max_distance: how far to look, m.
        tol: how near the level a point counts as on it, m.
    """
    s = np.zeros(len(p))
    found = np.zeros(len(p), dtype=bool)
    active = np.ones(len(p), dtype=bool)
    for _ in range(max_iter):
        if not active.any():
            break
        index = np.flatnonzero(active)
        f = np.abs(np.asarray(geometry.signed_distance(p[index] + s[index, None] * direction)) - level)
        done = f < tol
        found[index[done]] = True
        s[index[~done]] += f[~done]
        active[index[done]] = False
        active[index[~done][s[index[~done]] > max_distance]] = False
    return np.where(found, s, np.nan)


def _free_side(geometry, start, axis, radius, reach) -> float:
    """+1 when the start is on the +axis side of the surface (a crossing below it along −axis), else −1."""
    below = crossing_along(geometry, start[None, :], -axis, radius, reach)[0]
    above = crossing_along(geometry, start[None, :], axis, radius, reach)[0]
    return 1.0 if np.nan_to_num(below, nan=np.inf) <= np.nan_to_num(above, nan=np.inf) else -1.0


def _along_axis(geometries, p, gaps, radius, max_gap, axis, start, reach):
    """(centre, normal, ok) of the ball on the surfaces along the approach axis, touched from the free side.

    ``gaps[i]``: sd − r of surface i at p; a surface farther than max_gap has no crossing. For each
    surface the march starts ``reach`` beyond p on the start's side and runs back along the axis to the
    first crossing, within reach + max_gap; the crossing nearest p over the surfaces is kept.
    """
    best = np.full(len(p), np.inf)
    centre, normal = np.full((len(p), 3), np.nan), np.full((len(p), 3), np.nan)
    for geometry, gap in zip(geometries, gaps):
        near = np.flatnonzero(np.abs(gap) <= max_gap)
        side = _free_side(geometry, start, axis, radius, reach + max_gap)
        origin = p[near] + side * reach * axis
        s = crossing_along(geometry, origin, -side * axis, radius, reach + max_gap)
        offset = side * (reach - s)  # the crossing's position along the axis, relative to p
        nearer = np.abs(np.nan_to_num(offset, nan=np.inf)) < best[near]
        if nearer.any():
            index = near[nearer]
            c = p[index] + offset[nearer, None] * axis
            centre[index], normal[index] = c, geometry.normal(c)
            best[index] = np.abs(offset[nearer])
    return centre, normal, np.isfinite(best)


def _closest(geometries, p, gaps, radius, max_gap):
    """(centre, normal, ok): p moved along the normal of the nearest surface to where sd = r (p outside it)."""
    best = np.full(len(p), np.inf)
    centre, normal = np.full((len(p), 3), np.nan), np.full((len(p), 3), np.nan)
    for geometry, gap in zip(geometries, gaps):
        near = np.flatnonzero((np.abs(gap) <= max_gap) & (np.abs(gap) < best) & (gap > -radius))
        n = geometry.normal(p[near])
        ok = np.all(np.isfinite(n), axis=1)
        index = near[ok]
        centre[index], normal[index] = p[index] - gap[index, None] * n[ok], n[ok]
        best[index] = np.abs(gap[index])
    return centre, normal, np.isfinite(best)


def _poses(p, R) -> np.ndarray:
    X = np.broadcast_to(np.eye(4), (len(p), 4, 4)).copy()
    X[:, :3, :3], X[:, :3, 3] = R, p
    return X


def predict_poses(
    trajectory,
    controller,
    geometries: list,
    radius: float,
    *,
    duration: float,
    step: float = 0.05,
    max_gap: float = 0.15,
    reach: float = 0.3,
) -> list[PoseChain]:
    """The pose chains a run goes through (module docstring).

    ``path`` alone in free motion; for a hybrid controller whose path touches a
    surface, ``along task z`` (the contact poses from the projection along
    the approach axis) and, for the tool-space hybrid without surface
    following, ``closest point``.

    Args:
        trajectory: the scenario's :class:`~drake_hfp.systems.sources.trajectory_source.TaskTrajectory`.
        controller: the scenario's controller config.
        geometries: the surfaces' metrics geometry in T (those that have one).
        radius: the ball radius, m.
        duration: the run's length, s (the path is sampled up to it).
        step: the sampling period, s.
        max_gap: how far from the path a surface still counts as under it, m.
        reach: how far beyond the path point, on the start's side, the march along the axis begins, m.

    Returns:
        One chain per contact model; each pose labelled ``free`` or ``contact``.
    """
    times = sample_times(trajectory.end_time, duration, step)
    y = np.array([trajectory.eval(t)[0] for t in times])
    p, R = y[:, :3], np.array([R_from_oat(oat) for oat in y[:, 3:]])
    free = _poses(p, R)
    kinds = np.full(len(times), "free", dtype=object)
    hybrid = is_hybrid_config(controller) and geometries
    gaps = [np.asarray(g.signed_distance(p)) - radius for g in geometries] if hybrid else []
    touch = np.flatnonzero(np.min(gaps, axis=0) <= 0) if hybrid else []
    if len(touch) == 0:
        return [PoseChain("path", times, free, kinds)]
    after = np.arange(len(times)) >= max(int(touch[0]), 1)  # from the first touch on; the first pose is the start
    gaps = [np.where(after, gap, np.inf) for gap in gaps]  # no contact poses needed before it
    tool_space = controller.KIND.space == "tool"
    follow = surface_following_of(controller)
    thesis_law = tool_space and not (follow is not None and follow.enabled)
    d_C = force_axis_of(controller)
    along = _along_axis(geometries, p, gaps, radius, max_gap, approach_axis_of(controller), p[0], reach)
    projections = [("along task z", along)]
    if thesis_law:  # the closest point where the path is outside the material, else along the axis
        centre, normal, ok = _closest(geometries, p, gaps, radius, max_gap)
        inside = ~ok
        centre[inside], normal[inside] = along[0][inside], along[1][inside]
        projections.append(("closest point", (centre, normal, ok | along[2])))
    chains = []
    for name, (centre, normal, ok) in projections:
        use = after & ok
        X = free.copy()
        R_contact = aligned_rotations(R[use], -normal[use], d_C) if tool_space else R[use]
        X[use] = _poses(centre[use], R_contact)
        chains.append(PoseChain(name, times, X, np.where(use, "contact", kinds)))
    return chains
