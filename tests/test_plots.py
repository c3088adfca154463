"""Tests of drake_hfp.analysis.plots: the thesis-style PNG figures of a run."""

import re
import types

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from drake_hfp.analysis import figure_processes
from drake_hfp.analysis.plots import make as plots
from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import MAX_POINTS
from drake_hfp.analysis.plots.panels import BINS
from drake_hfp.analysis.plots.pose import not_position_controlled
from drake_hfp.math.oat import wrap_angle
from drake_hfp.run.log import LOG_KEYS

BASE = {"pose.png", "pose_error.png", "force_task.png", "force_tool.png", "torques.png"}
A, B = 6.0, -3.0  # thesis parabola z = 6x² − 3x
BALL = 0.01


def synthetic_log(n=500, contact=True, lost=True):
    """A log with every LOG_KEYS key: a parabola-like slide at 1 kHz, contact after 20 %."""
    t = np.arange(n) * 1e-3
    s = np.linspace(0.0, 1.0, n)
    x = 0.5 * s
    z_surf = A * x**2 + B * x
    n_out = np.stack([-(2 * A * x + B), np.zeros(n), np.ones(n)], axis=1)
    n_out /= np.linalg.norm(n_out, axis=1, keepdims=True)
    surf = np.stack([x, np.full(n, 0.2), z_surf], axis=1)
    p_TC = surf + BALL * n_out
    touching = (s >= 0.2) if contact else np.zeros(n, dtype=bool)
    mode = np.where(touching, 1.0, 0.0)
    if contact and lost:
        mode[(s > 0.8) & (s < 0.85)] = 2.0
    y = np.zeros((n, 6))
    y[:, :3] = p_TC
    y[:, 3] = -np.pi / 2 + 0.01 * np.sin(10 * t)
    y[:, 4] = 0.3 * s
    y[:, 5] = np.pi - 0.005  # near ±π: the error must wrap
    y_des = y + 1e-3
    y_des[:, 5] = -np.pi + 0.005
    f_des = np.full(n, 10.0)
    push = np.where(touching, 10.0 + 0.1 * np.sin(50 * t), 0.0)
    f_C = np.zeros((n, 3))
    f_C[:, 2] = -push
    tool_z = -n_out + 0.01
    tool_z /= np.linalg.norm(tool_z, axis=1, keepdims=True)
    R = np.tile(np.eye(3), (n, 1, 1))
    R[:, :, 2] = tool_z
    f_T = np.einsum("nij,nj->ni", R, f_C)
    nan3 = np.full((n, 3), np.nan)
    log = {
        "t": t,
        "q": np.zeros((n, 6)),
        "v": np.zeros((n, 6)),
        "tau": np.sin(np.outer(t, np.arange(1, 7))) * 20.0,
        "torque_clipped": (s > 0.9).astype(float),
        "p_TC": p_TC,
        "R_TC": R,
        "y": y,
        "y_des": y_des,
        "ydot": np.zeros((n, 6)),
        "ydot_des": np.zeros((n, 6)),
        "f_C": f_C,
        "tau_C": np.zeros((n, 3)),
        "f_T": f_T,
        "wrench_S": np.zeros((n, 6)),
        "f_des": f_des,
        "push": push,
        "mode": mode,
        "contact_force_T": -f_T,
        "contact_point_T": np.where(touching[:, None], surf, nan3),
        "in_contact": touching,
        "surface_normal_T": np.where(touching[:, None], n_out, nan3),
        "tool_z_T": tool_z,
        "f_des_T": f_des[:, None] * tool_z,  # a tool-space hybrid: f_des along tool z
    }
    log["push_true"] = push
    assert set(log) <= set(LOG_KEYS), set(log) - set(LOG_KEYS)  # plots uses these names
    for key, doc in LOG_KEYS.items():  # keys added to the log format later: zeros of the documented shape
        if key not in log:
            tail = tuple(int(k) for k in re.match(r"\(N((?:, *\d+)*)\)", doc).group(1).split(",")[1:])
            log[key] = np.zeros((n, *tail))
    return log


def names(paths):
    return {p.name for p in paths}


