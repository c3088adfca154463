"""Simulated faults the tool-space hybrid controller must survive without a runaway (table press)."""

import numpy as np

from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario


def press(tmp_path, name, duration, *overrides):
    scenario = load_scenario(
        "table_tool_hybrid", [f"duration={duration}", "outputs.figures=false", "outputs.metrics.windows=[]", *overrides]
    )
    result = simulate(scenario, tmp_path / name, meshcat=False, quiet=True)
    log = dict(np.load(tmp_path / name / "log.npz"))
    return result, log


def push_near(log, t0, t1):
    sel = (log["t"] >= t0) & (log["t"] <= t1)
    return log["push_true"][sel]


def test_single_force_spike(tmp_path):
    """One 60 N outlier sample at 2.5 s: the press recovers within 0.5 s, no contact loss, no runaway."""
    result, log = press(tmp_path, "spike", 3.5, "sensor.outliers=[[2.5, 0, 0, 60, 0, 0, 0]]")
    assert result.status == "completed"
    assert result.metrics["contact_losses"] == 0
    assert np.max(np.linalg.norm(log["contact_force_T"], axis=1)) < 30.0
    assert np.all(np.abs(push_near(log, 3.0, 3.5) - 10.0) < 0.2)
    assert np.any(np.abs(push_near(log, 2.5, 2.6) - 10.0) > 0.5)  # the spike did reach the loop


def test_jr3_like_noise(tmp_path):
    """Sensor noise (0.1–0.2 N, 5 mN m) through a 100 Hz filter: RMS force error < 0.3 N, no contact loss."""
    result, _ = press(
        tmp_path, "noise", 3.5, "sensor.noise_std=[0.1, 0.1, 0.2, 0.005, 0.005, 0.005]", "sensor.cutoff_hz=100.0"
    )
    assert result.status == "completed"
    assert result.metrics["contact_losses"] == 0 and result.metrics["force_error_rms_N"] < 0.3
    assert result.metrics["misalignment_max_deg"] < 2.0


def test_step_in_desired_force(tmp_path):
    """f_des steps 10 → 15 N at 2.5 s: settled within 0.7 s, overshoot < 3 N, no contact loss."""
    result, log = press(
        tmp_path,
        "step",
        3.5,
        "force=!Piecewise {times: [0, 2.5], pieces: [!Constant {value_N: 10}, !Constant {value_N: 15}]}",
    )
    assert result.status == "completed" and result.metrics["contact_losses"] == 0
    assert np.max(push_near(log, 2.5, 3.5)) < 18.0
    assert np.all(np.abs(push_near(log, 3.2, 3.5) - 15.0) < 0.2)


def test_sliding_off_the_edge(tmp_path):
    """The table ends under the sliding tool: contact lost (mode 2), bounded search and hold, no runaway."""
    result, log = press(
        tmp_path,
        "edge",
        6.0,
        "surfaces[0].size=[0.12, 0.3, 0.1]",
        "surfaces[0].pose=[0.4, 0.5, 0.135, 0, 0, 0]",
        "trajectory[2].duration=0.5",
    )
    assert result.status == "completed", result.reason
    lost = log["mode"] == 2
    assert np.any(lost) and result.metrics["contact_lost_time_s"] > 0.2
    speed = np.linalg.norm(log["ydot"][:, :3], axis=1)
    assert np.max(speed[lost]) < 0.15  # the slide brought to rest, the search at 0.02 m/s along tool z
    assert np.max(np.abs(log["tau"])) <= 186.4
