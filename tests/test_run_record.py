"""The run folder re-runs: its scenario.yaml, loaded from any folder, gives the first run's log array for array."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from drake_hfp.cli import main
from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.resources import DIAGRAMS_DIR, MODELS_DIR, PACKAGE_DIR
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.scenario.record import file_sha256, git_revision

NAMES = sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml"))
QUICK = ["outputs.figures=false", "outputs.progress=false", "outputs.meshcat=false"]


def run_and_rerun(source, tmp_path, monkeypatch, duration=0.02):
    """Runs ``source`` briefly, then runs the run folder's scenario.yaml from another folder; both logs."""
    first = simulate(load_scenario(source, [f"duration={duration}", *QUICK]), tmp_path / "first", quiet=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    again = simulate(load_scenario(first.out_dir.resolve() / "scenario.yaml"), "again", quiet=True)
    return first, again


def logs(first, again):
    return np.load(first.out_dir / "log.npz"), np.load(again.out_dir / "log.npz")


def assert_same_log(a, b):
    assert a.files == b.files
    for key in a.files:
        assert np.array_equal(a[key], b[key], equal_nan=True), key


@pytest.mark.parametrize("name", NAMES)
def test_run_folder_reruns_from_another_folder(tmp_path, monkeypatch, name):
    """Every named scenario: runs/X/scenario.yaml re-run from elsewhere gives the same log (and the same
    resolved scenario: the same scenario_sha256)."""
    first, again = run_and_rerun(name, tmp_path, monkeypatch)
    assert_same_log(*logs(first, again))
    assert first.metrics["scenario_sha256"] == again.metrics["scenario_sha256"]


def test_user_mesh_is_copied_into_the_run_folder(tmp_path, monkeypatch):
    """A mesh given by a relative path is copied (with its SHA-256); the re-run, past the first contact
    (≈ 1.69 s), needs no original and gives the same log."""
    user = tmp_path / "user"
    user.mkdir()
    shutil.copyfile(MODELS_DIR / "surfaces" / "waves_200mm.stl", user / "my_part.stl")
    text = (DIAGRAMS_DIR / "user_mesh.yaml").read_text(encoding="utf-8")
    text = text.replace("package://drake_hfp/models/surfaces/waves_200mm.stl", "my_part.stl")
    text = text.replace('description: "', 'description: "§5.4 — ')
    (user / "scenario.yaml").write_text(text, encoding="utf-8")
    sha = file_sha256(user / "my_part.stl")
    first = simulate(load_scenario(user / "scenario.yaml", ["duration=2.0", *QUICK]), tmp_path / "first", quiet=True)
    assert first.metrics["t_first_contact_s"] is not None and first.metrics["t_switch_s"] is not None
    (user / "my_part.stl").unlink()  # the record does not need the original
    record = (first.out_dir / "scenario.yaml").read_text(encoding="utf-8")
    assert "file: surface_0_my_part.stl" in record
    assert f"# surfaces[0].file: surface_0_my_part.stl, a copy of {user / 'my_part.stl'} (sha256 {sha})" in record
    assert "§5.4 — " in record and "\\x" not in record  # UTF-8 kept, not escaped
    assert "- !Hold\n" in record and "force: !Constant\n" in record  # the first kind keeps its tag too
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    again = simulate(load_scenario(first.out_dir.resolve() / "scenario.yaml"), "again", quiet=True)
    first_log, again_log = np.load(first.out_dir / "log.npz"), np.load(again.out_dir / "log.npz")
    assert first_log["in_contact"].any()
    assert_same_log(first_log, again_log)


def test_rerun_refuses_a_changed_mesh_copy(tmp_path, capsys):
    """The copy's SHA-256 is checked on loading the run folder's scenario.yaml: one error naming the copy."""
    user = tmp_path / "user"
    user.mkdir()
    shutil.copyfile(MODELS_DIR / "surfaces" / "waves_200mm.stl", user / "part.stl")
    text = (DIAGRAMS_DIR / "user_mesh.yaml").read_text(encoding="utf-8")
    (user / "scenario.yaml").write_text(text.replace("package://drake_hfp/models/surfaces/waves_200mm.stl", "part.stl"))
    first = simulate(load_scenario(user / "scenario.yaml", ["duration=0.002", *QUICK]), tmp_path / "first", quiet=True)
    record, copy = first.out_dir / "scenario.yaml", first.out_dir / "surface_0_part.stl"
    load_scenario(record)  # unchanged: loads
    data = copy.read_bytes()
    copy.write_bytes(bytes([data[0] ^ 1]) + data[1:])  # one bit of the binary STL's header
    with pytest.raises(ScenarioError, match=r"surfaces\[0\]\.file: .*surface_0_part\.stl is not the mesh") as error:
        load_scenario(record)
    assert str(copy.resolve()) in str(error.value) and file_sha256(copy) in str(error.value)
    assert main(["run", str(record), "--out", str(tmp_path / "again"), "--quiet"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("drake-hfp: error: ") and "surface_0_part.stl" in err[0]
    assert not (tmp_path / "again").exists()
    # a scenario that no longer names the copy (an override) does not check it
    load_scenario(record, ["surfaces[0].file=package://drake_hfp/models/surfaces/waves_200mm.stl"])


def test_metrics_name_the_git_revision(tmp_path):
    """metrics.json's versions has the checkout's revision when run from one (none from an installed wheel)."""
    checkout = PACKAGE_DIR.parent
    if (checkout / ".git").exists():
        head = subprocess.run(
            ["git", "-C", str(checkout), "rev-parse", "HEAD"], capture_output=True, text=True
        ).stdout.strip()
        assert git_revision().removesuffix("-dirty") == head
    else:
        assert git_revision() is None
    result = simulate(load_scenario("table_tool_hybrid", ["duration=0.01", *QUICK]), tmp_path / "run", quiet=True)
    versions = json.loads((result.out_dir / "metrics.json").read_text())["versions"]
    assert versions.get("git") == git_revision() and set(versions) >= {"drake_hfp", "drake"}


def test_a_run_folders_scenario_reruns_into_its_own_default_folder(tmp_path):
    """drake-hfp run runs/X/scenario.yaml writes runs/X_rerun by default (not runs/scenario)."""
    from drake_hfp.cli import default_run_name

    folder = tmp_path / "table"
    folder.mkdir()
    (folder / "scenario.yaml").write_text("duration: 1.0\n")
    assert default_run_name(str(folder / "scenario.yaml")) == "scenario"  # not a run folder
    (folder / "metrics.json").write_text("{}\n")
    assert default_run_name(str(folder / "scenario.yaml")) == "table_rerun"
    assert default_run_name("parabola") == "parabola"
