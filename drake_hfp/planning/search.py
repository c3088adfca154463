"""Task-frame placement: where to put T so that a scenario's poses fit the joint limits.

With the task frame at the shoulder some thesis poses need a joint beyond its
limit (docs/scenarios.md, "Task-frame placement"). The fix is per scenario: translate the task frame and
turn it about the vertical, keeping every pose *in T* (the experiment's
geometry) as it is.

Reach along a path (:func:`reach_along`). The arm starts on the IK branch the
run picks (the solution within the joint limits nearest ``q_nominal``) and
follows each chain of poses (:class:`PoseChain`, e.g. from
:func:`drake_hfp.planning.predicted_path.predict_poses`) by the closed-form IK solution
nearest the previous one, *without* the limits: the arm cannot jump to another
branch on the way, so a pose that needs a joint beyond its limit on this branch
shows as a negative margin instead of a silent branch change. The margin is
the smallest distance of any joint to its limits over all poses (rad;
negative: beyond; −inf: a pose out of reach).

Search (:func:`search_task_frame`). Turning T about the shoulder's vertical
axis is turning joint 1: with T = Tz(d1)·Trans(o)·Rz(ψ) = Rz(ψ)·Tz(d1)·Trans(u),
u = Rz(−ψ)·o, the IK walk for (o, ψ) is the walk for (u, 0) with q1 shifted by
ψ. So the walks are done once per offset u (from each start branch), and
the yaw is scanned on a fine grid for free. Offsets are scanned on a coarse
grid, then on finer ones around the best. The closed-form IK and the branch
choice run vectorised over all poses and offsets
(:func:`~drake_hfp.robots.puma560.kinematics.inverse_kinematics_batch`,
:func:`~drake_hfp.robots.puma560.kinematics.select_batch`).
"""

import dataclasses
import itertools
import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis

from drake_hfp.robots.puma560 import ik as puma_ik
from drake_hfp.robots.puma560 import kinematics as pk

__all__ = [
    "Placement",
    "PoseChain",
    "ReachReport",
    "X_0T_of",
    "reach_along",
    "reach_warning",
    "search_task_frame",
    "aligned_rotations",
]

_UNLIMITED = (np.full(6, -np.inf), np.full(6, np.inf))


@dataclasses.dataclass
class Placement:
    """A task-frame placement and the joint-limit margin it leaves (rad; < 0: a joint beyond a limit)."""

    offset: tuple[float, float, float]
    yaw: float
    margin: float


@dataclasses.dataclass
class PoseChain:
    """Tool poses X_TC the arm moves through one after the other, from the start pose.

    Attributes:
        name: what the chain is (shown in reports), e.g. ``"path"``.
        times: (N,) the time of each pose, s.
        X_TC: (N, 4, 4) the poses in T.
        kinds: (N,) a label per pose, e.g. ``"free"`` or ``"contact"``.
    """

    name: str
    times: np.ndarray
    X_TC: np.ndarray
    kinds: np.ndarray

    def every(self, k: int) -> "PoseChain":
        """Every k-th pose, and the last one."""
        index = np.unique(np.append(np.arange(0, len(self.times), max(1, k)), len(self.times) - 1))
        return PoseChain(self.name, self.times[index], self.X_TC[index], self.kinds[index])


