"""Scenario files: strict loading with clear errors, and short runs of every named scenario."""

import json
import subprocess
import sys

import numpy as np
import pytest

import drake_hfp
from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.resources import DIAGRAMS_DIR
from drake_hfp.run.log import LOG_KEYS
from drake_hfp.run.outputs import scenario_sha256
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario

NAMES = sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml"))


def test_the_thesis_experiments_are_there():
    """diagrams/ holds one scenario per thesis experiment of ch. 5."""
    assert set(NAMES) >= {
        "circle_task_ct",
        "circle_tool_ct",
        "table_task_hybrid",
        "table_tool_hybrid",
        "parabola",
        "parabola_sine",
        "parabola_task_hybrid",
        "sphere",
    }


@pytest.mark.parametrize("name", NAMES)
def test_named_scenarios_load(name):
    """Every named scenario loads strictly and has a description."""
    scenario = load_scenario(name)
    assert scenario.description and scenario.duration > 0


BAD = [
    ("duration: 1\nbogus: 3\n", "bogus: unknown field"),
    ("duration: abc\n", "duration: expected a number"),
    ("duration: -1\nstart: {q: [0, 0.8, -3.1, 0, -0.8, 0]}\n", "duration must be > 0"),
    ("controller: !NoSuchController {}\n", "controller: unknown kind !NoSuchController"),
    (
        "controller: !ToolHybridConfig {force: {kpf: -1}}\nstart: {q: [0, 0.8, -3.1, 0, -0.8, 0]}\n",
        "controller.force: kpf must be >= 0",
    ),
    ("trajectory: [!Line {target: [1, 2]}, !Nope {}]\n", "trajectory[1]: unknown kind !Nope"),
    ("ball: {radius: 0}\nstart: {q: [0, 0.8, -3.1, 0, -0.8, 0]}\n", "ball: radius must be > 0"),
    ("surfaces: [!Box {material: {friction: -0.1}}]\nstart: {q: [0, 0.8, -3.1, 0, -0.8, 0]}\n", "friction"),
    ("duration: [1, 2\n", "malformed YAML"),
    ("start: {}\n", "start: give exactly one of pose"),
]


@pytest.mark.parametrize("text,expected", BAD)
def test_bad_scenarios_name_file_and_field(tmp_path, text, expected):
    """A wrong key, type, range or tag is one ScenarioError naming the file and the field."""
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(path) in str(info.value) and expected in str(info.value)


def test_unknown_scenario_lists_the_known_ones():
    """An unknown name says which scenarios exist."""
    with pytest.raises(ScenarioError, match="known scenarios: .*parabola"):
        load_scenario("no_such_scenario")


def test_overrides():
    """--set style overrides reach nested fields, list items and Drake config structs."""
    s = load_scenario(
        "parabola",
        [
            "duration=3",
            "controller.force.kpf=0.25",
            "trajectory[1].duration=2.5",
            "plant.time_step=0.0005",
            "ball.friction=0.1",
        ],
    )
    assert s.duration == 3.0 and s.controller.force.kpf == 0.25 and s.trajectory[1].duration == 2.5
    assert s.plant.time_step == 0.0005 and s.ball.friction == 0.1
    with pytest.raises(ScenarioError, match="unknown field 'kpff'"):
        load_scenario("parabola", ["controller.force.kpff=1"])
    with pytest.raises(ScenarioError, match="kpf must be >= 0"):
        load_scenario("parabola", ["controller.force.kpf=-1"])


def test_source_fields_are_declared_and_not_yaml_fields(tmp_path):
    """load_scenario sets the declared source_path, source_text and overrides; a YAML file cannot set them, and
    the resolved dump (the run's scenario.yaml and hash) does not hold them."""
    from pydrake.common.yaml import yaml_dump_typed

    from drake_hfp.scenario.schema import Scenario

    assert Scenario.source_path is None and Scenario.source_text is None and Scenario.overrides == ()
    s = load_scenario("parabola", ["duration=3"])
    assert s.source_path == DIAGRAMS_DIR / "parabola.yaml" and s.source_text == s.source_path.read_text()
    assert s.overrides == ("duration=3",)
    assert "source_path" not in yaml_dump_typed(s) and "overrides" not in yaml_dump_typed(s)
    bad = tmp_path / "bad.yaml"
    bad.write_text("source_path: elsewhere.yaml\n")
    with pytest.raises(ScenarioError, match="source_path: unknown field"):
        load_scenario(bad)


