"""A contact loss that cannot run away: the loss test's pieces, the controller's search and hold at its ports,
the run's contact_loss_events and the stop_on_contact_loss safety stop (docs/contact_loss.md)."""

import numpy as np
import pytest
from controller_helpers import T_CONTROL, actuation, hybrid_state, step_once
from pydrake.multibody.plant import MultibodyPlant
from test_controllers import PRESS, V_SMALL, configuration, drive_to_contact, make, ref  # noqa: F401 (fixture)

from drake_hfp.analysis.contact_loss_events import ContactLossWatch, contact_loss_events, describe_loss
from drake_hfp.control.contact_loss import (
    count_weak,
    filter_coefficient,
    inertial_force_into,
    low_pass_into,
    search_advance,
)
from drake_hfp.control.hybrid import HybridState
from drake_hfp.control.hybrid_config import ImpactDetectionConfig
from drake_hfp.control.model import ControllerModel, ModelErrorConfig
from drake_hfp.control.tool_load import tool_load
from drake_hfp.robots.puma560.model import add_puma560
from drake_hfp.systems.controllers.tool_hybrid import AlignmentConfig, ContactLossConfig

RNG = np.random.default_rng(17)


# --- the pieces -------------------------------------------------------------------------------------


def test_tool_load_is_the_mass_beyond_the_sensor_weld():
    """m and the centre of mass from C equal the model file's two bodies (sensor body, tool), summed in the world."""
    model = ControllerModel()
    mass, r_C = tool_load(model)
    plant = MultibodyPlant(0.0)
    robot = add_puma560(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    bodies = [plant.GetBodyByName(name, robot.instance) for name in ("ft_sensor_body", "tool")]
    m_ref = sum(body.default_mass() for body in bodies)
    p_WCm = (
        sum(body.default_mass() * body.EvalPoseInWorld(context).multiply(body.default_com()) for body in bodies) / m_ref
    )
    assert mass == pytest.approx(m_ref, rel=1e-12)
    assert mass == pytest.approx(0.23798153399565236 + 0.1106477310174735, rel=1e-12)  # the model file's masses
    np.testing.assert_allclose(r_C, robot.tool_tip.CalcPoseInWorld(context).inverse().multiply(p_WCm), atol=1e-12)
    assert r_C[2] < -0.03  # the load's centre of mass sits 4 cm behind the ball centre, on the tool axis
    scaled, _ = tool_load(ControllerModel(model_error=ModelErrorConfig(tool_mass_scale=2.0)))
    assert scaled == pytest.approx(mass + bodies[1].default_mass(), rel=1e-12)  # the controller's model, errors in


@pytest.mark.parametrize("trial", range(3))
def test_inertial_force_is_m_times_the_centre_of_mass_acceleration(trial):
    """m (ν_v + ω × v + α × r + ω × (ω × r)) computed with numpy's cross products."""
    m, r, v, w, a, alpha = 0.35, RNG.normal(size=3) * 0.05, *RNG.normal(size=(4, 3))
    out = np.empty(3)
    inertial_force_into(m, r, v, w, a, alpha, out)
    expected = m * (a + np.cross(w, v) + np.cross(alpha, r) + np.cross(w, np.cross(w, r)))
    np.testing.assert_allclose(out, expected, atol=1e-14)


def test_low_pass_and_its_coefficient():
    """y ← y + α(x − y) with α = 1 − exp(−T/τ): after n samples of a step, 1 − e^(−nT/τ) of it; 0 s: no filter."""
    tau, period = 0.005, 0.001
    a = filter_coefficient(tau, period)
    y, x = np.zeros(3), np.array([3.0, -4.0, 0.0])
    for _ in range(10):
        norm = low_pass_into(y, x, a)
    np.testing.assert_allclose(y, x * (1 - np.exp(-10 * period / tau)), rtol=1e-12)
    assert norm == pytest.approx(np.linalg.norm(y))
    assert filter_coefficient(0.0, period) == 1.0


def test_weak_samples_count_up_and_strong_ones_down():
    """Up/down count: a strong sample among weak ones delays the loss by two samples, it does not restart it."""
    count, declared = 0.0, []
    for weak in [True] * 3 + [False] + [True] * 4:
        count, lost = count_weak(count, weak, 5)
        declared.append(lost)
    assert declared == [False] * 6 + [True, True]  # 5 in a row would declare at the 5th; the strong one costs 2
    assert count_weak(0.0, False, 5) == (0.0, False)


def test_search_moves_toward_its_goal_at_the_speed_and_stops_there():
    """s moves speed·dt per period toward the goal (±distance) and stays there; ṡ is the step's rate; not at dt = 0."""
    s, rates = 0.0, []
    for _ in range(4):
        s, rate = search_advance(s, 0.02, 0.001, 0.00005)
        rates.append(rate)
    assert s == pytest.approx(0.00005, abs=1e-18)
    np.testing.assert_allclose(rates, [0.02, 0.02, 0.01, 0.0], atol=1e-12)
    assert search_advance(0.00001, 0.02, 0.001, -0.00005) == pytest.approx((-0.00001, -0.02))
    assert search_advance(0.01, 0.02, 0.0, 0.02) == (0.01, 0.0)


# --- the controller at its ports ----------------------------------------------------------------------

WEAK = np.array([0.05, 0.0, -0.1, 0.0, 0.0, 0.0])


def lost_controller(ref, loss, **kw):
    """A tool hybrid driven into contact and then fed WEAK until it declares the loss; (controller, sim, ctx, q, v)."""
    q, v = configuration(ref, "tilted"), V_SMALL
    controller = make(
        "tool_hybrid",
        contact_loss=loss,
        alignment=AlignmentConfig(kp=100.0, kv=20.0),
        impact=ImpactDetectionConfig(force_threshold=1.0, samples=2),
        **kw,
    )
    simulator, ctx = drive_to_contact(controller, ref, q, v, PRESS)
    controller.GetInputPort("wrench_C").FixValue(ctx, WEAK)
    for _ in range(loss.samples):
        step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 2.0
    return controller, simulator, ctx, q, v


def test_search_ends_at_the_search_distance_then_holds(ref):
    """After the loss ν_z = (kv²/4)(s − e_z) + kv(ṡ − ḣ_z) with s growing at the approach speed up to search_distance."""
    loss = ContactLossConfig(
        samples=3, approach_speed=0.03, kv=30.0, filter_time=0.0, inertia_compensation=False, search_distance=0.0001
    )
    controller, simulator, ctx, q, v = lost_controller(ref, loss)
    h = ref.tool_twist(q, v)
    searched = []
    for _ in range(6):
        x = hybrid_state(controller, ctx)
        searched.append(x[HybridState.SEARCH])
        h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), WEAK))
        s, rate = searched[-1], (searched[-1] - (searched[-2] if len(searched) > 1 else 0.0)) / T_CONTROL
        assert h_dd[2] == pytest.approx(loss.kv**2 / 4 * s + loss.kv * (rate - h[2]), abs=1e-9)
        step_once(simulator)
    np.testing.assert_allclose(searched, [0.00003, 0.00006, 0.00009, 0.0001, 0.0001, 0.0001], atol=1e-15)
    np.testing.assert_allclose(x[HybridState.LOSS_AXIS], ref.pose(q)[1][:, 2], atol=1e-12)  # tool z at the loss


