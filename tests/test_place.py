"""drake-hfp place: the planner on thesis and user scenarios, the YAML written in place, the reach warning."""

import dataclasses
import math

import pytest
from pydrake.common.yaml import yaml_dump_typed

from drake_hfp.cli import main
from drake_hfp.common.errors import DrakeHfpError
from drake_hfp.common.resources import DIAGRAMS_DIR
from drake_hfp.planning.place import current_reach, plan_placement, write_task_frame
from drake_hfp.planning.search import Placement
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.station import build_diagram

# A user's surface: a convex ridge z = -4 x² (slopes to 50°) crossed by the tool-space hybrid at the table
# scenario's task frame, where the wrist (q4) runs 27° beyond its limit as the tool turns onto the normal.
RIDGE = """\
# a comment at the top
description: "ridge crossed at the table's placement"
duration: 14.0
task_frame:
  # the table's placement
  offset: [0.1, 0.1, -0.2]   # m
  yaw: 2.1363
start:
  pose: [0.5, 0.45, 0.2, -1.6, 0.0, 0.0]
surfaces:
  - !ParabolicCylinder
    # the ridge, its crest at z = 0.185
    a: -4.0
    b: 0.0
    x_range: [-0.2, 0.2]
    y_range: [-0.2, 0.2]
    pose: [0.5, 0.45, 0.185, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.5, 0.45, 0.16, -1.6, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 1.5}
  - !Line {target: [0.35, 0.45, 0.16, -1.6, 0.0, 0.0], duration: 5.0}
  - !Line {target: [0.62, 0.45, 0.16, -1.6, 0.0, 0.0], duration: 5.0}
sensor:
  gravity_compensation: true
"""


@pytest.mark.parametrize(
    "name,claimed", [("circle_tool_ct", 0.24), ("table_tool_hybrid", 0.55), ("parabola", 0.52), ("sphere", 1.02)]
)
def test_thesis_placements_keep_the_margin_their_yaml_states(name, claimed):
    """At each thesis scenario's own placement every predicted pose is within the limits, by about the stated margin."""
    report = current_reach(load_scenario(name))
    assert report.margin >= 0
    assert report.margin == pytest.approx(claimed, abs=0.015)


@pytest.mark.parametrize(
    "name", ["table_tool_hybrid", "table_task_hybrid", "parabola", "parabola_task_hybrid", "sphere"]
)
def test_thesis_hybrid_runs_get_no_reach_warning(name):
    assert build_diagram(load_scenario(name)).warnings == ()


def test_place_on_a_thesis_scenario_finds_no_worse_placement(capsys):
    """table_tool_hybrid: the report names the current placement and margin; the best is at least as good."""
    scenario = load_scenario("table_tool_hybrid")
    result = plan_placement(scenario)
    assert result.current.offset == (0.1, 0.1, -0.2) and result.current.yaw == 2.1363
    assert result.current.margin == pytest.approx(current_reach(scenario).margin)
    assert result.best.margin >= result.current.margin
    # the best placement's margin is what the reach check finds with that placement in the scenario
    placed = load_scenario(
        "table_tool_hybrid",
        [f"task_frame.offset={list(result.best.offset)!r}", f"task_frame.yaw={result.best.yaw!r}"],
    )
    assert current_reach(placed).margin == pytest.approx(result.best.margin, abs=1e-9)
    assert main(["place", "table_tool_hybrid"]) == 0
    out = capsys.readouterr().out
    assert "current placement: offset [0.1000, 0.1000, -0.2000] m, yaw 2.1363 rad" in out
    assert f"margin {result.current.margin:.3f} rad ({math.degrees(result.current.margin):.1f}°)" in out
    assert "along task z:" in out  # surface following (the default): the projection along the approach axis only
    assert "--write puts the best placement into" in out


@pytest.fixture()
def ridge(tmp_path):
    path = tmp_path / "ridge.yaml"
    path.write_text(RIDGE)
    return path


