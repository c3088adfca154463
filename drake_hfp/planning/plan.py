"""The run's checks and planning, before its Diagram is built (drake_hfp.station builds it).

:func:`plan_run` takes a scenario to what its Diagram needs, before any of it is
built (a frozen :class:`RunPlan`): the task frame's placement, the surfaces made ready
for the plant (:func:`drake_hfp.surfaces.registration.prepare_surface`), the arm's
kinematics on a plant of its own, the start joint angles q0 (IK of the start pose,
:func:`initial_joint_angles`), the start pose y0 and the task trajectory from
it, and the warnings found on the way. On the way it checks that the ball
starts clear of the surfaces (:func:`check_start_clear_of_surfaces`), that a
computed-torque controller's free-motion path is reachable and away from
singularities (:func:`check_free_motion_path`, by the IK walk
:func:`ik_along`), and, for a hybrid, that the predicted contact poses
(:func:`drake_hfp.planning.predicted_path.predict_poses`) keep clear of the joint
limits (:func:`check_hybrid_path_reach`, a warning only). The joint-space
controller's IK spline is :func:`joint_trajectory_by_ik`.
"""

import contextlib
import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from drake_hfp.common.errors import DrakeHfpError, ModelError, ScenarioError
from drake_hfp.control.config import JOINT_CT, TASK_CT, TOOL_CT
from drake_hfp.control.hybrid_config import is_hybrid_config
from drake_hfp.planning.arm_placement import arm_reach_along
from drake_hfp.planning.predicted_path import predict_poses
from drake_hfp.planning.run_length import run_length_warnings
from drake_hfp.planning.search import reach_along, reach_warning
from drake_hfp.robots.arm import Arm
from drake_hfp.robots.ik import ArmKinematics, kinematics_of
from drake_hfp.robots.limits import JOINT_LIMIT_BAND
from drake_hfp.robots.loading import add_arm, make_arm_plant, placement_frame_in_base, size_scale
from drake_hfp.robots.puma560.model import RobotKinematics, pose_to_y
from drake_hfp.scenario.loading import scenario_folder
from drake_hfp.scenario.schema import Scenario
from drake_hfp.surfaces.descriptions import SurfaceError, SurfaceMeshError, UserMesh
from drake_hfp.surfaces.registration import PreparedSurface, prepare_surface
from drake_hfp.trajectories.trajectory import TaskTrajectory

__all__ = [
    "RunPlan",
    "plan_run",
    "add_scenario_arm",
    "planning_arm",
    "prepare_scenario_surfaces",
    "check_sensor_for_controller",
    "task_frame_placement",
    "initial_joint_angles",
    "joint_trajectory_by_ik",
    "ik_along",
    "check_start_clear_of_surfaces",
    "check_free_motion_path",
    "check_hybrid_path_reach",
]


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """A run's plan, made before its Diagram (:func:`plan_run`); the station builds from it and changes nothing.

    Attributes:
        X_ST: the task frame in the arm's placement frame S (the PUMA's shoulder, a user arm's base).
        X_WT: the task frame in the world.
        surfaces: the scenario's surfaces made ready for the plant (shapes, metrics geometry, repairs).
        kinematics: the arm's kinematics in T (the PUMA's closed form, or the numerical IK of any arm), on
            a plant of the arm alone.
        q0: the start joint angles (the simulation plant's default positions).
        y0: the start pose (p_TC, OAT), the trajectory's first point.
        trajectory: the task trajectory from y0.
        warnings: what the checks found that does not stop the run (repairs of user meshes, the reach of
            the predicted contact poses, a duration that cuts the path short).
        joint_trajectory: for the joint-space controller, the task trajectory by IK at 100 Hz, splined
            (:func:`joint_trajectory_by_ik`); None for the others.
    """

    X_ST: RigidTransform
    X_WT: RigidTransform
    surfaces: tuple[PreparedSurface, ...]
    kinematics: RobotKinematics | ArmKinematics
    q0: np.ndarray
    y0: np.ndarray
    trajectory: TaskTrajectory
    warnings: tuple[str, ...]
    joint_trajectory: PiecewisePolynomial | None = None


