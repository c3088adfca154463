"""The run's safety limits (``scenario.safety``), checked after every simulation step.

A run stops cleanly (status "aborted", exit status 3, the log kept) at the
first step where a limit is exceeded; the reason names the limit. The checks
are those of :class:`~drake_hfp.scenario.schema.SafetyConfig`: joint speed, torque
saturation held too long, a joint at a position limit (if asked), contact
force, position tracking error, tool speed.

Cost: the simulator calls the monitor after every step (1 kHz). The linear
limits are screened in Drake C++ by one ``AffineSystem`` in the diagram
(:class:`drake_hfp.systems.safety_screen.SafetyScreen`): every entry of its output is negative while the
joint speeds, the torques, the contact force, the joint angles and a bound of
the tool speed are clear of their limits, so a step costs one read of that
vector; the exact checks (and the reason texts) run only when an entry is not
negative. The position error needs the tool pose (a query of the plant); it
is checked exactly, and then not again while it cannot have reached its
limit: while the screen is clear the tool tip moves less than
max_tool_speed · Δt per step, and the desired position less than the
trajectory's speed bound · Δt. The screen is conservative (an entry can be
non-negative without a limit being exceeded) and the exact checks are the
same as without it, so a run stops at the same step with the same reason.
"""

import math

import numpy as np
from pydrake.systems.framework import EventStatus

from drake_hfp.analysis.contact_loss_events import ContactLossWatch
from drake_hfp.analysis.joint_limit_events import JointLimitWatch
from drake_hfp.systems.safety_screen import AT_LIMIT, MARGIN

__all__ = ["TorqueSaturationWatch", "RunMonitor"]


class TorqueSaturationWatch:
    """How long each joint's torque has stayed clipped at its effort limit without a break."""

    def __init__(self, effort_limits: np.ndarray, max_time: float):
        self.limits = np.asarray(effort_limits, dtype=float)
        self.max_time = max_time
        self.thresholds = self.limits * AT_LIMIT  # |τ| at or above: at the limit
        self._since = np.full(self.limits.shape, np.nan)  # start time of each joint's current saturation
        self._any = False  # some joint is at its limit (some _since is set)

    def update(self, t: float, tau: np.ndarray) -> str | None:
        """Records τ at time t; returns a stop reason once a joint has been saturated > max_time."""
        at_limit = np.abs(tau) >= self.thresholds
        return self._record(t, at_limit) if at_limit.any() else self.clear()

    def clear(self) -> None:
        """Records a step with no joint at its limit (what :meth:`update` does for such τ); returns None."""
        if self._any:
            self._since[:] = np.nan
            self._any = False
        return None

    def _record(self, t: float, at_limit: np.ndarray) -> str | None:
        self._since[~at_limit] = np.nan
        self._since[at_limit & np.isnan(self._since)] = t
        self._any = True
        held = np.where(at_limit, t - self._since, 0.0)
        j = int(np.argmax(held))
        if held[j] > self.max_time:
            return (
                f"joint {j + 1} torque saturated at its effort limit {self.limits[j]:g} N m for "
                f"{held[j]:.3f} s (max_torque_saturation_time {self.max_time} s)"
            )
        return None


