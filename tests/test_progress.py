"""Progress that reads well everywhere: in place on a terminal, ten plain lines in a file; silent when quiet."""

import contextlib
import io
import json
import re
import time

import pytest
from pydrake.systems.analysis import Simulator

from drake_hfp.cli import main
from drake_hfp.run.loop import advance_times, run_simulation
from drake_hfp.run.outputs import results_block
from drake_hfp.run.progress import Progress, format_duration, time_left
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.station import build_diagram
from drake_hfp.studies.console import show_point_done, sweep_progress_text


class FakeTerminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_file_gets_one_plain_line_per_tenth():
    """Not a terminal: 37 updates give exactly the 10 lines of the tenths passed, without carriage returns."""
    stream = io.StringIO()
    progress = Progress(37, stream=stream)
    for done in range(1, 38):
        progress.update(done, f"done {done}")
    progress.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert lines == [f"done {d}" for d in (4, 8, 12, 15, 19, 23, 26, 30, 34, 37)]


def test_file_gets_one_line_when_one_update_passes_several_tenths():
    """Coarse updates (3 points): one line each, the last at the end."""
    stream = io.StringIO()
    progress = Progress(3, stream=stream)
    for done in (1, 2, 3):
        progress.update(done, f"{done}/3")
    assert stream.getvalue().splitlines() == ["1/3", "2/3", "3/3"]


def test_terminal_line_is_rewritten_in_place():
    """A terminal: every update rewrites one line (\\r, blanks over a longer earlier text), one newline at close."""
    stream = FakeTerminal()
    progress = Progress(4, stream=stream)
    progress.update(1, "first, a long text")
    progress.update(2, "short")
    progress.note("a line that stays")
    progress.update(3, "third")
    progress.close()
    assert stream.getvalue() == ("\rfirst, a long text" + "\rshort" + " " * 13 + "\ra line that stays\n" + "\rthird\n")


def test_durations_and_time_left():
    assert [format_duration(s) for s in (0.4, 42, 185, 3720)] == ["0 s", "42 s", "3 min 05 s", "1 h 02 min"]
    assert time_left(0, 10, 5.0) is None and time_left(2, 10, 5.0) == pytest.approx(20.0)


@pytest.mark.parametrize("duration", [0.3, 2.7, 20.0, 72.0, 13.0])
def test_advance_times_land_on_every_tenth(duration):
    """The simulator stops at most 0.5 s apart and on every tenth of the run, the last exactly at the end."""
    times = advance_times(duration)
    assert times[-1] == duration and all(b > a for a, b in zip([0.0, *times], times))
    assert max(b - a for a, b in zip([0.0, *times], times)) <= 0.5 + 1e-12
    for k in range(1, 11):
        assert min(abs(t - duration * k / 10) for t in times) < 1e-12


@pytest.fixture(scope="module")
def short_table():
    scenario = load_scenario("table_tool_hybrid", ["duration=0.3", "outputs.figures=false"])
    return scenario, build_diagram(scenario)


def test_run_progress_in_a_file_is_ten_lines(short_table, capsys):
    """A run whose stderr is not a terminal prints one line at each tenth: 0.03, 0.06, ... 0.30 s."""
    scenario, built = short_table
    status = run_simulation(built, scenario).status
    err = capsys.readouterr().err
    assert status == "completed" and "\r" not in err
    lines = err.splitlines()
    assert len(lines) == 10, err
    times = [float(re.match(r"\s+t =\s+([\d.]+) / 0\.30 s\s+wall", line).group(1)) for line in lines]
    assert times == pytest.approx([0.03 * k for k in range(1, 11)])
    assert "left" not in lines[-1] and "x real time" in lines[-1]


def test_run_progress_on_a_terminal_is_one_line(short_table, monkeypatch):
    """On a terminal the run rewrites its line in place and ends it with one newline."""
    scenario, built = short_table
    terminal = FakeTerminal()
    monkeypatch.setattr("sys.stderr", terminal)
    run_simulation(built, scenario)
    text = terminal.getvalue()
    assert text.count("\r") == len(advance_times(0.3)) and text.count("\n") == 1 and text.endswith("\n")


def test_quiet_run_is_silent(short_table, capsys):
    """--quiet (and outputs.progress: false) print nothing."""
    scenario, built = short_table
    run_simulation(built, scenario, quiet=True)
    scenario.outputs.progress = False
    run_simulation(built, scenario)
    scenario.outputs.progress = True
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_sweep_progress_counts_points_and_estimates_the_time_left():
    """The sweep's line: points done of the total, failures counted, the wall time left at the rate so far."""
    results = {"point_0000": {"status": "completed"}, "point_0001": {"status": "error"}}
    assert sweep_progress_text(results, 8, 30.0) == "  2/8 points done (1 error)   wall 30 s   about 1 min 30 s left"
    results.update({f"point_{i:04d}": {"status": "completed"} for i in range(2, 8)})
    assert sweep_progress_text(results, 8, 61.0) == "  8/8 points done (1 error)   wall 1 min 01 s"


