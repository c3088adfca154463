"""``drake-hfp place``: the task-frame placement of any scenario, and its YAML written in place.

The poses to reach are the scenario's start pose and its desired path every
``step`` seconds, and for a hybrid controller the poses the tool turns to on
the scenario's surfaces (:mod:`drake_hfp.planning.predicted_path`). The search
(:func:`drake_hfp.planning.search.search_task_frame`) moves only the task frame:
every pose in T stays as the scenario gives it. The result is the offset and
yaw from the shoulder, and the joint-limit margin along the poses for it and
for the scenario's current placement (:func:`plan_placement`,
:func:`format_report`).

:func:`write_task_frame` puts the new ``task_frame`` into the scenario file:
only the text of the numbers is replaced (at PyYAML's node positions), so
comments, tags, flow style, spacing and key order stay exactly as they were
(a round trip through ruamel.yaml would move comments that follow a tagged
list item, such as the tables' ``- !Box``); the file is loaded back and
compared with the scenario it should be before it is kept.
A scenario that starts from joint angles (``start.q``) is not written: with
another task frame its start pose in T would move.
"""

import dataclasses
import math
import pathlib

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_hfp.common.errors import DrakeHfpError, ScenarioError, UnreachablePoseError
from drake_hfp.control.gains import DampedLeastSquaresConfig
from drake_hfp.planning.arm_placement import arm_reach_along, placement_score, search_arm_task_frame
from drake_hfp.planning.plan import task_frame_placement
from drake_hfp.planning.predicted_path import predict_poses
from drake_hfp.planning.search import (
    Placement,
    PoseChain,
    ReachReport,
    X_0T_of,
    reach_along,
    search_task_frame,
    smallest_manipulability,
)
from drake_hfp.robots.config import Puma560
from drake_hfp.robots.ik import ArmIK
from drake_hfp.robots.limits import JOINT_LIMIT_BAND
from drake_hfp.robots.loading import make_arm_plant, placement_frame_in_base, size_scale
from drake_hfp.robots.puma560 import ik as puma_ik
from drake_hfp.robots.puma560 import kinematics as pk
from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant, pose_to_y
from drake_hfp.scenario.editing import set_task_frame
from drake_hfp.scenario.loading import scenario_folder
from drake_hfp.scenario.schema import Scenario
from drake_hfp.surfaces.descriptions import SurfaceError, SurfaceMeshError
from drake_hfp.surfaces.kinds import make_surface_geometry
from drake_hfp.trajectories.trajectory import TaskTrajectory

__all__ = [
    "PlaceResult",
    "plan_placement",
    "current_reach",
    "format_report",
    "no_placement_message",
    "check_writable",
    "write_task_frame",
    "scenario_pose_chains",
]


@dataclasses.dataclass
class PlaceResult:
    """What :func:`plan_placement` found.

    Attributes:
        scenario: the scenario planned for.
        chains: the pose chains in T (every ``step`` seconds).
        current, best: the scenario's placement and the best one found.
        current_report, best_report: their reach along the chains (None: the start is not reachable).
        current_problem: why the current placement has no report.
        notes: what the planner assumed (surfaces without geometry, a start given as joint angles).
    """

    scenario: Scenario
    chains: list[PoseChain]
    current: Placement
    current_report: ReachReport | None
    current_problem: str
    best: Placement
    best_report: ReachReport | None
    notes: list[str]


@dataclasses.dataclass
class _Robot:
    X_6C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    kinematics: RobotKinematics


def _robot(scenario: Scenario) -> _Robot:
    X_ST, _ = task_frame_placement(scenario)
    kinematics = RobotKinematics(make_robot_plant(X_ST=X_ST))
    return _Robot(kinematics.X_6C.GetAsMatrix4(), kinematics.q_lower, kinematics.q_upper, kinematics)


def _geometries(scenario: Scenario, notes: list[str]) -> list:
    """The surfaces' metrics geometry in T (a surface without one is noted and left out)."""
    base_dir = scenario.source_path
    base_dir = base_dir.parent if base_dir is not None else None
    out = []
    for i, surface in enumerate(scenario.surfaces):
        try:
            out.append(make_surface_geometry(surface, base_dir=base_dir))
        except SurfaceMeshError as error:
            raise ScenarioError(f"surfaces[{i}].file: {error}") from error
        except SurfaceError as error:
            notes.append(f"surfaces[{i}] has no distance geometry ({error}); its contact poses are not predicted")
    return out