def test_lift_off_backs_away_while_no_push_is_asked(ref):
    """A lift-off (f_des under the loss threshold): s moves back toward −search_distance at the approach speed."""
    loss = ContactLossConfig(samples=3, kv=30.0, filter_time=0.0, inertia_compensation=False)
    controller, simulator, ctx, q, v = lost_controller(ref, loss)
    controller.GetInputPort("f_des").FixValue(ctx, [0.0])
    for _ in range(3):
        step_once(simulator)
    s = hybrid_state(controller, ctx)[HybridState.SEARCH]
    step = loss.approach_speed * T_CONTROL
    assert s == pytest.approx(step - 3 * step)  # one step on in the declaring update, then three back
    h = ref.tool_twist(q, v)
    h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), WEAK))
    assert h_dd[2] == pytest.approx(loss.kv**2 / 4 * s + loss.kv * (-loss.approach_speed - h[2]), abs=1e-9)


SIDE = np.array([-5.0, 0.0, -0.5, 0.0, 0.0, 0.0])  # F_C of a face beside the approach: the push 84° off tool z
EPISODE = ContactLossConfig(
    samples=3, kv=30.0, filter_time=0.0, inertia_compensation=False, close_time=0.005, max_regains=2
)


def feed(controller, simulator, ctx, wrench, samples):
    """Feeds ``wrench`` for ``samples`` updates; returns the hybrid state after them."""
    controller.GetInputPort("wrench_C").FixValue(ctx, wrench)
    for _ in range(samples):
        step_once(simulator)
    return hybrid_state(controller, ctx)


