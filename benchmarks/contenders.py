"""Free motion: the thesis §5.2 circle, contenders (a)-(e) built from the same pieces.

(a) the bare plant with a constant torque, (b) Drake's C++
InverseDynamicsController on the IK joint trajectory, (c) JointComputedTorque,
(d) ToolComputedTorque, (e) ToolHybrid with its force loop idle. No loggers, no
Meshcat, no safety monitor. The contenders run in turn (a, b, c, d, e, a, b,
...) so that drift of the machine affects all; then one extra, separately timed
run per Python controller measures its own cost per update.
"""

import dataclasses
import gc
import statistics
import time

import numpy as np

from benchmarks.measure import UpdateTimer, bench_scenario, load_average, median, note, stats, timer_overhead_us

FREE_CONTENDERS = {  # key: (short name, one-line description)
    "a": ("floor", "plant alone, constant torque (gravity compensation at q0): the physical floor"),
    "b": ("idc", "Drake C++ InverseDynamicsController on the IK joint trajectory (kp 400, kd 40, ki 0)"),
    "c": ("joint_ct", "JointComputedTorque (Python) on the same joint trajectory"),
    "d": ("tool_ct", "ToolComputedTorque (Python) on TaskSpaceTrajectorySource(ThesisCircle)"),
    "e": ("tool_hybrid", "ToolHybrid (Python), zero wrench, f_des = 10 N: force loop idle"),
}


@dataclasses.dataclass
class FreeSetup:
    """What every free-motion contender shares: plant settings, task frame, start and path."""

    scenario: object
    plant_config: object
    X_ST: object
    q0: np.ndarray
    trajectory: object  # TaskTrajectory (the circle in T)
    q_traj: object  # PiecewisePolynomial: IK of the circle at 100 Hz, C2 spline
    ik_time_s: float


@dataclasses.dataclass
class Contender:
    diagram: object
    plant: object
    robot: object
    controller: object | None  # the Python controller (None for a and b)
    build_time_s: float = 0.0


def make_free_setup(joint_trajectory: bool = True) -> FreeSetup:
    from pydrake.multibody.plant import MultibodyPlantConfig

    from drake_hfp.planning.plan import initial_joint_angles, joint_trajectory_by_ik, task_frame_placement
    from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant, pose_to_y
    from drake_hfp.trajectories.trajectory import TaskTrajectory

    scenario = bench_scenario("circle_tool_ct")
    plant_config = MultibodyPlantConfig(
        time_step=1e-3, discrete_contact_approximation="sap", contact_model="hydroelastic_with_fallback"
    )
    for field in ("time_step", "discrete_contact_approximation", "contact_model"):
        if getattr(plant_config, field) != getattr(scenario.plant, field):
            raise RuntimeError(
                f"circle_tool_ct's plant.{field} is {getattr(scenario.plant, field)!r}, the "
                f"benchmark's {getattr(plant_config, field)!r}: update the benchmark"
            )
    X_ST, _ = task_frame_placement(scenario)
    kinematics = RobotKinematics(make_robot_plant(X_ST=X_ST))
    q0 = initial_joint_angles(scenario, kinematics)
    y0 = pose_to_y(kinematics.X_TC(q0), near=scenario.start.pose[3:] if scenario.start.pose else None)
    trajectory = TaskTrajectory(y0, scenario.trajectory)
    t0 = time.perf_counter()
    q_traj = joint_trajectory_by_ik(trajectory, kinematics, q0) if joint_trajectory else None
    return FreeSetup(scenario, plant_config, X_ST, q0, trajectory, q_traj, time.perf_counter() - t0)


def _robot_in_plant(builder, setup: FreeSetup):
    from pydrake.multibody.plant import AddMultibodyPlant

    from drake_hfp.robots.puma560.model import add_puma560

    plant, _ = AddMultibodyPlant(setup.plant_config, builder)
    robot = add_puma560(plant, X_ST=setup.X_ST, ball=setup.scenario.ball)
    plant.Finalize()
    return plant, robot