def scenario_pose_chains(scenario: Scenario, y0, geometries: list, *, step: float = 0.05) -> list[PoseChain]:
    """The pose chains of a scenario whose start pose is y0 (see :func:`drake_hfp.planning.predicted_path.predict_poses`).

    Raises:
        ScenarioError: the trajectory is invalid (naming ``trajectory[i]``).
    """
    try:
        trajectory = TaskTrajectory(y0, scenario.trajectory, segments_name="trajectory", y0_name="start")
    except DrakeHfpError as error:
        raise ScenarioError(str(error)) from error
    return predict_poses(
        trajectory, scenario.controller, geometries, scenario.ball.radius, duration=scenario.duration, step=step
    )


def _start(scenario: Scenario, robot: _Robot, notes: list[str]):
    """(y0, q_nominal): the start pose in T and the posture its IK branch is picked nearest."""
    start = scenario.start
    if start.q is None:
        return np.asarray(start.pose, dtype=float), start.q_nominal
    y0 = pose_to_y(robot.kinematics.X_TC(start.q))
    notes.append(
        f"start.q: the start is given as joint angles; planned for the pose they give at the current "
        f"placement, y = {np.round(y0, 6).tolist()} (write it as start.pose to move the task frame)"
    )
    return y0, start.q


def plan_placement(
    scenario: Scenario, *, step: float = 0.05, search_samples: int = 60, span: float = 0.3, z_span: float = 0.2
) -> PlaceResult:
    """The best task-frame placement for a scenario, and the margin of its current one (module docstring).

    Args:
        scenario: a loaded scenario.
        step: sampling period of the path for the reported margins, s.
        search_samples: poses per chain the search walks (the path subsampled evenly).
        span, z_span: half-widths of the scanned offsets, m.

    Raises:
        ScenarioError: a surface's mesh cannot be read, or the trajectory is invalid.
    """
    if not isinstance(scenario.robot, Puma560):
        return _plan_arm_placement(scenario, step=step, search_samples=search_samples)
    notes: list[str] = []
    chains, limits = _chains_and_limits(scenario, step, notes)
    current, current_report, problem = _evaluated(chains, scenario.task_frame.offset, scenario.task_frame.yaw, limits)
    thinned = [chain.every(math.ceil(len(chain.times) / search_samples)) for chain in chains]
    w_floor = _damping_threshold(scenario)
    found = search_task_frame(thinned, *limits, span=span, z_span=z_span, w_floor=w_floor)
    best, best_report, _ = _evaluated(chains, [round(v, 4) for v in found.offset], round(found.yaw, 4), limits)
    w_current, w_best = (_smallest_w(chains, p, limits) for p in (current, best))
    for placement, w in ((current, w_current), (best, w_best)):
        notes.append(
            f"at {_placement_text(placement)}: smallest manipulability |det J| {w:.3g} (the damping threshold: {w_floor:g})"
        )
    if (w_current >= w_floor, current.margin) >= (w_best >= w_floor, best.margin):
        best, best_report = current, current_report
    return PlaceResult(scenario, chains, current, current_report, problem, best, best_report, notes)


def _damping_threshold(scenario: Scenario) -> float:
    """The manipulability below which the scenario's controller damps its inverse (the default's for the joint one)."""
    dls = getattr(scenario.controller, "dls", None)
    return (dls or DampedLeastSquaresConfig()).manipulability_threshold


def _smallest_w(chains, placement: Placement, limits) -> float:
    """The smallest |det J| along the PUMA's walks at a placement (0 when the start is out of reach)."""
    X_6C, lower, upper, q_nominal = limits
    X_0T = X_0T_of(placement.offset, placement.yaw)
    try:
        q0 = puma_ik.solve_ik(
            X_0T @ chains[0].X_TC[0], X_6C, pk.Q_NOMINAL if q_nominal is None else q_nominal, lower, upper
        )
    except UnreachablePoseError:
        return 0.0
    return smallest_manipulability(chains, X_0T, X_6C, q0)


