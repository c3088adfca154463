"""Task-frame placement for any arm, by its numerical IK (``drake-hfp place`` for a ``!UserArm``).

The PUMA's search (:mod:`drake_hfp.planning.search`) walks its closed-form IK over all poses and
offsets at once; an arm without a closed form walks :class:`~drake_hfp.robots.ik.ArmIK` instead, pose
after pose from the previous solution, so it scans fewer placements:

* where the poses' centroid sits: at 35 % to 75 % of the arm's reach in front of its shoulder (the
  origin of its second joint), from 30 % of the reach below the shoulder to 30 % above;
* the task frame's yaw about the base's vertical, every 30°;
* then a finer grid around the best (half the steps, yaw every 7.5°).

A placement's score is its joint-limit margin along the walks (rad, as for the PUMA), and its
manipulability margin: the smallest w = √det(J Jᵀ) along them against the controllers' damping
threshold (``dls.manipulability_threshold``; below it the damped inverse leaves the path). A
placement whose walks keep w above the threshold beats any that does not; among those, the larger
joint margin wins up to 30°, and past that the larger smallest w (an arm whose limits are ±360°, as
a UR's, is then placed for dexterity, not for margins it has anyway).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.planning.search import Placement, PoseChain, ReachReport
from drake_hfp.robots.arm import Arm, shoulder_and_reach
from drake_hfp.robots.ik import ArmIK

__all__ = ["ArmReach", "arm_reach_along", "placement_score", "search_arm_task_frame"]


@dataclasses.dataclass(frozen=True)
class ArmReach:
    """The joint-limit report of walks along pose chains, with their smallest manipulability.

    Attributes:
        report: the joint-limit margin and where it is tightest (:class:`ReachReport`).
        manipulability: the smallest w = √det(J Jᵀ) along the walks (0 when a pose is out of reach).
        t_manipulability: where it is smallest, s.
    """

    report: ReachReport
    manipulability: float
    t_manipulability: float


def _X_BT(X_BS: RigidTransform, offset, yaw: float) -> RigidTransform:
    return X_BS @ RigidTransform(RotationMatrix.MakeZRotation(yaw), np.asarray(offset, dtype=float))


def arm_reach_along(
    ik: ArmIK,
    X_BT: RigidTransform,
    chains: list[PoseChain],
    q_nominal=None,
    *,
    q_start=None,
    band: float = 0.0,
    starts: int = 0,
) -> ArmReach:
    """The walks along the chains at the task frame X_BT (in the IK's frame), each pose from the previous solution.

    The start is ``q_start``, or the IK solution nearest ``q_nominal`` (within the limits); each later
    pose is solved from the previous one, within the limits, with ``starts`` more random starts where
    that fails (0: the arm stays on its branch; a pose it cannot reach so is reported out of reach,
    margin −inf). ``first_t`` is the first time a joint comes within ``band`` of a limit, rad.

    Raises:
        UnreachablePoseError: the start pose has no solution.
    """
    lower, upper = ik.q_lower, ik.q_upper
    if q_start is not None:
        q0 = np.asarray(q_start, dtype=float)
    else:
        q0 = ik.solve(X_BT @ RigidTransform(chains[0].X_TC[0]), q_nominal=q_nominal)
    worst, first, w_min, t_w = None, (math.inf, 0), math.inf, 0.0
    for chain in chains:
        qs, q = [], q0
        for k, X_TC in enumerate(chain.X_TC):
            try:
                q = ik.solve(X_BT @ RigidTransform(X_TC), q_nominal=q, starts=starts)
            except UnreachablePoseError as error:
                report = ReachReport(
                    -math.inf, 0, float(chain.times[k]), chain.name, str(chain.kinds[k]), message=str(error)
                )
                return ArmReach(dataclasses.replace(report, first_t=float(chain.times[k])), 0.0, float(chain.times[k]))
            qs.append(q)
            w = ik.manipulability(q)
            if w < w_min:
                w_min, t_w = w, float(chain.times[k])
        Q = np.array(qs)
        distance = np.minimum(Q - lower, upper - Q)
        close = np.flatnonzero(np.min(distance, axis=1) < band)
        if close.size and chain.times[close[0]] < first[0]:
            first = (float(chain.times[close[0]]), int(np.argmin(distance[close[0]])) + 1)
        k, j = np.unravel_index(int(np.argmin(distance)), distance.shape)
        if worst is None or distance[k, j] < worst.margin:
            limit = lower[j] if Q[k, j] - lower[j] < upper[j] - Q[k, j] else upper[j]
            worst = ReachReport(
                float(distance[k, j]), int(j) + 1, float(chain.times[k]), chain.name, str(chain.kinds[k]),
                float(Q[k, j]), float(limit),
            )  # fmt: skip
    if math.isfinite(first[0]):
        worst = dataclasses.replace(worst, first_t=first[0], first_joint=first[1])
    return ArmReach(worst, w_min, t_w)


#: A joint-limit margin beyond which more is worth nothing, rad (30°): past it the manipulability decides.
ENOUGH_MARGIN = math.radians(30.0)


def placement_score(reach: ArmReach | None, w_floor: float) -> tuple[float, float, float]:
    """Larger is better: manipulability clear of the floor, then the joint margin up to
    :data:`ENOUGH_MARGIN`, then the manipulability."""
    if reach is None or not math.isfinite(reach.report.margin):
        return (-math.inf, -math.inf, -math.inf)
    w = reach.manipulability
    return (min(w / w_floor, 1.0), min(reach.report.margin, ENOUGH_MARGIN), w)


def _centroid(chains: list[PoseChain]) -> np.ndarray:
    return np.mean(np.concatenate([chain.X_TC[:, :3, 3] for chain in chains]), axis=0)


def _evaluate(ik, X_BS, chains, q_nominal, offset, yaw) -> ArmReach | None:
    try:
        return arm_reach_along(ik, _X_BT(X_BS, offset, yaw), chains, q_nominal)
    except UnreachablePoseError:
        return None


def search_arm_task_frame(
    arm: Arm,
    chains: list[PoseChain],
    X_BS: RigidTransform,
    q_nominal=None,
    *,
    w_floor: float,
    yaw_step: float = math.radians(30.0),
) -> tuple[Placement, ArmReach | None]:
    """The placement (offset and yaw of T in the placement frame S) with the best score (module docstring).

    Args:
        arm: the arm, in a plant of its own.
        chains: pose chains in T, each from the start pose (thinned: every pose is an IK solve).
        X_BS: the placement frame S in the arm's base.
        q_nominal: the posture the start's solution is picked nearest.
        w_floor: the manipulability the walks should stay above (the controllers' damping threshold).
        yaw_step: the coarse yaw grid's step, rad.

    Returns:
        The best placement (margin −inf when none reaches every pose) and its walks.
    """
    ik = ArmIK(arm, frame=arm.base)
    shoulder, reach = shoulder_and_reach(arm)
    centroid = _centroid(chains)
    S_from_B = X_BS.inverse()

    def offset_for(radius: float, height: float, yaw: float) -> np.ndarray:
        target_B = np.array([radius * reach, 0.0, shoulder[2] + height * reach])  # in front, along base x
        return S_from_B @ target_B - RotationMatrix.MakeZRotation(yaw) @ centroid

    def scan(radii, heights, yaws):
        best = (Placement((0.0, 0.0, 0.0), 0.0, -math.inf), None)
        for radius, height, yaw in itertools.product(radii, heights, yaws):
            offset = offset_for(radius, height, yaw)
            reach_ = _evaluate(ik, X_BS, chains, q_nominal, offset, yaw)
            if placement_score(reach_, w_floor) > placement_score(best[1], w_floor):
                best = (Placement(tuple(float(v) for v in offset), float(yaw), reach_.report.margin), reach_)
        return best, radii, heights

    yaws = np.arange(-math.pi, math.pi, yaw_step)
    (best, walks), radii, heights = scan(np.linspace(0.35, 0.75, 5), np.linspace(-0.3, 0.3, 5), yaws)
    if walks is None:
        return best, None
    # around the best: half a coarse step either way in radius and height, and a quarter yaw step
    r0 = float(np.hypot(*(X_BS @ np.asarray(best.offset) + RotationMatrix.MakeZRotation(best.yaw) @ centroid)[:2]))
    h0 = float((X_BS @ np.asarray(best.offset) + RotationMatrix.MakeZRotation(best.yaw) @ centroid)[2])
    r0, h0 = r0 / reach, (h0 - shoulder[2]) / reach
    (fine, fine_walks), _, _ = scan(
        r0 + np.array([-0.05, 0.0, 0.05]), h0 + np.array([-0.075, 0.0, 0.075]),
        best.yaw + np.arange(-2, 3) * yaw_step / 4,
    )  # fmt: skip
    if placement_score(fine_walks, w_floor) > placement_score(walks, w_floor):
        return fine, fine_walks
    return best, walks