def check_png(path):
    """The file is a real, non-trivial PNG readable by matplotlib."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 10_000
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] >= 300 and img.shape[1] >= 500
    assert img[..., :3].std() > 0.01  # not a blank canvas


def test_default_figures_exist_and_are_pngs(tmp_path):
    """Auto kind without a surface writes the five base figures plus alignment (contact)."""
    paths = plots.make_figures(synthetic_log(), tmp_path, title="synthetic run")
    assert names(paths) == BASE | {"alignment.png", "contact.png"}
    assert {p.name for p in tmp_path.iterdir()} == names(paths)
    for p in paths:
        assert p.parent == tmp_path
        check_png(p)


def test_parabola_kind_adds_profile(tmp_path):
    """kind="parabola" adds profile.png (thesis parabola by default) and no sphere metric."""
    paths = plots.make_figures(synthetic_log(), tmp_path, kind="parabola")
    assert names(paths) == BASE | {"alignment.png", "contact.png", "profile.png"}
    check_png(tmp_path / "profile.png")


def test_sphere_kind_adds_metric(tmp_path):
    """kind="sphere" adds sphere_metric.png and no profile."""
    paths = plots.make_figures(synthetic_log(), tmp_path, kind="sphere")
    assert names(paths) == BASE | {"alignment.png", "contact.png", "sphere_metric.png"}
    check_png(tmp_path / "sphere_metric.png")


def test_auto_kind_follows_surface(tmp_path):
    """Auto picks profile for an object with a, b and sphere metric for one with radius, center."""
    par = types.SimpleNamespace(a=A, b=B, pose=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    sph = types.SimpleNamespace(radius=0.5, center=[0.0, 0.0, 0.0])
    log = synthetic_log(100)
    assert names(plots.make_figures(log, tmp_path / "p", surface=par)) == BASE | {
        "alignment.png",
        "contact.png",
        "profile.png",
    }
    assert names(plots.make_figures(log, tmp_path / "s", surface=[sph])) == BASE | {
        "alignment.png",
        "contact.png",
        "sphere_metric.png",
    }
    base = {n[:-4] for n in BASE} | {"alignment", "contact"}
    assert set(plots.build_figures(log, surface=object())) == base
    assert set(plots.build_figures(log, kind="none", surface=par)) == base
    assert set(plots.build_figures(log, surface=[par, sph])) == base | {"profile", "sphere_metric"}


def test_auto_kind_with_project_surfaces():
    """The project's ParabolicCylinder and HollowSphere dataclasses are recognised by auto."""
    from drake_hfp.surfaces.descriptions import HollowSphere, ParabolicCylinder

    log = synthetic_log(200)
    got = set(plots.build_figures(log, surface=ParabolicCylinder(pose=[0.05, 0, -0.02, 0, 0, 0.3])))
    assert "profile" in got and "sphere_metric" not in got
    got = set(plots.build_figures(log, surface=HollowSphere(center=[0.0, 0.1, 0.0])))
    assert "sphere_metric" in got and "profile" not in got


def test_no_contact_writes_no_alignment(tmp_path):
    """A log without contact (NaN normals and contact points) writes no alignment figure."""
    log = synthetic_log(contact=False)
    paths = plots.make_figures(log, tmp_path, kind="sphere")
    assert names(paths) == BASE | {"sphere_metric.png"}
    for p in paths:
        check_png(p)


@pytest.mark.parametrize("n, contact", [(0, True), (1, True), (1, False), (2, True), (3, False)])
def test_short_log_does_not_crash(tmp_path, n, contact):
    """Logs of 0 to 3 samples give the figures without an exception."""
    log = synthetic_log(500, contact=contact)
    log = {k: v[-n:] if n else v[:0] for k, v in log.items()}  # the last samples are in contact
    paths = plots.make_figures(log, tmp_path, kind="parabola", title=f"{n} samples")
    expected = BASE | {"profile.png"}
    if contact and n:
        expected |= {"alignment.png", "contact.png"}
    assert names(paths) == expected
    for p in paths:
        assert p.stat().st_size > 1000


def test_one_sample_log_with_sphere(tmp_path):
    """A 1-sample log also works for the sphere metric."""
    log = {k: v[250:251] for k, v in synthetic_log().items()}
    paths = plots.make_figures(log, tmp_path, kind="sphere")
    assert "sphere_metric.png" in names(paths)
    check_png(tmp_path / "sphere_metric.png")


def test_all_nan_log_does_not_crash():
    """A log whose signals are all NaN (e.g. an aborted run) still gives every figure."""
    log = {k: np.full_like(np.asarray(v, dtype=float), np.nan) for k, v in synthetic_log(20).items()}
    log["t"] = np.arange(20) * 1e-3
    log["in_contact"] = np.ones(20)
    both = [types.SimpleNamespace(a=A, b=B), types.SimpleNamespace(radius=0.5, center=[0, 0, 0])]
    figs = plots.build_figures(log, surface=both)
    assert set(figs) == {n[:-4] for n in BASE} | {"alignment", "contact", "profile", "sphere_metric"}
    for fig in figs.values():
        fig.canvas.draw()