def _plan_arm_placement(scenario: Scenario, *, step: float, search_samples: int) -> PlaceResult:
    """:func:`plan_placement` for an arm without a closed-form IK (:mod:`drake_hfp.planning.arm_placement`)."""
    notes: list[str] = []
    arm = make_arm_plant(scenario.robot, source_dir=scenario_folder(scenario))
    X_BS = placement_frame_in_base(scenario.robot)
    ik = ArmIK(arm, frame=arm.base)
    if scenario.start.q is not None:
        X_BT = X_BS @ task_frame_placement(scenario)[0]
        y0 = pose_to_y(X_BT.inverse() @ ik.X_FC(scenario.start.q))
        notes.append(
            f"start.q: planned for the pose the start angles give at the current placement, y = {np.round(y0, 6).tolist()}"
        )
    else:
        y0 = np.asarray(scenario.start.pose, dtype=float)
    q_nominal = scenario.start.q if scenario.start.q is not None else scenario.start.q_nominal
    chains = scenario_pose_chains(scenario, y0, _geometries(scenario, notes), step=step)
    w_floor = _damping_threshold(scenario) * size_scale(arm) ** 3

    def evaluated(offset, yaw):
        placement = Placement(tuple(float(v) + 0.0 for v in offset), float(yaw) + 0.0, -math.inf)
        X_BT = X_BS @ RigidTransform(RotationMatrix.MakeZRotation(yaw), np.asarray(offset, dtype=float))
        try:
            walks = arm_reach_along(ik, X_BT, chains, q_nominal, band=JOINT_LIMIT_BAND)
        except UnreachablePoseError as error:
            return placement, None, f"the start pose cannot be reached: {error}"
        notes.append(
            f"at {_placement_text(placement)}: smallest manipulability {walks.manipulability:.3g} at "
            f"t = {walks.t_manipulability:.2f} s (the damping threshold: {w_floor:g})"
        )
        return dataclasses.replace(placement, margin=walks.report.margin), walks, ""

    current, current_walks, problem = evaluated(scenario.task_frame.offset, scenario.task_frame.yaw)
    thinned = [chain.every(math.ceil(len(chain.times) / search_samples)) for chain in chains]
    found, _ = search_arm_task_frame(arm, thinned, X_BS, q_nominal, w_floor=w_floor)
    best, best_walks, _ = evaluated([round(v, 4) for v in found.offset], round(found.yaw, 4))
    if placement_score(current_walks, w_floor) >= placement_score(best_walks, w_floor):
        best, best_walks = current, current_walks
    current_report = current_walks.report if current_walks is not None else None
    best_report = best_walks.report if best_walks is not None else None
    return PlaceResult(scenario, chains, current, current_report, problem, best, best_report, notes)


def _chains_and_limits(scenario: Scenario, step: float, notes: list[str]):
    """(the pose chains, (X_6C, lower, upper, q_nominal)) of a scenario."""
    robot = _robot(scenario)
    y0, q_nominal = _start(scenario, robot, notes)
    chains = scenario_pose_chains(scenario, y0, _geometries(scenario, notes), step=step)
    return chains, (robot.X_6C, robot.lower, robot.upper, q_nominal)


def current_reach(scenario: Scenario, *, step: float = 0.05) -> ReachReport:
    """The reach along the scenario's poses at its own placement (what ``place`` prints as the current one).

    Raises:
        UnreachablePoseError: the start pose cannot be reached.
    """
    chains, (X_6C, lower, upper, q_nominal) = _chains_and_limits(scenario, step, [])
    offset, yaw = scenario.task_frame.offset, scenario.task_frame.yaw
    return reach_along(chains, X_0T_of(offset, yaw), X_6C, lower, upper, q_nominal, band=JOINT_LIMIT_BAND)


def _evaluated(chains, offset, yaw, limits) -> tuple[Placement, ReachReport | None, str]:
    """(the placement with its margin along the full chains, the reach report, a problem)."""
    X_6C, lower, upper, q_nominal = limits
    placement = Placement(tuple(float(v) + 0.0 for v in offset), float(yaw) + 0.0, -math.inf)
    try:
        report = reach_along(chains, X_0T_of(offset, yaw), X_6C, lower, upper, q_nominal, band=JOINT_LIMIT_BAND)
    except UnreachablePoseError as error:
        return placement, None, f"the start pose cannot be reached: {error}"
    return dataclasses.replace(placement, margin=report.margin), report, ""


def _placement_text(p: Placement) -> str:
    return f"offset [{p.offset[0]:.4f}, {p.offset[1]:.4f}, {p.offset[2]:.4f}] m, yaw {p.yaw:.4f} rad"