def plan_run(scenario: Scenario) -> RunPlan:
    """The start, the trajectory, the surfaces and the checks of a run, before any of its Diagram exists.

    Raises:
        ScenarioError: naming the field (the robot model, a surface, the start pose or joint angles, the
            path, the sensor).
    """
    X_ST, X_WT = task_frame_placement(scenario)
    kinematics = kinematics_of(planning_arm(scenario, X_ST))
    surfaces = prepare_scenario_surfaces(scenario, X_WT)
    q0 = initial_joint_angles(scenario, kinematics)
    check_start_clear_of_surfaces(kinematics.X_TC(q0).translation(), surfaces, scenario.ball.radius)
    y0 = pose_to_y(kinematics.X_TC(q0), near=scenario.start.pose[3:] if scenario.start.pose else None)
    trajectory = TaskTrajectory(y0, scenario.trajectory, segments_name="trajectory", y0_name="start")
    check_free_motion_path(trajectory, kinematics, q0, scenario.controller)
    warnings = [f"surfaces[{i}].file: {note}" for i, prepared in enumerate(surfaces) for note in prepared.repairs]
    warnings += check_hybrid_path_reach(scenario, trajectory, kinematics, q0, surfaces)
    check_sensor_for_controller(scenario)
    warnings += run_length_warnings(scenario, trajectory)
    joint = joint_trajectory_by_ik(trajectory, kinematics, q0) if scenario.controller.KIND == JOINT_CT else None
    q0.setflags(write=False)
    return RunPlan(X_ST, X_WT, surfaces, kinematics, q0, y0, trajectory, tuple(warnings), joint)


@contextlib.contextmanager
def _robot_model_errors():
    """A bad robot model (ModelError) as a ScenarioError naming ``robot.*``."""
    try:
        yield
    except ModelError as error:
        raise ScenarioError(str(error)) from error


def add_scenario_arm(plant, scenario: Scenario, X_ST: RigidTransform) -> Arm:
    """The scenario's arm with its sensor and ball added to the plant; a bad model is a ScenarioError naming ``robot.*``."""
    with _robot_model_errors():
        return add_arm(plant, scenario.robot, X_ST=X_ST, ball=scenario.ball, source_dir=scenario_folder(scenario))


def planning_arm(scenario: Scenario, X_ST: RigidTransform) -> Arm:
    """The scenario's arm, sensor and ball alone in a plant of their own, for the plan's kinematics."""
    with _robot_model_errors():
        return make_arm_plant(scenario.robot, X_ST=X_ST, ball=scenario.ball, source_dir=scenario_folder(scenario))


def prepare_scenario_surfaces(scenario: Scenario, X_WT: RigidTransform) -> tuple[PreparedSurface, ...]:
    """The scenario's surfaces made ready for the plant; a bad one is a ScenarioError naming ``surfaces[i]``."""
    base_dir = scenario_folder(scenario)
    prepared = []
    for i, surface in enumerate(scenario.surfaces):
        file_field = ".file" if isinstance(surface, UserMesh) else ""
        try:
            prepared.append(prepare_surface(surface, X_WT, f"surface_{i}", base_dir=base_dir))
        except (SurfaceMeshError, RuntimeError) as error:  # our mesh checks, or Drake reading the mesh file
            raise ScenarioError(f"surfaces[{i}]{file_field}: {error}") from error
        except SurfaceError as error:
            raise ScenarioError(f"surfaces[{i}]: {error}") from error
    return tuple(prepared)


def check_sensor_for_controller(scenario: Scenario) -> None:
    """A hybrid controller needs the sensor's gravity compensation (a ScenarioError otherwise)."""
    if is_hybrid_config(scenario.controller) and not scenario.sensor.gravity_compensation:
        raise ScenarioError(
            "sensor.gravity_compensation must be true with a hybrid controller: it feeds the "
            "sensed wrench forward as the contact wrench (the tool's weight is in its model)"
        )


def task_frame_placement(scenario: Scenario) -> tuple[RigidTransform, RigidTransform]:
    """(X_ST, X_WT): the task frame in the arm's placement frame S (the PUMA's shoulder, a user arm's base) and in the world."""
    cfg = scenario.task_frame
    X_ST = RigidTransform(RotationMatrix.MakeZRotation(cfg.yaw), np.asarray(cfg.offset, dtype=float))
    X_WS = placement_frame_in_base(scenario.robot)  # base at the world origin
    return X_ST, X_WS @ X_ST


def initial_joint_angles(scenario: Scenario, kinematics: RobotKinematics) -> np.ndarray:
    """q0 from the start pose (IK) or the given joint angles, inside the joint limits."""
    start = scenario.start
    if start.q is not None:
        q0 = np.asarray(start.q, dtype=float)
        lower, upper = kinematics.q_lower, kinematics.q_upper
        if q0.shape != lower.shape:
            raise ScenarioError(f"start.q: needs {lower.size} joint angles (one per arm joint); got {q0.size}")
        bad = [
            f"q{i + 1} = {q0[i]:.4f} rad not in [{lower[i]:.4f}, {upper[i]:.4f}]"
            for i in range(lower.size)
            if not lower[i] <= q0[i] <= upper[i]
        ]
        if bad:
            raise ScenarioError(f"start.q: joint(s) outside their limits: {'; '.join(bad)}")
        return q0
    n = kinematics.q_lower.size
    if start.q_nominal is not None and len(start.q_nominal) != n:
        raise ScenarioError(f"start.q_nominal: needs {n} joint angles (one per arm joint); got {len(start.q_nominal)}")
    try:
        return kinematics.ik(start.pose, q_nominal=start.q_nominal)
    except Exception as error:
        raise ScenarioError(f"start.pose: {error}") from None