def test_unknown_kind_raises(tmp_path):
    """An unknown kind is a ValueError, and nothing is written."""
    with pytest.raises(ValueError, match="kind"):
        plots.make_figures(synthetic_log(10), tmp_path / "out", kind="paraboloid")
    assert not (tmp_path / "out").exists()


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return np.asarray(line.get_ydata(), dtype=float)


def test_forces_are_plotted_as_tool_on_environment():
    """Force figures plot −f_C and −f_T (the tool's push), with f_des on the tool z panel."""
    log = synthetic_log()
    figs = plots.build_figures(log)
    label = "measured −f"
    tool_axes = figs["force_tool"].axes
    np.testing.assert_allclose(_line(tool_axes[2], label), -log["f_C"][:, 2])
    np.testing.assert_allclose(_line(tool_axes[2], "desired push f_des"), log["f_des"])
    pressing = log["in_contact"] & (log["mode"] == 1)
    assert np.all(_line(tool_axes[2], label)[pressing] > 9.0)
    task_axes = figs["force_task"].axes
    for i in range(3):
        np.testing.assert_allclose(_line(task_axes[i], label), -log["f_T"][:, i])
        np.testing.assert_allclose(_line(task_axes[i], "desired force"), log["f_des_T"][:, i])
    assert "tool on the environment" in figs["force_task"].get_suptitle()
    assert "task frame" in figs["force_task"].get_suptitle()


def test_desired_force_in_the_task_frame_for_a_task_hybrid():
    """A fixed push direction (task hybrid, −z): the desired force is −f_des on task z, none on x, y."""
    log = synthetic_log()
    log["f_des_T"] = log["f_des"][:, None] * np.array([0.0, 0.0, -1.0])
    task_axes = plots.build_figures(log)["force_task"].axes
    np.testing.assert_allclose(_line(task_axes[2], "desired force"), -log["f_des"])
    np.testing.assert_allclose(_line(task_axes[0], "desired force"), 0.0)


def test_no_desired_force_without_force_control():
    """f_des_T all NaN (a computed-torque run): neither force figure draws a desired force."""
    log = synthetic_log()
    log["f_des_T"] = np.full((len(log["t"]), 3), np.nan)
    figs = plots.build_figures(log)
    for name in ("force_task", "force_tool"):
        labels = {ln.get_label() for ax in figs[name].axes for ln in ax.get_lines()}
        assert not labels & {"desired force", "desired push f_des"}, name


def test_impact_line_and_contact_lost_shading():
    """The tool-frame force figure marks the first mode >= 1 sample and shades mode == 2."""
    log = synthetic_log()
    ax = plots.build_figures(log)["force_tool"].axes[2]
    t_sw = log["t"][np.flatnonzero(log["mode"] >= 1)[0]]
    vlines = [ln for ln in ax.get_lines() if ln.get_label().startswith("impact switch")]
    assert len(vlines) == 1 and np.allclose(vlines[0].get_xdata(), t_sw)
    assert any(p.get_label() == "contact lost (mode 2)" for p in ax.patches)
    quiet = synthetic_log(contact=False)
    ax = plots.build_figures(quiet)["force_tool"].axes[2]
    assert not [ln for ln in ax.get_lines() if ln.get_label().startswith("impact switch")]
    assert not ax.patches


def test_pose_error_wraps_angles():
    """Orientation errors are wrapped to (−π, π]; T near ±π gives a small error."""
    log = synthetic_log()
    ax_T = plots.build_figures(log)["pose_error"].axes[5]
    err = _line(ax_T, "error y_des − y")
    np.testing.assert_allclose(err, 10.0, atol=1e-6)  # in mrad
    w = wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.1, -0.1, np.nan]))
    np.testing.assert_allclose(w[:5], [np.pi, np.pi, np.pi, 0.1, -0.1])
    assert np.isnan(w[5])


def test_alignment_uses_inward_normal():
    """The alignment figure compares tool z with −surface_normal_T and gives the angle in degrees."""
    log = synthetic_log()
    fig = plots.build_figures(log)["alignment"]
    ax_x = fig.axes[0]
    (normal_label,) = [ln.get_label() for ln in ax_x.get_lines() if ln.get_label().startswith("inward")]
    np.testing.assert_allclose(_line(ax_x, normal_label), -log["surface_normal_T"][:, 0])
    angle = _line(fig.axes[3], "misalignment ∠(tool z, −n)")
    touching = log["in_contact"]
    assert np.all(np.isnan(angle[~touching]))
    assert np.all((angle[touching] > 0.0) & (angle[touching] < 5.0))


