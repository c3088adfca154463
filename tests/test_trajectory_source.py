"""TaskTrajectory / TaskSpaceTrajectorySource against formulas written out here."""

import math
import re

import numpy as np
import pytest
from fixed_inputs import fixed_input_test
from pydrake.common.yaml import yaml_load_typed

from drake_hfp.common.errors import DrakeHfpError, OatSingularityError
from drake_hfp.systems.sources.trajectory_source import TaskSpaceTrajectorySource, TrajectoryLeaf
from drake_hfp.trajectories.segments import Analytic, Hold, Line, Sampled, ThesisCircle, TrajectoryError
from drake_hfp.trajectories.trajectory import TaskTrajectory

PORTS = ("y_des", "ydot_des", "yddot_des")
Y0 = np.array([0.4, 0.5, 0.2, 0.0, 0.1, -0.1])
Y1 = np.array([0.5, 0.35, 0.05, -0.3, 0.4, 0.2])


def quintic(tau):
    """s, ds/dτ, d²s/dτ² of 10τ³ − 15τ⁴ + 6τ⁵."""
    return (
        10 * tau**3 - 15 * tau**4 + 6 * tau**5,
        30 * tau**2 - 60 * tau**3 + 30 * tau**4,
        60 * tau - 180 * tau**2 + 120 * tau**3,
    )


def circle_5_2(t, R=0.25, w=math.pi / 8, c=(0.4, 0.3, 0.1)):
    """Thesis §5.2 path and its derivatives, typed from the thesis."""
    y = [0.707 * R * math.cos(w * t) + c[0], R * math.sin(w * t) + c[1], 0.707 * R * math.cos(w * t) + c[2]]
    y += [-0.5 * math.sin(w * t) + 0.5] * 3
    yd = [-0.707 * R * w * math.sin(w * t), R * w * math.cos(w * t), -0.707 * R * w * math.sin(w * t)]
    yd += [-0.5 * w * math.cos(w * t)] * 3
    ydd = [-0.707 * R * w**2 * math.cos(w * t), -R * w**2 * math.sin(w * t), -0.707 * R * w**2 * math.cos(w * t)]
    ydd += [0.5 * w**2 * math.sin(w * t)] * 3
    return np.array(y), np.array(yd), np.array(ydd)


def wiggle(t):
    """A smooth analytic path starting at Y1, with its derivatives."""
    a = np.array([0.01, -0.02, 0.03, 0.1, -0.05, 0.2])
    y = Y1 + a * np.sin(2 * t) + 0.01 * t**3
    return y, 2 * a * np.cos(2 * t) + 0.03 * t**2, -4 * a * np.sin(2 * t) + 0.06 * t


SAMPLED = Sampled(times=[0.0, 0.4, 1.0, 1.5], values=[list(Y1), list(Y1 + 0.05), list(Y1 - 0.02), list(Y1 + 0.01)])


def source_eval(source, context, t):
    context.SetTime(t)
    return [source.GetOutputPort(name).Eval(context).copy() for name in PORTS]


def test_line_quintic_values():
    """A Line follows y0 + (target − y0)·s(t/T) with the quintic's exact rates; rest at both ends."""
    T = 2.0
    traj = TaskTrajectory(Y0, [Line(target=list(Y1), duration=T)])
    d = Y1 - Y0
    for tau in [0.0, 0.1, 0.37, 0.5, 0.8, 0.999]:
        y, yd, ydd = traj.eval(tau * T)
        s, sd, sdd = quintic(tau)
        assert np.allclose(y, Y0 + d * s, atol=1e-14, rtol=0)
        assert np.allclose(yd, d * sd / T, atol=1e-13, rtol=0)
        assert np.allclose(ydd, d * sdd / T**2, atol=1e-12, rtol=0)
    y_start, yd_start, ydd_start = traj.eval(0.0)
    y_end, yd_end, ydd_end = traj.eval(T - 1e-12)
    assert np.allclose(y_start, Y0, atol=1e-15) and np.allclose(y_end, Y1, atol=1e-12)
    assert np.max(np.abs(np.r_[yd_start, ydd_start, yd_end, ydd_end])) < 1e-9
    assert traj.end_time == T and np.array_equal(traj.segment_times, [0.0, T])