def format_report(result: PlaceResult) -> str:
    """The lines ``drake-hfp place`` prints."""
    scenario = result.scenario
    chain = result.chains[0]
    lines = [
        f"scenario: {scenario.source_path or ''} ({type(scenario.controller).__name__})",
        f"poses: the start and the path every {chain.times[1] - chain.times[0] if len(chain.times) > 1 else 0:g}"
        f" s to t = {chain.times[-1]:.2f} s ({len(chain.times)} samples)",
    ]
    for c in result.chains:
        contact = np.flatnonzero(c.kinds == "contact")
        if contact.size:
            lines.append(
                f"  {c.name}: {contact.size} contact poses (ball on a surface) from t = {c.times[contact[0]]:.2f} s"
            )
    lines += [f"note: {note}" for note in result.notes]
    current = result.current_report.describe() if result.current_report else result.current_problem
    lines.append(f"current placement: {_placement_text(result.current)}")
    lines.append(f"  {current}")
    if result.best_report is result.current_report:
        lines.append("best placement: the current one (the search found none better)")
    else:
        lines.append(f"best placement: {_placement_text(result.best)}")
        lines.append(f"  {result.best_report.describe()}")
    if result.best.margin < 0:
        lines.append("no placement in the searched range keeps every joint within its limits along these poses")
    return "\n".join(lines)


def _pose_at(result: PlaceResult, chain_name: str, t: float) -> str:
    """'y = (x, y, z, O, A, T) in T' of a chain's pose at time t."""
    for chain in result.chains:
        if chain.name == chain_name:
            k = int(np.argmin(np.abs(chain.times - t)))
            y = pose_to_y(RigidTransform(chain.X_TC[k]))
            return "y = (" + ", ".join(f"{v:.4f}" for v in y) + ") in T"
    return "its pose"


def no_placement_message(result: PlaceResult) -> str | None:
    """Why no placement fits (which pose fails, by how much, what to change); None when the best one fits."""
    if result.best.margin >= 0:
        return None
    report = result.best_report
    if report is None:  # the start itself is out of reach at every placement tried
        failing = result.current_problem
    elif not math.isfinite(report.margin):
        failing = (
            f"the pose at t = {report.t:.2f} s ({report.chain}, {report.kind} pose, "
            f"{_pose_at(result, report.chain, report.t)}) is {report.message}"
        )
    else:
        failing = (
            f"at the best placement ({_placement_text(result.best)}) the pose at t = {report.t:.2f} s "
            f"({report.chain}, {report.kind} pose, {_pose_at(result, report.chain, report.t)}) puts joint "
            f"{report.joint} at {math.degrees(report.q):.1f}°, {abs(math.degrees(report.margin)):.1f}° "
            f"({abs(report.margin):.3f} rad) beyond its limit {math.degrees(report.limit):.1f}°"
        )
    return (
        f"no task-frame placement in the searched range keeps every joint within its limits: {failing}; "
        f"change the path, the start or the surfaces, or search wider (--span, --z-span)"
    )


# ----------------------------------------------------------------------------
# Writing the YAML


def check_writable(scenario: Scenario) -> None:
    """Refuses a scenario whose start is given as joint angles: another task frame would move its start pose in T.

    Raises:
        DrakeHfpError: naming the file and ``start.q``.
    """
    if scenario.start.q is not None:
        raise DrakeHfpError(
            f"{scenario.source_path or 'the scenario'}: start.q: the start is given as joint angles, so "
            f"another task frame would move the start pose in T; give the start as start.pose (drake-hfp place "
            f"without --write prints the pose of these angles) and place again"
        )


def write_task_frame(path: pathlib.Path, scenario: Scenario, placement: Placement, *, note: str = "") -> None:
    """Sets ``task_frame`` in the scenario file ``path`` to the placement, everything else kept verbatim.

    Args:
        path: the scenario's YAML file.
        scenario: the scenario loaded from it (to check the file against after writing).
        placement: the new offset and yaw.
        note: an end-of-line comment for the yaw line (replaces an earlier ``drake-hfp place`` one).

    Raises:
        DrakeHfpError: the scenario starts from joint angles, or the file cannot be edited in place.
    """
    check_writable(scenario)
    set_task_frame(path, scenario, list(placement.offset), placement.yaw, note=note)