class RunMonitor:
    """The simulator monitor of a run (``Simulator.set_monitor``): stops at the first limit exceeded.

    ``reasons`` collects the stop reasons of that step, in the order joint torque
    saturation, joint position limit, joint speed, contact force, position error,
    tool speed; the run's reason is the first.

    Args:
        built: the Station (its subsystems ``controller``, ``contact_truth``,
            ``trajectory`` and, if present, ``safety_screen``).
        safety: the scenario's SafetyConfig.
        use_screen: read the diagram's ``safety_screen`` (False: the exact checks at every step, the
            reference the screen is tested against).
    """

    def __init__(self, built, safety, *, use_screen: bool = True):
        self._built = built
        self.limits = safety
        diagram = built.diagram
        self._v_max = safety.joint_velocity_factor * built.robot.velocity_limits()
        self._controller = diagram.GetSubsystemByName("controller")
        self._truth = diagram.GetSubsystemByName("contact_truth")
        self._source = diagram.GetSubsystemByName("trajectory")
        self._screen = (
            diagram.GetSubsystemByName("safety_screen")
            if use_screen and diagram.HasSubsystemNamed("safety_screen")
            else None
        )
        self.saturation = TorqueSaturationWatch(self._controller.model.effort_limits, safety.max_torque_saturation_time)
        self._at_limit = JointLimitWatch(*built.robot.position_limits()) if safety.stop_at_joint_limit else None
        self._error_screen = safety.max_position_error**2 * (1.0 - MARGIN)  # of the squared error
        # How fast the position error can grow while the screen is clear (the tip's bound and the
        # desired speed's), m/s; None: no skipping (a trajectory without a speed bound, or no screen).
        desired = built.trajectory.speed_bound() if self._screen is not None else None
        self._error_rate = None if desired is None else safety.max_tool_speed + desired
        self._budget = -1.0  # how much the error may still grow before it could exceed the limit, m
        self._t_previous = -math.inf
        self._ports = (
            self._controller.GetOutputPort("actuation"),
            self._truth.GetOutputPort("contact"),
            self._source.GetOutputPort("y_des"),
            self._screen.get_output_port() if self._screen is not None else None,
        )
        self._root = None
        self.reasons: list[str] = []
        self._loss = _contact_loss_stop(self._controller, safety)

    def _bind(self, root_context) -> None:
        """The subsystem contexts of this root context (looked up once per simulator context)."""
        built = self._built
        self._root = root_context
        self._plant_context = built.plant.GetMyContextFromRoot(root_context)
        self._controller_context = self._controller.GetMyContextFromRoot(root_context)
        self._truth_context = self._truth.GetMyContextFromRoot(root_context)
        self._source_context = self._source.GetMyContextFromRoot(root_context)
        self._screen_context = self._screen.GetMyContextFromRoot(root_context) if self._screen is not None else None

    def __call__(self, root_context):
        if root_context is not self._root:
            self._bind(root_context)
        t = root_context.get_time()
        screen = self._ports[3]
        if screen is None or not screen.Eval(self._screen_context).max() < 0.0:  # NaN: check too
            self._check_all(t)
        else:  # every screened limit is clear; the torques too, so no joint is saturated
            self.saturation.clear()
            if self._error_rate is not None:
                self._budget -= (t - self._t_previous) * self._error_rate
            if not self._budget > 0.0:
                self._check_position_error()
        if self._loss is not None:
            self._check_contact_loss(t)
        self._t_previous = t
        if self.reasons:
            return EventStatus.ReachedTermination(self._built.diagram, self.reasons[0])
        return EventStatus.DidNothing()

    def _check_all(self, t: float) -> None:
        """Every limit, exactly, appending the reasons in the order of :attr:`reasons`."""
        plant, robot, limits, reasons = self._built.plant, self._built.robot, self.limits, self.reasons
        pc = self._plant_context
        saturated = self.saturation.update(t, self._ports[0].Eval(self._controller_context))
        if saturated:
            reasons.append(saturated)
        limit_reason = self._at_limit.update(plant.GetPositions(pc, robot.instance)) if self._at_limit else None
        if limit_reason:
            reasons.append(limit_reason)
        v = plant.GetVelocities(pc, robot.instance)
        bad = np.flatnonzero(np.abs(v) > self._v_max)
        if bad.size:
            reasons.append(
                f"joint {bad[0] + 1} speed {abs(v[bad[0]]):.2f} rad/s exceeds "
                f"{limits.joint_velocity_factor} x its limit"
            )
        contact = self._ports[1].Eval(self._truth_context)
        force = float(np.linalg.norm(contact[:3]))
        if force > limits.max_contact_force:
            reasons.append(f"contact force {force:.1f} N exceeds max_contact_force {limits.max_contact_force} N")
        self._check_position_error()
        v_tool = plant.EvalBodySpatialVelocityInWorld(pc, robot.tool_tip.body()).translational()
        if np.linalg.norm(v_tool) > limits.max_tool_speed:
            reasons.append(
                f"tool speed {np.linalg.norm(v_tool):.2f} m/s exceeds max_tool_speed {limits.max_tool_speed} m/s"
            )

    def _check_contact_loss(self, t: float) -> None:
        """``stop_on_contact_loss``: the controller's mode port and the contact truth against :class:`ContactLossWatch`."""
        watch, port = self._loss
        touching = self._ports[1].Eval(self._truth_context)[6] > 0.5
        reason = watch.update(t, port.Eval(self._controller_context)[0], touching)
        if reason:
            self.reasons.append(reason)

    def _check_position_error(self) -> None:
        """|p_TC − y_des[:3]| against max_position_error; the exact norm only when the squares come near it."""
        plant, robot, limits = self._built.plant, self._built.robot, self.limits
        p_TC = plant.CalcRelativeTransform(self._plant_context, robot.task, robot.tool_tip).translation()
        y_des = self._ports[2].Eval(self._source_context)
        x, y, z = p_TC.tolist()
        xd, yd, zd = y_des[:3].tolist()
        squared = (x - xd) ** 2 + (y - yd) ** 2 + (z - zd) ** 2
        if squared >= self._error_screen:
            err = float(np.linalg.norm(p_TC - y_des[:3]))
            if err > limits.max_position_error:
                self.reasons.append(
                    f"position error {err:.3f} m exceeds max_position_error {limits.max_position_error} m"
                )
        if self._error_rate is not None:  # the growth left before the next exact check (with a margin)
            self._budget = limits.max_position_error * (1.0 - MARGIN) - math.sqrt(squared)


def _contact_loss_stop(controller, safety):
    """(watch, mode port) for ``safety.stop_on_contact_loss`` with a controller that has a mode, else None."""
    if not safety.stop_on_contact_loss or not controller.HasOutputPort("mode"):
        return None
    return ContactLossWatch(), controller.GetOutputPort("mode")