def test_line_duration_from_max_speed():
    """From max_speed the duration is 1.875·d/v and the peak speed equals max_speed."""
    target = Y0 + np.array([0.3, -0.4, 0.0, 0.0, 0.0, 0.0])  # 0.5 m, no rotation
    traj = TaskTrajectory(Y0, [Line(target=list(target), max_speed=0.1)])
    assert abs(traj.end_time - 1.875 * 0.5 / 0.1) < 1e-12
    speeds = [np.linalg.norm(traj.eval(t)[1][:3]) for t in np.linspace(0, traj.end_time, 2001)]
    assert abs(max(speeds) - 0.1) < 1e-9
    assert abs(np.linalg.norm(traj.eval(traj.end_time / 2)[1][:3]) - 0.1) < 1e-12


def test_line_duration_uses_the_larger_requirement():
    """With both limits, the binding one sets the duration; the other stays below its limit."""
    target = Y0 + np.array([0.01, 0.0, 0.0, 0.6, 0.0, 0.8])  # 0.01 m, 1 rad
    traj = TaskTrajectory(Y0, [Line(target=list(target), max_speed=0.1, max_angular_rate=0.5)])
    assert abs(traj.end_time - 1.875 * 1.0 / 0.5) < 1e-12
    _, yd, _ = traj.eval(traj.end_time / 2)
    assert abs(np.linalg.norm(yd[3:]) - 0.5) < 1e-9 and np.linalg.norm(yd[:3]) < 0.1


@pytest.mark.parametrize(
    "line, match",
    [
        (Line(target=list(Y1)), "give a duration"),
        (Line(target=list(Y1), duration=1.0, max_speed=0.1), "not both"),
        (Line(target=list(Y1), max_speed=0.1), "max_angular_rate is not given"),
        (Line(target=[0.1, 0.2], duration=1.0), "6 finite numbers"),
        (Line(target=list(Y1), duration=-1.0), "duration"),
    ],
)
def test_line_bad_parameters(line, match):
    """A Line without a usable duration or target is a TrajectoryError naming the segment."""
    with pytest.raises(TrajectoryError, match=match) as info:
        TaskTrajectory(Y0, [Hold(1.0), line])
    assert "segments[1] (Line)" in str(info.value)


def test_thesis_circle_5_2():
    """ThesisCircle outputs the §5.2 formulas and their analytic derivatives."""
    traj = TaskTrajectory(circle_5_2(0.0)[0], [ThesisCircle(duration=16.0)])
    for t in np.linspace(0.0, 15.9, 53):
        for got, expected in zip(traj.eval(t), circle_5_2(t)):
            assert np.allclose(got, expected, atol=1e-14, rtol=0)


def test_circle_params_and_analytic_equivalence():
    """Non-default circle parameters are used, and Analytic(circle.evaluate) gives the same numbers."""
    circle = ThesisCircle(duration=3.0, radius=0.1, omega=0.7, center=[0.1, -0.2, 0.3])
    start = circle_5_2(0.0, R=0.1, w=0.7, c=(0.1, -0.2, 0.3))[0]
    a = TaskTrajectory(start, [circle])
    b = TaskTrajectory(start, [Analytic(duration=3.0, function=circle.evaluate)])
    for t in np.linspace(0, 2.99, 11):
        expected = circle_5_2(t, R=0.1, w=0.7, c=(0.1, -0.2, 0.3))
        for got_a, got_b, e in zip(a.eval(t), b.eval(t), expected):
            assert np.allclose(got_a, e, atol=1e-14, rtol=0) and np.array_equal(got_a, got_b)