def test_long_log_is_decimated(tmp_path):
    """A 20 s log (20 000 samples) is plotted with <= 5000 points per line."""
    log = synthetic_log(20_000)
    paths = plots.make_figures(log, tmp_path, kind="parabola", surface=None, title="20 s")
    assert len(paths) == 8
    for fig in plots.build_figures(log, kind="parabola").values():
        for ax in fig.axes:
            for line in ax.get_lines():
                assert len(line.get_xdata()) <= MAX_POINTS


def test_no_global_matplotlib_state_changed(tmp_path):
    """make_figures leaves rcParams and the selected backend alone."""
    before_backend = matplotlib.rcParams["backend"]
    before = dict(matplotlib.rcParams)
    plots.make_figures(synthetic_log(50), tmp_path)
    assert matplotlib.rcParams["backend"] == before_backend
    assert dict(matplotlib.rcParams) == before


def test_npz_log_and_missing_keys(tmp_path):
    """An opened log.npz works; a figure whose keys are missing is skipped with a warning."""
    log = synthetic_log(100)
    np.savez(tmp_path / "log.npz", **log)
    with np.load(tmp_path / "log.npz") as npz:
        assert names(plots.make_figures(npz, tmp_path / "a")) == BASE | {"alignment.png", "contact.png"}
    partial = {k: v for k, v in log.items() if k != "tau"}
    with pytest.warns(UserWarning, match="tau"):
        got = names(plots.make_figures(partial, tmp_path / "b"))
    assert got == (BASE - {"torques.png"}) | {"alignment.png", "contact.png"}


def test_contact_figure_normal_force_angles_and_path_error():
    """contact.png: F·n, ∠(force axis, −n) and the task-plane path error, against values computed here."""
    log = synthetic_log(300, lost=False)
    z = log["tool_z_T"]  # proper rotations with this z (the synthetic R_TC only sets its third column)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    log["R_TC"] = np.stack((x, np.cross(z, x), z), axis=2)
    log["force_axis_T"] = z
    fig = plots.build_figures(log)["contact"]
    touching = log["in_contact"]
    normal_force = np.einsum("ni,ni->n", log["contact_force_T"], log["surface_normal_T"])
    np.testing.assert_allclose(_line(fig.axes[0], "normal force F·n")[touching], normal_force[touching], atol=1e-12)
    cos = np.einsum("ni,ni->n", log["tool_z_T"], -log["surface_normal_T"])
    (angle,) = [ln for ln in fig.axes[1].get_lines() if "∠(d, −n)" in ln.get_label()]
    assert angle.get_label() == "∠(z, −n) = ∠(d, −n)"  # d = tool z: one line, both names
    np.testing.assert_allclose(
        np.asarray(angle.get_ydata(), dtype=float)[touching],
        np.degrees(np.arccos(np.clip(cos, -1, 1)))[touching],
        atol=1e-9,
    )
    e_T = log["y_des"][:, :3] - log["p_TC"]  # the task-plane part: x and y of e_T, whatever its z
    for k, axis in enumerate("xy"):
        line = _line(fig.axes[2], f"path error along task {axis}")
        np.testing.assert_allclose(line[touching], 1e3 * e_T[touching, k], atol=1e-9)
        assert np.all(np.isnan(line[~touching]))


def test_drawing_in_processes_writes_the_same_files(tmp_path):
    """drawing_figures (processes forked where the platform forks) writes make_figures's files, byte for byte."""
    log = synthetic_log()
    serial = plots.make_figures(log, tmp_path / "serial", title="run", kind="parabola")
    with figure_processes.drawing_figures(log, tmp_path / "forked", processes=2, title="run", kind="parabola"):
        pass
    forked = sorted((tmp_path / "forked").iterdir())
    assert [p.name for p in forked] == sorted(p.name for p in serial)
    for path in forked:
        assert path.read_bytes() == (tmp_path / "serial" / path.name).read_bytes(), path.name


def test_a_failed_drawing_process_is_drawn_again_here(tmp_path, monkeypatch):
    """A figure whose process fails is drawn in the calling process, which raises its error."""

    def broken(*args, **kwargs):
        raise RuntimeError("no canvas")

    monkeypatch.setattr(plots, "fig_torques", broken)
    with pytest.raises(RuntimeError, match="no canvas"):
        with figure_processes.drawing_figures(synthetic_log(), tmp_path, processes=2, title="run"):
            pass