def build_floor(setup: FreeSetup) -> Contender:
    """(a) The plant alone with a constant torque: gravity compensation at q0."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    builder = DiagramBuilder()
    plant, robot = _robot_in_plant(builder, setup)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, robot.instance, setup.q0)
    B = plant.MakeActuationMatrix()  # v = B u (a permutation for this robot)
    u = np.linalg.lstsq(B, -plant.CalcGravityGeneralizedForces(ctx), rcond=None)[0]
    source = builder.AddNamedSystem("torque", ConstantVectorSource(u))
    builder.Connect(source.get_output_port(), plant.get_actuation_input_port(robot.instance))
    return Contender(builder.Build(), plant, robot, None)


def add_idc_on_joint_path(builder, plant, robot, X_ST, q_traj):
    """Drake's C++ InverseDynamicsController (the Python controllers' joint gains) tracking q_traj.

    Returns the controller's model (a robot-only plant): keep it alive as long
    as the diagram, the IDC holds a non-owned reference to its plant.
    """
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.primitives import TrajectorySource

    from drake_hfp.robots.puma560.model import make_robot_plant
    from drake_hfp.systems.controllers.joint_ct import JointComputedTorqueConfig

    gains = JointComputedTorqueConfig().gains  # the same gains as the Python controllers
    model = make_robot_plant(X_ST=X_ST)
    idc = builder.AddNamedSystem(
        "controller",
        InverseDynamicsController(
            model.plant, kp=gains.kp_array, ki=np.zeros(6), kd=gains.kv_array, has_reference_acceleration=True
        ),
    )
    desired_state = builder.AddNamedSystem(
        "joint_state_des", TrajectorySource(q_traj, output_derivative_order=1)
    )  # (q_des, qdot_des)
    desired_acceleration = builder.AddNamedSystem("joint_qddot_des", TrajectorySource(q_traj.MakeDerivative(2)))
    builder.Connect(plant.get_state_output_port(robot.instance), idc.get_input_port_estimated_state())
    builder.Connect(desired_state.get_output_port(), idc.get_input_port_desired_state())
    builder.Connect(desired_acceleration.get_output_port(), idc.get_input_port_desired_acceleration())
    builder.Connect(idc.get_output_port_generalized_force(), plant.get_actuation_input_port(robot.instance))
    return model


def build_idc(setup: FreeSetup) -> Contender:
    """(b) Drake's C++ InverseDynamicsController on the joint trajectory (IK at 100 Hz, splined)."""
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, robot = _robot_in_plant(builder, setup)
    model = add_idc_on_joint_path(builder, plant, robot, setup.X_ST, setup.q_traj)
    contender = Contender(builder.Build(), plant, robot, None)
    contender.keep_alive = model
    return contender


def _python_controller(builder, plant, robot, controller) -> None:
    builder.Connect(plant.get_state_output_port(robot.instance), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(robot.instance))


