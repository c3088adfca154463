"""drake-hfp sweep: spec loading and its errors, point expansion, local pool vs Dask, failing points, CLI."""

import contextlib
import csv
import io
import pathlib
import sys
import textwrap

import numpy as np
import pytest

from drake_hfp.cli import main
from drake_hfp.common.errors import DrakeHfpError, ScenarioError
from drake_hfp.common.resources import STUDIES_DIR
from drake_hfp.studies.loading import load_sweep
from drake_hfp.studies.points import point_seed
from drake_hfp.studies.spec import SweepError
from drake_hfp.studies.sweep import run_sweep

OK_POSE = "[0.4, 0.5, 0.2, -1.6, 0.1, -0.1]"
FAR_POSE = "[3.0, 0.5, 0.2, -1.6, 0.1, -0.1]"  # out of reach: the point fails when its diagram is built


def write(tmp_path, text, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def load_error(tmp_path, text) -> str:
    path = write(tmp_path, text)
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    return message


# ----------------------------------------------------------------------------
# Loading and its errors.


@pytest.mark.parametrize(
    "text, field",
    [
        ("scenario: table_tool_hybrid\ngrids: {duration: [1.0]}\n", "grids: unknown field"),
        ("scenario: table_tool_hybrid\nseed: zero\n", "seed: expected an integer"),
        ("scenario: table_tool_hybrid\nmonte_carlo: {points: many}\n", "monte_carlo.points: expected an integer"),
        (
            "scenario: table_tool_hybrid\nmonte_carlo: {vary: {ball.friction: {uniforn: [0, 1]}}}\n",
            "monte_carlo.vary.ball.friction.uniforn: unknown field",
        ),
        (
            "scenario: table_tool_hybrid\nmonte_carlo: {vary: {ball.friction: {uniform: [1, 0]}}}\n",
            "monte_carlo.vary.ball.friction: uniform needs [lo, hi] with lo <= hi",
        ),
        (
            "scenario: table_tool_hybrid\nmonte_carlo: {vary: {ball.friction: {uniform: [0, 1], normal: [0, 1]}}}\n",
            "monte_carlo.vary.ball.friction: give exactly one of",
        ),
        (
            "scenario: table_tool_hybrid\nmonte_carlo: {vary: {ball.friction: {uniform_each: [0, 1]}}}\n",
            "monte_carlo.vary.ball.friction: uniform_each needs a list-valued key",
        ),
        ("scenario: table_tool_hybrid\ngrid: {ball.friction: [[0, 1]]}\n", "grid.ball.friction[0]: expected a number"),
        ("scenario: table_tool_hybrid\ngrid: {ball.friction: []}\n", "grid.ball.friction: expected a non-empty list"),
        ("scenario: table_tool_hybrid\ngrid: [ball.friction]\n", "grid: expected a mapping"),
        ("scenario: table_tool_hybrid\nmonte_carlo: {vary: [ball.friction]}\n", "monte_carlo.vary: expected a mapping"),
        (
            "scenario: table_tool_hybrid\nfigures: [{x: ball.friction, y: force_error_rms_N, colour: red}]\n",
            "figures[0].colour: unknown field",
        ),
        (
            "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0]}\nfigures: [{x: ball.radius, y: force_error_rms_N}]\n",
            "figures[0].x: 'ball.radius' is not a varied column",
        ),
        (
            "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0]}\nfigures: [{x: ball.friction, y: nothing}]\n",
            "figures[0].y: 'nothing' is not one of the sweep's metrics",
        ),
        (
            "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0]}\nfigures: [{x: ball.friction, y: force_error_rms_N, "
            "where: {ball.radius: 0.01}}]\n",
            "figures[0].where.ball.radius: 'ball.radius' is not a varied column",
        ),
        (
            "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0]}\nfigures: [{x: ball.friction, y: force_error_rms_N, "
            "group_by_also: [ball.friction]}]\n",
            "figures[0].group_by_also: needs group_by",
        ),
        (
            "scenario: table_tool_hybrid\nmetrics: [status, real_time_factor]\n",
            "metrics[1]: real_time_factor is timing",
        ),
        ("grid: {ball.friction: [0.0]}\n", "scenario: give a scenario name"),
        ("scenario: table_tool_hybrid\ngrid: {ball: [1.0]\n", "malformed YAML"),
    ],
)
def test_spec_errors_name_file_and_field(tmp_path, text, field):
    assert field in load_error(tmp_path, text)


def test_scenario_errors_name_the_point_and_the_field(tmp_path):
    message = load_error(tmp_path, "scenario: table_tool_hybrid\ngrid: {ball.radiuss: [0.01]}\n")
    assert "point_0000 (ball.radiuss=0.01)" in message and "unknown field 'radiuss'" in message
    message = load_error(tmp_path, "scenario: table_tool_hybrid\ngrid: {ball.radius: [0.01, -0.01]}\n")
    assert "point_0001 (ball.radius=-0.01)" in message and "radius must be > 0" in message
    message = load_error(tmp_path, "scenario: table_tool_hybrid\noverrides: [durration=1.0]\n")
    assert "scenario/overrides" in message and "durration" in message
    assert "known scenarios" in load_error(tmp_path, "scenario: no_such_scenario\n")


def test_errors_are_scenario_errors_and_unknown_names_list_the_studies(tmp_path):
    with pytest.raises(ScenarioError, match="unknown sweep 'nope'; known studies: .*model_error.*noise.*stiffness"):
        load_sweep("nope")
    assert issubclass(SweepError, DrakeHfpError)


def test_scenario_path_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.yaml").write_text("duration: 0.2\nstart: {q: [0, 0, 0, 0, 0, 0]}\n")
    sweep = load_sweep(write(tmp_path, "scenario: sub/mine.yaml\ngrid: {ball.friction: [0.0, 0.1]}\n"))
    assert sweep.scenario == str((tmp_path / "sub" / "mine.yaml").resolve())
    assert [p.values for p in sweep.points] == [{"ball.friction": 0.0}, {"ball.friction": 0.1}]


# ----------------------------------------------------------------------------
# Expansion: grid order, seeds, Monte Carlo draws.


def test_grid_order_last_key_fastest_and_seeds_deterministic(tmp_path):
    path = write(
        tmp_path,
        """\
        scenario: table_tool_hybrid
        seed: 7
        overrides: [duration=0.5]
        grid:
          controller.force.kpf: [0.2, 0.3]
          ball.friction: [0.0, 0.1, 0.2]
          sensor.noise_std: ["[0, 0, 0.1, 0, 0, 0]"]
        """,
    )
    sweep = load_sweep(path)
    got = [(p.values["controller.force.kpf"], p.values["ball.friction"]) for p in sweep.points]
    assert got == [(0.2, 0.0), (0.2, 0.1), (0.2, 0.2), (0.3, 0.0), (0.3, 0.1), (0.3, 0.2)]
    assert [p.name for p in sweep.points] == [f"point_{i:04d}" for i in range(6)]
    assert [p.seed for p in sweep.points] == [point_seed(7, i) for i in range(6)]
    assert len({p.seed for p in sweep.points}) == 6
    assert [p.seed for p in load_sweep(path).points] == [p.seed for p in sweep.points]
    first = sweep.points[0].overrides
    assert first[:3] == [f"seed={sweep.points[0].seed}", f"sensor.seed={sweep.points[0].seed}", "duration=0.5"]
    assert "sensor.noise_std=[0, 0, 0.1, 0, 0, 0]" in first and "outputs.progress=false" in first
    noise_columns = [f"sensor.noise_std[{i}]" for i in range(6)]
    assert sweep.varied_columns == ["controller.force.kpf", "ball.friction", *noise_columns]


def test_linked_grid_key_sets_every_key(tmp_path):
    """A grid key a+b gives each value to both keys (ball and surface friction together)."""
    path = write(
        tmp_path,
        """\
        scenario: table_tool_hybrid
        grid:
          ball.friction+surfaces[0].material.friction: [0.1, 0.3]
        """,
    )
    sweep = load_sweep(path)
    for point, mu in zip(sweep.points, (0.1, 0.3)):
        assert f"ball.friction={mu}" in point.overrides
        assert f"surfaces[0].material.friction={mu}" in point.overrides
    bad = write(tmp_path, "scenario: table_tool_hybrid\ngrid: {ball.friction+ball.nothing: [0.1]}\n", "bad.yaml")
    with pytest.raises(SweepError, match="nothing"):
        load_sweep(bad)


def test_monte_carlo_draws_deterministic_in_bounds_and_per_draw(tmp_path):
    text = """\
        scenario: parabola
        monte_carlo:
          points: {n}
          seed: 3
          vary:
            controller_model.link_mass_scale: {{uniform_each: [0.8, 1.2]}}
            controller_model.tool_mass_scale: {{uniform: [0.8, 1.2]}}
            controller.force.kpf: {{normal: [0.3, 0.01]}}
        """
    sweep = load_sweep(write(tmp_path, text.format(n=40)))
    again = load_sweep(write(tmp_path, text.format(n=40), "again.yaml"))
    fewer = load_sweep(write(tmp_path, text.format(n=5), "fewer.yaml"))
    assert [p.values for p in sweep.points] == [p.values for p in again.points]
    assert [p.values for p in sweep.points[:5]] == [p.values for p in fewer.points]  # draw j depends on j only
    links = np.array([p.values["controller_model.link_mass_scale"] for p in sweep.points])
    tool = np.array([p.values["controller_model.tool_mass_scale"] for p in sweep.points])
    kpf = np.array([p.values["controller.force.kpf"] for p in sweep.points])
    assert links.shape == (40, 6) and np.all((links >= 0.8) & (links < 1.2)) and np.all((tool >= 0.8) & (tool < 1.2))
    assert len(np.unique(links)) == links.size  # every entry drawn independently
    assert abs(np.mean(kpf) - 0.3) < 0.01 and 0.005 < np.std(kpf) < 0.02
    assert sweep.points[0].values["controller_model.link_mass_scale"] == list(
        np.random.default_rng([3, 0]).uniform(0.8, 1.2, 6)
    )


def test_summary_figure_lines_per_combination_of_the_grouping_columns_where_selected():
    """group_by + group_by_also: one line per combination, in x order; where: only the matching points."""
    from drake_hfp.studies.figures import summary_figure
    from drake_hfp.studies.spec import SweepFigure

    rows = [
        {"a": a, "s": s, "f": f, "m": 10 * a + s + 100 * f, "status": "completed"}
        for a in (3.0, 1.0, 2.0)
        for s in (0.01, 0.05)
        for f in (False, True)
    ]
    fig = summary_figure(rows, SweepFigure(x="a", y="m", group_by="f", group_by_also=["s"], where={"s": 0.05}), "t")
    lines = {line.get_label(): line for line in fig.axes[0].get_lines()}
    assert set(lines) == {"f = False, s = 0.05", "f = True, s = 0.05"}
    np.testing.assert_array_equal(lines["f = True, s = 0.05"].get_xdata(), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(lines["f = True, s = 0.05"].get_ydata(), [110.05, 120.05, 130.05])
    assert "s = 0.05" in fig.axes[0].get_title()


def test_summary_figure_legend_sits_below_the_axes():
    """The legend is drawn under the plot (one line per entry), so it covers no point whatever the data."""
    from drake_hfp.studies.figures import summary_figure
    from drake_hfp.studies.spec import SweepFigure

    rows = [{"a": a, "f": f, "m": a * (1 + f), "status": "completed"} for a in (1.0, 2.0) for f in (0, 1, 2, 3)]
    fig = summary_figure(rows, SweepFigure(x="a", y="m", group_by="f"), "t")
    fig.canvas.draw()
    legend, axes = fig.legends[0].get_window_extent(), fig.axes[0].get_tightbbox()
    assert len(fig.legends[0].get_texts()) == 4
    assert legend.y1 <= axes.y0 + 1e-6  # entirely below the axes and their tick labels


def test_summary_csv_reads_back_as_written(tmp_path):
    """read_summary inverts the summary's cells: None, bools, ints, floats (repr, nan), lists, text."""
    from drake_hfp.studies.tables import read_summary, write_csv

    rows = [
        {
            "point": 0,
            "status": "completed",
            "a": 0.1,
            "flag": True,
            "m": None,
            "v": [1.0, 2.5],
            "x": float("nan"),
            "reason": "joint 4 speed 8.01 rad/s",
        },
        {"point": 1, "status": "aborted", "a": 1e-7, "flag": False, "m": 3, "v": [], "x": float("inf"), "reason": ""},
    ]
    write_csv(tmp_path / "summary.csv", list(rows[0]), rows)
    back = read_summary(tmp_path / "summary.csv")
    assert [{k: v for k, v in r.items() if k != "x"} for r in back] == [
        {**{k: v for k, v in r.items() if k != "x"}, "reason": r["reason"] or None} for r in rows
    ]
    assert np.isnan(back[0]["x"]) and back[1]["x"] == float("inf")
    assert type(back[0]["point"]) is int and type(back[0]["flag"]) is bool


def test_figures_only_draws_a_studys_figures_from_its_summary(tmp_path):
    """drake-hfp sweep NAME --figures-only: the study's figures from the folder's summary.csv, nothing run."""
    import shutil

    from drake_hfp.studies.spec import figure_name

    sweep = load_sweep("friction")
    shutil.copy(pathlib.Path(__file__).parent.parent / "docs" / "studies" / "friction" / "summary.csv", tmp_path)
    assert main(["sweep", "friction", "--figures-only", "--out", str(tmp_path), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(f"{figure_name(f)}.png" for f in sweep.spec.figures)
    assert main(["sweep", "friction", "--figures-only", "--out", str(tmp_path), "--quiet", "--format", "pdf"]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.pdf")) == sorted(f"{figure_name(f)}.pdf" for f in sweep.spec.figures)
    with pytest.raises(SweepError, match="no summary.csv"):
        from drake_hfp.studies.figures import redraw_figures

        redraw_figures(sweep, tmp_path / "empty")


def test_the_surfaces_study_crosses_curvature_speed_and_both_options():
    """studies/surfaces.yaml: 4 amplitudes x 3 slide speeds x surface following x feed-forward, slide metrics."""
    sweep = load_sweep("surfaces")
    assert len(sweep.points) == 4 * 3 * 2 * 2
    combos = {
        (p.values["controller.surface_following.enabled"], p.values["controller.alignment.feedforward"])
        for p in sweep.points
    }
    assert combos == {(False, False), (False, True), (True, False), (True, True)}
    assert all(metric.startswith(("segment_3.", "contact_losses")) for metric in sweep.spec.metrics)


def test_the_edges_study_crosses_angle_sign_speed_and_friction():
    """studies/edges.yaml: crease angles 15-45°, convex and concave, speeds up to 4 cm/s, friction 0 and 0.5."""
    sweep = load_sweep("edges")
    assert len(sweep.points) == 3 * 2 * 2 * 2
    values = {key: {p.values[key] for p in sweep.points} for key in sweep.points[0].values}
    assert values["surfaces[0].relief.angle_deg"] == {15.0, 30.0, 45.0}
    assert values["surfaces[0].relief.concave"] == {False, True}
    assert max(values["trajectory[3].max_speed"]) <= 0.04
    assert values["ball.friction+surfaces[0].material.friction"] == {0.0, 0.5}
    assert sweep.spec.labels and sweep.spec.figures


def test_the_three_studies_load():
    stiffness, noise, model_error = (load_sweep(n) for n in ("stiffness", "noise", "model_error"))
    moduli = {p.values["ball.hydroelastic_modulus"] for p in stiffness.points}
    assert max(moduli) / min(moduli) >= 1e3
    assert len(noise.points) >= 9 and "sensor.cutoff_hz" in noise.varied_columns
    assert len(model_error.points) >= 50
    scales = np.array(
        [
            [*p.values["controller_model.link_mass_scale"], p.values["controller_model.tool_mass_scale"]]
            for p in model_error.points
        ]
    )
    assert np.all((scales >= 0.8) & (scales <= 1.2))
    for sweep in (stiffness, noise, model_error):
        assert sweep.spec.figures and sweep.spec.description


# ----------------------------------------------------------------------------
# Running: the local pool and a Dask LocalCluster give the same table; failures are rows.

TINY = f"""\
    description: tiny sweep for the tests
    scenario: table_tool_hybrid
    overrides: [duration=0.4, "trajectory[0].duration=0.1", outputs.metrics.position_settle_time=0.05]
    grid:
      trajectory[1].duration: [1.0, 2.0]
      start.pose: ["{OK_POSE}", "{FAR_POSE}"]
    metrics: [position_error_rms_m, position_error_max_m, force_error_rms_N]
    figures:
      - {{x: "trajectory[1].duration", y: position_error_rms_m}}
    """


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    """The tiny sweep through the CLI (local pool, 2 workers; its console output kept) and on a Dask LocalCluster."""
    folder = tmp_path_factory.mktemp("sweeps")
    path = write(folder, TINY, "tiny.yaml")
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        status = main(["sweep", str(path), "--workers", "2", "--out", str(folder / "pool")])
    (folder / "console.err").write_text(err.getvalue())
    dask = run_sweep(path, folder / "dask", workers=2, scheduler="local", quiet=True)
    return folder, status, dask


def read_summary(folder):
    with open(folder / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_pool_and_dask_give_byte_identical_summaries(tiny_runs):
    folder, _, dask = tiny_runs
    pool_csv = (folder / "pool" / "summary.csv").read_bytes()
    assert pool_csv == (folder / "dask" / "summary.csv").read_bytes()
    rows = read_summary(folder / "pool")
    assert [r["point"] for r in rows] == ["point_0000", "point_0001", "point_0002", "point_0003"]
    done = [r for r in rows if r["status"] == "completed"]
    assert [r["start.pose[0]"] for r in done] == ["0.4", "0.4"]
    errors = [float(r["position_error_rms_m"]) for r in done]
    assert all(e > 0 for e in errors) and errors[0] != errors[1]  # the varied value changed the run
    assert b"wall" not in pool_csv and b"real_time" not in pool_csv
    assert (folder / "dask" / "points" / "point_0000" / "metrics.json").is_file()
    assert (folder / "pool" / "position_error_rms_m_vs_trajectory_1.duration.png").stat().st_size > 1000
    assert "Dask LocalCluster" in (folder / "dask" / "sweep.json").read_text()
    assert read_summary(folder / "pool")[0].keys() == read_summary(folder / "dask")[0].keys()
    assert dask.count("completed") == 2


def test_a_failing_point_is_an_error_row_and_the_sweep_goes_on(tiny_runs):
    folder, status, _ = tiny_runs
    assert status == 3  # the sweep was written; some points are errors
    rows = read_summary(folder / "pool")
    assert [r["status"] for r in rows] == ["completed", "error", "completed", "error"]
    for row in rows[1::2]:
        assert "out of reach" in row["reason"] and row["position_error_rms_m"] == ""
        assert "Traceback" in (folder / "pool" / "points" / row["point"] / "error.txt").read_text()
    timing = (folder / "pool" / "timing.csv").read_text().splitlines()
    assert timing[0] == "point,wall_time_s,sim_wall_time_s,real_time_factor" and len(timing) == 5


def test_sweep_progress_off_a_terminal(tiny_runs):
    """Not a terminal: plain lines of points done and total, each failed point named once; no carriage return."""
    folder, _, _ = tiny_runs
    err = (folder / "console.err").read_text()
    assert "\r" not in err
    done = [line for line in err.splitlines() if "points done" in line]
    assert [line.split()[0] for line in done] == ["1/4", "2/4", "3/4", "4/4"]
    assert "left" in done[0] and "left" not in done[-1] and done[-1].startswith("  4/4 points done (2 error)")
    failed = [line for line in err.splitlines() if " error: " in line]
    assert sorted(line.split()[0] for line in failed) == ["point_0001", "point_0003"]


# ----------------------------------------------------------------------------
# The command line.


def test_cli_refuses_an_existing_out_folder(tmp_path, capsys):
    path = write(tmp_path, TINY)
    (tmp_path / "taken").mkdir()
    assert main(["sweep", str(path), "--out", str(tmp_path / "taken")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("drake-hfp: error: ") and "exists" in err and "--overwrite" in err
    assert "Traceback" not in err
    assert set(tmp_path.iterdir()) == {path, tmp_path / "taken"}  # no temporary folder left behind


def test_cli_names_the_sweep_file_and_field(tmp_path, capsys):
    path = write(tmp_path, "scenario: table_tool_hybrid\ngrid: {ball.friction: true}\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 1
    assert f"drake-hfp: error: {path}: grid.ball.friction: expected a non-empty list" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_scheduler_without_dask_is_one_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if dask were not installed
    with pytest.raises(DrakeHfpError, match=r"--scheduler needs Dask: pip install 'drake_hfp\[sweep\]'"):
        run_sweep(write(tmp_path, TINY), tmp_path / "out", scheduler="local", quiet=True)
    assert not (tmp_path / "out").exists()


def test_summary_figure_uses_the_sweep_files_labels_and_units():
    """labels: the axes and the groups in the user's words; a metric without one is named from its key, with units."""
    from drake_hfp.studies.figures import metric_label, summary_figure
    from drake_hfp.studies.spec import SweepFigure

    rows = [
        {"a": a, "f": f, "segment_3.misalignment_max_deg": a + f, "status": "completed"}
        for a in (0.01, 0.02)
        for f in (False, True)
    ]
    spec = SweepFigure(x="a", y="segment_3.misalignment_max_deg", group_by="f")
    fig = summary_figure(rows, spec, "t", labels={"a": "wave amplitude (m)", "f": "feed-forward"})
    ax = fig.axes[0]
    assert ax.get_xlabel() == "wave amplitude (m)"
    assert ax.get_ylabel() == "max misalignment over trajectory[3] (°)"
    assert {line.get_label() for line in ax.get_lines()} == {"feed-forward off", "feed-forward on"}
    assert metric_label("window_0.normal_force_error_rms_N") == "RMS normal force error in window 0 (N)"
    assert metric_label("contact_losses") == "contact losses"


def test_summary_figure_names_values_from_value_labels_in_a_one_line_title():
    """value_labels: a group's legend entry in the user's words ("convex", not "concave crease off"), numbers
    matched as numbers; the title one line however long, cut at a word."""
    from drake_hfp.studies.figures import summary_figure
    from drake_hfp.studies.spec import SweepFigure

    rows = [
        {"a": a, "c": c, "v": v, "m": a + v, "status": "completed"}
        for a in (15.0, 30.0)
        for c in (False, True)
        for v in (0.02, 0.04)
    ]
    spec = SweepFigure(x="a", y="m", group_by="c", group_by_also=["v"])
    names = {"c": {True: "concave", False: "convex"}, "v": {0.02: "2 cm/s", 0.04: "4 cm/s"}}
    title = "edges: " + "a long description of what the study varies and measures, " * 3
    fig = summary_figure(rows, spec, title, labels={"c": "concave crease"}, value_labels=names)
    ax = fig.axes[0]
    labels = {line.get_label() for line in ax.get_lines()}
    assert labels == {"convex, 2 cm/s", "convex, 4 cm/s", "concave, 2 cm/s", "concave, 4 cm/s"}
    fig.canvas.draw()
    text = ax.title.get_text()
    assert "\n" not in text and text.endswith(" …") and text.startswith("edges: a long")
    assert ax.title.get_window_extent().width <= fig.bbox.width
    plain = summary_figure(rows, spec, "t", labels={"c": "concave crease"})
    assert "concave crease off, v = 0.02" in {line.get_label() for line in plain.axes[0].get_lines()}


def test_value_labels_must_name_a_varied_column(tmp_path):
    from drake_hfp.studies.loading import load_sweep
    from drake_hfp.studies.spec import SweepError

    text = "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0, 0.5]}\nvalue_labels: {ball.radius: {0.5: big}}\n"
    with pytest.raises(SweepError, match="value_labels.ball.radius: not a varied column"):
        load_sweep(write(tmp_path, text))
    good = (
        "scenario: table_tool_hybrid\ngrid: {ball.friction: [0.0, 0.5]}\nvalue_labels: {ball.friction: {0.5: rough}}\n"
    )
    assert load_sweep(write(tmp_path, good)).spec.value_labels == {"ball.friction": {0.5: "rough"}}


def test_every_study_labels_its_figures_axes():
    """The shipped studies give every figure's x, y and groups a label (human words, units)."""
    import yaml

    for path in sorted(STUDIES_DIR.glob("*.yaml")):
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))  # the file's text only (load_sweep checks the rest)
        for figure in spec["figures"]:
            for key in [figure["x"], figure["y"], figure.get("group_by"), *figure.get("group_by_also", [])]:
                assert key is None or key in spec["labels"], (path.name, key)


def test_a_label_for_an_unknown_column_is_refused(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "scenario: table_tool_hybrid\ngrid:\n  controller.force.kpf: [0.2, 0.3]\n"
        'labels:\n  controller.force.kvf: "kvf"\n'
    )
    with pytest.raises(SweepError, match="labels.controller.force.kvf: not a varied column"):
        load_sweep(path)