def test_a_loss_inside_the_episode_goes_on_from_the_distance_searched(ref):
    """Lost, regained (a facing push) and lost again before close_time: the search goes on from where it was."""
    controller, simulator, ctx, _, _ = lost_controller(ref, EPISODE)
    feed(controller, simulator, ctx, WEAK, 30)
    x = feed(controller, simulator, ctx, PRESS, controller.hybrid_config.impact.samples)
    assert x[HybridState.MODE] == 1.0 and x[HybridState.REGAINS] == 1.0 and x[HybridState.EPISODE] == 1.0
    searched = x[HybridState.SEARCH]
    assert searched > 0.0005
    x = feed(controller, simulator, ctx, WEAK, EPISODE.samples)
    assert x[HybridState.MODE] == 2.0
    step = EPISODE.approach_speed * T_CONTROL
    assert x[HybridState.SEARCH] == pytest.approx(searched + step, abs=1e-15)  # one step on, not one step from 0


def test_contact_held_for_close_time_closes_the_episode(ref):
    """After close_time in contact a new loss opens a new episode: its search starts again from nothing."""
    controller, simulator, ctx, _, _ = lost_controller(ref, EPISODE)
    feed(controller, simulator, ctx, WEAK, 4)
    x = feed(controller, simulator, ctx, PRESS, controller.hybrid_config.impact.samples + 6)
    assert x[HybridState.EPISODE] == 0.0 and x[HybridState.REGAINS] == 0.0
    x = feed(controller, simulator, ctx, WEAK, EPISODE.samples)
    assert x[HybridState.MODE] == 2.0 and x[HybridState.EPISODE] == 1.0
    assert x[HybridState.SEARCH] == pytest.approx(EPISODE.approach_speed * T_CONTROL, abs=1e-15)


def test_a_regain_on_a_side_face_backs_off_and_holds(ref):
    """A strong force far from the loss's axis is no regain: mode stays 2 and the tool backs off along its axis."""
    controller, simulator, ctx, q, v = lost_controller(ref, EPISODE)
    feed(controller, simulator, ctx, WEAK, 4)
    x = feed(controller, simulator, ctx, SIDE, controller.hybrid_config.impact.samples)
    assert x[HybridState.MODE] == 2.0 and x[HybridState.HELD] == 1.0
    x = feed(controller, simulator, ctx, SIDE, 10)
    step = EPISODE.approach_speed * T_CONTROL
    assert x[HybridState.SEARCH] == pytest.approx(-11 * step, abs=1e-15)  # toward −backoff: from the refusing update
    h = ref.tool_twist(q, v)
    h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), SIDE))
    s = x[HybridState.SEARCH]  # the back-off's origin is where the tool was at the refused regain (q is fixed here)
    assert h_dd[2] == pytest.approx(EPISODE.kv**2 / 4 * s + EPISODE.kv * (-EPISODE.approach_speed - h[2]), abs=1e-9)
    x = feed(controller, simulator, ctx, PRESS, 300)  # held: not even a facing push is a regain now
    assert x[HybridState.MODE] == 2.0 and x[HybridState.SEARCH] == pytest.approx(-EPISODE.backoff_distance)