@dataclasses.dataclass
class ReachReport:
    """The result of :func:`reach_along`: the margin and where it is tightest.

    Attributes:
        margin: smallest distance of a joint to its limits, rad (< 0 beyond; −inf out of reach).
        joint: the tightest joint, 1–6 (0 when a pose is out of reach).
        t: time of the tightest pose, s.
        chain, kind: the chain and the pose kind there.
        q: the tightest joint's angle, rad (NaN out of reach).
        limit: the limit it is nearest, rad (NaN out of reach).
        first_t: the first time any joint comes within ``band`` of a limit (or out of reach); None if never.
        first_joint: the joint then (0: out of reach).
        message: for an out-of-reach pose, the IK's explanation.
    """

    margin: float
    joint: int
    t: float
    chain: str
    kind: str
    q: float = math.nan
    limit: float = math.nan
    first_t: float | None = None
    first_joint: int = 0
    message: str = ""

    def describe(self) -> str:
        """'margin … rad (…°): joint j at t = … s (chain, kind pose) at …°, …° from its limit …°'."""
        if not math.isfinite(self.margin):
            return f"the pose at t = {self.t:.2f} s ({self.chain}, {self.kind} pose) is {self.message}"
        return f"margin {self.margin:.3f} rad ({math.degrees(self.margin):.1f}°): {self.tightest()}"

    def tightest(self) -> str:
        """'joint j at t = … s (chain, kind pose) at …°, …° from (beyond) its limit …°'."""
        where = "beyond" if self.margin < 0 else "from"
        return (
            f"joint {self.joint} at t = {self.t:.2f} s ({self.chain}, {self.kind} pose) at "
            f"{math.degrees(self.q):.1f}°, {abs(math.degrees(self.margin)):.1f}° {where} its limit "
            f"{math.degrees(self.limit):.1f}°"
        )


def reach_warning(report: ReachReport, band: float) -> str | None:
    """The warning for a path whose poses come within ``band`` of a joint limit (None when they do not)."""
    if report.first_t is None:
        return None
    if not math.isfinite(report.margin):
        return f"reach: the predicted pose at t = {report.t:.2f} s ({report.chain}, {report.kind} pose) is {report.message}"
    return (
        f"reach: on the start's IK branch the predicted poses bring joint {report.first_joint} within "
        f"{math.degrees(band):g}° of its limit at t = {report.first_t:.2f} s (tightest: {report.tightest()}); "
        f"the arm may stop at the limit there (drake-hfp place finds a task frame with more margin)"
    )


def _rotated_offset(offset, yaw) -> np.ndarray:
    """u = Rz(−ψ)·o: the offset in the frame of T turned back by its yaw (module docstring)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1], offset[2]])


def X_0T_of(offset, yaw) -> np.ndarray:
    """The task frame in DH frame 0 for a placement (offset and yaw from the shoulder)."""
    c, s = np.cos(yaw), np.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    X[:3, 3] = [offset[0], offset[1], pk.DH_TABLE[0][0] + offset[2]]
    return X


def _walk(C: np.ndarray, q_start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The IK walks without limits: each pose takes the candidate (any 2π shift) nearest the previous one.

    Args:
        C: (M, N, 8, 6) candidate solutions of M pose chains (NaN: no solution on that branch);
            pose 0 is the start.
        q_start: (M, B, 6) start joint angles: B walks along each chain.

    Returns:
        Q (M, B, N, 6), and (M, B) the index of the first pose out of reach (-1: none); after it
        a walk stays where it was.
    """
    M, N = C.shape[:2]
    Q = np.empty(q_start.shape[:2] + (N, 6))
    Q[:, :, 0] = q = q_start
    bad = np.full(q_start.shape[:2], -1)
    for k in range(1, N):
        nearest, index = puma_ik.select_batch(C[:, None, k], q, *_UNLIMITED)
        lost = index < 0
        bad[lost & (bad < 0)] = k
        Q[:, :, k] = q = np.where(lost[..., None], q, nearest)
    return Q, bad


