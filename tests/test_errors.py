"""Bad input gets one clear message and a non-zero exit status; safety limits stop a run cleanly."""

import json

import numpy as np
import pytest

from drake_hfp.cli import main

GOOD_START = "start: {pose: [0.4, 0.5, 0.2, 0.0, 0.0, 0.0]}\n"
HYBRID = "controller: !ToolHybridConfig {}\nsensor: {gravity_compensation: true}\n" + GOOD_START


def run_cli(args, capsys):
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.err


CASES = [
    ("unknown key", "duration: 1\ndurration: 2\n", "durration: unknown field"),
    ("wrong type", "duration: soon\n", "duration: expected a number"),
    ("missing start", "duration: 1\n", "start: give exactly one of pose"),
    ("negative duration", "duration: -2\n" + GOOD_START, "duration must be > 0"),
    ("time step", "plant: {time_step: 0}\n" + GOOD_START, "plant.time_step: must be a finite number > 0 s; got 0"),
    (
        "plant unknown key",
        "plant: {time_stepp: 0.001}\n" + GOOD_START,
        "plant.time_stepp: unknown field; allowed: time_step, ",
    ),
    ("plant wrong type", "plant: {time_step: fast}\n" + GOOD_START, "plant.time_step: expected a number; got 'fast'"),
    (
        "plant approximation",
        "plant: {discrete_contact_approximation: sapp}\n" + GOOD_START,
        "plant.discrete_contact_approximation: unknown value 'sapp'; allowed: tamsi, sap, ",
    ),
    (
        "plant contact model",
        "plant: {contact_model: hydro}\n" + GOOD_START,
        "plant.contact_model: unknown value 'hydro'; allowed: point, ",
    ),
    ("plant stiction", "plant: {stiction_tolerance: 0.0}\n" + GOOD_START, "plant.stiction_tolerance: must be"),
    (
        "simulator unknown key",
        "simulator: {max_step: 0.1}\n" + GOOD_START,
        "simulator.max_step: unknown field; allowed: integration_scheme, max_step_size, ",
    ),
    ("simulator max step 0", "simulator: {max_step_size: 0.0}\n" + GOOD_START, "simulator.max_step_size: must be"),
    ("simulator max step < 0", "simulator: {max_step_size: -1.0}\n" + GOOD_START, "simulator.max_step_size: must be"),
    (
        "simulator scheme",
        "simulator: {integration_scheme: rk4}\n" + GOOD_START,
        "simulator.integration_scheme: unknown value 'rk4'; allowed: ",
    ),
    (
        "negative constant force",
        "force: !Constant {value_N: -10.0}\n" + HYBRID,
        "force.value_N: the desired force must stay >= 0 N",
    ),
    (
        "sine force dips below 0",
        "force: !Sine {offset: 10, amplitude: 20}\n" + HYBRID,
        "force: the desired force must stay >= 0 N",
    ),
    (
        "piecewise force piece",
        "force: !Piecewise {times: [0.0, 1.0], pieces: [!Constant {}, !Ramp {end: -1.0}]}\n" + HYBRID,
        "force.pieces[1].end: the desired force must stay >= 0 N",
    ),
    ("duplicate key", "duration: 20.0\nduration: 3.0\n" + GOOD_START, "duration: duplicate key (lines 1 and 2)"),
    (
        "duplicate nested key",
        "controller: !ToolHybridConfig\n  force: {kpf: 0.1, kpf: 0.2}\n" + GOOD_START,
        "controller.force.kpf: duplicate key",
    ),
    (
        "bad line segment",
        GOOD_START + "trajectory: [!Hold {duration: 1.0}, !Line {target: [0.4, 0.5, 0.2, 0, 0, 0], duration: -1.0}]\n",
        "trajectory[1] (Line): duration (s) must be a finite number > 0",
    ),
    (
        "negative gain",
        "controller: !ToolComputedTorqueConfig {gains: {kp: [-1, 1, 1, 1, 1, 1]}}\n" + GOOD_START,
        "controller.gains: kp entries must be finite and >= 0",
    ),
    ("friction", "ball: {friction: -0.2}\n" + GOOD_START, "ball: friction must be >= 0"),
    (
        "force threshold",
        "controller: !ToolHybridConfig {impact: {force_threshold: 0}}\n" + GOOD_START,
        "controller.impact: force_threshold must be > 0",
    ),
    ("ball radius", "ball: {radius: -0.01}\n" + GOOD_START, "ball: radius must be > 0"),
    ("unknown controller", "controller: !PidConfig {}\n" + GOOD_START, "unknown kind !PidConfig"),
    ("unknown surface", "surfaces: [!Cone {}]\n" + GOOD_START, "surfaces[0]: unknown kind !Cone"),
    ("malformed", "duration: [1,\n", "malformed YAML"),
    (
        "unreachable",
        "start: {pose: [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]}\n",
        "start.pose: the tool pose (x, y, z) = (1.5000, 0.0000, 0.0000) m, (O, A, T) = (0.0000, 0.0000, 0.0000) rad in "
        "the task frame T is out of reach: the arm's wrist centre would be ",
    ),
    (
        "figure format",
        "outputs: {figure_format: jpg}\n" + GOOD_START,
        "outputs: figure_format: unknown value 'jpg'; allowed: png, svg, pdf",
    ),
    ("figure dpi", "outputs: {figure_dpi: 0}\n" + GOOD_START, "outputs: figure_dpi: must be a number in [10, 2400]"),
    (
        "joint limits",
        "start: {q: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}\n",
        "start.q: joint(s) outside their limits: q3 = 1.0000 rad not in [",
    ),
    (
        "missing mesh",
        "surfaces: [!UserMesh {file: no_such_mesh.obj}]\n" + GOOD_START,
        "surfaces[0].file: mesh file 'no_such_mesh.obj' (",
    ),
    (
        "inside material",
        "surfaces: [!Box {size: [0.4, 0.4, 0.1], pose: [0.4, 0.5, 0.16, 0, 0, 0]}]\n"
        "controller: !ToolHybridConfig {}\nsensor: {gravity_compensation: true}\n" + GOOD_START,
        "inside surfaces[0]",
    ),
    (
        "OAT singularity",
        GOOD_START + "trajectory: [!Line {target: [0.4, 0.5, 0.2, 0.0, 1.8, 0.0], duration: 2}]\n",
        "trajectory[0] (Line): at t = ",
    ),
    ("sensor for hybrid", "controller: !ToolHybridConfig {}\n" + GOOD_START, "sensor.gravity_compensation"),
]


