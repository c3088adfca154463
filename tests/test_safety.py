"""The torque-saturation safety limit: the watch by itself, and a run it stops."""

import json

import numpy as np
import pytest

from drake_hfp.cli import main
from drake_hfp.run.monitor import TorqueSaturationWatch

LIMITS = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])


def test_watch_counts_only_unbroken_saturation():
    """A joint at its limit 0–0.004 s, released, then at it again: only the second, longer run counts."""
    watch = TorqueSaturationWatch(LIMITS, max_time=0.005)
    at_limit = np.zeros(6)
    at_limit[3] = -LIMITS[3]
    below = at_limit * 0.99
    for k in range(5):  # 0 … 0.004 s saturated: held 0.004 s ≤ 0.005 s
        assert watch.update(k * 1e-3, at_limit) is None
    assert watch.update(0.005, below) is None  # the break resets the count
    reasons = [watch.update(0.006 + k * 1e-3, at_limit) for k in range(8)]  # 0.006 … 0.013 s
    held = [0.006 + k * 1e-3 - 0.006 for k in range(8)]
    assert [r is not None for r in reasons] == [h > 0.005 for h in held]
    first = next(r for r in reasons if r)
    assert first.startswith("joint 4 torque saturated") and "24.2 N m" in first


def test_watch_ignores_torques_below_the_limits():
    watch = TorqueSaturationWatch(LIMITS, max_time=0.001)
    for k in range(100):
        assert watch.update(k * 1e-3, 0.999 * LIMITS * np.sign(np.sin(np.arange(6) + k))) is None


def test_persistent_saturation_stops_the_run(tmp_path, capsys):
    """The parabola's impact saturates the wrist ≈ 46 ms; a 10 ms limit stops the run there, log and metrics kept."""
    out = tmp_path / "run"
    status = main(
        [
            "run",
            "parabola",
            "--duration",
            "1.8",
            "--out",
            str(out),
            "--quiet",
            "--no-meshcat",
            "--set",
            "safety.max_torque_saturation_time=0.01",
            "--set",
            "outputs.figures=false",
        ]
    )
    capsys.readouterr()
    assert status == 3
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "aborted" and "torque saturated" in metrics["reason"]
    log = np.load(out / "log.npz")
    assert 1.5 < log["t"][-1] < 1.8  # at the impact (t_sw ≈ 1.6 s), not the end
    assert log["torque_clipped"][-10:].all()  # the last 10 ms logged were all at the limit


def test_default_limit_lets_the_impact_saturation_pass(tmp_path, capsys):
    """With the default 0.2 s the same impact (≈ 46 ms at the limit) runs to the end."""
    out = tmp_path / "run"
    status = main(
        [
            "run",
            "parabola",
            "--duration",
            "1.8",
            "--out",
            str(out),
            "--quiet",
            "--no-meshcat",
            "--set",
            "outputs.figures=false",
        ]
    )
    capsys.readouterr()
    assert status == 0
    log = np.load(out / "log.npz")
    assert log["torque_clipped"].sum() > 10  # the saturation did happen


TIGHT = [
    "safety.joint_velocity_factor=0.05",
    "safety.max_tool_speed=0.01",
    "safety.max_position_error=0.002",
    "safety.max_contact_force=8.0",
    "safety.max_torque_saturation_time=0.001",
    "safety.stop_at_joint_limit=true",
]