def test_processes_started_early_write_the_same_files(tmp_path):
    """FigureProcesses (started before the log exists) draw the files make_figures writes; unused ones close."""
    log = synthetic_log()
    serial = plots.make_figures(log, tmp_path / "serial", title="run", kind="sphere")
    workers = figure_processes.FigureProcesses(processes=2)
    with figure_processes.drawing_figures(log, tmp_path / "early", workers=workers, title="run", kind="sphere"):
        pass
    early = sorted((tmp_path / "early").iterdir())
    assert [p.name for p in early] == sorted(p.name for p in serial)
    assert all(p.read_bytes() == (tmp_path / "serial" / p.name).read_bytes() for p in early)
    unused = figure_processes.FigureProcesses(processes=2)
    unused.close()
    assert not unused


def test_a_failed_early_process_is_drawn_again_here(tmp_path, monkeypatch):
    """A figure whose early process fails is drawn in the calling process, which raises its error."""

    def broken(*args, **kwargs):
        raise RuntimeError("no canvas")

    monkeypatch.setattr(plots, "fig_pose_error", broken)
    workers = figure_processes.FigureProcesses(processes=2)
    with pytest.raises(RuntimeError, match="no canvas"):
        with figure_processes.drawing_figures(synthetic_log(), tmp_path, workers=workers, title="run"):
            pass
    assert (tmp_path / "pose.png").is_file()  # the other figures were written


def _processes_in_a_daemon(_):
    return bool(figure_processes.FigureProcesses(processes=2))


def test_no_drawing_processes_inside_a_daemonic_worker():
    """A pool's worker (daemonic: it may not have children) draws in itself."""
    import multiprocessing

    with multiprocessing.get_context("fork").Pool(1) as pool:
        assert pool.map(_processes_in_a_daemon, [0]) == [False]


def test_contact_figures_show_the_settled_window_at_its_own_scale():
    """With a settled window (t_sw + settle_time inside the run), contact.png has a second column over it:
    f_des − push there, and alignment.png a misalignment panel over it."""
    log = synthetic_log(4000, lost=False)  # contact (and the switch) at 0.8 s
    t_sw = log["t"][np.flatnonzero(log["mode"] >= 1)[0]]
    figures = plots.build_figures(log, settle_time=1.5)
    contact = figures["contact"]
    assert len(contact.axes) == 6
    (error,) = [ln for ln in contact.axes[1].get_lines() if ln.get_label().startswith("f_des − push")]
    t = np.asarray(error.get_xdata())
    assert t[0] >= t_sw + 1.5 and t[0] - (t_sw + 1.5) < 2e-3
    k = np.searchsorted(log["t"], t)
    np.testing.assert_allclose(error.get_ydata(), log["f_des"][k] - log["push_true"][k], atol=1e-12)
    assert len(figures["alignment"].axes) == 5
    assert len(plots.build_figures(log, settle_time=None)["contact"].axes) == 3
    assert len(plots.build_figures(log, settle_time=10.0)["contact"].axes) == 3  # the window is after the end


def test_the_settled_column_ends_where_the_contact_is_lost_for_good():
    """With a tool hybrid whose contact is lost for good (mode 2 from 3.2 s to the end, the ball off the
    surface), the settled column of contact.png and the settled panel of alignment.png end where that loss
    starts, as metrics.json's settled window does (settled_end_s); its title says so."""
    from drake_hfp.analysis.metrics import settled_end
    from drake_hfp.systems.controllers.tool_hybrid import ToolHybridConfig

    log = synthetic_log(4000, lost=False)  # contact (and the switch) at 0.8 s
    lost = log["t"] >= 3.2
    log["mode"][lost], log["in_contact"][lost] = 2.0, False
    controller = ToolHybridConfig()
    end = settled_end(log, controller)
    assert end == pytest.approx(3.2)
    figures = plots.build_figures(log, settle_time=1.5, controller=controller)
    (error,) = [ln for ln in figures["contact"].axes[1].get_lines() if ln.get_label().startswith("f_des − push")]
    assert np.max(error.get_xdata()) < end <= np.max(error.get_xdata()) + 2e-3
    assert "< 3.20 s" in figures["contact"].axes[1].get_title()
    (angle,) = figures["alignment"].axes[4].get_lines()
    assert np.max(angle.get_xdata()) < end
    open_end = plots.build_figures(synthetic_log(4000, lost=False), settle_time=1.5, controller=controller)
    (error,) = [ln for ln in open_end["contact"].axes[1].get_lines() if ln.get_label().startswith("f_des − push")]
    assert np.max(error.get_xdata()) > 3.9


