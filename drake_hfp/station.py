"""Scenario + plan → Drake Diagram (docs/running.md, "Python API").

:func:`build_station` builds, from a scenario and its plan (:func:`drake_hfp.planning.plan.plan_run`,
made before), the Diagram with named subsystems:

* ``plant``/``scene_graph``: the arm with the scenario's sensor and ball, and the
  unknown surfaces welded to the world; the plan's q0 is the plant's default posture;
* ``trajectory`` (TaskSpaceTrajectorySource), ``force_profile``
  (ForceProfileSource), ``ft_sensor`` (ForceTorqueSensor), ``controller`` (one
  of the five, with its own robot-only model), ``contact_truth`` (ground
  truth for logs only), ``safety_screen`` (the linear safety limits in C++,
  read by the run's monitor, drake_hfp.run.monitor);
* VectorLogSinks sampled every control period, and optionally Meshcat (its
  camera framed on the robot and the surfaces, drake_hfp.common.meshcat_view).

It returns a frozen :class:`Station`, which nothing changes afterwards. :func:`build_diagram`
is the two steps in one, plan then build. For the joint computed-torque controller the
plan's joint trajectory (IK of the task trajectory at 100 Hz, a C2 spline) drives it.
The sensed wrench goes to the hybrid controllers only (the computed-torque
controllers run in free motion); they feed it forward as the contact wrench,
so the sensor must compensate the tool's weight, which their model already
holds.
"""

import dataclasses
import pathlib

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource

from drake_hfp.common.errors import DrakeHfpError, ScenarioError
from drake_hfp.common.meshcat_view import frame_work_cell
from drake_hfp.common.resources import PACKAGE_DIR
from drake_hfp.control.model import ControllerModel
from drake_hfp.planning.plan import RunPlan, add_scenario_arm, plan_run
from drake_hfp.robots.arm import Arm
from drake_hfp.scenario.loading import scenario_folder
from drake_hfp.scenario.schema import Scenario
from drake_hfp.surfaces.registration import register_surface
from drake_hfp.systems.controllers.joint_ct import JointComputedTorque, JointComputedTorqueConfig
from drake_hfp.systems.controllers.task_ct import TaskComputedTorque, TaskComputedTorqueConfig
from drake_hfp.systems.controllers.task_hybrid import TaskHybrid, TaskHybridConfig
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig
from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid, ToolHybridConfig
from drake_hfp.systems.safety_screen import SafetyScreen
from drake_hfp.systems.sensors.contact_truth import ContactGroundTruth
from drake_hfp.systems.sensors.ft_sensor import ForceTorqueSensor, ForceTorqueSensorConfig
from drake_hfp.systems.sources.force_profile import ForceProfileSource
from drake_hfp.systems.sources.trajectory_source import TaskSpaceTrajectorySource
from drake_hfp.trajectories.trajectory import TaskTrajectory

__all__ = ["Station", "build_station", "build_diagram", "make_controller", "controller_config", "CONTROLLERS"]

CONTROLLERS = {
    JointComputedTorqueConfig: JointComputedTorque,
    TaskComputedTorqueConfig: TaskComputedTorque,
    ToolComputedTorqueConfig: ToolComputedTorque,
    TaskHybridConfig: TaskHybrid,
    ToolHybridConfig: ToolHybrid,
}


@dataclasses.dataclass(frozen=True)
class Station:
    """The built Diagram, its plan, and the handles a run needs; nothing changes it once built.

    The start posture q0 is the plant's default (a context made from the diagram starts there).
    """

    diagram: object
    plant: object
    scene_graph: object
    robot: Arm
    controller: object
    surfaces: tuple
    loggers: dict
    meshcat: Meshcat | None
    plan: RunPlan

    @property
    def q0(self) -> np.ndarray:
        return self.plan.q0

    @property
    def y0(self) -> np.ndarray:
        return self.plan.y0

    @property
    def X_WT(self) -> RigidTransform:
        return self.plan.X_WT

    @property
    def trajectory(self) -> TaskTrajectory:
        return self.plan.trajectory

    @property
    def warnings(self) -> tuple[str, ...]:
        return self.plan.warnings


def make_controller(config, model: ControllerModel):
    """The controller LeafSystem for a controller config (picked by its type)."""
    return CONTROLLERS[type(config)](model, config)


def controller_config(scenario: Scenario):
    """The scenario's controller config, a wrench normal's null ball fields filled from the scenario's ball."""
    config = scenario.controller
    normal = getattr(config, "wrench_normal", None)
    if normal is None:
        return config
    ball = scenario.ball
    filled = dataclasses.replace(
        normal,
        ball_radius=ball.radius if normal.ball_radius is None else normal.ball_radius,
        ball_modulus=ball.hydroelastic_modulus if normal.ball_modulus is None else normal.ball_modulus,
    )
    return dataclasses.replace(config, wrench_normal=filled)


def sensor_config(scenario: Scenario) -> ForceTorqueSensorConfig:
    """The sensor's options with its noise seed drawn from (scenario.seed, sensor.seed)."""
    seed = int(np.random.SeedSequence([scenario.seed, scenario.sensor.seed]).generate_state(1)[0])
    return dataclasses.replace(scenario.sensor, seed=seed)


