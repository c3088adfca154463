"""The C++ screen of the linear safety limits, read by the run's monitor at every step."""

import itertools
import math

import numpy as np
from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer

from drake_hfp.robots.limits import JOINT_LIMIT_BAND

__all__ = ["add_safety_screen", "tool_speed_arms", "AT_LIMIT", "MARGIN"]


def tool_speed_arms(plant, robot) -> np.ndarray:
    """r_i ≥ the distance from joint i's axis to the tool body's origin and to the tool tip C, always, m.

    Each joint's frame origins lie on its axis and are fixed in the link
    between it and the next joint, so the distance between consecutive joint
    origins (and from joint 6 to the tool body's origin or to C, welded to
    the last link) is constant; r_i is the sum of those distances from joint i on
    (triangle inequality). Then for either point |v| = |Σ q̇_i a_i × (p − p_i)|
    ≤ Σ r_i |q̇_i|, and a step Δq moves it by at most Σ r_i |Δq_i|.
    """
    context = plant.CreateDefaultContext()
    joints = robot.joints
    world = plant.world_frame()
    p = [plant.CalcRelativeTransform(context, world, joint.frame_on_child()).translation() for joint in joints]
    gaps = [float(np.linalg.norm(b - a)) for a, b in zip(p, p[1:])]
    last = max(
        float(np.linalg.norm(plant.CalcRelativeTransform(context, world, frame).translation() - p[-1]))
        for frame in (robot.tool_tip.body().body_frame(), robot.tool_tip)
    )
    gaps.append(last)
    return np.array([sum(gaps[i:]) for i in range(len(joints))])


def add_safety_screen(builder, plant, robot, controller, truth, safety):
    """The C++ screen of the linear limits: one vector whose entries are all < 0 while they are clear.

    Entries (rows of one feedthrough ``AffineSystem`` on [x (2n), τ (n), F_W (3)], n the arm's joints):

    * ±v_i − joint_velocity_factor · v_max,i (exact: > 0 iff |v_i| exceeds it);
    * ±τ_i − (1 − 1e-12) τ_max,i (≥ 0 iff joint i is clipped at its effort limit; the
      saturation watch then counts);
    * ±F_i − max_contact_force / √3 (1 − 1e-9): clear means |F| < max_contact_force;
    * Σ_i s_i r_i v_i − max_tool_speed (1 − 1e-9) for every sign pattern s: clear means
      Σ r_i |v_i| < max_tool_speed, a bound of the tool speed (:func:`tool_speed_arms`);
    * with ``stop_at_joint_limit``: lower_i + band + 1e-9 − q_i and q_i − (upper_i − band − 1e-9).

    Returns the system (its output port is the screen).
    """
    n = robot.num_joints
    v_max = safety.joint_velocity_factor * robot.velocity_limits()
    tau_max = np.asarray(controller.model.effort_limits, dtype=float) * AT_LIMIT
    f_max = safety.max_contact_force / math.sqrt(3.0) * (1.0 - MARGIN)
    arms = tool_speed_arms(plant, robot)
    In, Z = np.eye(n), np.zeros
    rows, offsets = [], []

    def add(block_q, block_v, block_tau, block_f, offset):
        rows.append(np.hstack([block_q, block_v, block_tau, block_f]))
        offsets.append(offset)

    for sign in (1.0, -1.0):
        add(Z((n, n)), sign * In, Z((n, n)), Z((n, 3)), -v_max)
        add(Z((n, n)), Z((n, n)), sign * In, Z((n, 3)), -tau_max)
        add(Z((3, n)), Z((3, n)), Z((3, n)), sign * np.eye(3), np.full(3, -f_max))
    signs = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
    k = len(signs)
    add(Z((k, n)), signs * arms, Z((k, n)), Z((k, 3)), np.full(k, -safety.max_tool_speed * (1.0 - MARGIN)))
    if safety.stop_at_joint_limit:
        lower, upper = robot.position_limits()
        add(-In, Z((n, n)), Z((n, n)), Z((n, 3)), lower + JOINT_LIMIT_BAND + MARGIN)
        add(In, Z((n, n)), Z((n, n)), Z((n, 3)), -(upper - JOINT_LIMIT_BAND - MARGIN))
    force = builder.AddNamedSystem("safety_contact_force", Demultiplexer([3, 4]))  # F_W only: p_W may be NaN
    inputs = builder.AddNamedSystem("safety_inputs", Multiplexer([2 * n, n, 3]))
    screen = builder.AddNamedSystem("safety_screen", AffineSystem(D=np.vstack(rows), y0=np.concatenate(offsets)))
    builder.Connect(truth.GetOutputPort("contact"), force.get_input_port())
    builder.Connect(plant.get_state_output_port(robot.instance), inputs.get_input_port(0))
    builder.Connect(controller.GetOutputPort("actuation"), inputs.get_input_port(1))
    builder.Connect(force.get_output_port(0), inputs.get_input_port(2))
    builder.Connect(inputs.get_output_port(), screen.get_input_port())
    return screen


# Torques at or above this fraction of the effort limit count as clipped at it.
AT_LIMIT = 1.0 - 1e-12


# The screen's margin for limits compared in a different arithmetic than the exact check.
MARGIN = 1e-9
