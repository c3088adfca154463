"""A contact loss that cannot run away: the loss test's pieces, the controller's search and hold at its ports,
the run's contact_loss_events and the stop_on_contact_loss safety stop (docs/contact_loss.md)."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from controller_helpers import T_CONTROL, actuation, hybrid_state, step_once
from drake_hfp.contact_loss_events import ContactLossWatch, contact_loss_events, describe_loss
from drake_hfp.robot import add_puma560
from drake_hfp.systems.contact_loss import (count_weak, filter_coefficient, inertial_force_into, low_pass_into,
                                            search_advance, tool_load)
from drake_hfp.systems.controller_base import ControllerModel
from drake_hfp.systems.hybrid_common import HybridState, ImpactDetectionConfig
from drake_hfp.systems.tool_hybrid import AlignmentConfig, ContactLossConfig
from test_controllers import PRESS, V_SMALL, configuration, drive_to_contact, make, ref  # noqa: F401 (fixture)

RNG = np.random.default_rng(17)


# --- the pieces -------------------------------------------------------------------------------------


def test_tool_load_is_the_mass_beyond_the_sensor_weld():
    """m and the centre of mass from C equal the plant's own total mass and CoM of the sensor body and tool."""
    model = ControllerModel()
    mass, r_C = tool_load(model)
    plant = MultibodyPlant(0.0)
    robot = add_puma560(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    bodies = [plant.GetBodyByName(name, robot.instance).index() for name in ("ft_sensor_body", "tool")]
    m_ref = plant.CalcTotalMass(context, [robot.instance]) - sum(
        plant.get_body(i).default_mass() for i in plant.GetBodyIndices(robot.instance) if i not in bodies)
    p_WCm = plant.CalcCenterOfMassPositionInWorld(context, [robot.instance]) * 0  # placeholder: per body below
    p_WCm = sum(plant.get_body(i).default_mass() * plant.EvalBodyPoseInWorld(context, plant.get_body(i)).multiply(
        plant.get_body(i).default_com()) for i in bodies) / m_ref
    X_WC = robot.tool_tip.CalcPoseInWorld(context)
    assert mass == pytest.approx(m_ref, rel=1e-12)
    assert mass == pytest.approx(0.23798153399565236 + 0.1106477310174735, rel=1e-12)  # the model file's masses
    np.testing.assert_allclose(r_C, X_WC.inverse().multiply(p_WCm), atol=1e-12)
    assert r_C[2] < -0.03  # the load's centre of mass sits 4 cm behind the ball centre, on the tool axis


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


def test_search_grows_at_the_speed_and_stops_at_the_distance():
    """s advances speed·dt per period up to the distance; ṡ is the step's rate; nothing at dt = 0."""
    s, rates = 0.0, []
    for _ in range(4):
        s, rate = search_advance(s, 0.02, 0.001, 0.00005)
        rates.append(rate)
    assert s == 0.00005
    np.testing.assert_allclose(rates, [0.02, 0.02, 0.01, 0.0], atol=1e-12)
    assert search_advance(0.01, 0.02, 0.0, 0.02) == (0.01, 0.0)


# --- the controller at its ports ----------------------------------------------------------------------

WEAK = np.array([0.05, 0.0, -0.1, 0.0, 0.0, 0.0])


def lost_controller(ref, loss, **kw):
    """A tool hybrid driven into contact and then fed WEAK until it declares the loss; (controller, sim, ctx, q, v)."""
    q, v = configuration(ref, "tilted"), V_SMALL
    controller = make("tool_hybrid", contact_loss=loss, alignment=AlignmentConfig(kp=100.0, kv=20.0),
                      impact=ImpactDetectionConfig(force_threshold=1.0, samples=2), **kw)
    simulator, ctx = drive_to_contact(controller, ref, q, v, PRESS)
    controller.GetInputPort("wrench_C").FixValue(ctx, WEAK)
    for _ in range(loss.samples):
        step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 2.0
    return controller, simulator, ctx, q, v


def test_search_ends_at_the_search_distance_then_holds(ref):
    """After the loss ν_z = (kv²/4)(s − e_z) + kv(ṡ − ḣ_z) with s growing at the approach speed up to search_distance."""
    loss = ContactLossConfig(samples=3, approach_speed=0.03, kv=30.0, filter_time=0.0, inertia_compensation=False,
                             search_distance=0.0001)
    controller, simulator, ctx, q, v = lost_controller(ref, loss)
    h = ref.tool_twist(q, v)
    searched = []
    for _ in range(6):
        x = hybrid_state(controller, ctx)
        searched.append(x[HybridState.SEARCH])
        h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), WEAK))
        s, rate = searched[-1], (searched[-1] - (searched[-2] if len(searched) > 1 else 0.0)) / T_CONTROL
        assert h_dd[2] == pytest.approx(loss.kv ** 2 / 4 * s + loss.kv * (rate - h[2]), abs=1e-9)
        step_once(simulator)
    np.testing.assert_allclose(searched, [0.00003, 0.00006, 0.00009, 0.0001, 0.0001, 0.0001], atol=1e-15)
    np.testing.assert_allclose(x[HybridState.LOSS_AXIS], ref.pose(q)[1][:, 2], atol=1e-12)  # tool z at the loss


def test_no_search_while_no_push_is_asked(ref):
    """A lift-off (f_des under the loss threshold): the loss holds the pose, ν_z = −kv ḣ_z, s stays 0."""
    loss = ContactLossConfig(samples=3, kv=30.0, filter_time=0.0, inertia_compensation=False)
    controller, simulator, ctx, q, v = lost_controller(ref, loss)
    controller.GetInputPort("f_des").FixValue(ctx, [0.0])
    for _ in range(3):
        step_once(simulator)
    assert hybrid_state(controller, ctx)[HybridState.SEARCH] == pytest.approx(loss.approach_speed * T_CONTROL)
    h = ref.tool_twist(q, v)
    h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), WEAK))
    s = loss.approach_speed * T_CONTROL  # searched in the declaring update, before f_des went to 0
    assert h_dd[2] == pytest.approx(loss.kv ** 2 / 4 * s - loss.kv * h[2], abs=1e-9)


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
    """The same feed with inertia_compensation off: no loss (the runaway of issue 17's plate edge)."""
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
    """Each stretch of mode 2: start, duration to the next sample out of it, recovered if mode 1 follows."""
    t = np.arange(12) * 0.001
    mode = np.array([0, 1, 1, 2, 2, 2, 1, 1, 2, 2, 2, 2])
    p = np.arange(36, dtype=float).reshape(12, 3)
    events = contact_loss_events(t, mode, p)
    assert events == [
        {"t_start_s": 0.003, "duration_s": pytest.approx(0.003), "recovered": True, "position_T": [9.0, 10.0, 11.0]},
        {"t_start_s": 0.008, "duration_s": pytest.approx(0.004), "recovered": False,
         "position_T": [24.0, 25.0, 26.0]},
    ]
    assert "t = 0.008 s" in describe_loss(events[1]) and "not regained" in describe_loss(events[1])
    assert contact_loss_events(t, np.ones(12), p) == []


def test_contact_loss_watch_names_the_setting():
    """The stop reason appears at mode 2 only and names safety.stop_on_contact_loss."""
    watch = ContactLossWatch()
    assert watch.update(1.0, 1.0) is None and watch.update(1.0, 0.0) is None
    assert "stop_on_contact_loss" in watch.update(1.25, 2.0)