def test_past_max_regains_the_tool_backs_off_and_holds(ref):
    """max_regains regains in one episode; the next (facing) one is refused: back off and hold."""
    controller, simulator, ctx, _, _ = lost_controller(ref, EPISODE)
    n = controller.hybrid_config.impact.samples
    for regains in (1.0, 2.0):
        x = feed(controller, simulator, ctx, PRESS, n)
        assert x[HybridState.MODE] == 1.0 and x[HybridState.REGAINS] == regains
        x = feed(controller, simulator, ctx, WEAK, EPISODE.samples)
        assert x[HybridState.MODE] == 2.0
    x = feed(controller, simulator, ctx, PRESS, n)
    assert x[HybridState.MODE] == 2.0 and x[HybridState.HELD] == 1.0


def test_the_regain_angle_is_a_setting(ref):
    """The same side push is a regain when regain_max_angle_deg allows 85°."""
    import dataclasses

    loss = dataclasses.replace(EPISODE, regain_max_angle_deg=85.0)
    controller, simulator, ctx, _, _ = lost_controller(ref, loss)
    x = feed(controller, simulator, ctx, SIDE, controller.hybrid_config.impact.samples)
    assert x[HybridState.MODE] == 1.0 and x[HybridState.HELD] == 0.0


def test_a_force_that_is_only_the_tools_inertia_counts_as_no_contact(ref):
    """Sensed f = −m a_cm (the tool's own inertia, no contact): weak for the loss test, whatever its size."""
    loss = ContactLossConfig(samples=5, filter_time=0.0)
    q, v = configuration(ref, "tilted"), V_SMALL
    controller = make("tool_hybrid", contact_loss=loss)
    simulator, ctx = drive_to_contact(controller, ref, q, v, PRESS)
    modes, sizes = [], []
    for _ in range(8):  # feed the force the tool's commanded motion puts on the sensor two updates later
        inertial = hybrid_state(controller, ctx)[HybridState.INERTIAL][:3]
        sizes.append(np.linalg.norm(inertial))
        controller.GetInputPort("wrench_C").FixValue(ctx, np.concatenate((-inertial, np.zeros(3))))
        step_once(simulator)
        modes.append(controller.GetOutputPort("mode").Eval(ctx)[0])
    assert min(sizes[2:]) > loss.force_threshold  # over the threshold as a raw magnitude
    assert modes[-1] == 2.0


def test_the_inertia_term_off_keeps_that_force_as_contact(ref):
    """The same feed with inertia_compensation off: no loss (the plate edge's runaway before the inertia compensation)."""
    loss = ContactLossConfig(samples=5, filter_time=0.0, inertia_compensation=False)
    q, v = configuration(ref, "tilted"), V_SMALL
    reference = make("tool_hybrid", contact_loss=ContactLossConfig(samples=5, filter_time=0.0))
    controller = make("tool_hybrid", contact_loss=loss)
    sims = [drive_to_contact(c, ref, q, v, PRESS) for c in (reference, controller)]
    for _ in range(8):
        inertial = hybrid_state(reference, sims[0][1])[HybridState.INERTIAL][:3]
        for c, (sim, ctx) in zip((reference, controller), sims):
            c.GetInputPort("wrench_C").FixValue(ctx, np.concatenate((-inertial, np.zeros(3))))
            step_once(sim)
    assert controller.GetOutputPort("mode").Eval(sims[1][1])[0] == 1.0


# --- the run's report ---------------------------------------------------------------------------------