def short_run(name, tmp_path, duration, *extra):
    scenario = load_scenario(name, [f"duration={duration}", "outputs.figures=false", "outputs.progress=false", *extra])
    result = simulate(scenario, tmp_path / name, meshcat=False, quiet=True)
    assert result.status == "completed", result.reason
    return result.metrics, dict(np.load(tmp_path / name / "log.npz"))


@pytest.mark.parametrize("name", ["circle_task_ct", "circle_tool_ct"])
def test_circle_tracks(tmp_path, name):
    """§5.2 (first 2.5 s): RMS position error < 2e-4 m, max < 1e-3 m after 1 s; orientation RMS < 1e-3 rad."""
    m, _ = short_run(name, tmp_path, 2.5)
    assert m["position_error_rms_m"] < 2e-4 and m["position_error_max_m"] < 1e-3
    assert m["orientation_error_rms_rad"] < 1e-3


@pytest.mark.parametrize("name", ["table_task_hybrid", "table_tool_hybrid"])
def test_table_press(tmp_path, name):
    """§5.3 with the hold shortened (slide 4–8 s instead of 10–14 s): switch within 0.05 s of contact, hold
    error < 0.2 N mean abs from t_sw + 2 s, < 0.5 N RMS while sliding, no loss, tool z within 1° of the normal."""
    m, log = short_run(
        name, tmp_path, 8.0, "trajectory[2].duration=1.5", "outputs.metrics.windows=[[3.1, 4.0], [4.0, 8.0]]"
    )
    assert m["switch_delay_s"] is not None and 0 <= m["switch_delay_s"] <= 0.05
    hold, slide = m["window_0"], m["window_1"]
    assert hold["force_error_mean_abs_N"] < 0.2
    assert slide["force_error_rms_N"] < 0.5
    assert np.ptp(log["p_TC"][log["t"] >= 4.0, 0]) > 0.09  # it did slide (0.1 m or 0.2 m along x)
    assert m["contact_losses"] == 0
    if name == "table_tool_hybrid":
        assert m["misalignment_max_deg"] < 1.0


@pytest.mark.parametrize("name", ["parabola", "parabola_sine", "sphere"])
def test_curved_surface_alignment(tmp_path, name):
    """§5.4/§5.5 (first 5 s): contact, the tool turns onto the unknown normal, 10 N held, no loss."""
    m, log = short_run(name, tmp_path, 5.0)
    assert m["t_switch_s"] is not None and m["contact_losses"] == 0
    assert m["misalignment_rms_deg"] < 2.0 and m["misalignment_max_deg"] < 5.0
    assert m["force_error_rms_N"] < 0.5 and m["force_error_max_N"] < 2.0
    assert m["penetration_variation_m"] < 2e-3


def test_task_hybrid_fails_on_the_parabola(tmp_path):
    """§5.4 with the task-space hybrid (first 5 s): task-z force held, but the contact force is far off that axis."""
    m, _ = short_run("parabola_task_hybrid", tmp_path, 5.0)
    assert m["t_switch_s"] is not None and m["force_error_rms_N"] < 0.5  # the axis it controls is fine
    assert m["force_off_axis_rms_deg"] > 45.0 and m["contact_force_max_N"] > 20.0  # the surface pushes elsewhere


# --- beyond the thesis (friction, force axis, contact transition, drift) ---------------------------


def test_friction_estimator_keeps_the_tool_on_the_normal_while_sliding(tmp_path):
    """Table, friction 0.3, the slide moved to 3.5–7.5 s: the raw force leans atan 0.3 = 16.7° off the normal;
    with the estimator the tool stays within 3° of it and the normal force within 0.2 N RMS of f_des."""
    slide = ["trajectory[2].duration=1.0", "outputs.metrics.windows=[[4.5, 7.0]]"]
    raw, _ = short_run("table_friction", tmp_path / "raw", 7.5, *slide, "controller.friction_estimator.enabled=false")
    est, _ = short_run("table_friction", tmp_path / "est", 7.5, *slide)
    w_raw, w_est = raw["window_0"], est["window_0"]
    assert 14.0 < w_raw["misalignment_rms_deg"] < 19.0  # atan 0.3 = 16.7°
    assert w_est["misalignment_rms_deg"] < 3.0
    assert w_est["normal_force_error_rms_N"] < 0.2 < w_raw["normal_force_error_rms_N"]
    assert est["contact_losses"] == 0


