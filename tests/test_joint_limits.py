"""Joint limits during a run: the events in metrics.json, their warnings, and the safety stop."""

import contextlib
import io
import json
import logging
import math

import numpy as np
import pytest

from drake_hfp.analysis.joint_limit_events import JointLimitWatch, describe_event, joint_limit_events
from drake_hfp.cli import main
from drake_hfp.robots.limits import JOINT_LIMIT_BAND
from drake_hfp.robots.puma560.kinematics import qlim
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario

LOWER, UPPER = qlim().T

# Free motion, tool-space hybrid: the path turns the wrist from q5 = -80° toward -104°, past its -100° limit
# (the poses are the FK of Q_NOMINAL with q5 = -80° and -104°, task frame at the shoulder).
WRIST_TO_LIMIT = """\
description: "the wrist driven past its limit"
duration: 1.6
start:
  pose: [0.52747, -0.15005, -0.11265, -3.141592653589793, 0.0, -0.61087]
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.2}
  - !Line {target: [0.49344, -0.15005, -0.07616, -3.141592653589793, 0.0, -1.02974], duration: 1.0}
  - !Hold {duration: 0.4}
sensor:
  gravity_compensation: true
safety:
  max_torque_saturation_time: 5.0   # the wrist pushes against its stop: let the run go on
outputs:
  figures: false
  meshcat: false
"""


def _stretch_q(t, stretches):
    """q (N, 6) at the middle of every range, with joint j at distance d (rad) from a limit over [t0, t1)."""
    q = np.tile((LOWER + UPPER) / 2, (len(t), 1))
    for j, t0, t1, side, d in stretches:
        sel = (t >= t0) & (t < t1)
        q[sel, j] = LOWER[j] + d if side == "lower" else UPPER[j] - d
    return q


def test_events_are_the_stretches_within_one_degree():
    """Two stretches of joint 5, one of joint 2 at its upper limit and one at the end of the log: four events."""
    t = np.arange(0, 2.0, 1e-3)
    q = _stretch_q(
        t,
        [
            (4, 0.1, 0.3, "lower", 0.5 * JOINT_LIMIT_BAND),
            (4, 0.5, 0.6, "lower", -0.01),
            (1, 0.2, 0.25, "upper", 0.9 * JOINT_LIMIT_BAND),
            (0, 1.9, 3.0, "lower", 0.0),
            (2, 1.0, 1.5, "upper", 1.1 * JOINT_LIMIT_BAND),
        ],
    )  # 1.1° away: not an event
    events = joint_limit_events(t, q, LOWER, UPPER)
    assert [(e["joint"], e["limit"]) for e in events] == [(5, "lower"), (2, "upper"), (5, "lower"), (1, "lower")]
    assert [e["t_start_s"] for e in events] == pytest.approx([0.1, 0.2, 0.5, 1.9])
    assert [e["duration_s"] for e in events] == pytest.approx([0.2, 0.05, 0.1, 0.1])  # the last runs to 2.0 s
    assert events[2]["closest_deg"] == pytest.approx(math.degrees(-0.01))  # beyond the limit: negative
    assert events[1]["limit_deg"] == pytest.approx(225.0)
    assert json.loads(json.dumps(events)) == events  # plain JSON


def test_no_event_when_every_joint_is_clear():
    t = np.arange(0, 1.0, 1e-3)
    assert joint_limit_events(t, _stretch_q(t, []), LOWER, UPPER) == []
    assert joint_limit_events(t[:0], np.zeros((0, 6)), LOWER, UPPER) == []


def test_event_line_names_joint_limit_and_time():
    event = {
        "joint": 5,
        "t_start_s": 0.863,
        "duration_s": 0.168,
        "limit": "lower",
        "limit_deg": -100.0,
        "closest_deg": 0.005,
    }
    assert describe_event(event) == (
        "joint 5 within 1° of its lower limit -100.0° for 0.168 s from t = 0.863 s (closest 0.01°)"
    )


def test_watch_stops_within_the_band_and_names_angle_and_limit():
    watch = JointLimitWatch(LOWER, UPPER)
    q = (LOWER + UPPER) / 2
    assert watch.update(q) is None
    q[4] = LOWER[4] + 1.01 * JOINT_LIMIT_BAND
    assert watch.update(q) is None
    q[4] = LOWER[4] + 0.99 * JOINT_LIMIT_BAND
    assert watch.update(q) == (
        "joint 5 at -99.01° is within 1° of its lower limit -100.0° (safety.stop_at_joint_limit)"
    )


@pytest.fixture(scope="module")
def wrist_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("wrist") / "wrist.yaml"
    path.write_text(WRIST_TO_LIMIT)
    return path


@pytest.fixture(scope="module")
def wrist_run(wrist_file, tmp_path_factory):
    """The wrist scenario run once on the command line: (exit status, stderr, metrics, log)."""
    out = tmp_path_factory.mktemp("wrist_run") / "run"
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        status = main(["run", str(wrist_file), "--out", str(out)])
    log = dict(np.load(out / "log.npz"))
    return status, err.getvalue(), json.loads((out / "metrics.json").read_text()), log


