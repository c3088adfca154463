"""Scenario → Drake Diagram (docs/running.md, "Python API").

``build_diagram(scenario)`` wires, with named subsystems:

* ``plant``/``scene_graph``: the PUMA 560 with the scenario's ball, and the
  unknown surfaces welded to the world;
* ``trajectory`` (TaskSpaceTrajectorySource), ``force_profile``
  (ForceProfileSource), ``ft_sensor`` (ForceTorqueSensor), ``controller`` (one
  of the five, with its own robot-only model), ``contact_truth`` (ground
  truth for logs only), ``safety_screen`` (the linear safety limits in C++,
  read by the run's monitor, drake_hfp.run.monitor);
* VectorLogSinks sampled every control period, and optionally Meshcat (its
  camera framed on the robot and the surfaces, drake_hfp.common.meshcat_view).

The run's checks and planning (the start by IK, the path's reach, the predicted
contact poses) are drake_hfp.planning.plan's, done before the systems are added; its
names stay importable from here. For the joint computed-torque controller the
task trajectory is converted to a joint trajectory by IK at 100 Hz (a C2
spline through the IK solutions, drake_hfp.planning.plan.joint_trajectory_by_ik).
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

from drake_hfp.common.errors import DrakeHfpError, ModelError, ScenarioError
from drake_hfp.common.meshcat_view import frame_work_cell
from drake_hfp.common.resources import PACKAGE_DIR
from drake_hfp.control.model import ControllerModel
from drake_hfp.planning.plan import (
    joint_trajectory_by_ik,
    plan_run,
    task_frame_placement,
)
from drake_hfp.robots.arm import Arm
from drake_hfp.robots.loading import add_arm
from drake_hfp.scenario.loading import scenario_folder
from drake_hfp.scenario.schema import Scenario
from drake_hfp.surfaces.descriptions import SurfaceError, SurfaceMeshError, UserMesh
from drake_hfp.surfaces.registration import add_surface
from drake_hfp.systems.controllers.joint_ct import JointComputedTorque, JointComputedTorqueConfig
from drake_hfp.systems.controllers.task_ct import TaskComputedTorque, TaskComputedTorqueConfig
from drake_hfp.systems.controllers.task_hybrid import TaskHybrid, TaskHybridConfig
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig
from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid, ToolHybridConfig
from drake_hfp.systems.safety_screen import add_safety_screen
from drake_hfp.systems.sensors.contact_truth import ContactGroundTruth
from drake_hfp.systems.sensors.ft_sensor import ForceTorqueSensor, ForceTorqueSensorConfig
from drake_hfp.systems.sources.force_profile import ForceProfileSource
from drake_hfp.systems.sources.trajectory_source import TaskSpaceTrajectorySource
from drake_hfp.trajectories.trajectory import TaskTrajectory

__all__ = ["BuiltDiagram", "build_diagram", "make_controller", "add_scenario_surfaces"]

CONTROLLERS = {
    JointComputedTorqueConfig: JointComputedTorque,
    TaskComputedTorqueConfig: TaskComputedTorque,
    ToolComputedTorqueConfig: ToolComputedTorque,
    TaskHybridConfig: TaskHybrid,
    ToolHybridConfig: ToolHybrid,
}


@dataclasses.dataclass
class BuiltDiagram:
    """The diagram and the handles a run needs."""

    diagram: object
    plant: object
    scene_graph: object
    robot: Arm
    controller: object
    q0: np.ndarray
    y0: np.ndarray
    X_WT: RigidTransform
    surfaces: list
    loggers: dict
    meshcat: Meshcat | None
    trajectory: TaskTrajectory
    # The simulator's root context, once a run has started (drake_hfp.run.simulate).
    context: object = None
    # Warnings found while building (the user meshes' repairs, the reach check of a hybrid path).
    warnings: list = dataclasses.field(default_factory=list)


def make_controller(config, model: ControllerModel):
    """The controller LeafSystem for a controller config (picked by its type)."""
    return CONTROLLERS[type(config)](model, config)


def sensor_config(scenario: Scenario) -> ForceTorqueSensorConfig:
    """The sensor's options with its noise seed drawn from (scenario.seed, sensor.seed)."""
    seed = int(np.random.SeedSequence([scenario.seed, scenario.sensor.seed]).generate_state(1)[0])
    return dataclasses.replace(scenario.sensor, seed=seed)