@pytest.mark.parametrize(
    "y0, segment",
    [
        (Y0, Hold(2.0)),
        (Y0, Line(target=list(Y1), duration=2.0)),
        (circle_5_2(0.0)[0], ThesisCircle(duration=16.0)),
        (Y1, Analytic(duration=2.0, function=wiggle)),
        (Y1, SAMPLED),
    ],
    ids=["Hold", "Line", "ThesisCircle", "Analytic", "Sampled"],
)
def test_rates_are_derivatives_of_ports(y0, segment):
    """ẏ_des and ÿ_des equal central differences of the y_des and ẏ_des ports."""
    source = TaskSpaceTrajectorySource(TaskTrajectory(y0, [segment]))
    context = source.CreateDefaultContext()
    h = 1e-5
    end = source.trajectory.end_time
    for t in np.linspace(0.013, end - 0.013, 17):
        y_p, yd_p, _ = source_eval(source, context, t + h)
        y_m, yd_m, _ = source_eval(source, context, t - h)
        _, yd, ydd = source_eval(source, context, t)
        assert np.max(np.abs(yd - (y_p - y_m) / (2 * h))) < 1e-6
        assert np.max(np.abs(ydd - (yd_p - yd_m) / (2 * h))) < 1e-4


def joint_steps(traj, eps=1e-9):
    """|right − left| of y, ẏ, ÿ at each interior segment boundary and at the end."""
    steps = []
    for tb in traj.segment_times[1:]:
        left, right = traj.eval(tb - eps), traj.eval(tb)
        steps.append([right[i] - left[i] for i in range(3)])
    return steps


def test_continuity_hold_line_line_hold():
    """Hold→Line→Line→Hold: y, ẏ and ÿ are continuous at every joint and at the end."""
    y2 = Y1 + np.array([0.05, 0.1, -0.05, 0.2, -0.1, 0.3])
    traj = TaskTrajectory(
        Y0, [Hold(1.0), Line(target=list(Y1), duration=1.5), Line(target=list(y2), duration=0.8), Hold(0.5)]
    )
    assert np.allclose(traj.segment_times, [0.0, 1.0, 2.5, 3.3, 3.8])
    for dy, dyd, dydd in joint_steps(traj):
        assert np.max(np.abs(dy)) < 1e-8 and np.max(np.abs(dyd)) < 1e-7 and np.max(np.abs(dydd)) < 1e-6
    assert np.allclose(traj.eval(2.5)[0], Y1) and np.allclose(traj.eval(3.3)[0], y2)


def test_continuity_hold_circle():
    """Hold→Circle: y is continuous; ẏ and ÿ step by the circle's initial rates (it starts moving, as in §5.2)."""
    start, yd0, ydd0 = circle_5_2(0.0)
    traj = TaskTrajectory(start, [Hold(1.0), ThesisCircle(duration=4.0)])
    (dy, dyd, dydd), (dy_end, _, _) = joint_steps(traj)
    assert np.max(np.abs(dy)) < 1e-8 and np.max(np.abs(dy_end)) < 1e-8
    assert np.allclose(dyd, yd0, atol=1e-12) and np.allclose(dydd, ydd0, atol=1e-12)
    assert np.allclose(traj.y_end, circle_5_2(4.0)[0], atol=1e-14)


def test_jump_raises_trajectory_error():
    """A circle that does not start at y0 raises TrajectoryError naming the segment and suggesting a Line."""
    with pytest.raises(TrajectoryError) as info:
        TaskTrajectory(Y0, [Hold(1.0), ThesisCircle(duration=16.0)])
    message = str(info.value)
    assert "segments[1] (ThesisCircle)" in message and "Line(" in message
    jump = np.linalg.norm(circle_5_2(0.0)[0][:3] - Y0[:3])
    assert f"{jump:.6g} m" in message
    assert isinstance(info.value, DrakeHfpError)


def test_sampled_jump_and_bad_table():
    """A Sampled table not starting at the previous end, or malformed, raises TrajectoryError naming it."""
    with pytest.raises(TrajectoryError, match=r"segments\[0\] \(Sampled\) starts"):
        TaskTrajectory(Y0, [SAMPLED])
    with pytest.raises(TrajectoryError, match=r"segments\[0\] \(Sampled\).*times\[0\] must be 0"):
        TaskTrajectory(Y1, [Sampled(times=[0.5, 1.0], values=[list(Y1), list(Y1)])])
    with pytest.raises(TrajectoryError, match="rows"):
        TaskTrajectory(Y1, [Sampled(times=[0.0, 1.0], values=[list(Y1)])])