def _tight_limits_run(limits, duration=1.8):
    """The parabola through its impact (the wrist saturates) with the given limits; a monitor comparing
    the screened and the exact checks at every step (and never stopping)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    from drake_hfp.run.monitor import RunMonitor
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario("parabola", [f"duration={duration}", "outputs.figures=false"] + limits)
    built = build_diagram(scenario)
    screened = RunMonitor(built, scenario.safety)
    exact = RunMonitor(built, scenario.safety, use_screen=False)
    steps = []

    def both(context):
        screened(context), exact(context)
        steps.append(
            (
                context.get_time(),
                list(screened.reasons),
                list(exact.reasons),
                built.diagram.GetSubsystemByName("safety_screen")
                .get_output_port()
                .Eval(built.diagram.GetSubsystemByName("safety_screen").GetMyContextFromRoot(context))
                .copy(),
                _screen_inputs(built, context),
            )
        )
        screened.reasons.clear()
        exact.reasons.clear()
        return EventStatus.DidNothing()

    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.SetPositions(built.plant.GetMyContextFromRoot(context), built.robot.instance, built.q0)
    simulator.set_monitor(both)
    simulator.AdvanceTo(duration)
    return built, scenario, steps


def _screen_inputs(built, context):
    plant, robot = built.plant, built.robot
    pc = plant.GetMyContextFromRoot(context)
    controller, truth = built.controller, built.diagram.GetSubsystemByName("contact_truth")
    return (
        plant.GetPositions(pc, robot.instance).copy(),
        plant.GetVelocities(pc, robot.instance).copy(),
        controller.GetOutputPort("actuation").Eval(controller.GetMyContextFromRoot(context)).copy(),
        truth.GetOutputPort("contact").Eval(truth.GetMyContextFromRoot(context))[:3].copy(),
        np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(pc, robot.tool_tip.body()).translational()),
    )


@pytest.fixture(scope="module")
def tight_run():
    return _tight_limits_run(TIGHT)


def test_screened_monitor_gives_the_exact_reasons_at_every_step(tight_run):
    """With every limit tight, the screened monitor finds at each step the reasons the exact checks find."""
    _, _, steps = tight_run
    assert len(steps) > 1000
    kinds = set()
    for t, screened, exact, _, _ in steps:
        assert screened == exact, t
        kinds.update(" ".join(reason.split(" ")[:3:2]) for reason in exact)  # "joint speed", "contact 12.3", ...
    assert any(not exact for _, _, exact, _, _ in steps)  # steps where nothing trips: the screen's fast path
    assert {"contact", "position", "tool", "joint torque", "joint speed"} <= {
        k if k.startswith("joint") else k.split(" ")[0] for k in kinds
    }  # every limit but the position limit


def test_position_error_is_checked_where_the_screen_is_clear():
    """Only the position limit tight: the screen stays clear, the position error still stops (same reasons)."""
    _, _, steps = _tight_limits_run(["safety.max_position_error=0.0002"])
    found = [t for t, screened, exact, screen, _ in steps if exact and screen.max() < 0]
    assert found and all(screened == exact for _, screened, exact, _, _ in steps)


def test_screen_entries_from_the_state_torque_and_force(tight_run):
    """The screen's entries, computed here from q, v, τ and F: speed, torque, force, tool-speed bound, joint limits."""
    from drake_hfp.robots.limits import JOINT_LIMIT_BAND
    from drake_hfp.systems.safety_screen import tool_speed_arms

    built, scenario, steps = tight_run
    plant, limits = built.plant, scenario.safety
    v_max = limits.joint_velocity_factor * plant.GetVelocityUpperLimits()[:6]
    tau_max = built.controller.model.effort_limits * (1 - 1e-12)
    arms = tool_speed_arms(plant, built.robot)
    lower, upper = plant.GetPositionLowerLimits()[:6], plant.GetPositionUpperLimits()[:6]
    for _, _, _, screen, (q, v, tau, F, tool_speed) in steps[::50]:
        expected = np.concatenate(
            [
                v - v_max,
                tau - tau_max,
                F - limits.max_contact_force / np.sqrt(3) * (1 - 1e-9),
                -v - v_max,
                -tau - tau_max,
                -F - limits.max_contact_force / np.sqrt(3) * (1 - 1e-9),
            ]
        )
        assert np.allclose(screen[: len(expected)], expected, rtol=0, atol=1e-12)
        bound = screen[len(expected) : len(expected) + 64]
        assert np.isclose(bound.max(), np.sum(arms * np.abs(v)) - limits.max_tool_speed * (1 - 1e-9), atol=1e-12)
        assert tool_speed <= np.sum(arms * np.abs(v)) + 1e-12  # the bound holds
        joint = screen[len(expected) + 64 :]
        band = JOINT_LIMIT_BAND + 1e-9
        assert np.allclose(joint, np.concatenate([lower + band - q, q - upper + band]), rtol=0, atol=1e-12)


def test_tool_speed_bound_holds_at_random_states():
    """|v| of the tool body's origin and of the tool tip <= sum r_i |v_i| at random states (the plant's velocities)."""
    from drake_hfp.robots.puma560.model import make_robot_plant
    from drake_hfp.systems.safety_screen import tool_speed_arms

    robot = make_robot_plant()
    plant = robot.plant
    context = plant.CreateDefaultContext()
    arms = tool_speed_arms(plant, robot)
    rng = np.random.default_rng(3)
    tight = 0.0
    for _ in range(500):
        q, v = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6)
        plant.SetPositions(context, robot.instance, q)
        plant.SetVelocities(context, robot.instance, v)
        speed = np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(context, robot.tool_tip.body()).translational())
        tip = np.linalg.norm(robot.tool_tip.CalcSpatialVelocityInWorld(context).translational())
        assert max(speed, tip) <= np.sum(arms * np.abs(v)) * (1 + 1e-12)
        tight = max(tight, speed / np.sum(arms * np.abs(v)))
    assert tight > 0.5  # a bound, not a wild over-estimate


def test_position_checks_skipped_while_they_cannot_fail():
    """Default limits: the screened monitor queries the tool pose on a few steps only, and stops nowhere."""
    from drake_hfp.run.loop import run_simulation
    from drake_hfp.run.monitor import RunMonitor
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario("table_tool_hybrid", ["duration=2.0", "outputs.figures=false"])
    built = build_diagram(scenario)
    assert 0 < built.trajectory.speed_bound() < 0.5
    calls = []
    original = RunMonitor._check_position_error

    def counted(self):
        calls.append(1)
        return original(self)

    RunMonitor._check_position_error = counted
    try:
        status, reason, _, _ = run_simulation(built, scenario, quiet=True)
    finally:
        RunMonitor._check_position_error = original
    assert status == "completed" and reason == ""
    assert 0 < len(calls) < 200  # of 2000 steps