def build_joint_ct(setup: FreeSetup) -> Contender:
    """(c) JointComputedTorque on the same joint trajectory, wired as build_diagram does."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource

    from drake_hfp.control.model import ControllerModel
    from drake_hfp.systems.controllers.joint_ct import JointComputedTorque, JointComputedTorqueConfig

    builder = DiagramBuilder()
    plant, robot = _robot_in_plant(builder, setup)
    controller = builder.AddNamedSystem(
        "controller", JointComputedTorque(ControllerModel(setup.X_ST), JointComputedTorqueConfig())
    )
    _python_controller(builder, plant, robot, controller)
    for k, name in enumerate(("q_des", "qdot_des", "qddot_des")):
        traj = setup.q_traj if k == 0 else setup.q_traj.MakeDerivative(k)
        src = builder.AddNamedSystem(f"joint_{name}", TrajectorySource(traj))
        builder.Connect(src.get_output_port(), controller.GetInputPort(name))
    return Contender(builder.Build(), plant, robot, controller)


def _task_source(builder, setup, controller) -> None:
    from drake_hfp.systems.sources.trajectory_source import TaskSpaceTrajectorySource

    source = builder.AddNamedSystem("trajectory", TaskSpaceTrajectorySource(setup.trajectory))
    for name in ("y_des", "ydot_des", "yddot_des"):
        builder.Connect(source.GetOutputPort(name), controller.GetInputPort(name))


def build_tool_ct(setup: FreeSetup) -> Contender:
    """(d) ToolComputedTorque on TaskSpaceTrajectorySource(ThesisCircle), wrench port unconnected."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_hfp.control.model import ControllerModel
    from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig

    builder = DiagramBuilder()
    plant, robot = _robot_in_plant(builder, setup)
    config = setup.scenario.controller
    if not isinstance(config, ToolComputedTorqueConfig):
        config = ToolComputedTorqueConfig()
    controller = builder.AddNamedSystem("controller", ToolComputedTorque(ControllerModel(setup.X_ST), config))
    _python_controller(builder, plant, robot, controller)
    _task_source(builder, setup, controller)
    return Contender(builder.Build(), plant, robot, controller)