def test_place_on_a_user_surface_frees_the_wrist(ridge):
    """The ridge at the table's placement: q4 beyond its limit, and the pre-run warning says so;
    the planner's placement has margin, and the same scenario then builds without the warning."""
    scenario = load_scenario(ridge)
    result = plan_placement(scenario)
    assert result.current_report.margin < math.radians(-20) and result.current_report.joint == 4
    (warning,) = build_diagram(scenario).warnings
    assert warning.startswith(
        "reach: on the start's IK branch the predicted poses bring joint 4 within 1° of its limit at t = 7."
    )
    assert result.best.margin > 0.3
    placed = dataclasses.replace(
        scenario,
        task_frame=dataclasses.replace(scenario.task_frame, offset=list(result.best.offset), yaw=result.best.yaw),
    )
    assert build_diagram(placed).warnings == ()


def _changed_lines(before: str, after: str) -> list[tuple[str, str]]:
    a, b = before.splitlines(), after.splitlines()
    assert len(a) == len(b)
    return [(x, y) for x, y in zip(a, b) if x != y]


def test_write_changes_only_the_offset_and_yaw_and_loads_back(ridge, capsys):
    """--write: two lines change (values, and a note on the yaw line); comments, tags, flow style stay;
    the file loads back with the new task frame and every other field as before."""
    before = ridge.read_text()
    original = load_scenario(ridge)
    assert main(["place", str(ridge), "--write"]) == 0
    out = capsys.readouterr().out
    assert f"wrote task_frame to {ridge}" in out
    after = ridge.read_text()
    (offset_line, yaw_line) = _changed_lines(before, after)
    assert offset_line[0] == "  offset: [0.1, 0.1, -0.2]   # m" and offset_line[1].endswith("]   # m")
    assert yaw_line[1].startswith("  yaw: ") and "  # drake-hfp place: margin " in yaw_line[1]
    loaded = load_scenario(ridge)
    best = plan_placement(original).best  # deterministic: the same search again
    assert loaded.task_frame.offset == list(best.offset) and loaded.task_frame.yaw == best.yaw
    expected = dataclasses.replace(original, task_frame=loaded.task_frame)
    assert yaml_dump_typed(loaded) == yaml_dump_typed(expected)
    # a second write replaces the note instead of adding one
    write_task_frame(ridge, loaded, Placement((0.0, 0.0, 0.0), 0.5, 0.1), note="margin 0.100 rad")
    assert ridge.read_text().count("drake-hfp place") == 1
    assert "  yaw: 0.5  # drake-hfp place: margin 0.100 rad\n" in ridge.read_text()


START = "start:\n  pose: [0.5, 0.45, 0.2, -1.6, 0.0, 0.0]\n"