def test_friction_estimator_on_the_parabola_slope(tmp_path):
    """parabola_friction with the hold and the first line shortened (slide down the slope from 4.5 s): the true
    contact force leans atan 0.3 = 16.7° off the normal while sliding, yet tool z stays within 3° of the normal
    and the normal force within 0.2 N RMS of f_des."""
    from drake_hfp.analysis.metrics import angle_between_deg

    m, log = short_run(
        "parabola_friction",
        tmp_path,
        9.0,
        "trajectory[2].duration=1.0",
        "trajectory[3].duration=8.0",
        "outputs.metrics.windows=[[6.5, 9.0]]",
    )
    window = m["window_0"]
    assert m["contact_losses"] == 0
    assert window["misalignment_rms_deg"] < 3.0 and window["normal_force_error_rms_N"] < 0.2
    sliding = (log["t"] > 6.5) & log["in_contact"]
    lean = angle_between_deg(log["contact_force_T"][sliding], log["surface_normal_T"][sliding])
    assert 15.0 < np.median(lean) < 18.5


UNKNOWN_SURFACES = ["waves", "dome", "saddle", "ridge", "tilted_plane", "scanned", "user_mesh"]


@pytest.mark.parametrize("name", UNKNOWN_SURFACES)
def test_unknown_surface_scenarios_trace_the_path(tmp_path, name):
    """The generated surfaces and the user STL, hold shortened, into 1.5 s of the slide: no loss, force error
    RMS < 0.3 N / max < 1.5 N, task-plane path error RMS < 0.5 mm / max < 2 mm, misalignment RMS < 1.5° /
    max < 4° (the noisy scan: RMS < 6°, measured against its own facets, which tilt by about 3°)."""
    scenario = load_scenario(name)
    start = sum(s.duration for s in scenario.trajectory[:2])
    m, _ = short_run(name, tmp_path, start + 2.0, "trajectory[2].duration=0.5", "outputs.metrics.settle_time=1.0")
    assert m["contact_losses"] == 0 and m["joint_limit_events"] == []
    cut = [w for w in m["warnings"] if w.startswith(f"duration = {start + 2.0:g} s ends before the trajectory")]
    assert m["warnings"] == cut and len(cut) == 1  # the run stops 1.5 s into the slide, and says so; nothing else
    assert m["force_error_rms_N"] < 0.3 and m["force_error_max_N"] < 1.5
    assert m["path_error_rms_m"] < 5e-4 and m["path_error_max_m"] < 2e-3
    if name == "scanned":
        assert m["misalignment_rms_deg"] < 6.0
    else:
        assert m["misalignment_rms_deg"] < 1.5 and m["misalignment_max_deg"] < 4.0


def test_plate_edge_declares_the_loss_and_holds(tmp_path):
    """plate_edge, the hold before the slide shortened, to 1 s after the edge: the loss within 50 ms of the ball
    leaving the plate (ground truth), not regained, in contact_loss_events, the tool within 2.5 cm of that point."""
    m, log = short_run("plate_edge", tmp_path, 5.8, "trajectory[2].duration=0.3")
    [event] = m["contact_loss_events"]
    switch = np.flatnonzero(log["mode"] >= 1)[0]
    leave = switch + np.flatnonzero(~log["in_contact"][switch:])[0]
    assert 0.0 <= event["t_start_s"] - log["t"][leave] <= 0.050 and not event["recovered"]
    assert np.linalg.norm(log["p_TC"][leave:] - log["p_TC"][leave], axis=1).max() <= 0.025