def add_scenario_arm(plant, scenario: Scenario, X_ST: RigidTransform) -> Arm:
    """The scenario's arm with its sensor and ball added to the plant; a bad model is a ScenarioError naming ``robot.*``."""
    try:
        return add_arm(plant, scenario.robot, X_ST=X_ST, ball=scenario.ball, source_dir=scenario_folder(scenario))
    except ModelError as error:
        raise ScenarioError(str(error)) from error


def add_scenario_surfaces(plant, scenario: Scenario, X_WT: RigidTransform) -> list:
    """The scenario's surfaces added to the plant; a bad one is a ScenarioError naming ``surfaces[i]``."""
    base_dir = scenario.source_path
    base_dir = base_dir.parent if base_dir is not None else None
    handles = []
    for i, surface in enumerate(scenario.surfaces):
        file_field = ".file" if isinstance(surface, UserMesh) else ""
        try:
            handles.append(add_surface(plant, surface, X_WT, f"surface_{i}", base_dir=base_dir))
        except (SurfaceMeshError, RuntimeError) as error:  # our mesh checks, or Drake reading the mesh file
            raise ScenarioError(f"surfaces[{i}]{file_field}: {error}") from error
        except SurfaceError as error:
            raise ScenarioError(f"surfaces[{i}]: {error}") from error
    return handles


def build_diagram(scenario: Scenario, *, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """Builds the simulation diagram of a scenario (see module docstring).

    Raises:
        ScenarioError: naming the field, for a mistake :func:`~drake_hfp.scenario.loading.load_scenario`
            cannot see (a mesh file, the start pose, the path). A ValueError or RuntimeError
            raised by drake_hfp's own code or a Drake call in it (a check the loader missed)
            becomes a ScenarioError too, with the original as its ``__cause__`` (``--debug``
            shows both tracebacks); any other exception, or one raised inside another library,
            propagates unchanged.
    """
    try:
        return _build_diagram(scenario, meshcat)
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


def _build_diagram(scenario: Scenario, meshcat: Meshcat | None) -> BuiltDiagram:
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    X_ST, X_WT = task_frame_placement(scenario)
    robot = add_scenario_arm(plant, scenario, X_ST)
    surfaces = add_scenario_surfaces(plant, scenario, X_WT)
    plant.Finalize()

    plan = plan_run(scenario, robot, surfaces)
    kinematics, q0, y0, trajectory = plan.kinematics, plan.q0, plan.y0, plan.trajectory
    warnings = [f"surfaces[{i}].file: {note}" for i, handle in enumerate(surfaces) for note in handle.repairs]
    warnings += plan.warnings

    model = ControllerModel(
        X_ST, scenario.controller_model, robot=scenario.robot, source_dir=scenario_folder(scenario), q_nominal=q0
    )
    controller = builder.AddNamedSystem("controller", make_controller(scenario.controller, model))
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
    add_safety_screen(builder, plant, robot, controller, truth, scenario.safety)  # read by the run's monitor
    if isinstance(controller, JointComputedTorque):
        q_traj = joint_trajectory_by_ik(trajectory, kinematics, q0)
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

    diagram = builder.Build()
    diagram.set_name("drake_hfp")
    built = BuiltDiagram(
        diagram,
        plant,
        scene_graph,
        robot,
        controller,
        q0,
        y0,
        X_WT,
        surfaces,
        loggers,
        meshcat,
        trajectory,
        warnings=warnings,
    )
    if meshcat is not None:
        frame_work_cell(meshcat, built)  # the view opens on the robot and the surfaces
    return built