def test_run_records_the_wrist_at_its_limit(wrist_run):
    """The run completes; joint_limit_events holds joint 5 at its lower limit over exactly the stretches the
    log's q5 spends within 1° of it (the wrist may bounce off the stop and come back: one event per stretch)."""
    status, _, metrics, log = wrist_run
    assert status == 0 and metrics["status"] == "completed"
    events = metrics["joint_limit_events"]
    assert events and all((e["joint"], e["limit"]) == (5, "lower") for e in events)
    near = log["q"][:, 4] - LOWER[4] < JOINT_LIMIT_BAND  # independent: straight from the log
    edges = np.flatnonzero(np.diff(np.concatenate(([0], near.astype(int), [0]))))
    stretches = list(zip(edges[::2], edges[1::2]))  # [start, stop) sample indices
    assert len(events) == len(stretches)
    # metrics.json comes from the full-precision q; log.npz keeps q as float32 (one ulp ≈ 1.2e-7 rad here)
    float32_ulp_deg = float(np.degrees(np.spacing(np.float32(abs(LOWER[4])))))
    for event, (k0, k1) in zip(events, stretches):
        assert event["t_start_s"] == pytest.approx(log["t"][k0])
        assert event["duration_s"] == pytest.approx((k1 - k0) * 1e-3)
        assert event["closest_deg"] == pytest.approx(
            np.degrees(np.min(log["q"][k0:k1, 4]) - LOWER[4]), abs=float32_ulp_deg
        )
    others = np.delete(log["q"], 4, axis=1)
    assert np.all(np.minimum(others - np.delete(LOWER, 4), np.delete(UPPER, 4) - others) >= JOINT_LIMIT_BAND)


def test_run_warns_before_and_after(wrist_run):
    """One reach warning before the run (joint 5, and when) and one line per event after it, on stderr and in metrics."""
    _, err, metrics, log = wrist_run
    reach, *event_lines = metrics["warnings"]
    assert reach.startswith(
        "reach: on the start's IK branch the predicted poses bring joint 5 within 1° of its limit at t = 0."
    )
    assert "4.0° beyond its limit -100.0°" in reach
    # the wrist's stop puts a force on the sensor (the switch to contact) with no surface; the loss test's mode 2
    # that follows is no contact loss (nothing was touched)
    assert (log["mode"] == 2).any() and not log["in_contact"].any()
    assert metrics["contact_loss_events"] == []
    assert event_lines == [describe_event(event) for event in metrics["joint_limit_events"]]
    lines = [line for line in err.splitlines() if line.startswith("drake-hfp: warning: ")]
    assert lines == [f"drake-hfp: warning: {line}" for line in (reach, *event_lines)]


def test_stop_at_joint_limit_aborts_with_status_3_and_keeps_the_log(wrist_file, wrist_run, tmp_path, capsys):
    """With safety.stop_at_joint_limit the run stops where the event starts, exit 3, the folder complete."""
    out = tmp_path / "stopped"
    status = main(["run", str(wrist_file), "--out", str(out), "--quiet", "--set", "safety.stop_at_joint_limit=true"])
    assert status == 3
    err = capsys.readouterr().err  # --quiet: no progress line, the warnings all the same
    metrics = json.loads((out / "metrics.json").read_text())
    assert err.splitlines() == [f"drake-hfp: warning: {line}" for line in metrics["warnings"]]
    assert metrics["status"] == "aborted"
    assert metrics["reason"].startswith("joint 5 at -99.") and "of its lower limit -100.0°" in metrics["reason"]
    log = np.load(out / "log.npz")
    t_event = wrist_run[2]["joint_limit_events"][0]["t_start_s"]
    assert log["t"][-1] == pytest.approx(t_event, abs=2e-3)
    assert (out / "scenario.yaml").is_file()


class _Recorder(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.lines = []

    def emit(self, record):
        self.lines.append(record.getMessage())


def test_python_api_sends_the_warnings_to_the_logger(wrist_file, tmp_path):
    """simulate() logs each warning once on the drake_hfp logger (quiet=False), none when quiet."""
    scenario = load_scenario(wrist_file, ["duration=1.0"])
    recorder = _Recorder()
    logging.getLogger("drake_hfp").addHandler(recorder)
    try:
        result = simulate(scenario, tmp_path / "a")
        loud, recorder.lines = recorder.lines, []
        simulate(scenario, tmp_path / "b", quiet=True)
    finally:
        logging.getLogger("drake_hfp").removeHandler(recorder)
    assert loud == result.metrics["warnings"] and len(loud) == 3  # reach, the path cut (duration=1.0), one event
    assert "ends before the trajectory" in loud[1]
    assert recorder.lines == []


def test_stop_option_defaults_off_and_is_a_boolean(tmp_path, capsys):
    assert load_scenario("table_tool_hybrid").safety.stop_at_joint_limit is False
    path = tmp_path / "bad.yaml"
    path.write_text("safety: {stop_at_joint_limit: 1.0}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "x")]) == 1
    assert "safety.stop_at_joint_limit: expected true or false" in capsys.readouterr().err