def test_sweep_progress_in_a_file_notes_failures():
    """Not a terminal: a failed point gets its own line, the progress one line per tenth (here per point)."""
    stream = io.StringIO()
    progress = Progress(4, stream=stream)
    results = {}
    for i, status in enumerate(["completed", "error", "completed", "aborted"]):
        results[f"point_{i:04d}"] = {"status": status, "reason": "" if status == "completed" else f"why {i}\n(more)"}
        show_point_done(progress, results, f"point_{i:04d}")
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("  1/4 points done   wall ") and "left" in lines[0]
    assert lines[1] == "  point_0001 error: why 1 (more)"
    assert lines[2].startswith("  2/4 points done (1 error)")
    assert lines[4] == "  point_0003 aborted: why 3 (more)"
    assert lines[5].startswith("  4/4 points done (1 aborted, 1 error)   wall ") and "left" not in lines[5]
    assert len(lines) == 6


@pytest.fixture(scope="module")
def slow_start_run(tmp_path_factory):
    """``drake-hfp run`` of 3.5 s of the table (settled from ≈ 3.06 s), its Simulator.Initialize made 0.5 s
    slower (as a first run's compile): (stdout, stderr, metrics.json)."""
    out = tmp_path_factory.mktemp("console") / "run"
    initialize = Simulator.Initialize

    def slow_initialize(simulator):
        time.sleep(0.5)
        return initialize(simulator)

    stdout, stderr = io.StringIO(), io.StringIO()
    Simulator.Initialize = slow_initialize
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            status = main(["run", "table_tool_hybrid", "--duration", "3.5", "--out", str(out), "--no-meshcat"])
    finally:
        Simulator.Initialize = initialize
    assert status == 0
    return stdout.getvalue(), stderr.getvalue(), json.loads((out / "metrics.json").read_text())


def test_real_time_factor_is_the_simulations_own(slow_start_run):
    """metrics.json's real_time_factor is simulated time over the simulation's wall time (the progress line's
    clock), the initialisation (where a first run compiles) apart in timing_s.initialize_s."""
    _, err, m = slow_start_run
    timing = m["timing_s"]
    assert timing["initialize_s"] >= 0.5
    assert m["wall_time_s"] == timing["simulation_s"]
    assert m["real_time_factor"] == pytest.approx(m["duration_s"] / m["wall_time_s"], rel=1e-12)
    assert timing["build_s"] + timing["initialize_s"] + timing["simulation_s"] <= timing["total_s"]
    last = [line for line in err.splitlines() if "x real time" in line][-1]
    assert f"({m['real_time_factor']:.2f}x real time)" in last
    assert f"wall {m['wall_time_s']:6.1f} s" in last


def test_run_ends_with_the_results_block(slow_start_run):
    """After the status line: the settled force error, misalignment, path error, the events and the speed, as
    metrics.json holds them."""
    out, _, m = slow_start_run
    lines = out.splitlines()
    assert lines[0].startswith("completed: ")
    assert lines[1:] == [
        f"  force error      RMS {m['force_error_rms_N']:.3g} N, max {m['force_error_max_N']:.3g} N (settled)",
        f"  misalignment     RMS {m['misalignment_rms_deg']:.3g}°, max {m['misalignment_max_deg']:.3g}°",
        f"  path error       RMS {m['path_error_rms_m'] * 1e3:.3g} mm, max {m['path_error_max_m'] * 1e3:.3g} mm",
        "  contact losses   none",
        "  joint limits     none",
        f"  speed            3.50 s simulated in {m['wall_time_s']:.2f} s wall: {m['real_time_factor']:.2f}x real time; "
        f"initialisation {m['timing_s']['initialize_s']:.2f} s apart (a first run compiles the control step there)",
    ]


def test_results_block_names_events_and_why_metrics_are_none():
    """The events' count and first starts; a null metric's reason once."""
    metrics = {
        "duration_s": 2.0,
        "wall_time_s": 1.0,
        "real_time_factor": 2.0,
        "contact_loss_events": [{"t_start_s": 1.5}],
        "joint_limit_events": [{"joint": 5, "t_start_s": 0.25}, {"joint": 4, "t_start_s": 1.0}],
        "force_error_rms_N": None,
        "force_error_max_N": None,
        "misalignment_rms_deg": None,
        "misalignment_max_deg": None,
        "path_error_rms_m": None,
        "path_error_max_m": None,
        "null_reasons": {k: "the window is empty" for k in ("force_error_rms_N", "misalignment_rms_deg")},
    }
    assert results_block(metrics).splitlines() == [
        "  force error      none (settled)",
        "  misalignment     none",
        "  path error       none",
        "  (none: the window is empty)",
        "  contact losses   1 (at t = 1.500 s)",
        "  joint limits     2 (joint 5 at t = 0.250 s, joint 4 at t = 1.000 s)",
        "  speed            2.00 s simulated in 1.00 s wall: 2.00x real time",
    ]


def test_quiet_run_prints_no_progress(tmp_path, capsys):
    """--quiet: no progress line; the warnings (here the path cut short) on stderr, the status line and the
    results block on stdout."""
    args = ["run", "circle_tool_ct", "--duration", "1.2", "--out", str(tmp_path / "run"), "--quiet", "--no-meshcat"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "x real time" not in captured.err and "drake-hfp: warning: duration = 1.2 s ends before" in captured.err
    out = captured.out.splitlines()
    assert out[0].startswith("completed: ") and out[1].startswith("  position error   RMS ")
    assert out[-1].startswith("  speed            1.20 s simulated in ")