def test_one_legend_per_panel_and_no_offset_notation():
    """No figure-level legend; a panel with labelled lines has its own legend unless an earlier panel has the
    same entries; no axis uses offset notation."""
    log = synthetic_log(4000)
    log["y"][:, 1] = 0.2 + 1e-5 * np.sin(np.arange(4000))  # a coordinate held within 10 µm: offset notation before
    for name, fig in plots.build_figures(log, settle_time=1.5).items():
        fig.canvas.draw()
        assert not fig.legends, name
        seen = set()
        for ax in fig.axes:
            labels = tuple(ax.get_legend_handles_labels()[1])
            assert (ax.get_legend() is not None) == (bool(labels) and labels not in seen), (name, labels)
            seen.add(labels)
            for axis in (ax.xaxis, ax.yaxis):
                assert axis.get_offset_text().get_text() == "", (name, ax.get_ylabel())


def test_clipped_torques_are_marked_on_the_joints_at_their_limit():
    """A ▼ at the start of every run of clipped samples, with the count in the label, on the joints whose torque
    was at its limit then; the others have none. The limits are drawn as ±τ_max lines."""
    log = synthetic_log(2000)
    clipped = np.zeros(2000)
    clipped[[100, 101, 102, 1500]] = 1.0  # two runs: 3 samples and 1 sample
    log["torque_clipped"] = clipped
    limits = np.full(6, 25.0)
    log["tau"][clipped > 0, 3] = -25.0  # joint 4 held at its limit
    fig = plots.build_figures(log, torque_limits=limits)["torques"]
    for i, ax in enumerate(fig.axes):
        marks = [ln for ln in ax.get_lines() if ln.get_label().startswith("at the limit")]
        if i != 3:
            assert not marks, i
            continue
        (marks,) = marks
        np.testing.assert_allclose(marks.get_xdata(), log["t"][[100, 1500]])
        assert marks.get_marker() == "v" and "4 samples" in marks.get_label()
    for ax in fig.axes:
        levels = sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines() if ln.get_linestyle() == "--")
        assert levels == [-25.0, 25.0]
    without = plots.build_figures(log)["torques"]  # no limits given: the joint at its largest |τ| when clipped
    marked = [
        i
        for i, ax in enumerate(without.axes)
        if any(ln.get_label().startswith("at the limit") for ln in ax.get_lines())
    ]
    assert marked == [3]


@pytest.mark.parametrize("joints", [6, 7])
def test_torques_have_one_panel_per_joint(joints):
    """The torque figure reads the joint count from tau's shape (a 7-joint arm: 7 panels, no more)."""
    log = synthetic_log(300)
    log["tau"] = np.sin(np.outer(log["t"], np.arange(1, joints + 1))) * 20.0
    fig = plots.build_figures(log, torque_limits=np.full(joints, 30.0), only={"torques"})["torques"]
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == [f"τ{i + 1} (N m)" for i in range(joints)]
    for i, ax in enumerate(visible):
        np.testing.assert_allclose(_line(ax, "commanded τ"), log["tau"][:, i])