def reach_along(
    chains: list[PoseChain],
    X_0T: np.ndarray,
    X_6C: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    q_nominal=None,
    *,
    q_start=None,
    band: float = 0.0,
) -> ReachReport:
    """The joint-limit margin along pose chains, each walked from the start's IK branch (module docstring).

    Args:
        chains: the chains; each starts with the start pose.
        X_0T: the task frame in DH frame 0 (e.g. :func:`X_0T_of`).
        X_6C: tool_tip in DH frame 6.
        lower, upper: (6,) the joint limits, rad.
        q_nominal: the posture the start's branch is picked nearest (default ``Q_NOMINAL``).
        q_start: the joint angles at the start pose, if known (else solved as the run does).
        band: ``first_t`` is the first time a joint comes within this distance of a limit, rad.

    Raises:
        UnreachablePoseError: the start pose has no solution within the limits.
    """
    q_nominal = pk.Q_NOMINAL if q_nominal is None else np.asarray(q_nominal, dtype=float)
    q0 = (
        puma_ik.solve_ik(X_0T @ chains[0].X_TC[0], X_6C, q_nominal, lower, upper)
        if q_start is None
        else np.asarray(q_start, dtype=float)
    )
    worst, first = None, (math.inf, 0)
    for chain, Q, bad in zip(chains, *_walk_chains(chains, X_0T, X_6C, q0)):
        reached = Q if bad < 0 else Q[:bad]
        distance = np.minimum(reached - lower, upper - reached)
        close = np.flatnonzero(np.min(distance, axis=1) < band)
        if close.size and chain.times[close[0]] < first[0]:
            first = (float(chain.times[close[0]]), int(np.argmin(distance[close[0]])) + 1)
        if bad >= 0:
            first = min(first, (float(chain.times[bad]), 0))
            worst = ReachReport(
                -math.inf,
                0,
                float(chain.times[bad]),
                chain.name,
                str(chain.kinds[bad]),
                message=_out_of_reach(X_0T, chain.X_TC[bad], X_6C),
            )
            break
        worst = _tightest(chain, Q, lower, upper, worst)
    if math.isfinite(first[0]):
        worst = dataclasses.replace(worst, first_t=first[0], first_joint=first[1])
    return worst


def _walk_chains(chains: list[PoseChain], X_0T, X_6C, q0) -> tuple[list[np.ndarray], list[int]]:
    """Each chain's walk from q0: (joint angles (N, 6), first pose out of reach or -1); equal-length chains at once."""
    if len({len(chain.times) for chain in chains}) == 1:
        C = puma_ik.inverse_kinematics_batch(X_0T @ np.array([chain.X_TC for chain in chains]), X_6C)
        Q, bad = _walk(C, np.broadcast_to(q0, (len(chains), 1, 6)))
        return list(Q[:, 0]), [int(b) for b in bad[:, 0]]
    walks = [_walk(puma_ik.inverse_kinematics_batch(X_0T @ chain.X_TC, X_6C)[None], q0[None, None]) for chain in chains]
    return [Q[0, 0] for Q, _ in walks], [int(bad[0, 0]) for _, bad in walks]


def _out_of_reach(X_0T: np.ndarray, X_TC: np.ndarray, X_6C: np.ndarray) -> str:
    """Why a pose X_TC in T is out of reach at the placement X_0T, in T: by how much, toward which point."""
    direction, distance, shoulder_0 = puma_ik.reach_shortfall(X_0T @ X_TC, X_6C)
    if not direction:  # at the workspace's boundary, within rounding
        return "out of reach, just (at the edge of the arm's workspace)"
    shoulder_T = np.linalg.solve(X_0T, np.append(shoulder_0, 1.0))[:3]
    where = ", ".join(f"{v:.3f}" for v in shoulder_T)
    how = {"toward the shoulder": "far from", "away from the shoulder": "near"}.get(
        direction, "near the joint-1 axis through"
    )
    return (
        f"out of reach: the arm's wrist centre would be {distance:.4f} m too {how} the shoulder at ({where}) m "
        f"in T (the pose must move at least {distance:.3f} m {direction})"
    )


def _tightest(chain: PoseChain, Q: np.ndarray, lower, upper, best: ReachReport | None) -> ReachReport:
    distance = np.minimum(Q - lower, upper - Q)
    k, j = np.unravel_index(int(np.argmin(distance)), distance.shape)
    margin = float(distance[k, j])
    if best is not None and best.margin <= margin:
        return best
    limit = lower[j] if Q[k, j] - lower[j] < upper[j] - Q[k, j] else upper[j]
    return ReachReport(
        margin, int(j) + 1, float(chain.times[k]), chain.name, str(chain.kinds[k]), float(Q[k, j]), float(limit)
    )


# ----------------------------------------------------------------------------
# The search


