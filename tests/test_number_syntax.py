"""Numbers as people type them: a float field takes what Python's float() reads, in files, --set and sweeps.

YAML 1.1 resolves ``2e4`` or ``.5e1`` as strings; the scenario loader reads a
scalar by its field's type (as Drake's loader does), so a float field takes
them, an integer field still takes integers only and a string field keeps the
text.
"""

import textwrap

import pytest

from drake_hfp.common.errors import ScenarioError
from drake_hfp.run.outputs import scenario_sha256
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.studies.loading import load_sweep

START = "start: {q: [0, 0.8, -3.1, 0, -0.8, 0]}\n"
TYPED = ["1e9", "2e4", "-3E-2", ".5", "1E+3", "2.5e-3", "7"]


def write(tmp_path, text, name="scenario.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.parametrize("text", TYPED)
def test_set_takes_what_float_reads(text):
    """--set duration=1e9 (and the other spellings) sets the float float(text)."""
    if float(text) <= 0:
        with pytest.raises(ScenarioError, match=f"duration must be > 0 s; got {float(text)!r}"):
            load_scenario("table_tool_hybrid", [f"duration={text}"])
        return
    scenario = load_scenario("table_tool_hybrid", [f"duration={text}"])
    assert type(scenario.duration) is float and scenario.duration == float(text)


def test_set_in_lists_nested_structs_and_drake_configs():
    """Lists of floats, lists of lists, list items, tagged kinds and Drake's config structs take 1e-2 alike."""
    scenario = load_scenario(
        "table_tool_hybrid",
        [
            "start.q_nominal=[1e-2, 8e-1, -3.1, 0, -8E-1, 0]",
            "outputs.metrics.windows=[[3e0, 5], [5, 9e0]]",
            "trajectory[1].target[2]=-2.5e-1",
            "controller.force.kpf=2e-1",
            "plant.time_step=5e-4",
            "ball.hydroelastic_modulus=2e6",
            "task_frame.offset=[1e-1, 1e-1, -2e-1]",
        ],
    )
    assert scenario.start.q_nominal == [0.01, 0.8, -3.1, 0.0, -0.8, 0.0]
    assert all(type(v) is float for v in scenario.start.q_nominal)
    assert scenario.outputs.metrics.windows == [[3.0, 5.0], [5.0, 9.0]]
    assert scenario.trajectory[1].target[2] == -0.25
    assert scenario.controller.force.kpf == 0.2 and scenario.plant.time_step == 5e-4
    assert scenario.ball.hydroelastic_modulus == 2e6 and scenario.task_frame.offset == [0.1, 0.1, -0.2]


def test_set_keeps_integers_and_strings():
    """An integer field still wants an integer; a string field keeps '2e4' as text."""
    scenario = load_scenario("table_tool_hybrid", ["seed=12", "description=2e4"])
    assert scenario.seed == 12 and type(scenario.seed) is int
    assert scenario.description == "2e4"
    with pytest.raises(ScenarioError, match="--set seed: expected an integer; got '1e3'"):
        load_scenario("table_tool_hybrid", ["seed=1e3"])
    with pytest.raises(ScenarioError, match="--set controller.force.kpf: expected a number; got '1e'"):
        load_scenario("table_tool_hybrid", ["controller.force.kpf=1e"])


def test_scenario_file_takes_what_float_reads(tmp_path):
    """A file writing 2e4, .5 and 1e-3 loads the same scenario (same hash) as one writing 20000.0, 0.5, 0.001."""
    body = """\
        description: "{d}"
        duration: {duration}
        seed: 3
        ball: {{hydroelastic_modulus: {modulus}}}
        plant: {{time_step: {step}}}
        controller: !ToolHybridConfig {{approach: {{enabled: true, expected_stiffness: {k}}}}}
        sensor: {{gravity_compensation: true, noise_std: [{noise}, 0, 0, 0, 0, 0]}}
        force: !Constant {{value_N: {f}}}
        """
    typed = load_scenario(
        write(
            tmp_path,
            textwrap.dedent(body).format(
                d="2e4", duration=".5", modulus="2e6", step="1e-3", k="2e4", noise="1E-1", f="1e1"
            )
            + START,
            "typed.yaml",
        )
    )
    plain = load_scenario(
        write(
            tmp_path,
            textwrap.dedent(body).format(
                d="2e4", duration="0.5", modulus="2000000.0", step="0.001", k="20000.0", noise="0.1", f="10.0"
            )
            + START,
            "plain.yaml",
        )
    )
    assert typed.duration == 0.5 and typed.ball.hydroelastic_modulus == 2e6 and typed.plant.time_step == 1e-3
    assert typed.controller.approach.expected_stiffness == 2e4 and typed.sensor.noise_std[0] == 0.1
    assert typed.description == "2e4" and typed.seed == 3
    assert scenario_sha256(typed) == scenario_sha256(plain)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("duration: 1e\n", "duration: expected a number; got '1e'"),
        ("seed: 1e3\n", "seed: expected an integer; got '1e3'"),
        ("description: 2e4\nduration: 2e4\nball: {radius: 1e-2x}\n", "ball.radius: expected a number; got '1e-2x'"),
        ("start: {q: [0, 8e-1, -3.1, 0, -0.8, zero]}\n", "start.q[5]: expected a number; got 'zero'"),
    ],
)
def test_scenario_file_errors_still_name_the_field(tmp_path, text, expected):
    """What float() does not read is still one error naming the file and the field; ints stay strict."""
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: ") and expected in str(info.value), info.value


def test_sweep_grid_and_monte_carlo_take_what_float_reads(tmp_path):
    """Grid values 1e5 are numbers in the summary (and the override), Monte Carlo bounds 8e-1 are floats."""
    path = write(
        tmp_path,
        """\
        scenario: table_tool_hybrid
        grid:
          ball.hydroelastic_modulus: [1e5, 2.5E+6]
          description: [2e4]
        monte_carlo:
          points: 1
          vary:
            controller_model.tool_mass_scale: {uniform: [8e-1, 1.2e0]}
        """,
        "sweep.yaml",
    )
    sweep = load_sweep(path)
    moduli = [p.values["ball.hydroelastic_modulus"] for p in sweep.points]
    assert moduli == [1e5, 2.5e6] and all(type(m) is float for m in moduli)
    assert [p.values["description"] for p in sweep.points] == ["2e4", "2e4"]  # a string field keeps the text
    assert "ball.hydroelastic_modulus=1e5" in sweep.points[0].overrides
    assert sweep.spec.monte_carlo.vary["controller_model.tool_mass_scale"].uniform == [0.8, 1.2]
    scenario = load_scenario(sweep.scenario, sweep.points[1].overrides)
    assert scenario.ball.hydroelastic_modulus == 2.5e6 and scenario.description == "2e4"