@pytest.mark.parametrize(
    "text",
    [
        START,  # no task_frame: appended
        "task_frame: {offset: [0.1, 0.2, 0.3], yaw: 1.0}  # flow style\n" + START,
        "task_frame:\n  yaw: 1.0   # only the yaw\n" + START,
        "task_frame:\n  offset:\n    - 0.1  # block list\n    - 0.2\n    - 0.3\n  yaw: 1.0\n" + START,
        "# top\nduration: 1.0  # s\n" + START,
    ],
)
def test_write_handles_every_way_of_giving_task_frame(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    placement = Placement((-0.125, 0.25, 0.0), -2.5, 0.3)
    write_task_frame(path, load_scenario(path), placement)
    loaded = load_scenario(path)
    assert loaded.task_frame.offset == [-0.125, 0.25, 0.0] and loaded.task_frame.yaw == -2.5
    assert loaded.start.pose == [0.5, 0.45, 0.2, -1.6, 0.0, 0.0]
    for comment in ("# flow style", "# only the yaw", "# block list", "# top", "# s"):
        assert (comment in text) == (comment in path.read_text())


def test_write_keeps_the_thesis_files_drake_tags_and_layout(tmp_path):
    """Every shipped scenario with a pose start: writing its own placement back leaves the file byte for byte."""
    for source in sorted(DIAGRAMS_DIR.glob("*.yaml")):
        path = tmp_path / source.name
        path.write_text(source.read_text())
        scenario = load_scenario(path)
        frame = scenario.task_frame
        write_task_frame(path, scenario, Placement(tuple(frame.offset), frame.yaw, 0.0))
        assert path.read_text() == source.read_text(), source.name


def test_write_through_an_alias_shared_with_another_field_is_undone(tmp_path):
    """An offset list that is also the task hybrid's selection: the edit would change both, so the file is restored."""
    path = tmp_path / "alias.yaml"
    text = (
        "_shared: &axes [0.0, 0.0, 1.0]\ntask_frame:\n  offset: *axes\n  yaw: 1.0\n"
        + START
        + "controller: !TaskHybridConfig\n  selection: *axes\n  push_direction: [0.0, 0.0, -1.0]\n"
        "sensor: {gravity_compensation: true}\n"
    )
    path.write_text(text)
    with pytest.raises(DrakeHfpError, match="task_frame: cannot be updated in place"):
        write_task_frame(path, load_scenario(path), Placement((0.1, 0.2, 0.3), 0.5, 0.0))
    assert path.read_text() == text


def test_write_refuses_a_start_given_as_joint_angles(tmp_path, capsys):
    """start.q: one error line, exit 1, the file untouched; without --write the planner says what it assumed."""
    path = tmp_path / "q.yaml"
    text = "duration: 1.0\nstart:\n  q: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, -0.7853981633974483, 0.0]\n"
    path.write_text(text)
    assert main(["place", str(path), "--write"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"drake-hfp: error: {path}: start.q: the start is given as joint angles")
    assert path.read_text() == text
    assert main(["place", str(path)]) == 0
    out = capsys.readouterr().out
    assert "note: start.q: the start is given as joint angles; planned for the pose they give" in out


def test_place_of_an_unknown_scenario_lists_the_known_ones(capsys):
    assert main(["place", "no_such_scenario"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("drake-hfp: error: unknown scenario 'no_such_scenario'") and "parabola" in err


def test_write_refuses_when_no_placement_reaches(tmp_path, capsys):
    """A path out of the arm's reach wherever T is: the report says so, --write exits 1 and writes nothing."""
    path = tmp_path / "far.yaml"
    text = (
        "duration: 2.0\nstart:\n  pose: [0.5, 0.45, 0.2, -1.6, 0.0, 0.0]\ncontroller: !ToolComputedTorqueConfig {}\n"
        "trajectory:\n  - !Line {target: [2.5, 0.45, 0.2, -1.6, 0.0, 0.0], duration: 2.0}\n"
    )
    path.write_text(text)
    assert main(["place", str(path), "--write"]) == 1
    captured = capsys.readouterr()
    assert "no placement in the searched range keeps every joint within its limits" in captured.out
    assert "task_frame: not written" in captured.err and "out of reach" in captured.err
    assert path.read_text() == text


def test_place_exits_non_zero_when_no_placement_fits(tmp_path, capsys):
    """Without --write too: exit 1, the failing pose in T and by how much, and no --write suggestion."""
    path = tmp_path / "far.yaml"
    path.write_text(
        "duration: 2.0\nstart:\n  pose: [0.5, 0.45, 0.2, -1.6, 0.0, 0.0]\n"
        "controller: !ToolComputedTorqueConfig {}\n"
        "trajectory:\n  - !Line {target: [2.5, 0.45, 0.2, -1.6, 0.0, 0.0], duration: 2.0}\n"
    )
    assert main(["place", str(path)]) == 1
    captured = capsys.readouterr()
    assert "--write puts" not in captured.out
    err = captured.err
    assert "no task-frame placement in the searched range keeps every joint within its limits" in err
    assert "out of reach" in err and " in T" in err and "m too far from the shoulder" in err