def test_contact_loss_events_from_the_mode():
    """Episodes apart (contact for close_time between them): start, duration to the next sample out of the
    last loss, recovered if mode 1 follows it."""
    t = np.arange(12) * 0.001
    mode = np.array([0, 1, 1, 2, 2, 2, 1, 1, 2, 2, 2, 2])
    p = np.arange(36, dtype=float).reshape(12, 3)
    touching = mode == 1
    events = contact_loss_events(t, mode, p, touching, close_time=0.002)
    one = {"losses": 1}
    assert events == [
        {"t_start_s": 0.003, "duration_s": pytest.approx(0.003), "recovered": True, "position_T": [9.0, 10.0, 11.0]}
        | one
        | {"regains": 1},
        {"t_start_s": 0.008, "duration_s": pytest.approx(0.004), "recovered": False, "position_T": [24.0, 25.0, 26.0]}
        | one
        | {"regains": 0},
    ]
    assert "t = 0.008 s" in describe_loss(events[1]) and "not regained" in describe_loss(events[1])
    assert contact_loss_events(t, np.ones(12), p, touching) == []


def test_a_loss_needs_a_contact_before_it():
    """Mode 2 without a contact (ground truth) since the previous episode is no loss: the controller switched on
    a force that no surface made (no surface at all, or the wrist at its stop). Episodes apart (a short
    close_time)."""
    t = np.arange(12) * 0.001
    mode = np.array([0, 1, 1, 2, 2, 2, 1, 1, 2, 2, 2, 2])
    p = np.zeros((12, 3))
    assert contact_loss_events(t, mode, p, np.zeros(12, dtype=bool), close_time=0.002) == []
    touched_once = np.arange(12) == 1  # only before the first stretch
    assert [e["t_start_s"] for e in contact_loss_events(t, mode, p, touched_once, close_time=0.002)] == [0.003]
    touched_late = np.arange(12) == 7  # only before the second
    assert [e["t_start_s"] for e in contact_loss_events(t, mode, p, touched_late, close_time=0.002)] == [0.008]
    during = np.arange(12) == 4  # touching while the first stretch lasts: neither counts
    assert contact_loss_events(t, mode, p, during, close_time=0.002) == []


def test_losses_within_close_time_of_a_regain_are_one_episode():
    """Mode 1 for less than close_time between two losses: one event (2 losses, 2 regains); longer: two events."""
    t = np.arange(40) * 0.01
    mode = np.array([1] * 5 + [2] * 5 + [1] * 10 + [2] * 5 + [1] * 15)
    p = np.arange(120, dtype=float).reshape(40, 3)
    touching = mode == 1
    [event] = contact_loss_events(t, mode, p, touching, close_time=0.2)
    assert event["t_start_s"] == pytest.approx(0.05) and event["duration_s"] == pytest.approx(0.2)
    assert event["recovered"] and event["losses"] == 2 and event["regains"] == 2
    assert "2 loss(es), 2 regain(s)" in describe_loss(event)
    assert len(contact_loss_events(t, mode, p, touching, close_time=0.1)) == 2


def test_the_events_close_time_is_the_configs_default():
    """contact_loss_events' default close_time is ContactLossConfig's."""
    from drake_hfp.analysis.contact_loss_events import CLOSE_TIME

    assert CLOSE_TIME == ContactLossConfig().close_time


def test_contact_loss_watch_names_the_setting():
    """The stop reason appears at mode 2 after a contact only and names safety.stop_on_contact_loss."""
    watch = ContactLossWatch()
    assert watch.update(0.5, 1.0, False) is None and watch.update(0.75, 2.0, False) is None  # no contact yet
    assert watch.update(1.0, 1.0, True) is None and watch.update(1.0, 0.0, False) is None
    assert "stop_on_contact_loss" in watch.update(1.25, 2.0, False)


# --- closed loop: the cases a user meets ----------------------------------------------------------

