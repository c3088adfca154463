"""The C++ screen of the linear safety limits, read by the run's monitor at every step."""

import itertools
import math

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer

from drake_hfp.robots.limits import JOINT_LIMIT_BAND

__all__ = ["SafetyScreen", "screen_matrices", "tool_speed_arms", "AT_LIMIT", "MARGIN"]

# Torques at or above this fraction of the effort limit count as clipped at it.
AT_LIMIT = 1.0 - 1e-12


# The screen's margin for limits compared in a different arithmetic than the exact check.
MARGIN = 1e-9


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


class SafetyScreen(Diagram):
    """The C++ screen of the linear limits: one vector whose entries are all < 0 while they are clear.

    Input ports ``state`` (the arm's x, 2n), ``actuation`` (τ, n) and ``contact`` (the contact truth's
    output, of which F_W, its first 3 entries, is read: p_W may be NaN); output port ``screen``. Its
    entries, rows of one feedthrough ``AffineSystem`` on [x (2n), τ (n), F_W (3)], n the arm's joints:

    * ±v_i − joint_velocity_factor · v_max,i (exact: > 0 iff |v_i| exceeds it);
    * ±τ_i − (1 − 1e-12) τ_max,i (≥ 0 iff joint i is clipped at its effort limit; the
      saturation watch then counts);
    * ±F_i − max_contact_force / √3 (1 − 1e-9): clear means |F| < max_contact_force;
    * Σ_i s_i r_i v_i − max_tool_speed (1 − 1e-9) for every sign pattern s: clear means
      Σ r_i |v_i| < max_tool_speed, a bound of the tool speed (:func:`tool_speed_arms`);
    * with ``stop_at_joint_limit``: lower_i + band + 1e-9 − q_i and q_i − (upper_i − band − 1e-9).

    Args:
        plant: the simulation plant (finalised), for the tool-speed arms r_i.
        robot: the arm in it.
        effort_limits: the controller's τ_max per joint, N·m.
        safety: the scenario's ``safety`` section.
    """

    def __init__(self, plant, robot, effort_limits, safety):
        super().__init__()
        D, y0 = screen_matrices(plant, robot, effort_limits, safety)
        n = robot.num_joints
        builder = DiagramBuilder()
        force = builder.AddNamedSystem("contact_force", Demultiplexer([3, 4]))  # F_W only: p_W may be NaN
        inputs = builder.AddNamedSystem("inputs", Multiplexer([2 * n, n, 3]))
        screen = builder.AddNamedSystem("limits", AffineSystem(D=D, y0=y0))
        builder.Connect(force.get_output_port(0), inputs.get_input_port(2))
        builder.Connect(inputs.get_output_port(), screen.get_input_port())
        builder.ExportInput(inputs.get_input_port(0), "state")
        builder.ExportInput(inputs.get_input_port(1), "actuation")
        builder.ExportInput(force.get_input_port(), "contact")
        builder.ExportOutput(screen.get_output_port(), "screen")
        builder.BuildInto(self)


def screen_matrices(plant, robot, effort_limits, safety) -> tuple[np.ndarray, np.ndarray]:
    """(D, y0) of the screen's rows (:class:`SafetyScreen`): screen = D [x, τ, F_W] + y0."""
    n = robot.num_joints
    v_max = safety.joint_velocity_factor * robot.velocity_limits()
    tau_max = np.asarray(effort_limits, dtype=float) * AT_LIMIT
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
    return np.vstack(rows), np.concatenate(offsets)