def build_diagram(scenario: Scenario, *, meshcat: Meshcat | None = None) -> Station:
    """Plans the run, then builds its station: :func:`build_station` of :func:`~drake_hfp.planning.plan.plan_run`.

    Raises:
        ScenarioError: naming the field, for a mistake :func:`~drake_hfp.scenario.loading.load_scenario`
            cannot see (a mesh file, the start pose, the path). A ValueError or RuntimeError
            raised by drake_hfp's own code or a Drake call in it (a check the loader missed)
            becomes a ScenarioError too, with the original as its ``__cause__`` (``--debug``
            shows both tracebacks); any other exception, or one raised inside another library,
            propagates unchanged.
    """
    try:
        return build_station(scenario, plan_run(scenario), meshcat=meshcat)
    except DrakeHfpError:
        raise
    except (ValueError, RuntimeError) as error:
        if not _raised_in_drake_hfp(error):
            raise
        raise ScenarioError(
            f"building the diagram: {type(error).__name__}: {error} (--debug shows the traceback)".replace("\n", " ")
        ) from error


def _raised_in_drake_hfp(error: BaseException) -> bool:
    """True when the innermost Python frame of the traceback is drake_hfp code (a check, or a call into Drake)."""
    tb = error.__traceback__
    while tb.tb_next is not None:
        tb = tb.tb_next
    return pathlib.Path(tb.tb_frame.f_code.co_filename).resolve().is_relative_to(PACKAGE_DIR.resolve())


def build_station(scenario: Scenario, plan: RunPlan, *, meshcat: Meshcat | None = None) -> Station:
    """The simulation Diagram of a scenario from its plan (see the module docstring), q0 the plant's default."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    robot = add_scenario_arm(plant, scenario, plan.X_ST)
    surfaces = tuple(register_surface(plant, prepared) for prepared in plan.surfaces)
    plant.Finalize()
    q0, trajectory = plan.q0, plan.trajectory

    model = ControllerModel(
        plan.X_ST, scenario.controller_model, robot=scenario.robot, source_dir=scenario_folder(scenario), q_nominal=q0
    )
    controller = builder.AddNamedSystem("controller", make_controller(controller_config(scenario), model))
    sensor = builder.AddNamedSystem("ft_sensor", ForceTorqueSensor(plant, robot, sensor_config(scenario)))
    force = builder.AddNamedSystem("force_profile", ForceProfileSource(scenario.force, horizon=scenario.duration + 1.0))
    source = builder.AddNamedSystem("trajectory", TaskSpaceTrajectorySource(trajectory))
    (ball_geometry,) = plant.GetCollisionGeometriesForBody(robot.tool_tip.body())
    truth = builder.AddNamedSystem("contact_truth", ContactGroundTruth(plant, ball_geometry))

    state_port = plant.get_state_output_port(robot.instance)
    builder.Connect(state_port, controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(robot.instance))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    builder.Connect(plant.get_contact_results_output_port(), truth.GetInputPort("contact_results"))
    screen = builder.AddNamedSystem(  # read by the run's monitor
        "safety_screen", SafetyScreen(plant, robot, controller.model.effort_limits, scenario.safety)
    )
    builder.Connect(state_port, screen.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("actuation"), screen.GetInputPort("actuation"))
    builder.Connect(truth.GetOutputPort("contact"), screen.GetInputPort("contact"))
    if isinstance(controller, JointComputedTorque):
        q_traj = plan.joint_trajectory
        for k, name in enumerate(("q_des", "qdot_des", "qddot_des")):
            traj = q_traj if k == 0 else q_traj.MakeDerivative(k)
            src = builder.AddNamedSystem(f"joint_{name}", TrajectorySource(traj))
            builder.Connect(src.get_output_port(), controller.GetInputPort(name))
    else:
        for name in ("y_des", "ydot_des", "yddot_des"):
            builder.Connect(source.GetOutputPort(name), controller.GetInputPort(name))
    if controller.HasInputPort("f_des"):  # the hybrids: the sensed wrench is the contact wrench
        builder.Connect(sensor.GetOutputPort("wrench_C"), controller.GetInputPort("wrench_C"))
    if controller.HasInputPort("f_des"):
        builder.Connect(force.GetOutputPort("f_des"), controller.GetInputPort("f_des"))
        builder.Connect(force.GetOutputPort("f_des_dot"), controller.GetInputPort("f_des_dot"))

    period = controller.period
    loggers = {
        "state": LogVectorOutput(state_port, builder, period),
        "tau": LogVectorOutput(controller.GetOutputPort("actuation"), builder, period),
        "clipped": LogVectorOutput(controller.GetOutputPort("torque_clipped"), builder, period),
        "wrench_C": LogVectorOutput(sensor.GetOutputPort("wrench_C"), builder, period),
        "wrench_S": LogVectorOutput(sensor.GetOutputPort("wrench_S"), builder, period),
        "f_des": LogVectorOutput(force.GetOutputPort("f_des"), builder, period),
        "y_des": LogVectorOutput(source.GetOutputPort("y_des"), builder, period),
        "ydot_des": LogVectorOutput(source.GetOutputPort("ydot_des"), builder, period),
        "contact": LogVectorOutput(truth.GetOutputPort("contact"), builder, period),
    }
    if controller.HasOutputPort("mode"):
        loggers["mode"] = LogVectorOutput(controller.GetOutputPort("mode"), builder, period)

    if meshcat is not None:
        params = MeshcatVisualizerParams(role=Role.kIllustration, prefix="visual")
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
        ContactVisualizer.AddToBuilder(
            builder, plant, meshcat, ContactVisualizerParams(newtons_per_meter=100.0, radius=0.003)
        )

    plant.SetDefaultPositions(robot.instance, q0)  # the run starts at q0
    diagram = builder.Build()
    diagram.set_name("drake_hfp")
    built = Station(diagram, plant, scene_graph, robot, controller, surfaces, loggers, meshcat, plan)
    if meshcat is not None:
        frame_work_cell(meshcat, built)  # the view opens on the robot and the surfaces
    return built
