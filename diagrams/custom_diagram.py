#!/usr/bin/env python3
"""Build a drake_hfp diagram by hand from the pieces, without a scenario file.

A PUMA 560 presses its ball tip on a tilted table it knows nothing about with
the tool-space hybrid controller, then slides along it. Run:

    python diagrams/custom_diagram.py [--duration 4.0]
"""

import argparse

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_hfp.control.model import ControllerModel
from drake_hfp.robots.puma560.kinematics import DH_TABLE
from drake_hfp.robots.puma560.model import RobotKinematics, add_puma560
from drake_hfp.surfaces.descriptions import Box
from drake_hfp.surfaces.registration import add_surface
from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid
from drake_hfp.systems.sensors.ft_sensor import ForceTorqueSensor, ForceTorqueSensorConfig
from drake_hfp.systems.sources.force_profile import Constant, ForceProfileSource
from drake_hfp.systems.sources.trajectory_source import TaskSpaceTrajectorySource
from drake_hfp.trajectories.segments import Hold, Line
from drake_hfp.trajectories.trajectory import TaskTrajectory


def run(duration: float = 4.0) -> tuple[float | None, float]:
    """Builds and runs the diagram; returns (impact switch time s or None, mean push over the last second N)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=1e-3, discrete_contact_approximation="sap", contact_model="hydroelastic_with_fallback"
        ),
        builder,
    )
    robot = add_puma560(plant)  # task frame at the shoulder
    X_WT = RigidTransform([0.0, 0.0, DH_TABLE[0][0]])
    # a 10 cm slab whose top passes through (0.45, 0.3, -0.2) in T, tilted 10° about task x
    tilt = np.radians(10.0)
    centre = np.array([0.45, 0.3, -0.2]) - 0.05 * np.array([0.0, -np.sin(tilt), np.cos(tilt)])
    add_surface(plant, Box(size=[0.6, 0.6, 0.1], pose=[*centre, tilt, 0.0, 0.0]), X_WT, "table")
    plant.Finalize()

    y0 = np.array([0.45, 0.3, -0.17, 0.0, 0.0, 0.0])  # tool down, 2 cm above the plane
    q0 = RobotKinematics(robot).ik(y0)
    trajectory = TaskTrajectory(
        y0,
        [
            Hold(0.2),
            Line(target=[0.45, 0.3, -0.23, 0, 0, 0], duration=1.5),
            Line(target=[0.55, 0.3, -0.23, 0, 0, 0], duration=2.0),
        ],
    )
    controller = builder.AddNamedSystem("controller", ToolHybrid(ControllerModel()))
    sensor = builder.AddNamedSystem(
        "ft_sensor", ForceTorqueSensor(plant, robot, ForceTorqueSensorConfig(gravity_compensation=True))
    )
    source = builder.AddNamedSystem("trajectory", TaskSpaceTrajectorySource(trajectory))
    force = builder.AddNamedSystem("force_profile", ForceProfileSource(Constant(10.0)))

    builder.Connect(plant.get_state_output_port(robot.instance), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(robot.instance))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    builder.Connect(sensor.GetOutputPort("wrench_C"), controller.GetInputPort("wrench_C"))
    for name in ("y_des", "ydot_des", "yddot_des"):
        builder.Connect(source.GetOutputPort(name), controller.GetInputPort(name))
    builder.Connect(force.GetOutputPort("f_des"), controller.GetInputPort("f_des"))
    builder.Connect(force.GetOutputPort("f_des_dot"), controller.GetInputPort("f_des_dot"))
    wrench_log = LogVectorOutput(sensor.GetOutputPort("wrench_C"), builder, 1e-3)
    mode_log = LogVectorOutput(controller.GetOutputPort("mode"), builder, 1e-3)
    diagram = builder.Build()

    simulator = Simulator(diagram)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), robot.instance, q0)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    push = -wrench_log.FindLog(context).data()[2]
    mode = mode_log.FindLog(context).data()[0]
    t = wrench_log.FindLog(context).sample_times()
    switch = float(t[np.argmax(mode >= 1)]) if np.any(mode >= 1) else None
    return switch, float(push[t > duration - 1.0].mean())


def main(argv: list[str] | None = None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--duration", type=float, default=4.0, help="simulated time, s (> 1: the push is averaged over the last second)"
    )
    args = parser.parse_args(argv)
    if not args.duration > 1.0:
        parser.error(f"--duration must be > 1 s (the push is averaged over the last second); got {args.duration}")
    switch, push = run(args.duration)
    when = "no impact" if switch is None else f"impact switch at t = {switch:.3f} s"
    print(f"{when}; push over the last second: {push:.3f} N (desired 10 N)")


if __name__ == "__main__":
    main()