@pytest.mark.parametrize("fmt,magic", [("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_vector_formats(tmp_path, fmt, magic):
    """fmt='svg'/'pdf' writes <name>.svg/.pdf files (no date in them: the same log, the same bytes)."""
    log = synthetic_log(300)
    paths = plots.make_figures(log, tmp_path / "a", fmt=fmt, only={"torques", "contact"})
    assert {p.name for p in paths} == {f"torques.{fmt}", f"contact.{fmt}"}
    assert all(p.read_bytes().startswith(magic) for p in paths)
    again = plots.make_figures(log, tmp_path / "b", fmt=fmt, only={"torques"})
    assert again[0].read_bytes() == (tmp_path / "a" / f"torques.{fmt}").read_bytes()


def test_dpi_sets_the_png_size(tmp_path):
    (path,) = plots.make_figures(synthetic_log(300), tmp_path, dpi=50, only={"torques"})
    assert matplotlib.image.imread(path).shape[:2] == (350, 600)  # 12 x 7 in at 50 dpi


@pytest.mark.parametrize("fmt,dpi", [("jpg", 100), ("png", 0), ("png", float("nan"))])
def test_bad_format_or_dpi_is_refused(tmp_path, fmt, dpi):
    with pytest.raises(ValueError, match="figure (format|dpi)"):
        plots.make_figures(synthetic_log(10), tmp_path, fmt=fmt, dpi=dpi)


def _pdf_page_sizes(data: bytes) -> list[tuple[float, float]]:
    return [
        (float(b[2]) - float(b[0]), float(b[3]) - float(b[1]))
        for b in (m.split() for m in re.findall(rb"/MediaBox\s*\[([^\]]*)\]", data))
    ]


def test_plot_size_writes_one_column_pdfs_without_type3_fonts(tmp_path, capsys):
    """drake-hfp plot DIR --format pdf --size 3.5x2.5: every PDF page is 252 x 180 pt (3.5 x 2.5 in) and embeds
    TrueType (Type 42) fonts, no Type 3 font; the screen default is wider."""
    from drake_hfp.cli import main

    np.savez(tmp_path / "log.npz", **synthetic_log(600))
    assert main(["plot", str(tmp_path), "--format", "pdf", "--size", "3.5x2.5"]) == 0
    pdfs = sorted(tmp_path.glob("*.pdf"))
    assert {p.stem for p in pdfs} == {
        "pose",
        "pose_error",
        "force_task",
        "force_tool",
        "torques",
        "alignment",
        "contact",
    }
    for path in pdfs:
        data = path.read_bytes()
        assert _pdf_page_sizes(data) == [(252.0, 180.0)], path.name
        assert not re.search(rb"/Subtype\s*/Type3", data), path.name
        assert re.search(rb"/Subtype\s*/(CIDFontType2|TrueType)", data), path.name
    (default,) = plots.make_figures(synthetic_log(100), tmp_path / "screen", fmt="pdf", only={"torques"})
    assert _pdf_page_sizes(default.read_bytes()) == [(864.0, 504.0)]  # 12 x 7 in
    assert not re.search(rb"/Subtype\s*/Type3", default.read_bytes())


@pytest.mark.parametrize("text", ["3.5", "3.5x", "ax2", "0.5x2", "3.5x2.5x1", "50x3"])
def test_bad_size_is_refused_naming_the_option(tmp_path, capsys, text):
    from drake_hfp.cli import main

    np.savez(tmp_path / "log.npz", **synthetic_log(50))
    assert main(["plot", str(tmp_path), "--size", text]) != 0
    assert "--size: figure size" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))
    with pytest.raises(ValueError, match="figure size"):
        plots.make_figures(synthetic_log(10), tmp_path / "out", size=(3.5, 0.2))


def test_figure_size_in_the_scenario_is_checked_and_used():
    from drake_hfp.scenario.schema import OutputsConfig

    OutputsConfig(figure_size=[3.5, 2.5]).validate()
    OutputsConfig().validate()  # empty: the figures' own sizes
    for bad in ([3.5], [3.5, 0.0], [3.5, float("nan")], [3.5, 2.5, 1.0]):
        with pytest.raises(ValueError, match="^figure_size: "):
            OutputsConfig(figure_size=bad).validate()


def test_paper_style_has_small_text_one_legend_above_and_the_size():
    """At a given size: 8 pt text, thin lines, no title, one figure legend with each entry once and no panel
    legend; two columns of panels under 6 in; rcParams are restored afterwards."""
    before = dict(matplotlib.rcParams)
    figures = plots.build_figures(synthetic_log(4000), size=(3.5, 2.5), settle_time=1.5)
    assert dict(matplotlib.rcParams) == before
    for name, fig in figures.items():
        fig.canvas.draw()
        assert tuple(fig.get_size_inches()) == (3.5, 2.5), name
        assert not fig.get_suptitle(), name
        assert len(fig.legends) == 1 and not any(ax.get_legend() for ax in fig.axes), name
        texts = [t.get_text() for t in fig.legends[0].get_texts()]
        assert len(texts) == len(set(texts)), name
        assert {t.get_fontsize() for t in fig.legends[0].get_texts()} == {8.0}, name
        for ax in fig.axes:
            assert ax.yaxis.label.get_fontsize() == 8.0
            assert all(line.get_linewidth() <= 0.8 for line in ax.get_lines()), name
    assert np.shape(plots.build_figures(synthetic_log(300), size=(3.5, 2.5))["pose"].axes) == (6,)
    pose = plots.build_figures(synthetic_log(300), size=(3.5, 2.5))["pose"]
    columns = {round(ax.get_subplotspec().colspan.start) for ax in pose.axes}
    assert columns == {0, 1}
    assert len(figures["contact"].axes) == 3 and len(figures["alignment"].axes) == 4  # one column: no settled panels
    wide = plots.build_figures(synthetic_log(4000), size=(7.0, 4.0), settle_time=1.5, only={"contact", "alignment"})
    assert len(wide["contact"].axes) == 6 and len(wide["alignment"].axes) == 5


def test_pose_error_greys_the_coordinates_the_selection_does_not_position_control():
    """A task hybrid: its selected force axes; a tool hybrid pressing along task z with the tool pointing down:
    z is force-controlled, the angles that tilt tool z (A, T; O is its roll) alignment-controlled."""
    from drake_hfp.systems.controllers.task_hybrid import TaskHybridConfig
    from drake_hfp.systems.controllers.tool_hybrid import ToolHybridConfig

    log = synthetic_log(400)
    log["y"][:, 3:] = 0.0  # O = A = T = 0: tool z = (0, 0, −1)
    log["y_des"][:, 3:] = 0.01
    log["force_axis_T"] = np.tile([0.0, 0.0, -1.0], (400, 1))
    data = FigureLog(log)
    assert not_position_controlled(TaskHybridConfig(selection=[1.0, 0.0, 1.0]), data) == {
        0: "force-controlled",
        2: "force-controlled",
    }
    free = not_position_controlled(ToolHybridConfig(), data)
    assert free == {2: "force-controlled", 4: "alignment-controlled", 5: "alignment-controlled"}
    assert not_position_controlled(None, data) == {}
    fig = plots.build_figures(log, controller=ToolHybridConfig())["pose_error"]
    for i, ax in enumerate(fig.axes):
        labels = {line.get_label() for line in ax.get_lines()}
        assert (free.get(i) in labels) == (i in free), i
    after = log["mode"] >= 1
    (grey,) = [ln for ln in fig.axes[2].get_lines() if ln.get_label() == "force-controlled"]
    np.testing.assert_allclose(np.asarray(grey.get_ydata())[after], 1.0)  # y_des − y = 1 mm, after the switch
    assert np.all(np.isnan(np.asarray(grey.get_ydata())[~after]))


def test_a_dense_signal_is_its_min_max_band_and_mean():
    """A fast oscillation over a long run: a band through each bin's min and max (the true extrema) and a mean
    line of at most BINS points, not a decimated line that fills the panel."""
    n = 40_000
    log = synthetic_log(n, lost=False)
    t = log["t"]
    wobble = np.where(log["in_contact"], np.sin(2 * np.pi * 97.0 * t), 0.0)
    log["f_C"][:, 2] = -(log["push"] + wobble)
    ax = plots.build_figures(log, only={"force_tool"})["force_tool"].axes[2]
    (band,) = [c for c in ax.collections if c.get_label() == "min–max per bin"]  # not the constant f_des
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "measured −f"]
    assert len(line.get_xdata()) <= BINS
    top = band.get_paths()[0].vertices[:, 1].max()
    np.testing.assert_allclose(top, (-log["f_C"][:, 2]).max(), atol=1e-9)
    quiet = plots.build_figures(synthetic_log(n, lost=False), only={"force_tool"})["force_tool"].axes[2]
    assert not quiet.collections or all(c.get_label() != "min–max per bin" for c in quiet.collections)


def test_the_impact_peak_does_not_flatten_the_steady_state():
    """A 100 N peak just after the switch over a 10 N push: the y limits are the steady state's, the peak a ▲
    at the top with its value in the legend; without a peak the limits are the data's."""
    log = synthetic_log(4000, lost=False)
    k = np.flatnonzero(log["mode"] >= 1)[0] + 20
    log["f_C"][k, 2] = -100.0
    ax = plots.build_figures(log, only={"force_tool"})["force_tool"].axes[2]
    lo, hi = ax.get_ylim()
    assert hi < 15.0 and lo > -2.0
    (mark,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("off scale")]
    assert mark.get_label() == "off scale: 100 N" and mark.get_marker() == "^"
    np.testing.assert_allclose(mark.get_xdata(), log["t"][k])
    plain = plots.build_figures(synthetic_log(4000, lost=False), only={"force_tool"})["force_tool"].axes[2]
    assert not [ln for ln in plain.get_lines() if ln.get_label().startswith("off scale")]
    assert plain.get_ylim()[1] < 12.0  # no legend headroom: the data's own limits