def test_every_named_scenario_has_a_short_run():
    """The scenarios the short-run tests above cover are exactly those of diagrams/ (a new one needs a test)."""
    covered = {
        "circle_task_ct",
        "circle_tool_ct",
        "table_task_hybrid",
        "table_tool_hybrid",
        "parabola",
        "parabola_sine",
        "sphere",
        "parabola_task_hybrid",
        "table_friction",
        "parabola_friction",
        "table_tilted_force",
        "table_soft_landing",
        "plate_edge",
        "crease_convex",  # their short runs are in tests/test_crease.py (crease_runs)
        "crease_concave",
        *UNKNOWN_SURFACES,
    }
    assert set(NAMES) == covered


def test_force_axis_at_15_degrees_tilts_the_tool(tmp_path):
    """Force axis 15° from tool z on the frictionless table: the tool stands 15° off the normal, the force is
    along the axis and held."""
    m, _ = short_run(
        "table_tilted_force", tmp_path, 5.0, "outputs.metrics.windows=[]", "outputs.metrics.settle_time=1.5"
    )
    assert m["tilt_mean_deg"] == pytest.approx(15.0, abs=0.5)
    assert m["axis_misalignment_rms_deg"] < 0.5 and m["force_off_axis_rms_deg"] < 0.5
    assert m["force_error_rms_N"] < 0.1 and m["normal_force_error_rms_N"] < 0.1


def test_soft_landing_lowers_the_impact_overshoot(tmp_path):
    """Table, first 4 s: the speed-limited approach with the impedance phase overshoots less than the hard switch,
    and both settle; drift on tool x, y stays within its bound while pressing."""
    hard, _ = short_run(
        "table_tool_hybrid", tmp_path / "hard", 4.0, "outputs.metrics.windows=[]", "outputs.metrics.settle_time=1.0"
    )
    soft, _ = short_run(
        "table_soft_landing", tmp_path / "soft", 4.0, "outputs.metrics.windows=[]", "outputs.metrics.settle_time=1.0"
    )
    assert soft["impact_overshoot_N"] < 0.5 * hard["impact_overshoot_N"]
    assert soft["impact_overshoot_N"] < 0.5  # the approach speed's design value
    assert hard["force_settle_time_s"] is not None and soft["force_settle_time_s"] is not None
    for m in (hard, soft):
        assert m["drift_within_bound"] and m["drift_max_m"] <= m["drift_bound_m"]


def meshcat_commands(html_path) -> bytes:
    """The Meshcat commands a StaticHtml recording embeds (base64 msgpack blobs), decoded and joined."""
    import base64
    import re

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html_path.read_text())
    assert blobs, "no recorded commands"
    return b"".join(base64.b64decode(b) for b in blobs)