def _scan(chains, offsets: np.ndarray, yaws: np.ndarray, X_6C, q_nominal, lower, upper, w_floor=None) -> Placement:
    """The best (offset, yaw) over rotated offsets u (M, 3) × yaws (module docstring: walks at yaw 0).

    With ``w_floor``, the placement of the largest margin whose walks keep |det J| ≥ w_floor
    (:func:`_clear_of_singularities`).
    """
    e1 = np.eye(6)[0]
    X_0T = np.array([X_0T_of(u, 0.0) for u in offsets])
    starts = puma_ik.inverse_kinematics_batch(X_0T @ chains[0].X_TC[0], X_6C)  # (M, 8, 6)
    # the branch the run picks at each yaw: the start solution within the limits nearest q_nominal
    q0, branch = puma_ik.select_batch(starts[:, None] + yaws[None, :, None, None] * e1, q_nominal, lower, upper)
    dq_min, dq_max = np.zeros(starts.shape), np.zeros(starts.shape)  # (M, 8, 6) over the walks from each branch
    lost = ~np.all(np.isfinite(starts), axis=-1)
    for chain in chains:
        Q, bad = _walk(puma_ik.inverse_kinematics_batch(X_0T[:, None] @ chain.X_TC[None], X_6C), np.nan_to_num(starts))
        dq = Q - starts[:, :, None]
        dq_min, dq_max = np.minimum(dq_min, dq.min(axis=2)), np.maximum(dq_max, dq.max(axis=2))
        lost |= bad >= 0
    pick = np.maximum(branch, 0)[..., None, None]
    low = np.take_along_axis(dq_min[:, None], pick, axis=2)[:, :, 0]  # (M, Y, 6)
    high = np.take_along_axis(dq_max[:, None], pick, axis=2)[:, :, 0]
    margin = np.min(np.minimum(q0 + low - lower, upper - q0 - high), axis=-1)
    margin = np.where((branch < 0) | np.take_along_axis(lost, np.maximum(branch, 0), axis=1), -np.inf, margin)
    if w_floor is None:
        m, y = np.unravel_index(int(np.argmax(margin)), margin.shape)
        return _placement(offsets[m], yaws[y], float(margin[m, y]))
    return _clear_of_singularities(chains, offsets, yaws, margin, X_6C, q0, w_floor)


#: How many placements, best margin first, are walked for their manipulability before the search gives up.
SINGULARITY_CANDIDATES = 40


def smallest_manipulability(chains, X_0T: np.ndarray, X_6C: np.ndarray, q0: np.ndarray) -> float:
    """The smallest |det J| of the tool Jacobian along the IK walks of the chains from q0 (0 out of reach)."""
    smallest = math.inf
    for Q, bad in zip(*_walk_chains(chains, X_0T, X_6C, q0)):
        if bad >= 0:
            return 0.0
        for q in Q:
            smallest = min(smallest, abs(float(np.linalg.det(pk.geometric_jacobian(q, X_6C)))))
    return smallest


def _clear_of_singularities(chains, offsets, yaws, margin, X_6C, q0, w_floor) -> Placement:
    """The largest-margin placement whose walks keep |det J| ≥ w_floor, among the best
    :data:`SINGULARITY_CANDIDATES`; when none does, the one of them with the largest smallest |det J|."""
    order = np.argsort(-margin, axis=None)[:SINGULARITY_CANDIDATES]
    fallback, fallback_w = None, -math.inf
    for flat in order:
        m, y = np.unravel_index(int(flat), margin.shape)
        if not np.isfinite(margin[m, y]):
            break
        placement = _placement(offsets[m], yaws[y], float(margin[m, y]))
        w = smallest_manipulability(chains, X_0T_of(placement.offset, placement.yaw), X_6C, q0[m, y])
        if w >= w_floor:
            return placement
        if w > fallback_w:
            fallback, fallback_w = placement, w
    if fallback is None:
        m, y = np.unravel_index(int(np.argmax(margin)), margin.shape)
        return _placement(offsets[m], yaws[y], float(margin[m, y]))
    return fallback


def _placement(u, yaw: float, margin: float) -> Placement:
    """The placement (offset o = Rz(ψ)·u, ψ) of a rotated offset u."""
    c, s = math.cos(yaw), math.sin(yaw)
    return Placement((c * u[0] - s * u[1], s * u[0] + c * u[1], float(u[2])), float(yaw), margin)