# plate_edge's placement and plate (top z = 0.175 m in T, edge at x = 0.55 m); the tool starts 1 cm over the
# plate 2 cm before the edge, presses 10 N and slides along +x to SLIDE_X at up to 5 cm/s.
PLATE = "  - !Box {size: [0.2, 0.3, 0.05], pose: [0.45, 0.45, 0.15, 0.0, 0.0, 0.0]}\n"
# a pocket 1 cm deep and 6 cm wide beyond the same edge: a base slab (top 0.165) and the two upper parts
POCKET = (
    "  - !Box {size: [0.4, 0.3, 0.05], pose: [0.55, 0.45, 0.14, 0.0, 0.0, 0.0]}\n"
    "  - !Box {size: [0.2, 0.3, 0.01], pose: [0.45, 0.45, 0.17, 0.0, 0.0, 0.0]}\n"
    "  - !Box {size: [0.14, 0.3, 0.01], pose: [0.68, 0.45, 0.17, 0.0, 0.0, 0.0]}\n"
)
LIFT_OFF = (
    "!Sum {terms: [!Constant {value_N: 10.0}, !Ramp {start: 0.0, end: -10.0, t_start: 1.4, duration: 0.3}, "
    "!Ramp {start: 0.0, end: 10.0, t_start: 2.2, duration: 0.3}]}"
)
SEARCH = 0.02  # contact_loss.search_distance's default, m


def plate_scenario(surfaces, slide_x, *, force="!Constant {value_N: 10.0}", hold=0.8, duration=3.5):
    return (
        'description: "contact loss"\n'
        f"duration: {duration}\n"
        "task_frame: {offset: [-0.0745, -0.0315, -0.4222], yaw: 1.693}\n"
        "start: {pose: [0.53, 0.45, 0.195, -1.6, 0.1, -0.1]}\n"
        "surfaces:\n" + surfaces + "controller: !ToolHybridConfig {}\n"
        "trajectory:\n"
        "  - !Hold {duration: 0.2}\n"
        "  - !Line {target: [0.53, 0.45, 0.17, -1.6, 0.1, -0.1], duration: 0.6}\n"
        "  - !Hold {duration: 0.4}\n"
        f"  - !Line {{target: [{slide_x}, 0.45, 0.17, -1.6, 0.1, -0.1], max_speed: 0.05}}\n"
        f"  - !Hold {{duration: {hold}}}\n"
        f"force: {force}\n"
        "sensor: {gravity_compensation: true}\n"
        "outputs: {figures: false, meshcat: false, progress: false, metrics: {settle_time: 0.5}}\n"
    )


def loss_measures(log, metrics):
    """Ground truth around the loss: the ball leaves (first sample out of contact after the switch), the loss
    (first sample of mode 2), the tool's largest displacement after each, the largest joint speed / its limit."""
    from pydrake.multibody.plant import MultibodyPlant

    from drake_hfp.robots.puma560.model import add_puma560

    plant = MultibodyPlant(0.001)
    add_puma560(plant)
    plant.Finalize()
    t, mode, p = log["t"], log["mode"], log["p_TC"].astype(float)
    switch = np.flatnonzero(mode >= 1)[0]
    leave = switch + np.flatnonzero(~log["in_contact"][switch:])[0]
    loss = np.flatnonzero(mode == 2)[0]
    return {
        "delay": t[loss] - t[leave],
        "leave": leave,
        "loss": loss,
        "travel_after_leave": np.linalg.norm(p[leave:] - p[leave], axis=1).max(),
        "travel_after_loss": np.linalg.norm(p[loss:] - p[loss], axis=1).max(),
        "joint_speed_fraction": np.max(np.abs(log["v"]) / plant.GetVelocityUpperLimits()[:6]),
    }