@pytest.mark.parametrize("name,text,expected", CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_is_one_clear_error(tmp_path, capsys, name, text, expected):
    """Each mistake exits with status 1, no traceback, and a message naming the file and what to change."""
    path = tmp_path / "scenario.yaml"
    path.write_text("duration: 0.2\n" + text if not text.startswith("duration") else text)
    status, err = run_cli(["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-meshcat"], capsys)
    assert status == 1
    assert err.startswith("drake-hfp: error: ") and "Traceback" not in err
    assert str(path) in err and expected in err, err
    assert not (tmp_path / "out").exists()


def test_unknown_scenario_name(capsys):
    """An unknown name lists the known scenarios."""
    status, err = run_cli(["run", "no_such_thing"], capsys)
    assert status == 1 and "known scenarios:" in err and "parabola" in err


def test_output_folder_not_writable(tmp_path, capsys):
    """An output folder that cannot be created is a clear error."""
    blocked = tmp_path / "file"
    blocked.write_text("x")
    status, err = run_cli(
        ["run", "circle_tool_ct", "--duration", "0.05", "--out", str(blocked / "run"), "--quiet", "--no-meshcat"],
        capsys,
    )
    assert status == 1 and "cannot write the output folder" in err


def test_existing_output_folder_needs_overwrite(tmp_path, capsys):
    """An existing run folder is refused unless --overwrite."""
    out = tmp_path / "run"
    args = ["run", "circle_tool_ct", "--duration", "0.05", "--out", str(out), "--quiet", "--no-meshcat"]
    assert run_cli(args, capsys)[0] == 0
    status, err = run_cli(args, capsys)
    assert status == 1 and "--overwrite" in err
    assert run_cli(args + ["--overwrite"], capsys)[0] == 0


def test_safety_limit_stops_the_run_and_keeps_the_log(tmp_path, capsys):
    """A contact-force limit below the press stops the run: status 3, log up to then, metrics 'aborted'."""
    out = tmp_path / "run"
    status, _ = run_cli(
        [
            "run",
            "table_tool_hybrid",
            "--duration",
            "3",
            "--out",
            str(out),
            "--quiet",
            "--no-meshcat",
            "--set",
            "safety.max_contact_force=5.0",
        ],
        capsys,
    )
    assert status == 3
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "aborted" and "max_contact_force" in metrics["reason"]
    log = np.load(out / "log.npz")
    assert 1.0 < log["t"][-1] < 3.0  # stopped soon after the impact (~1.05 s), not at the end
    assert np.linalg.norm(log["contact_force_T"][-1]) > 4.0
    assert list(out.glob("*.png"))


def test_interrupted_run_is_marked_incomplete(tmp_path):
    """Ctrl-C: no folder under the final name; <out>.incomplete holds what was logged, status 'interrupted'."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "drake_hfp.cli",
            "run",
            "table_tool_hybrid",
            "--out",
            str(out),
            "--no-meshcat",
            "--quiet",
            "--set",
            "outputs.figures=false",
        ],
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a runner started in the background may ignore SIGINT
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 60
    while not list(tmp_path.glob(".run.tmp-*")) and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(3.0)  # simulating by now
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err
    assert not out.exists() and not list(tmp_path.glob(".run.tmp-*"))
    incomplete = tmp_path / "run.incomplete"
    metrics = json.loads((incomplete / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and 0 < metrics["duration_s"] < 20
    assert len(np.load(incomplete / "log.npz")["t"]) > 100


def test_log_of_a_run_stopped_between_two_loggers_is_consistent():
    """Ctrl-C can land after one logger's publish and before another's: the log keeps the common samples."""
    from drake_hfp.run.log import make_log
    from drake_hfp.run.loop import run_simulation
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario("table_tool_hybrid", ["duration=0.05", "outputs.progress=false"])
    built = build_diagram(scenario)
    context = run_simulation(built, scenario, quiet=True).context
    common = len(built.loggers["state"].FindLog(context).sample_times())
    for name in ("state", "y_des"):  # these two published once more before the interrupt
        log = built.loggers[name].FindMutableLog(context)
        log.AddData(0.051, log.data()[:, -1])
    log = make_log(built, scenario, context)
    assert {len(value) for value in log.values()} == {common}
    assert log["t"][-1] == pytest.approx(0.05)


def test_path_through_a_robot_singularity_is_refused(tmp_path, capsys):
    """A computed-torque path into the wrist singularity (q5 = 0) is refused before the run, naming the time."""
    from drake_hfp.robots.puma560 import kinematics as pk
    from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant

    kin = RobotKinematics(make_robot_plant())
    q_sing = np.array(pk.Q_NOMINAL)
    q_sing[4] = 0.0
    y_start, y_sing = kin.y(np.array(pk.Q_NOMINAL)), kin.y(q_sing)
    path = tmp_path / "singular.yaml"
    path.write_text(
        f"duration: 3\nstart: {{pose: {y_start.tolist()}}}\ncontroller: !ToolComputedTorqueConfig {{}}\n"
        f"trajectory: [!Line {{target: {y_sing.tolist()}, duration: 2.0}}]\n"
    )
    status, err = run_cli(["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-meshcat"], capsys)
    assert status == 1 and f"{path}: trajectory: at t = " in err and "robot singularity" in err, err


@pytest.mark.parametrize(
    "limit,value", [("joint_velocity_factor", 0.02), ("max_tool_speed", 0.005), ("max_position_error", 0.0005)]
)
def test_each_safety_limit_stops_the_run(tmp_path, capsys, limit, value):
    """Joint speed, tool speed and tracking-error limits each stop the run (status 3, reason named, log kept)."""
    out = tmp_path / "run"
    status, _ = run_cli(
        [
            "run",
            "table_tool_hybrid",
            "--duration",
            "2",
            "--out",
            str(out),
            "--quiet",
            "--no-meshcat",
            "--set",
            f"safety.{limit}={value}",
            "--set",
            "outputs.figures=false",
        ],
        capsys,
    )
    assert status == 3
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "aborted" and metrics["reason"]
    keyword = {
        "joint_velocity_factor": "speed",
        "max_tool_speed": "max_tool_speed",
        "max_position_error": "max_position_error",
    }[limit]
    assert keyword in metrics["reason"]
    assert np.load(out / "log.npz")["t"][-1] < 2.0


@pytest.mark.parametrize(
    "content,expected",
    [
        (b"", "has no faces (the file is empty)"),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n",
            "is not a closed surface",
        ),  # a face missing
        (b"\x89PNG\r\n\x1a\n" + bytes(range(256)), "is not a text OBJ file"),  # a binary file
        (b"hello world\n", "has no faces (is it an OBJ file?)"),  # text, but not OBJ
        (None, "is a folder, not a mesh file"),  # a folder named part.obj
    ],
    ids=["empty", "open", "binary", "not obj", "folder"],
)
def test_bad_user_mesh_names_the_field(tmp_path, capsys, content, expected):
    """An empty, non-closed, unreadable or non-file user mesh is one error naming the file and surfaces[i].file."""
    mesh = tmp_path / "part.obj"
    mesh.mkdir() if content is None else mesh.write_bytes(content)
    path = tmp_path / "scenario.yaml"
    path.write_text(
        "duration: 0.2\n" + GOOD_START + "surfaces: [!Plane {point: [0, 0, -1.0]}, !UserMesh {file: part.obj}]\n"
    )
    status, err = run_cli(["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-meshcat"], capsys)
    assert status == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"{path}: surfaces[1].file: mesh file " in err and "part.obj" in err and expected in err, err


def write_scenario(tmp_path, text):
    path = tmp_path / "scenario.yaml"
    path.write_text("duration: 0.2\n" + text)
    return path


SUM_FORCE = "force: !Sum {terms: [!Constant {value_N: 10.0}, !Ramp {start: 0.0, end: 3.0}]}\n"
OVERRIDES = [
    ("plant.discrete_contact_approximation=foo", "plant.discrete_contact_approximation: unknown value 'foo'"),
    ("plant.contact_model=hydro", "plant.contact_model: unknown value 'hydro'"),
    ("plant.time_step=fast", "plant.time_step: expected a number; got 'fast'"),
    ("plant.time_stepp=0.001", "plant.time_stepp: unknown field 'time_stepp'; allowed: time_step, "),
    (
        "simulator.max_step_size=-1.0",
        "simulator.max_step_size: must be a finite number > 0 s; got -1.0 "
        "(from the override simulator.max_step_size=-1.0)",
    ),
    ("simulator.max_step_size=0.0", "simulator.max_step_size: must be a finite number > 0 s"),
    ("force.terms[0].value_N=-20.0", "force.terms: the desired force must stay >= 0 N"),
    ("force={_tag: '!Sine', offset: 10.0, amplitude: 20.0}", "force: the desired force must stay >= 0 N"),
]


@pytest.mark.parametrize("override,expected", OVERRIDES, ids=[o[0] for o in OVERRIDES])
def test_bad_override_is_one_clear_error(tmp_path, capsys, override, expected):
    """A --set of a Drake config field or of the force profile is checked like the file: status 1, the field named."""
    path = write_scenario(tmp_path, SUM_FORCE + HYBRID)
    status, err = run_cli(
        ["run", str(path), "--out", str(tmp_path / "out"), "--quiet", "--no-meshcat", "--set", override], capsys
    )
    assert status == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith("drake-hfp: error: ") and expected in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["-1", "0", "nan"])
def test_bad_duration_option_names_the_option(tmp_path, capsys, value):
    """--duration -1 is reported as the command line's --duration, not as the file's duration field."""
    path = write_scenario(tmp_path, GOOD_START)
    status, err = run_cli(["run", str(path), "--duration", value, "--out", str(tmp_path / "out")], capsys)
    assert status == 1 and err.startswith("drake-hfp: error: --duration: "), err
    assert str(path) not in err


def test_joint_limit_message_gives_values_and_limits(tmp_path, capsys):
    """start.q outside the limits names each offending joint with its value and the model's limits."""
    from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant

    kin = RobotKinematics(make_robot_plant())
    q = [0.0, 0.0, 1.0, 0.0, 5.0, 0.0]
    path = write_scenario(tmp_path, f"start: {{q: {q}}}\n")
    status, err = run_cli(["run", str(path), "--out", str(tmp_path / "out")], capsys)
    assert status == 1 and f"{path}: start.q: joint(s) outside their limits: " in err, err
    for i in range(6):
        text = f"q{i + 1} = {q[i]:.4f} rad not in [{kin.q_lower[i]:.4f}, {kin.q_upper[i]:.4f}]"
        assert (text in err) == (not kin.q_lower[i] <= q[i] <= kin.q_upper[i]), (text, err)
    assert err.count(" rad not in [") == 2


@pytest.mark.parametrize("where", ["after", "before"])
def test_debug_is_accepted_before_and_after_the_command(tmp_path, where):
    """`run X --debug` (as the README lists it) and `--debug run X`: a bad input raises with its traceback."""
    from drake_hfp.common.errors import ScenarioError

    path = write_scenario(tmp_path, "plant: {contact_model: hydro}\n" + GOOD_START)
    args = ["run", str(path), "--out", str(tmp_path / "out")]
    with pytest.raises(ScenarioError, match=r"plant\.contact_model: unknown value 'hydro'") as info:
        main(args + ["--debug"] if where == "after" else ["--debug"] + args)
    assert info.value.__cause__ is not None  # the traceback goes down to the check that failed


def test_debug_prints_the_traceback_and_exits_1(tmp_path):
    """From a shell: `drake-hfp run bad.yaml --debug` prints a traceback ending in the message, status 1."""
    import subprocess
    import sys

    path = write_scenario(tmp_path, "simulator: {max_step_size: -1.0}\n" + GOOD_START)
    proc = subprocess.run(
        [sys.executable, "-m", "drake_hfp.cli", "run", str(path), "--out", str(tmp_path / "o"), "--debug"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and "Traceback (most recent call last)" in proc.stderr, proc.stderr
    assert "simulator.max_step_size: must be a finite number > 0 s" in proc.stderr.strip().splitlines()[-1]


def test_plant_choices_are_drakes():
    """The plant's allowed strings are the 'Valid strings' of Drake's docs, Drake accepts each and refuses others."""
    import re

    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from drake_hfp.scenario.drake_checks import PLANT_CHOICES

    for field, choices in PLANT_CHOICES.items():
        doc = getattr(MultibodyPlantConfig, field).__doc__
        documented = re.findall(r'"(\w+)"', re.search(r"Valid strings are:(.*?)(?:\n\n|$)", doc, re.S).group(1))
        assert tuple(documented) == choices, field
        for value in choices + ("no_such_value",):
            config = MultibodyPlantConfig(time_step=1e-3, **{field: value})
            if value in choices:
                AddMultibodyPlant(config, DiagramBuilder())
            else:
                with pytest.raises(RuntimeError, match="no_such_value"):
                    AddMultibodyPlant(config, DiagramBuilder())


def test_duplicate_keys_merge_keys_are_not_duplicates(tmp_path):
    """A key merged in with '<<' and then overridden is not a duplicate; the same key twice is, with its path."""
    from drake_hfp.common.errors import ScenarioError
    from drake_hfp.scenario.loading import load_scenario

    body = (
        "_templates:\n  gains: &g {kpf: 0.1, kif: 0.0}\ncontroller: !ToolHybridConfig\n  force:\n    <<: *g\n"
        "    kpf: 0.3\nsensor: {gravity_compensation: true}\n" + GOOD_START
    )
    assert load_scenario(write_scenario(tmp_path, body)).controller.force.kpf == 0.3
    expected = r"scenario\.yaml: trajectory\[1\]\.duration: duplicate key \(lines 13 and 14\)"
    with pytest.raises(ScenarioError, match=expected):
        load_scenario(
            write_scenario(
                tmp_path,
                body + "trajectory:\n  - !Hold {duration: 1.0}\n  - !Hold\n    duration: 1.0\n    duration: 2.0\n",
            )
        )


def bad_force_scenario(tmp_path):
    from drake_hfp.scenario.loading import load_scenario

    scenario = load_scenario(write_scenario(tmp_path, HYBRID))
    scenario.force.value_N = -5.0  # after the load-time check, as a program might
    return scenario


def test_build_diagram_turns_its_own_check_into_a_scenario_error(tmp_path):
    """A ValueError of drake_hfp's own checks while building (here the force source's) is a ScenarioError."""
    from drake_hfp.common.errors import ScenarioError
    from drake_hfp.station import build_diagram

    with pytest.raises(ScenarioError, match=r"building the diagram: ValueError: profile\.value_N: .*>= 0 N") as info:
        build_diagram(bad_force_scenario(tmp_path))
    assert type(info.value.__cause__) is ValueError


def test_build_diagram_turns_drakes_refusal_into_a_scenario_error(tmp_path):
    """A RuntimeError of a Drake call in drake_hfp (a plant setting set after loading) is a ScenarioError."""
    from drake_hfp.common.errors import ScenarioError
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario(write_scenario(tmp_path, HYBRID))
    scenario.plant.contact_model = "hydro"
    with pytest.raises(ScenarioError, match="building the diagram: RuntimeError: .*hydro") as info:
        build_diagram(scenario)
    assert type(info.value.__cause__) is RuntimeError


@pytest.mark.parametrize("kind", [TypeError, ValueError])
def test_build_diagram_does_not_hide_programming_errors(tmp_path, monkeypatch, kind):
    """A TypeError, or a ValueError raised outside drake_hfp's code, propagates unchanged (with its traceback)."""
    import drake_hfp.planning.plan
    import drake_hfp.station

    def broken(*args, **kwargs):
        raise kind("a bug")

    from drake_hfp.scenario.loading import load_scenario

    scenario = load_scenario(write_scenario(tmp_path, HYBRID))
    monkeypatch.setattr(drake_hfp.planning.plan, "add_arm", broken)
    with pytest.raises(kind, match="a bug") as info:
        drake_hfp.station.build_diagram(scenario)
    assert type(info.value) is kind


def test_missed_check_still_gives_one_message_on_the_command_line(tmp_path, capsys, monkeypatch):
    """Without the load-time plant check, the build-time safety net still gives status 1 and one line with the file."""
    import drake_hfp.scenario.schema

    monkeypatch.setattr(drake_hfp.scenario.schema, "check_plant_config", lambda config, path: None)
    path = write_scenario(tmp_path, "plant: {contact_model: hydro}\n" + HYBRID)
    status, err = run_cli(["run", str(path), "--out", str(tmp_path / "out"), "--no-meshcat", "--quiet"], capsys)
    assert status == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"{path}: building the diagram: RuntimeError: " in err and "hydro" in err, err


@pytest.mark.parametrize("unbuffered", ["1", ""])
def test_a_reader_that_stops_early_gets_no_traceback(unbuffered):
    """`drake-hfp list | head -1`: the reader has gone; the command stops quietly (status 141, as SIGPIPE),
    whether stdout is buffered (the last flush meets the closed pipe) or not (the first print does)."""
    import os
    import subprocess
    import sys

    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before anything is written
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    try:
        done = subprocess.run(
            [sys.executable, "-c", "import sys; from drake_hfp.cli import main; sys.exit(main())", "list"],
            stdout=write_end,
            stderr=subprocess.PIPE,
            env=env,
            timeout=120,
        )
    finally:
        os.close(write_end)
    stderr = done.stderr.decode()
    assert done.returncode == 141, stderr
    assert "Traceback" not in stderr and "BrokenPipe" not in stderr


def test_list_and_help_import_neither_pydrake_nor_numba():
    """`drake-hfp list` and `--help` start fast: they import neither pydrake nor numba (nor numpy)."""
    import subprocess
    import sys

    check = (
        "import sys; from drake_hfp.cli import main\n"
        "try:\n    main(sys.argv[1:])\n"
        "finally:\n    print(sorted(m for m in sys.modules if m.split('.')[0] in ('pydrake', 'numba', 'numpy')))"
    )
    for args in (["list"], ["--help"]):
        done = subprocess.run([sys.executable, "-c", check, *args], capture_output=True, text=True, timeout=120)
        assert done.stdout.strip().splitlines()[-1] == "[]", (args, done.stdout[-2000:], done.stderr[-2000:])


def test_list_gives_each_scenarios_own_description(capsys):
    """The descriptions `drake-hfp list` reads from the YAML are those load_scenario gives."""
    from drake_hfp.cli import main
    from drake_hfp.common.resources import DIAGRAMS_DIR
    from drake_hfp.scenario.loading import load_scenario

    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    paths = [*sorted(DIAGRAMS_DIR.glob("*.yaml")), *sorted(DIAGRAMS_DIR.glob("arms/*.yaml"))]
    names = [path.relative_to(DIAGRAMS_DIR).with_suffix("").as_posix() for path in paths]
    assert lines == [f"{name:24s} {load_scenario(path).description}" for name, path in zip(names, paths)]
    assert "arms/panda_table" in names


def test_a_runs_imports_leave_matplotlib_to_the_figures():
    """What `drake-hfp run` imports before its first step (simulate, the scenario loader) holds no matplotlib:
    importing it takes most of a second, and the figures import it in their own processes."""
    import subprocess
    import sys

    check = (
        "import sys\nimport drake_hfp.run.simulate, drake_hfp.scenario.loading\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))"
    )
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, timeout=300)
    assert done.stdout.strip().splitlines()[-1] == "[]", (done.stdout[-2000:], done.stderr[-2000:])