def _grid(centre, half: float, z_half: float, steps: int) -> np.ndarray:
    axes = [
        np.linspace(c - h, c + h, n)
        for c, h, n in zip(centre, (half, half, z_half), (steps, steps, max(3, steps // 2 + 1)))
    ]
    return np.array(list(itertools.product(*axes)))


def search_task_frame(
    chains: list[PoseChain],
    X_6C: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    q_nominal=None,
    *,
    span: float = 0.3,
    z_span: float = 0.2,
    steps: int = 7,
    yaw_step: float = math.radians(2.0),
    refinements: int = 2,
    w_floor: float | None = None,
) -> Placement:
    """The placement with the largest joint-limit margin along the chains (coarse grid, then refined).

    Only the joint limits count: neither the search nor the simulation checks
    the robot's links against the surfaces.

    Args:
        chains: pose chains in T, each from the start pose (see :func:`reach_along`).
        X_6C: tool_tip in DH frame 6.
        lower, upper: (6,) the joint limits, rad.
        q_nominal: the posture the start branch is picked nearest (default ``Q_NOMINAL``).
        span, z_span: half-widths of the scanned offsets (in T's yaw-0 frame) around the shoulder, m.
        steps: grid points per horizontal axis (half as many, at least 3, vertically).
        yaw_step: yaw grid step, rad.
        refinements: how many times the grid is scanned again around the best, one grid step wide.
        w_floor: the manipulability |det J| the walks must keep (the controllers' damping threshold):
            each scan's best is the largest-margin placement that keeps it; None: the margin alone.

    Returns:
        The best placement (margin −inf if no scanned placement reaches every pose).
    """
    q_nominal = pk.Q_NOMINAL if q_nominal is None else np.asarray(q_nominal, dtype=float)
    args = (X_6C, q_nominal, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float), w_floor)
    half, z_half = span, z_span
    best = _scan(chains, _grid((0.0, 0.0, 0.0), half, z_half, steps), np.arange(-math.pi, math.pi, yaw_step), *args)
    for _ in range(refinements):
        if not math.isfinite(best.margin):
            break
        u = _rotated_offset(best.offset, best.yaw)
        # one grid step of the last scan either side of the best, and 2 yaw steps
        half, z_half, yaw_step = 2 * half / (steps - 1), 2 * z_half / (max(3, steps // 2 + 1) - 1), yaw_step / 4
        found = _scan(chains, _grid(u, half, z_half, steps), best.yaw + np.arange(-8, 9) * yaw_step, *args)
        best = found if found.margin > best.margin else best
    return best


# ----------------------------------------------------------------------------
# Poses


def aligned_rotations(R_des: np.ndarray, a: np.ndarray, d_C=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Each R_des turned by the smallest rotation that takes its axis d (in C) onto the unit vector a.

    The orientation a tool-space hybrid controller reaches on a surface: the
    force axis d (tool z by default) along the inward normal, the roll about it
    as close to the trajectory's as the tilt allows: the turn is about
    R_des·d × a by the angle between them (for a = −R_des·d, a half turn about
    an axis ⟂ R_des·d).

    Args:
        R_des: (N, 3, 3) or (3, 3) orientations R_TC.
        a: (N, 3) or (3,) target directions in T.
        d_C: the axis in the tool frame C.
    """
    R_des = np.asarray(R_des, dtype=float)
    single = R_des.ndim == 2
    R_des = R_des[None] if single else R_des
    d_C = np.asarray(d_C, dtype=float) / np.linalg.norm(d_C)
    a = np.broadcast_to(np.asarray(a, dtype=float), (len(R_des), 3))
    axis_now = R_des @ d_C
    cross = np.cross(axis_now, a / np.linalg.norm(a, axis=1, keepdims=True))
    sin, cos = np.linalg.norm(cross, axis=1), np.einsum("ni,ni->n", axis_now, a) / np.linalg.norm(a, axis=1)
    out = np.empty_like(R_des)
    for k in range(len(R_des)):
        turn_axis = cross[k] / sin[k] if sin[k] > 1e-12 else R_des[k] @ _perpendicular(d_C)
        out[k] = AngleAxis(math.atan2(sin[k], cos[k]), turn_axis).rotation() @ R_des[k]
    return out[0] if single else out


def _perpendicular(d: np.ndarray) -> np.ndarray:
    """A unit vector ⟂ d."""
    v = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    return v / np.linalg.norm(v)
