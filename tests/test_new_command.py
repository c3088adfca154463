"""drake-hfp new: a named scenario copied to a file of one's own, which loads and names its files absolutely."""

import pathlib

import pytest

from drake_hfp.cli import main
from drake_hfp.common.errors import ScenarioError
from drake_hfp.scenario.loading import copy_scenario, load_scenario


def test_new_copies_a_named_scenario_that_loads(tmp_path, capsys):
    """The copy keeps the text (comments too) and loads to the same scenario."""
    target = tmp_path / "mine.yaml"
    assert main(["new", str(target), "--from", "table_tool_hybrid"]) == 0
    assert "drake-hfp place" in capsys.readouterr().out
    source = load_scenario("table_tool_hybrid")
    assert target.read_text() == source.source_path.read_text()
    assert load_scenario(target).trajectory == source.trajectory


def test_new_makes_relative_files_absolute(tmp_path):
    """A relative user-mesh path still names the same file from the copy's folder."""
    folder = tmp_path / "a"
    folder.mkdir()
    (folder / "part.stl").write_bytes(
        (
            pathlib.Path(load_scenario("user_mesh").source_path).parents[1] / "models/surfaces/waves_200mm.stl"
        ).read_bytes()
    )
    text = load_scenario("user_mesh").source_path.read_text()
    text = text.replace("package://drake_hfp/models/surfaces/waves_200mm.stl", "part.stl  # a relative path")
    (folder / "s.yaml").write_text(text)
    copy = copy_scenario(folder / "s.yaml", tmp_path / "b.yaml")
    assert f"file: {(folder / 'part.stl').resolve()}  # a relative path" in copy.read_text()
    assert load_scenario(copy).surfaces[0].file == str((folder / "part.stl").resolve())


def test_new_refuses_to_overwrite(tmp_path):
    """An existing target is one error, the file untouched."""
    target = tmp_path / "x.yaml"
    target.write_text("keep")
    with pytest.raises(ScenarioError, match="exists"):
        copy_scenario("parabola", target)
    assert target.read_text() == "keep"