def test_run_command_writes_every_output(tmp_path):
    """`drake-hfp run` end to end: exit 0, log keys, metrics, figures, meshcat.html, scenario copy; `plot` again."""
    out = tmp_path / "run"
    exe = [sys.executable, "-m", "drake_hfp.cli"]
    result = subprocess.run(
        exe + ["run", "table_tool_hybrid", "--duration", "1.5", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    log = np.load(out / "log.npz")
    assert set(LOG_KEYS) <= set(log.files)
    n = len(log["t"])
    assert log["q"].shape == (n, 6) and log["R_TC"].shape == (n, 3, 3) and log["f_C"].shape == (n, 3)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "completed" and metrics["versions"]["drake"]
    assert metrics["versions"]["drake_hfp"] == drake_hfp.__version__ and metrics["seed"] == 0
    assert metrics["scenario_sha256"] == scenario_sha256(load_scenario("table_tool_hybrid", ["duration=1.5"]))
    assert metrics["t_switch_s"] is not None  # 1.5 s reaches the impact (≈ 1.06 s): the contact figures too
    recording = meshcat_commands(out / "meshcat.html")
    for path in (
        b"/drake/visual/surface_0_visual",
        b"/drake/visual/puma560/tool/puma560/ball",
        b"/drake/contact_forces/hydroelastic/tool+world/force_C_W",
        b"set_animation",
    ):
        assert path in recording, path  # the surface, the arm, the contact force arrow, the animation
    assert (out / "scenario.yaml").is_file()
    assert {p.stem for p in out.glob("*.png")} == {
        "pose",
        "pose_error",
        "force_task",
        "force_tool",
        "torques",
        "alignment",
        "contact",
    }
    again = subprocess.run(exe + ["plot", str(out)], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    from drake_hfp.cli import main

    assert main(["plot", str(out), "--format", "svg", "--dpi", "150"]) == 0  # in this process: no second start-up
    assert {p.stem for p in out.glob("*.svg")} == {p.stem for p in out.glob("*.png")}
    refused = subprocess.run(
        exe + ["run", "table_tool_hybrid", "--duration", "0.1", "--out", str(out)], capture_output=True, text=True
    )
    assert refused.returncode != 0 and "exists" in refused.stderr and "Traceback" not in refused.stderr


def test_scenario_hash_is_the_resolved_scenario():
    """The SHA-256 in metrics.json names what was run: the same by name or by path, another for another value."""
    path = DIAGRAMS_DIR / "table_tool_hybrid.yaml"
    by_name, by_path = load_scenario("table_tool_hybrid"), load_scenario(str(path))
    assert scenario_sha256(by_name) == scenario_sha256(by_path) == scenario_sha256(load_scenario(str(path)))
    assert scenario_sha256(load_scenario("table_tool_hybrid", ["duration=20.0"])) == scenario_sha256(by_name)
    assert scenario_sha256(load_scenario("table_tool_hybrid", ["duration=19.0"])) != scenario_sha256(by_name)
    assert scenario_sha256(load_scenario("table_tool_hybrid", ["seed=1"])) != scenario_sha256(by_name)


def test_custom_diagram_example_runs():
    """diagrams/custom_diagram.py (a diagram wired by hand, no scenario): impact detected, 10 N held while sliding."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("custom_diagram", DIAGRAMS_DIR / "custom_diagram.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    switch, push = module.run()
    assert switch is not None and 0.2 < switch < 1.7  # the tool starts 2 cm above the tilted table
    assert push == pytest.approx(10.0, abs=0.1)


def test_custom_diagram_takes_duration(monkeypatch, capsys):
    """custom_diagram.py --duration S runs S seconds (argparse); a bad one is refused with a message."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("custom_diagram", DIAGRAMS_DIR / "custom_diagram.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    asked = []
    monkeypatch.setattr(module, "run", lambda duration=4.0: asked.append(duration) or (0.5, 10.0))
    module.main(["--duration", "2.5"])
    module.main([])
    assert asked == [2.5, 4.0]
    for bad in ("0.5", "abc"):
        with pytest.raises(SystemExit) as exit_info:
            module.main(["--duration", bad])
        assert exit_info.value.code == 2 and "--duration" in capsys.readouterr().err


def test_same_scenario_same_log(tmp_path):
    """Determinism: the same scenario and seed give bit-identical logs (noisy sensor included)."""
    logs = []
    for run in ("a", "b"):
        scenario = load_scenario(
            "table_tool_hybrid",
            ["duration=1.3", "outputs.figures=false", "sensor.noise_std=[0.2, 0.2, 0.2, 0.002, 0.002, 0.002]"],
        )
        simulate(scenario, tmp_path / run, meshcat=False, quiet=True)
        logs.append(np.load(tmp_path / run / "log.npz"))
    assert logs[0].files == logs[1].files
    for key in logs[0].files:
        assert np.array_equal(logs[0][key], logs[1][key], equal_nan=True), key
    assert (tmp_path / "a" / "log.npz").read_bytes() == (tmp_path / "b" / "log.npz").read_bytes()


def test_scenario_seed_drives_the_sensor_noise():
    """scenario.seed (with sensor.seed) picks the noise stream: same seeds, same stream; another seed, another."""
    from drake_hfp.station import sensor_config

    seeds = {}
    for seed, sensor_seed in ((0, 0), (0, 0), (1, 0), (0, 1)):
        scenario = load_scenario("table_tool_hybrid", [f"seed={seed}", f"sensor.seed={sensor_seed}"])
        seeds.setdefault((seed, sensor_seed), set()).add(sensor_config(scenario).seed)
    assert all(len(s) == 1 for s in seeds.values())
    assert len({next(iter(s)) for s in seeds.values()}) == 3