def build_tool_hybrid(setup: FreeSetup, model=None) -> Contender:
    """(e) ToolHybrid in free motion: zero wrench, f_des = 10 N (the force loop stays idle).

    ``model``: the controller's model (default a ControllerModel of the setup's task frame).
    """
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_hfp.control.model import ControllerModel
    from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid, ToolHybridConfig

    builder = DiagramBuilder()
    plant, robot = _robot_in_plant(builder, setup)
    model = model or ControllerModel(setup.X_ST)
    controller = builder.AddNamedSystem("controller", ToolHybrid(model, ToolHybridConfig()))
    _python_controller(builder, plant, robot, controller)
    _task_source(builder, setup, controller)
    for port, value in (("wrench_C", np.zeros(6)), ("f_des", [10.0]), ("f_des_dot", [0.0])):
        src = builder.AddNamedSystem(f"const_{port}", ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(src.get_output_port(), controller.GetInputPort(port))
    return Contender(builder.Build(), plant, robot, controller)


BUILDERS = {"a": build_floor, "b": build_idc, "c": build_joint_ct, "d": build_tool_ct, "e": build_tool_hybrid}


def run_free(contender: Contender, setup: FreeSetup, duration: float, timer: bool = False) -> dict:
    """One run: Initialize(), then AdvanceTo(duration) timed with perf_counter."""
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(contender.diagram)
    context = simulator.get_mutable_context()
    plant_context = contender.plant.GetMyMutableContextFromRoot(context)
    contender.plant.SetPositions(plant_context, contender.robot.instance, setup.q0)
    update_timer = UpdateTimer(contender.controller) if timer else None
    try:
        simulator.Initialize()
        gc.collect()
        cpu = time.process_time()
        start = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - start
        cpu = time.process_time() - cpu
    finally:
        if update_timer is not None:
            update_timer.remove()
    X_TC = contender.plant.CalcRelativeTransform(plant_context, contender.robot.task, contender.robot.tool_tip)
    p_des = setup.trajectory.eval(duration)[0][:3]
    out = {
        "wall_s": wall,
        "cpu_s": cpu,
        "steps": int(simulator.get_num_steps_taken()),
        "discrete_updates": int(simulator.get_num_discrete_updates()),
        "final_position_error_m": float(np.linalg.norm(X_TC.translation() - p_des)),
    }
    if update_timer is not None:
        out["controller_update"] = update_timer.summary()
    return out


def bench_free(keys: list[str], duration: float, reps: int, quiet: bool) -> dict:
    load_before = load_average()
    t_group = time.perf_counter()
    setup = make_free_setup()
    note(
        f"free motion: circle_tool_ct placement, {duration:g} s simulated, {reps} repetition(s); "
        f"IK of the joint trajectory {setup.ik_time_s:.2f} s",
        quiet,
    )
    contenders, errors = {}, {}
    for key in keys:
        t0 = time.perf_counter()
        try:
            contenders[key] = BUILDERS[key](setup)
            contenders[key].build_time_s = time.perf_counter() - t0
        except Exception as error:  # keep the others; the report shows it
            errors[key] = f"{type(error).__name__}: {error}"
            note(f"  ({key}) build failed: {errors[key]}", quiet)
    runs = {key: [] for key in contenders}
    order = []
    for rep in range(reps):
        for key, contender in contenders.items():
            if key in errors:
                continue
            try:
                result = run_free(contender, setup, duration)
            except Exception as error:
                errors[key] = f"{type(error).__name__}: {error}"
                note(f"  ({key}) run failed: {errors[key]}", quiet)
                continue
            runs[key].append(result)
            order.append(key)
            note(
                f"  rep {rep + 1} ({key}) {FREE_CONTENDERS[key][0]:12s} {result['wall_s']:7.3f} s  "
                f"{duration / result['wall_s']:6.2f}x real time",
                quiet,
            )
    timing = {}
    for key, contender in contenders.items():
        if contender.controller is None or key in errors:
            continue
        try:
            result = run_free(contender, setup, duration, timer=True)
            timing[key] = {"wall_s_with_timer": result["wall_s"], **result["controller_update"]}
            summary = result["controller_update"]
            if summary.get("count"):
                note(
                    f"  timing ({key}) {FREE_CONTENDERS[key][0]:12s} {summary['mean_us']:7.1f} us mean, "
                    f"{summary['median_us']:7.1f} us median per update",
                    quiet,
                )
        except Exception as error:
            timing[key] = {"count": 0, "note": f"{type(error).__name__}: {error}"}

    steps = round(duration / setup.plant_config.time_step)
    results = {}
    floor = [r["wall_s"] for r in runs.get("a", [])]
    ref = [r["wall_s"] for r in runs.get("b", [])]
    for key in keys:
        name, description = FREE_CONTENDERS[key]
        walls = [r["wall_s"] for r in runs.get(key, [])]
        entry = {
            "name": name,
            "description": description,
            "error": errors.get(key),
            "build_time_s": contenders[key].build_time_s if key in contenders else None,
            "wall_s": walls,
            "wall": stats(walls),
            "rtf_median": duration / median(walls) if walls else None,
            "cpu_over_wall_median": median([r["cpu_s"] / r["wall_s"] for r in runs.get(key, [])]),
            "step_us_median": median(walls) / steps * 1e6 if walls else None,
            "steps_taken": runs[key][0]["steps"] if runs.get(key) else None,
            "discrete_updates": runs[key][0]["discrete_updates"] if runs.get(key) else None,
            "final_position_error_m": runs[key][-1]["final_position_error_m"] if runs.get(key) else None,
            "num_continuous_states": (contenders[key].diagram.num_continuous_states() if key in contenders else None),
        }
        if walls and len(ref) == len(walls):
            ratios = [w / r for w, r in zip(walls, ref)]
            entry["ratio_to_b"] = ratios
            entry["ratio_to_b_median"] = statistics.median(ratios)
        if walls and len(floor) == len(walls):
            entry["over_floor_us_per_step"] = statistics.median([(w - f) / steps * 1e6 for w, f in zip(walls, floor)])
        if key in timing:
            entry["controller_update"] = timing[key]
        results[key] = entry
    return {
        "scenario": "circle_tool_ct (task-frame placement, start, path)",
        "duration_s": duration,
        "reps": reps,
        "steps": steps,
        "order": order,
        "ik_time_s": setup.ik_time_s,
        "timer_overhead_us": timer_overhead_us(),
        "contenders": results,
        "load_before": load_before,
        "load_after": load_average(),
        "elapsed_s": time.perf_counter() - t_group,
    }