def test_sampled_spline_through_samples_at_rest():
    """Sampled passes through its samples, with zero velocity at both ends (clamped spline)."""
    traj = TaskTrajectory(Y1, [Hold(0.5), SAMPLED])
    for t, v in zip(SAMPLED.times, SAMPLED.values):
        assert np.allclose(traj.eval(0.5 + t - (1e-12 if t == SAMPLED.times[-1] else 0))[0], v, atol=1e-10)
    assert np.max(np.abs(traj.eval(0.5)[1])) < 1e-12
    assert np.max(np.abs(traj.eval(2.0 - 1e-12)[1])) < 1e-9


def time_in_message(message):
    return float(re.search(r"t = ([-+0-9.e]+) s", message).group(1))


def test_line_through_singularity():
    """A Line from A = 1.2 to A = 1.8 raises OatSingularityError naming the segment and a time inside it."""
    start = np.array([0.4, 0.3, 0.2, 0.0, 1.2, 0.0])
    target = [0.4, 0.3, 0.2, 0.0, 1.8, 0.0]
    with pytest.raises(OatSingularityError) as info:
        TaskTrajectory(start, [Hold(1.0), Line(target=target, duration=2.0)])
    message = str(info.value)
    assert "segments[1] (Line)" in message and "A = +1.570796" in message
    assert 1.0 < time_in_message(message) < 3.0


def test_singularity_margin_at_line_end():
    """A Line ending 0.005 rad short of π/2 violates the 1e-2 margin; 0.02 rad short is fine."""
    start = [0.4, 0.3, 0.2, 0.0, 1.2, 0.0]
    with pytest.raises(OatSingularityError, match=r"segments\[0\] \(Line\)"):
        TaskTrajectory(start, [Line(target=[0.4, 0.3, 0.2, 0.0, math.pi / 2 - 0.005, 0.0], duration=1.0)])
    TaskTrajectory(start, [Line(target=[0.4, 0.3, 0.2, 0.0, math.pi / 2 - 0.02, 0.0], duration=1.0)])


def test_analytic_through_singularity_found_on_grid():
    """An Analytic path whose A crosses π/2 inside the segment is caught by the grid check, with its time."""

    def f(t):
        a = 1.5 + 0.2 * math.sin(t)
        return (
            np.array([0, 0, 0, 0, a, 0.0]),
            np.array([0, 0, 0, 0, 0.2 * math.cos(t), 0]),
            np.array([0, 0, 0, 0, -0.2 * math.sin(t), 0]),
        )

    with pytest.raises(OatSingularityError, match=r"segments\[1\] \(Analytic\)") as info:
        TaskTrajectory(f(0.0)[0], [Hold(1.0), Analytic(duration=2.0, function=f)])
    t_cross = 1.0 + math.asin((math.pi / 2 - 1.5) / 0.2)
    assert abs(time_in_message(str(info.value)) - t_cross) < 2e-3


def test_thesis_start_orientations_are_regular():
    """The §5.4 parabola (−π/2, 0, 0) and §5.5 sphere start orientations pass the singularity check."""
    parabola = [0.0, 0.2, 0.0, -math.pi / 2, 0.0, 0.0]
    traj = TaskTrajectory(
        parabola, [Hold(10.0), Line(target=[0.25, 0.2, -0.375, -math.pi / 2, 0.0, 0.0], max_speed=0.05)]
    )
    assert traj.end_time > 10.0
    sphere = [0.0, 0.4, -0.3, -math.pi / 2, -0.321751, 0.901832]
    TaskTrajectory(sphere, [Hold(10.0), Line(target=[0.4, 0.25, -0.1658] + sphere[3:], duration=10.0)])


