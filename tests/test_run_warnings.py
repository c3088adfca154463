"""Nothing to guess: a run shorter than its path says so, and a null metric says why."""

import json
import logging
import subprocess
import sys

import numpy as np
import pytest

from drake_hfp.planning.run_length import path_table, run_length_warnings, segment_summaries
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.trajectories.segments import QUINTIC_PEAK_RATE
from drake_hfp.trajectories.trajectory import TaskTrajectory


def trajectory_of(scenario):
    return TaskTrajectory(scenario.start.pose, scenario.trajectory, segments_name="trajectory")


def test_a_line_given_max_speed_lasts_1875_length_over_speed():
    """user_mesh's slide: 1.875 · L / v s long, L = |Δp|, peak speed = max_speed."""
    scenario = load_scenario("user_mesh")
    rows = segment_summaries(scenario, trajectory_of(scenario))
    slide = rows[3]
    length = np.linalg.norm(np.subtract([0.56, 0.45, 0.18], [0.42, 0.33, 0.17]))
    assert slide["length_m"] == pytest.approx(length, rel=1e-5)
    assert slide["t1_s"] - slide["t0_s"] == pytest.approx(QUINTIC_PEAK_RATE * length / 0.04, rel=1e-12)
    assert slide["peak_speed_m_s"] == pytest.approx(0.04, rel=1e-4)
    assert rows[0]["length_m"] == 0.0


def test_a_run_shorter_than_its_path_says_where_it_is_cut():
    """--duration 8 on user_mesh cuts the slide at L · s(τ) (the quintic), and the warning gives the path's end."""
    scenario = load_scenario("user_mesh", ["duration=8"])
    trajectory = trajectory_of(scenario)
    (line,) = run_length_warnings(scenario, trajectory)
    t0, t1 = trajectory.segment_times[3:5]
    tau = (8.0 - t0) / (t1 - t0)
    length = np.linalg.norm(np.subtract([0.56, 0.45, 0.18], [0.42, 0.33, 0.17]))
    cut = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    assert f"is cut at {cut:.4f} m" in line and f"ends at {trajectory.end_time:.3f} s" in line
    assert f"trajectory[3] (Line, {length:.4f} m" in line
    assert run_length_warnings(load_scenario("user_mesh"), trajectory) == []  # its own duration plays all of it
    assert "path: 0.2247 m" in path_table(scenario, trajectory)


def test_a_run_shorter_than_its_force_profile_warns():
    scenario = load_scenario("table_tool_hybrid", ["duration=12.5"])  # the ramp runs 12 to 13 s
    lines = run_length_warnings(scenario, trajectory_of(scenario))
    assert any("force profile, whose last change is at 13.000 s" in line for line in lines)


def test_short_run_warns_and_gives_each_null_metric_a_reason(tmp_path, caplog):
    """table_tool_hybrid for 1.5 s: the switch (≈ 1.06 s) + settle_time 2 s is after the end; metrics.json says so."""
    scenario = load_scenario(
        "table_tool_hybrid", ["duration=1.5", "outputs.figure_format=svg", "outputs.progress=false"]
    )
    with caplog.at_level(logging.WARNING, logger="drake_hfp"):
        result = simulate(scenario, tmp_path / "run", meshcat=False)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    start = metrics["t_switch_s"] + 2.0
    assert metrics["force_error_rms_N"] is None
    reason = metrics["null_reasons"]["force_error_rms_N"]
    assert f"starts at {start:.3f} s, after the run's end at 1.500 s" in reason
    assert "window_0.force_error_rms_N" in metrics["null_reasons"]  # the scenario's extra windows too
    assert set(metrics["null_reasons"]) == {k for k, v in metrics.items() if v is None} | {
        f"{k}.{s}"
        for k, v in metrics.items()
        if k.startswith(("window_", "segment_"))
        for s, x in v.items()
        if x is None
    }
    messages = [r.getMessage() for r in caplog.records]
    assert any("ends before the trajectory" in m for m in messages)
    assert any("force_error_rms_N" in m and reason in m for m in messages)
    assert result.metrics["warnings"] == metrics["warnings"]
    figures = {p.name for p in (tmp_path / "run").glob("*.svg")}  # outputs.figure_format: the run's figures in SVG
    assert {"pose.svg", "contact.svg", "torques.svg"} <= figures and not list((tmp_path / "run").glob("*.png"))


def test_run_path_prints_the_segments():
    done = subprocess.run(
        [sys.executable, "-m", "drake_hfp.cli", "run", "user_mesh", "--path", "--duration", "8"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "[3] Line" in done.stdout and "is cut at" in done.stdout


def test_a_resolution_for_vector_figures_warns_once(tmp_path, capsys):
    """outputs.figure_dpi with svg figures, and plot --dpi with svg or pdf: one warning that the dpi is ignored
    (in metrics.json and on stderr); none for png, nor for svg at the default resolution."""
    from drake_hfp.cli import main

    out = tmp_path / "run"
    overrides = ["--set", "outputs.figure_format=svg", "--set", "outputs.figure_dpi=300"]
    assert main(["run", "table_tool_hybrid", "--duration", "0.05", "--out", str(out), "--no-meshcat", *overrides]) == 0
    expected = "outputs.figure_dpi = 300 is ignored: svg figures are vector graphics (the resolution is for png)"
    assert json.loads((out / "metrics.json").read_text())["warnings"].count(expected) == 1
    assert capsys.readouterr().err.count(expected) == 1

    def plot_warnings(*args):
        assert main(["plot", str(out), *args]) == 0
        return [line for line in capsys.readouterr().err.splitlines() if "is ignored" in line]

    assert plot_warnings() == [f"drake-hfp: warning: {expected}"]  # the run's own format and resolution
    assert plot_warnings("--dpi", "150") == [
        "drake-hfp: warning: --dpi = 150 is ignored: svg figures are vector graphics (the resolution is for png)"
    ]
    assert plot_warnings("--format", "png", "--dpi", "150") == []
    default = tmp_path / "default"
    assert main(["run", "table_tool_hybrid", "--duration", "0.01", "--out", str(default), "--no-meshcat",
                 "--set", "outputs.figure_format=svg"]) == 0  # fmt: skip
    assert not any("is ignored" in w for w in json.loads((default / "metrics.json").read_text())["warnings"])