def check_start_clear_of_surfaces(p_TC: np.ndarray, surfaces: list, radius: float) -> None:
    """The ball must not start inside a surface's material (a clear error otherwise)."""
    for i, handle in enumerate(surfaces):
        if handle.geometry is None:
            continue
        d = float(handle.geometry.signed_distance(p_TC))
        if d < radius:
            raise ScenarioError(
                f"start: the ball (centre {np.round(p_TC, 4).tolist()} m in T, radius {radius} m) starts "
                f"{radius - d:.4f} m inside surfaces[{i}] ({type(handle.surface).__name__}); start it off the "
                f"surface and approach with a Line segment"
            )


def ik_along(trajectory: TaskTrajectory, kinematics: RobotKinematics, q0: np.ndarray, step: float):
    """(times, joint angles) along the trajectory every ``step`` s, each IK nearest the previous.

    Raises:
        ScenarioError: naming the first time whose pose cannot be reached.
    """
    times = np.arange(0.0, trajectory.end_time + step, step)
    qs = [q0]
    for t in times[1:]:
        try:
            qs.append(kinematics.ik(trajectory.eval(t)[0], q_nominal=qs[-1]))
        except DrakeHfpError as error:
            raise ScenarioError(f"trajectory: the desired pose at t = {t:.2f} s cannot be reached: {error}") from None
    return times, np.array(qs)


def check_free_motion_path(
    trajectory: TaskTrajectory, kinematics: RobotKinematics, q0: np.ndarray, controller_config, *, step: float = 0.05
) -> None:
    """For the task- and tool-space computed-torque controllers (free motion: the desired path is the path).

    Every pose along the trajectory (every ``step`` seconds) must be reachable
    within the joint limits on the branch of q0, and the tool Jacobian must not
    come near singular: |det J| below a tenth of the controller's damping
    threshold means the damped inverse would not track the path there. The
    joint-space controller's path is checked by :func:`joint_trajectory_by_ik`
    (its own IK walk), and the hybrid controllers not at all: in contact they
    leave the desired path (the tool turns onto the surface normal).
    """
    if controller_config.KIND not in (TASK_CT, TOOL_CT):
        return
    floor = 0.1 * controller_config.dls.manipulability_threshold * size_scale(kinematics.robot) ** 3
    for t, q in zip(*ik_along(trajectory, kinematics, q0, step)):
        w = kinematics.manipulability(q)
        if w < floor:
            raise ScenarioError(
                f"trajectory: at t = {t:.2f} s the path passes a robot singularity (|det J| = {w:.2e} < {floor:.1e});"
                f" the controller cannot track it there — move the path or the task frame"
            )


def check_hybrid_path_reach(
    scenario: Scenario,
    trajectory: TaskTrajectory,
    kinematics: RobotKinematics,
    q0: np.ndarray,
    surfaces: list,
    *,
    step: float = 0.1,
) -> list[str]:
    """For the hybrid controllers: warnings (not errors) when the predicted poses come within 1° of a joint limit.

    The poses are those :func:`drake_hfp.planning.predicted_path.predict_poses` expects
    (the path, and on the surfaces the ball resting on them with the tool on
    the normal), every ``step`` s, walked by IK from q0 on its branch as
    ``drake-hfp place`` does. Only a warning: the surface may differ from
    what the prediction assumes.
    """
    if not is_hybrid_config(scenario.controller):
        return []
    geometries = [handle.geometry for handle in surfaces if handle.geometry is not None]
    chains = predict_poses(
        trajectory, scenario.controller, geometries, scenario.ball.radius, duration=scenario.duration, step=step
    )
    if isinstance(kinematics, RobotKinematics):  # the PUMA's closed form, all poses at once
        report = reach_along(
            chains,
            kinematics.X_BT.GetAsMatrix4(),
            kinematics.X_6C.GetAsMatrix4(),
            kinematics.q_lower,
            kinematics.q_upper,
            q_start=q0,
            band=JOINT_LIMIT_BAND,
        )
    else:
        # the arm's numerical IK in T, pose after pose, with the run's default restarts where one fails
        walks = arm_reach_along(
            kinematics.solver, RigidTransform(), chains, q_start=q0, band=JOINT_LIMIT_BAND, starts=16
        )
        report = walks.report
    warning = reach_warning(report, JOINT_LIMIT_BAND)
    return [warning] if warning else []


def joint_trajectory_by_ik(trajectory: TaskTrajectory, kinematics: RobotKinematics, q0: np.ndarray):
    """IK of the task trajectory at 100 Hz, splined (for the joint-space controller)."""
    times, qs = ik_along(trajectory, kinematics, q0, 0.01)
    n = qs.shape[1]
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, qs.T, np.zeros(n), np.zeros(n))