def test_source_ports_match_eval_and_hold():
    """The ports return TaskTrajectory.eval (to rounding); y0 / the end pose held with zero rates outside [0, end]."""
    start = circle_5_2(0.0)[0]
    traj = TaskTrajectory(start, [ThesisCircle(duration=2.0), Hold(0.5), Line(target=list(Y1), duration=1.0)])
    source = TaskSpaceTrajectorySource(traj)
    assert source.compiled  # these segments are evaluated in C++
    assert [source.get_output_port(i).get_name() for i in range(3)] == list(PORTS)
    assert all(source.GetOutputPort(name).size() == 6 for name in PORTS)
    context = source.CreateDefaultContext()
    for t in [-1.0, 0.0, 0.3, 0.5, 1.7, 2.5, 3.2, 3.5, 50.0]:
        for got, expected in zip(source_eval(source, context, t), traj.eval(t)):
            assert np.max(np.abs(got - expected)) <= 1e-12
    for t, pose in [(-1.0, start), (3.5, Y1), (50.0, Y1)]:
        y, yd, ydd = source_eval(source, context, t)
        assert np.allclose(y, pose, atol=1e-12) and not yd.any() and not ydd.any()
    ends_moving = TaskSpaceTrajectorySource(TaskTrajectory(start, [ThesisCircle(duration=2.0)]))
    y, yd, ydd = source_eval(ends_moving, ends_moving.CreateDefaultContext(), 2.5)
    assert np.allclose(y, circle_5_2(2.0)[0], atol=1e-14) and not yd.any() and not ydd.any()


@pytest.mark.parametrize(
    "y0, segments",
    [
        (Y0, [Hold(0.5), Line(target=list(Y1), duration=2.0), Hold(1.0), Line(target=list(Y0), duration=0.7)]),
        (circle_5_2(0.0)[0], [ThesisCircle(duration=16.0)]),
        (
            circle_5_2(0.0)[0],
            [
                ThesisCircle(duration=2.0),
                Hold(0.5),
                Line(target=list(Y1), duration=1.0),
                SAMPLED,
                Line(target=list(circle_5_2(0.0)[0]), duration=1.0),
                ThesisCircle(duration=3.0, radius=0.25, omega=math.pi / 8),
            ],
        ),
        (
            circle_5_2(0.0, R=0.1, w=1.3, c=(0.3, 0.2, 0.1))[0],
            [ThesisCircle(duration=5.0, radius=0.1, omega=1.3, center=[0.3, 0.2, 0.1])],
        ),
    ],
    ids=["hold-line", "circle", "all-kinds", "other-circle"],
)
def test_compiled_ports_equal_the_python_evaluation(y0, segments):
    """Without Analytic segments the ports are one C++ trajectory; it equals TaskTrajectory.eval to 1e-12.

    Dense grid, every segment boundary exactly and just before it, and outside [0, end].
    """
    traj = TaskTrajectory(y0, segments)
    source = TaskSpaceTrajectorySource(traj)
    assert source.compiled
    context = source.CreateDefaultContext()
    times = np.concatenate(
        [
            np.linspace(-1.5, traj.end_time + 1.5, 3001),
            traj.segment_times,
            np.nextafter(traj.segment_times, -np.inf),
            [-1.0, traj.end_time + 1.0, 1e4],
        ]
    )
    worst = 0.0
    for t in times:
        for got, expected in zip(source_eval(source, context, float(t)), traj.eval(float(t))):
            worst = max(worst, float(np.max(np.abs(got - expected))))
    assert worst <= 1e-12, worst


def test_analytic_segments_keep_the_python_evaluation():
    """With an Analytic segment the ports are TaskTrajectory.eval itself (bit for bit)."""
    traj = TaskTrajectory(Y1, [Hold(0.2), Analytic(duration=1.0, function=wiggle)], check_step=0.1)
    source = TaskSpaceTrajectorySource(traj)
    assert not source.compiled
    context = source.CreateDefaultContext()
    for t in [-1.0, 0.0, 0.1, 0.2, 0.7, 1.2, 5.0]:
        for got, expected in zip(source_eval(source, context, t), traj.eval(t)):
            assert np.array_equal(got, expected)


def test_three_ports_cost_one_evaluation():
    """Evaluating the three ports at one time calls the segment function once."""
    calls = []

    def counted(t):
        calls.append(t)
        return wiggle(t)

    source = TaskSpaceTrajectorySource(TaskTrajectory(Y1, [Analytic(duration=1.0, function=counted)], check_step=0.1))
    context = source.CreateDefaultContext()
    for t in [0.25, 0.5]:
        calls.clear()
        source_eval(source, context, t)
        assert calls == [t]