@pytest.fixture(scope="module")
def plate_runs(tmp_path_factory):
    from drake_hfp.run.simulate import simulate
    from drake_hfp.scenario.loading import load_scenario

    tmp = tmp_path_factory.mktemp("contact_loss")
    cases = {
        "edge": (plate_scenario(PLATE, 0.58), []),
        "edge_stop": (plate_scenario(PLATE, 0.58), ["safety.stop_on_contact_loss=true"]),
        "pocket": (plate_scenario(POCKET, 0.585), []),
        "hold": (plate_scenario(PLATE, 0.566, hold=1.5, duration=4.0), []),
        "lift_off": (plate_scenario(PLATE, 0.53, force=LIFT_OFF, duration=3.2), []),
    }
    runs = {}
    for name, (text, overrides) in cases.items():
        path = tmp / f"{name}.yaml"
        path.write_text(text)
        result = simulate(load_scenario(path, overrides), tmp / name, quiet=True)
        with np.load(tmp / name / "log.npz") as log:
            runs[name] = (result, {key: log[key].copy() for key in log.files})
    return runs


def test_running_off_an_edge_at_5_cm_s_is_caught_and_bounded(plate_runs):
    """The edge's acceptance: loss within 50 ms of the ball leaving, travel ≤ search + 5 mm, joints < ½ limit, event."""
    result, log = plate_runs["edge"]
    assert result.status == "completed", result.reason
    m = loss_measures(log, result.metrics)
    assert 0.0 <= m["delay"] <= 0.050
    assert m["travel_after_leave"] <= SEARCH + 0.005
    assert m["joint_speed_fraction"] < 0.5
    assert np.max(np.abs(log["ydot"][:, :3]), axis=0)[2] < 0.1  # no dive (the issue measured 0.5 m/s)
    [event] = result.metrics["contact_loss_events"]
    assert event["t_start_s"] == pytest.approx(log["t"][m["loss"]]) and not event["recovered"]
    np.testing.assert_allclose(event["position_T"], log["p_TC"][m["loss"]], atol=1e-6)
    assert any(line.startswith("contact lost at t =") for line in result.metrics["warnings"])
    final = log["p_TC"][-1].astype(float)
    np.testing.assert_allclose(final, log["p_TC"][m["loss"]] + [0.0, 0.0, -SEARCH], atol=1e-3)  # searched, held


def test_stop_on_contact_loss_ends_the_run_and_keeps_the_log(plate_runs):
    """safety.stop_on_contact_loss: status aborted (exit 3) at the loss, the reason names it, the log is written."""
    result, log = plate_runs["edge_stop"]
    assert result.status == "aborted" and "stop_on_contact_loss" in result.reason
    assert log["mode"][-1] == 2 and log["t"][-1] < 2.4
    assert len(result.metrics["contact_loss_events"]) == 1


def test_a_pocket_in_the_surface_is_found_again(plate_runs):
    """Off the edge into a 1 cm deep pocket: the search meets its floor within the search distance, contact regained."""
    result, log = plate_runs["pocket"]
    assert result.status == "completed", result.reason
    [event] = result.metrics["contact_loss_events"]
    assert event["recovered"] and event["duration_s"] < 0.5
    m = loss_measures(log, result.metrics)
    assert m["delay"] <= 0.050
    assert log["mode"][-1] == 1 and abs(log["push_true"][-1] - 10.0) < 0.2  # pressing on the pocket's floor
    assert log["p_TC"][:, 2].min() > 0.165 + 0.005  # the ball centre never below floor + half the radius


def test_a_path_that_ends_in_a_hold_past_the_edge_holds(plate_runs):
    """The slide stops 1.6 cm past the edge: the loss is declared, the tool searches, then holds for the Hold."""
    result, log = plate_runs["hold"]
    assert result.status == "completed", result.reason
    [event] = result.metrics["contact_loss_events"]
    assert not event["recovered"]
    m = loss_measures(log, result.metrics)
    assert m["delay"] <= 0.050 and m["travel_after_leave"] <= SEARCH + 0.005
    last = log["t"] > log["t"][-1] - 0.5
    assert np.ptp(log["p_TC"][last].astype(float), axis=0).max() < 1e-5  # at rest