def test_segments_load_from_yaml():
    """The segment dataclasses are built by Drake's typed YAML loader; a missing duration is named at build."""
    line = yaml_load_typed(schema=Line, data="target: [0.5, 0.35, 0.05, -0.3, 0.4, 0.2]\nmax_speed: 0.1\n")
    circle = yaml_load_typed(schema=ThesisCircle, data="duration: 8.0\nradius: 0.1\n")
    assert line == Line(target=list(Y1), max_speed=0.1, max_angular_rate=None)
    assert circle == ThesisCircle(duration=8.0, radius=0.1)
    with pytest.raises(TrajectoryError, match=r"segments\[0\] \(Hold\): duration \(s\) is not set"):
        TaskTrajectory(Y0, [yaml_load_typed(schema=Hold, data="{}")])


def test_messages_use_the_callers_names():
    """A scenario's trajectory names its segments trajectory[i] and its initial pose start, as in the YAML."""
    names = {"segments_name": "trajectory", "y0_name": "start"}
    with pytest.raises(TrajectoryError, match=r"^trajectory\[1\] \(Line\): duration \(s\) must be"):
        TaskTrajectory(Y0, [Hold(1.0), Line(target=list(Y1), duration=-1.0)], **names)
    with pytest.raises(
        TrajectoryError,
        match=r"^trajectory\[0\] \(Sampled\) starts .* from where start ends.*"
        r"before trajectory\[0\]",
    ):
        TaskTrajectory(Y0, [Sampled(times=[0.0, 1.0], values=[list(Y1), list(Y1)])], **names)
    with pytest.raises(OatSingularityError, match=r"^start: at t = 0 s"):
        TaskTrajectory(Y0 + np.array([0, 0, 0, 0, math.pi / 2 - 0.1, 0]), [], **names)


@pytest.mark.parametrize(
    "y0, segments",
    [
        (Y0, [Hold(0.5), Line(target=list(Y1), duration=2.0), Hold(1.0)]),
        (circle_5_2(0.0)[0], [ThesisCircle(duration=16.0)]),
        (circle_5_2(0.0)[0], [ThesisCircle(duration=2.0), Hold(0.5), Line(target=list(Y1), duration=1.0), SAMPLED]),
    ],
    ids=["line", "circle", "all-kinds"],
)
def test_speed_bound_holds_and_is_close(y0, segments):
    """speed_bound() >= |ẏ_des[:3]| everywhere (dense grid), and within 10 % of the largest value found."""
    traj = TaskTrajectory(y0, segments)
    times = np.linspace(-0.5, traj.end_time + 0.5, 40001)
    peak = max(np.linalg.norm(traj.eval(float(t))[1][:3]) for t in times)
    assert peak <= traj.speed_bound() <= 1.1 * peak + 1e-12


def test_no_speed_bound_with_an_analytic_segment():
    """An Analytic segment's speed is unknown: no bound (the safety monitor then checks every step)."""
    assert TaskTrajectory(Y1, [Analytic(duration=1.0, function=wiggle)], check_step=0.1).speed_bound() is None


@fixed_input_test(TrajectoryLeaf)
def test_trajectory_leaf_outputs_the_analytic_function():
    """TrajectoryLeaf, the Python system of a source with an Analytic segment: its ports are the function's
    (y, ẏ, ÿ) at the segment's local time, and the held first pose before t = 0."""
    leaf = TrajectoryLeaf(TaskTrajectory(Y1, [Hold(0.2), Analytic(duration=1.0, function=wiggle)], check_step=0.1))
    context = leaf.CreateDefaultContext()
    for t in [0.25, 0.7, 1.1]:
        context.SetTime(t)
        for i, expected in enumerate(wiggle(t - 0.2)):
            np.testing.assert_allclose(leaf.get_output_port(i).Eval(context), expected, rtol=0, atol=1e-15)
    context.SetTime(-1.0)
    np.testing.assert_array_equal(leaf.GetOutputPort("y_des").Eval(context), Y1)
    np.testing.assert_array_equal(leaf.GetOutputPort("yddot_des").Eval(context), np.zeros(6))