def test_a_force_profile_that_goes_to_zero_lifts_off_and_comes_back(plate_runs):
    """f_des → 0: one loss, the tool backs off along its axis (no dive), and regains contact when f_des returns."""
    result, log = plate_runs["lift_off"]
    assert result.status == "completed", result.reason
    [event] = result.metrics["contact_loss_events"]
    assert event["recovered"]
    t, z = log["t"], log["p_TC"][:, 2].astype(float)
    z_loss = event["position_T"][2]
    lost = (t >= event["t_start_s"]) & (t < event["t_start_s"] + event["duration_s"])
    assert z[lost].min() >= z_loss - 1e-4  # never toward the surface beyond where it let go
    assert 0.005 < z[lost].max() - z_loss <= SEARCH + 0.001  # backed off, at most the search distance
    assert log["mode"][-1] == 1 and abs(log["push_true"][-1] - 10.0) < 0.5


def test_in_free_motion_the_sensor_reads_minus_m_a_cm(plate_runs):
    """(CL.2) checked on the edge run after the loss, no contact: the logged sensed force (in T) equals −m a_cm with
    a_cm the second difference of the load's centre of mass p_TC + R_TC r (one sample later: the held reading)."""
    _, log = plate_runs["edge"]
    mass, r_C = tool_load(ControllerModel())
    p_cm = log["p_TC"].astype(float) + log["R_TC"].astype(float) @ r_C
    lost = np.flatnonzero(log["mode"] == 2)
    free = np.linalg.norm(log["contact_force_T"], axis=1) == 0
    k = lost[10:300][free[lost[10:300]]]
    h = 5  # samples: a central second difference over 5 ms keeps float32 rounding of p_TC under 3e-3 m/s²
    a_cm = (p_cm[k + h] - 2 * p_cm[k] + p_cm[k - h]) / (h * T_CONTROL) ** 2
    expected, sensed = -mass * a_cm, log["f_T"][k + 1].astype(float)
    size = np.sqrt(np.mean(expected**2))
    assert size > 0.05  # the tool decelerates and starts its search: a tenth of a newton of inertia
    assert np.sqrt(np.mean((sensed - expected) ** 2)) < 0.03 * size


# A Hold with the ball on the plate's 90° edge (friction 0.2): the slide stops with the ball centre 8 mm past the
# edge at 3 cm/s; the ball rolls over the corner, the contact is lost, and the ball meets the side face.
EDGE_HOLD = PLATE.replace("0.0]}", "0.0], material: {friction: 0.2}}")


def test_a_hold_on_the_edge_does_not_slide_down_the_side(tmp_path):
    """The regain on the side face is refused: the tool backs off and holds at the rim (the old law walked the ball
    down the side face, 4 cm, and stopped on a joint speed 1.5 times its limit): one episode, not regained, the
    ball centre less than its radius under the top and at rest, joints under 0.8 of their limit."""
    from drake_hfp.run.simulate import simulate
    from drake_hfp.scenario.loading import load_scenario

    text = plate_scenario(EDGE_HOLD, 0.56, hold=1.5, duration=4.5).replace("max_speed: 0.05", "max_speed: 0.03")
    path = tmp_path / "edge_hold.yaml"
    path.write_text(text)
    result = simulate(load_scenario(path), tmp_path / "run", quiet=True)
    assert result.status == "completed", result.reason
    with np.load(tmp_path / "run" / "log.npz") as log:
        log = {key: log[key].copy() for key in log.files}
    [event] = result.metrics["contact_loss_events"]
    assert not event["recovered"] and log["mode"][-1] == 2
    p = log["p_TC"].astype(float)
    assert p[:, 2].min() > 0.175 - 0.01  # the ball centre never a radius under the top (the old law: 4.2 cm)
    last = log["t"] > log["t"][-1] - 0.5
    assert np.ptp(p[last], axis=0).max() < 1e-4
    plant = MultibodyPlant(0.001)
    add_puma560(plant)
    plant.Finalize()
    assert np.max(np.abs(log["v"]) / plant.GetVelocityUpperLimits()[:6]) < 0.8
