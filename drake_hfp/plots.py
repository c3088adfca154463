"""Thesis-style figures of a run (Goradia, ch. 5), written as PNG, SVG or PDF files.

:func:`make_figures` takes a log with the keys of
:data:`drake_hfp.simulate.LOG_KEYS` (N samples, 1 kHz) and writes one file per
figure (:data:`FORMATS`; PNG at ``dpi``); :func:`build_figures` returns the same figures as
:class:`matplotlib.figure.Figure` objects without saving them (for tests and
notebooks).

Figures (file name: content):

* ``pose.png``: desired (dashed) and actual (solid) x, y, z (m) and O, A, T
  (rad) of the tool in the task frame T (thesis Fig. 5.1, 5.15, 5.25, 5.34).
* ``pose_error.png``: y_des − y in mm and mrad, angles wrapped to (−π, π] (Fig. 5.3, 5.17).
* ``force_task.png``: the force **the tool exerts on the environment**, −f_T,
  in T, with the desired force f_des along the controlled axis (dashed, from
  ``f_des_T``; hybrid controllers only) (Fig. 5.13, 5.21, 5.26, 5.35). The
  log's ``f_T``/``f_C`` are the force of the environment on the tool
  (docs/conventions.md); the thesis plots the opposite, so pressing down on a table
  shows −10 N along task z.
* ``force_tool.png``: the same in the tool frame C, −f_C, with the desired
  push f_des along the force axis (dashed; tool z unless ``force_axis`` is
  set) (Fig. 5.22, 5.27, 5.36); a vertical line marks the impact switch
  (first sample with mode ≥ 1) and shading the samples with mode == 2
  (contact lost).
* ``torques.png``: commanded joint torques; every stretch where a torque was
  clipped is a red band (at least 0.5 % of the run wide) with a ▼ at the top.
* ``alignment.png`` (only when the ball touches a surface): x, y, z of tool z
  (solid) against the *inward* surface normal −n (dashed; ``surface_normal_T``
  is the outward one), and the angle between them in degrees (Fig. 5.29, 5.38);
  a last panel shows the angle over the settled window alone.
* ``contact.png`` (the same): push and normal force against f_des, the angles
  of tool z, the force axis and the contact force, the task-plane path error;
  a second column shows f_des − push, the angles and the path error over the
  settled window (t ≥ t_sw + ``settle_time``, what metrics.json measures) at
  their own scale. Curves that coincide there are drawn once, with both names.
* ``profile.png`` (parabolic cylinder): the x–z path of the tool tip p_TC
  against the surface z = a x² + b x (dashed), in T (Fig. 5.28).
* ``sphere_metric.png`` (hollow sphere): m = |p − c|² of the contact point
  (the tool tip where there is no contact point) against r² (dashed)
  (Fig. 5.37; the thesis sphere has c = 0, r² = 0.25 m²).

Each panel has its own legend, placed above its curves (a panel with the same
entries as an earlier one has none), and no axis uses offset notation.

Only the object-oriented matplotlib API is used (``Figure`` with an Agg
canvas, never pyplot), so the module changes no global matplotlib state and
runs headless. Lines are decimated to at most :data:`MAX_POINTS` points.

Drawing a figure is mostly matplotlib's ticks and text (≈ 0.2 s each, the
lines little), and importing matplotlib takes ≈ 0.8 s (done at the first
figure, not at this module's import). The processes that draw a run's
figures beside its other work are :mod:`drake_hfp.figure_processes`'s.
"""

from __future__ import annotations

import math
import pathlib
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from drake_hfp.oat import wrap_angle

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "make_figures",
    "build_figures",
    "wrap_angle",
    "KINDS",
    "MAX_POINTS",
    "FIGURE_NAMES",
    "FORMATS",
    "DEFAULT_DPI",
    "save_figure",
    "check_format",
    "ignored_dpi_warning",
]

#: Accepted values of ``kind``: "auto" decides from ``surface``; "none" adds no surface figure.
KINDS = ("auto", "parabola", "sphere", "none")

#: At most this many points per plotted line (the log is decimated by a constant stride).
MAX_POINTS = 5000

#: Every figure name :func:`make_figures` may write (``<name>.png``), in order.
FIGURE_NAMES = (
    "pose",
    "pose_error",
    "force_task",
    "force_tool",
    "torques",
    "alignment",
    "contact",
    "profile",
    "sphere_metric",
)

#: The file formats :func:`make_figures` writes (matplotlib's Agg, SVG and PDF backends).
FORMATS = ("png", "svg", "pdf")

#: Resolution of the PNG figures, dots per inch (the vector formats scale freely).
DEFAULT_DPI = 100
_SAMPLE_PERIOD = 1e-3  # s, used only when the log has no "t"
_THESIS_PARABOLA = (6.0, -3.0)  # z = 6x² − 3x (§5.4)
_THESIS_SPHERE = (np.zeros(3), 0.5)  # centre, radius (§5.5)
_POSE_LABELS = ("x (m)", "y (m)", "z (m)", "O (rad)", "A (rad)", "T (rad)")
_AXES = ("x", "y", "z")
_DESIRED = dict(linestyle="--", color="tab:orange", linewidth=1.2)
_ACTUAL = dict(linestyle="-", color="tab:blue", linewidth=1.0)


# ---------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------


def make_figures(
    log: Mapping[str, np.ndarray],
    out_dir: pathlib.Path,
    *,
    kind: str = "auto",
    title: str = "",
    surface=None,
    only=None,
    fmt: str = "png",
    dpi: float = DEFAULT_DPI,
    settle_time: float | None = 2.0,
) -> list[pathlib.Path]:
    """Write the thesis-style figures of a run (PNG, SVG or PDF files); returns their paths.

    Args:
        log: signals keyed as :data:`drake_hfp.simulate.LOG_KEYS` (a dict or an
            opened ``log.npz``). A figure whose required keys are missing is
            skipped with a warning; NaNs (no contact) leave gaps; any N >= 0 works.
        out_dir: folder for the PNGs (created if needed; files are overwritten).
        kind: "auto" (surface figure chosen from ``surface``), "parabola"
            (adds ``profile.png``), "sphere" (adds ``sphere_metric.png``) or
            "none".
        title: names the run in every figure's title.
        surface: the surface description (or its metrics geometry, or a
            ``SurfaceHandle``, or a list of them). Parabola-like objects have
            ``a`` and ``b`` (and optionally ``pose`` [x, y, z, roll, pitch, yaw]
            or ``X_TS``); sphere-like ones ``radius`` and ``center``. Without
            one, an explicit kind uses the thesis surface (z = 6x² − 3x; r = 0.5 m
            at the origin).
        only: if given, the figure names to write (of :data:`FIGURE_NAMES`); the others are skipped.
        fmt: the file format, one of :data:`FORMATS` (``<name>.<fmt>``).
        dpi: the resolution of PNG files, dots per inch.
        settle_time: the contact figures' settled window starts this long after the impact switch,
            s (the scenario's ``outputs.metrics.settle_time``, over which metrics.json measures);
            None: no settled panels.

    Raises:
        ValueError: ``kind``, ``fmt`` or ``dpi`` is not valid.
    """
    check_format(fmt, dpi)
    figures = build_figures(log, kind=kind, title=title, surface=surface, only=only, settle_time=settle_time)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        path = out_dir / f"{name}.{fmt}"
        save_figure(fig, path, fmt, dpi)
        paths.append(path)
    return paths


def save_figure(fig: Figure, path: pathlib.Path, fmt: str, dpi: float) -> None:
    """Saves a figure as ``fmt`` (PNG at ``dpi``); SVG and PDF without a date and with fixed ids, so the same
    data give the same bytes."""
    import matplotlib

    with matplotlib.rc_context({"svg.hashsalt": "drake_hfp"}):  # restored on exit
        fig.savefig(path, format=fmt, dpi=dpi, metadata=_file_metadata(fmt))


def check_format(fmt: str, dpi: float) -> None:
    """Raises ValueError naming the allowed values for a figure format or resolution no figure can have."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(FORMATS)}; got {fmt!r}")
    if not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and 10 <= dpi <= 2400):
        raise ValueError(f"figure dpi must be a number in [10, 2400]; got {dpi!r}")


def ignored_dpi_warning(fmt: str, dpi: float, setting: str) -> str | None:
    """The warning for a resolution given with a vector format (SVG and PDF have none), else None.

    ``setting``: how the resolution was given (``--dpi``, ``outputs.figure_dpi``), for the message.
    """
    if fmt == "png":
        return None
    return f"{setting} = {dpi:g} is ignored: {fmt} figures are vector graphics (the resolution is for png)"


def _file_metadata(fmt: str) -> dict:
    """No creation date in SVG and PDF files, so the same log gives the same file."""
    return {"Date": None} if fmt == "svg" else {"CreationDate": None} if fmt == "pdf" else {}


def build_figures(
    log: Mapping[str, np.ndarray],
    *,
    kind: str = "auto",
    title: str = "",
    surface=None,
    only=None,
    settle_time: float | None = 2.0,
) -> dict[str, Figure]:
    """The figures :func:`make_figures` writes, by name (without the suffix), unsaved.

    Same arguments as :func:`make_figures`. Each figure has an Agg canvas.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    data = _Log(log)
    parabola, sphere = _surface_figures(kind, surface)
    builders = [
        ("pose", ("y", "y_des"), _fig_pose),
        ("pose_error", ("y", "y_des"), _fig_pose_error),
        ("force_task", ("f_T",), lambda d, t: _fig_force(d, t, "f_T", "task")),
        ("force_tool", ("f_C",), lambda d, t: _fig_force(d, t, "f_C", "tool")),
        ("torques", ("tau",), _fig_torques),
    ]
    if data.has("in_contact") and data.in_contact.any():
        builders.append(("alignment", ("tool_z_T", "surface_normal_T"), lambda d, t: _fig_alignment(d, t, settle_time)))
        builders.append(
            (
                "contact",
                ("push_true", "f_des", "contact_force_T", "surface_normal_T"),
                lambda d, t: _fig_contact(d, t, settle_time),
            )
        )
    if parabola is not None:
        builders.append(("profile", ("p_TC",), lambda d, t: _fig_profile(d, t, parabola)))
    if sphere is not None:
        builders.append(("sphere_metric", (), lambda d, t: _fig_sphere(d, t, sphere)))
    if only is not None:
        builders = [b for b in builders if b[0] in only]
    figures = {}
    for name, required, build in builders:
        missing = [k for k in required if not data.has(k)]
        if missing:
            warnings.warn(f"drake_hfp.plots: log has no {', '.join(missing)}; {name}.png skipped", stacklevel=3)
            continue
        fig = build(data, title)
        if fig is not None:
            figures[name] = fig
    return figures


# ---------------------------------------------------------------------------
# Log access
# ---------------------------------------------------------------------------


class _Log:
    """The log as float arrays of a common length N, plus a decimation index."""

    def __init__(self, log: Mapping[str, np.ndarray]):
        self._raw = log
        lengths = []
        for key in log.keys() if hasattr(log, "keys") else log:
            arr = np.asarray(log[key])
            if arr.ndim >= 1:
                lengths.append(arr.shape[0])
        if "t" in log:
            n = int(np.asarray(log["t"]).reshape(-1).shape[0])
        else:
            n = min(lengths) if lengths else 0
        self.n = n
        self.t = self.get("t", ()) if "t" in log else np.arange(n) * _SAMPLE_PERIOD
        step = max(1, math.ceil(n / MAX_POINTS))
        idx = np.arange(0, n, step)
        if n and idx[-1] != n - 1:
            idx = np.append(idx[:-1] if len(idx) >= MAX_POINTS else idx, n - 1)
        self.idx = idx
        self.ts = self.t[idx]  # decimated time
        self.marker = "." if n <= 3 else None  # a 1-sample line is otherwise invisible
        self.in_contact = (
            np.nan_to_num(self.get("in_contact", ()), nan=0.0) > 0.5
            if self.has("in_contact")
            else np.zeros(n, dtype=bool)
        )
        self.mode = np.nan_to_num(self.get("mode", ())) if self.has("mode") else np.zeros(n)

    def has(self, key: str) -> bool:
        return key in self._raw

    def joints(self) -> int:
        """The arm's number of joints: the columns of the logged joint angles (6 when there are none)."""
        q = self._raw.get("q")
        return int(np.shape(q)[1]) if q is not None and np.ndim(q) == 2 else 6

    def get(self, key: str, tail: tuple) -> np.ndarray:
        """Float array of shape (N, *tail), NaN-padded if shorter (missing key: all NaN)."""
        out = np.full((self.n, *tail), np.nan)
        if key not in self._raw:
            return out
        arr = np.asarray(self._raw[key], dtype=float)
        width = int(np.prod(tail)) if tail else 1
        arr = arr.reshape(-1, width) if arr.size else np.empty((0, width))
        m = min(self.n, arr.shape[0])
        out.reshape(self.n, width)[:m] = arr[:m]
        return out

    def dec(self, arr: np.ndarray) -> np.ndarray:
        """Decimated rows of a per-sample array."""
        return arr[self.idx]

    def impact_time(self):
        hits = np.flatnonzero(self.mode >= 1)
        return float(self.t[hits[0]]) if hits.size else None


# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------


def _new_figure(rows: int, cols: int, name: str, title: str, *, size=(12.0, 7.0), sharex=True, top_in=0.55, wspace=0.4):
    # Fixed margins instead of a layout engine: constrained layout costs about half of each savefig.
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # here: importing matplotlib takes ≈ 0.8 s
    from matplotlib.figure import Figure

    w, h = size
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    axes = fig.subplots(
        rows,
        cols,
        sharex=sharex,
        squeeze=False,
        gridspec_kw=dict(
            left=1.0 / w,
            right=1.0 - 0.3 / w,
            top=1.0 - top_in / h,
            bottom=0.75 / h,
            wspace=wspace if cols > 1 else 0.0,
            hspace=0.12 if sharex else 0.3,
        ),
    )
    title = title.replace("$", r"\$")  # no mathtext from a run name
    fig.suptitle(f"{title} — {name}" if title else name)
    return fig, axes


def _finish(fig: Figure, axes, ylabels, *, xlabel="time (s)"):
    """Labels, grids, plain tick labels (no offset notation) and one legend per panel."""
    flat = axes.ravel()
    for ax, label in zip(flat, ylabels):
        ax.set_ylabel(label)
    for ax in flat:
        ax.grid(True, alpha=0.3)
        _plain_ticks(ax)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    _panel_legends(flat)
    fig.align_ylabels()
    return fig


def _plain_ticks(ax) -> None:
    """Tick labels as plain numbers: no '+2e-1' offset (a linear axis's ScalarFormatter only)."""
    from matplotlib.ticker import ScalarFormatter

    for axis in (ax.xaxis, ax.yaxis):
        formatter = axis.get_major_formatter()
        if isinstance(formatter, ScalarFormatter):
            formatter.set_useOffset(False)


def _panel_legends(axes) -> None:
    """A legend in each panel that has labelled lines; panels with the same entries as an earlier one have none."""
    entries, seen = [], set()
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        if labels and tuple(labels) not in seen:
            seen.add(tuple(labels))
            entries.append((ax, (handles, labels)))
    for ax, (handles, labels) in entries:
        if ax.get_aspect() != "auto":  # an equal-aspect plot (the profile) keeps its limits
            ax.legend(handles, labels, loc="best", fontsize="small", framealpha=0.85)
            continue
        _headroom(ax, len(labels))
        ax.legend(handles, labels, loc="upper right", fontsize="small", framealpha=0.85)


def _headroom(ax, entries: int) -> None:
    """Raises the top of a linear y axis so that a legend of ``entries`` lines sits above every curve."""
    if ax.get_yscale() != "linear":
        return
    height_in = ax.get_position().height * ax.figure.get_figheight()
    share = min(0.6, (0.21 * entries + 0.2) / max(height_in, 1e-6))
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, lo + (hi - lo) / (1.0 - share))


def _min_span(ax, span: float) -> None:
    """Widens the y range to at least ``span`` about its middle (a flat line stays a flat line, not noise)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _events(ax, d: _Log, *, impact=True, lost=True):
    """Impact line (first mode >= 1) and shading of contact-lost samples (mode == 2)."""
    t_sw = d.impact_time() if impact else None
    if t_sw is not None:
        ax.axvline(t_sw, color="tab:red", linestyle=":", linewidth=1.0, label=f"impact switch (t = {t_sw:.3f} s)")
    if lost and d.n and (d.mode == 2).any():
        _shade(ax, d, d.mode == 2, "contact lost (mode 2)", "tab:gray")


def _shade(ax, d: _Log, mask: np.ndarray, label: str, color: str):
    # Shade each run of True samples from its first to its last sample time, plus one period.
    m = np.concatenate([[False], mask, [False]])
    starts = np.flatnonzero(~m[:-1] & m[1:])
    ends = np.flatnonzero(m[:-1] & ~m[1:]) - 1
    dt = float(np.median(np.diff(d.t))) if d.n > 1 else _SAMPLE_PERIOD
    if len(starts) > 200:  # chattering: shade its envelope on the decimated grid instead
        ax.fill_between(
            d.ts,
            0,
            1,
            where=d.dec(mask),
            transform=ax.get_xaxis_transform(),
            color=color,
            alpha=0.25,
            linewidth=0,
            label=label,
            step="post",
        )
        return
    for i, (s, e) in enumerate(zip(starts, ends)):
        ax.axvspan(d.t[s], d.t[e] + dt, color=color, alpha=0.25, linewidth=0, label=label if i == 0 else None)


def _plot(ax, d: _Log, y: np.ndarray, style: dict, label: str):
    ax.plot(d.ts, d.dec(y), marker=d.marker, label=label, **style)


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------


def _fig_pose(d: _Log, title: str):
    y, y_des = d.get("y", (6,)), d.get("y_des", (6,))
    fig, axes = _new_figure(2, 3, "tool pose in the task frame (desired dashed, actual solid)", title)
    for i, ax in enumerate(axes.ravel()):
        _plot(ax, d, y_des[:, i], _DESIRED, "desired")
        _plot(ax, d, y[:, i], _ACTUAL, "actual")
        _min_span(ax, 0.01)  # 1 cm, 0.01 rad: a held coordinate is a flat line (pose_error.png has the error)
    return _finish(fig, axes, _POSE_LABELS)


def _fig_pose_error(d: _Log, title: str):
    err = d.get("y_des", (6,)) - d.get("y", (6,))
    with np.errstate(invalid="ignore"):  # NaN rows (no data) stay NaN
        err[:, 3:] = wrap_angle(err[:, 3:])
    err *= 1e3  # mm and mrad: the errors are small
    fig, axes = _new_figure(2, 3, "pose error y_des − y in the task frame (angles wrapped to (−π, π])", title)
    for i, ax in enumerate(axes.ravel()):
        _plot(ax, d, err[:, i], _ACTUAL, "error y_des − y")
        ax.axhline(0.0, color="k", linewidth=0.5)
    labels = [f"error {lab.replace('(m)', '(mm)').replace('(rad)', '(mrad)')}" for lab in _POSE_LABELS]
    return _finish(fig, axes, labels)


def _desired_force(d: _Log, frame: str) -> np.ndarray | None:
    """(N, 3) desired force of the tool on the environment in ``frame``; None without force control.

    From ``f_des_T`` (f_des along the controlled axis, in T; NaN for
    controllers without force control), expressed in C with R_TCᵀ for the
    tool frame. Logs without ``f_des_T`` give f_des on tool z only.
    """
    if not d.has("f_des"):
        return None
    if d.has("f_des_T"):
        f_des_T = d.get("f_des_T", (3,))
        if not np.isfinite(f_des_T).any():
            return None
        return f_des_T if frame == "task" else np.einsum("nji,nj->ni", d.get("R_TC", (3, 3)), f_des_T)
    if frame == "task":
        return None
    desired = np.full((d.n, 3), np.nan)
    desired[:, 2] = d.get("f_des", ())
    return desired


def _fig_force(d: _Log, title: str, key: str, frame: str):
    """−f (the tool's force on the environment) per axis of ``frame``, with the desired force dashed."""
    f = -d.get(key, (3,))
    desired = _desired_force(d, frame)
    fig, axes = _new_figure(
        3, 1, f"force of the tool on the environment, {frame} frame (= −{key})", title, size=(10.0, 8.0)
    )
    for i, ax in enumerate(axes[:, 0]):
        if desired is not None and np.isfinite(desired[:, i]).any():
            _plot(ax, d, desired[:, i], _DESIRED, "desired push f_des" if frame == "tool" else "desired force")
        _plot(ax, d, f[:, i], _ACTUAL, "force of the tool on the environment")
        _events(ax, d)
    return _finish(fig, axes, [f"{frame} {a} force (N)" for a in _AXES])


def _fig_torques(d: _Log, title: str):
    joints = d.joints()
    tau = d.get("tau", (joints,))
    clipped = (np.nan_to_num(d.get("torque_clipped", ())) > 0.5) if d.has("torque_clipped") else None
    fig, axes = _new_figure(2, math.ceil(joints / 2), "commanded joint torques", title)
    for i, ax in enumerate(axes.ravel()):
        if i >= joints:  # an odd number of joints leaves one panel empty
            ax.set_visible(False)
            continue
        _plot(ax, d, tau[:, i], _ACTUAL, "commanded torque")
        if clipped is not None and clipped.any():
            _mark_clipped(ax, d, clipped)
    labels = [f"τ{i + 1} (N m)" for i in range(joints)]
    return _finish(fig, axes, labels + [""] * (axes.size - joints))


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) sample index of each run of True samples."""
    m = np.concatenate([[False], mask, [False]])
    return np.flatnonzero(~m[:-1] & m[1:]), np.flatnonzero(m[:-1] & ~m[1:]) - 1


def _mark_clipped(ax, d: _Log, clipped: np.ndarray) -> None:
    """Clipped torques, visible at any run length: a red band at least 0.5 % of the run wide and a ▼ at the top."""
    starts, ends = _runs(clipped)
    dt = float(np.median(np.diff(d.t))) if d.n > 1 else _SAMPLE_PERIOD
    span = float(d.t[-1] - d.t[0]) if d.n > 1 else dt
    label = f"a torque clipped ({int(clipped.sum())} samples, {clipped.sum() * dt * 1e3:.0f} ms)"
    if len(starts) > 200:  # chattering: its envelope on the decimated grid
        ax.fill_between(
            d.ts,
            0,
            1,
            where=d.dec(clipped),
            transform=ax.get_xaxis_transform(),
            color="tab:red",
            alpha=0.3,
            linewidth=0,
            step="post",
        )
    else:
        for s_, e_ in zip(starts, ends):
            width = max(d.t[e_] + dt - d.t[s_], 0.005 * span)
            ax.axvspan(d.t[s_], d.t[s_] + width, color="tab:red", alpha=0.3, linewidth=0)
    ax.plot(
        d.t[starts],
        np.ones(len(starts)),
        linestyle="none",
        marker="v",
        color="tab:red",
        markersize=7,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=label,
    )


def _settled(d: _Log, settle_time: float | None):
    """(start s, sample indices decimated to MAX_POINTS) of the settled window t >= t_sw + settle_time, or None."""
    t_sw = d.impact_time()
    if settle_time is None or t_sw is None:
        return None
    start = t_sw + settle_time
    index = np.flatnonzero(d.t >= start)
    if index.size < 2:
        return None
    return start, index[:: max(1, math.ceil(index.size / MAX_POINTS))]


def _plot_window(ax, d: _Log, index: np.ndarray, y: np.ndarray, style: dict, label: str):
    ax.plot(d.t[index], y[index], label=label, **style)


def _settled_title(ax, start: float, settle_time: float) -> None:
    ax.set_title(
        f"settled window, t ≥ {start:.2f} s (impact switch + settle_time {settle_time:g} s)", fontsize="medium"
    )


def _fig_alignment(d: _Log, title: str, settle_time: float | None = 2.0):
    from drake_hfp.metrics import angle_between_deg  # the metrics' own angle (imports pydrake: not at start-up)

    z = d.get("tool_z_T", (3,))
    inward = -d.get("surface_normal_T", (3,))
    angle = angle_between_deg(z, inward)
    settled = _settled(d, settle_time)
    rows = 5 if settled else 4
    fig, axes = _new_figure(
        rows,
        1,
        "tool z axis against the inward surface normal −n, task frame",
        title,
        size=(10.0, 11.0 if settled else 9.0),
        sharex=False,
        top_in=0.6,
    )
    for ax in axes[1:4, 0]:
        ax.sharex(axes[0, 0])
    for ax in axes[:3, 0]:
        ax.tick_params(labelbottom=False)
    for i, ax in enumerate(axes[:3, 0]):
        _plot(ax, d, inward[:, i], _DESIRED, "inward surface normal −n (n = surface_normal_T, outward)")
        _plot(ax, d, z[:, i], _ACTUAL, "tool z axis (approach vector a)")
    _plot(axes[3, 0], d, angle, dict(_ACTUAL, color="tab:green"), "misalignment ∠(tool z, −n)")
    for ax in axes[:4, 0]:
        _events(ax, d)
    labels = [f"{a} component (unitless)" for a in _AXES] + ["misalignment (deg)"]
    if settled:
        start, index = settled
        _plot_window(
            axes[4, 0],
            d,
            index,
            angle,
            dict(_ACTUAL, color="tab:green"),
            f"misalignment in the settled window, t ≥ {start:.2f} s (impact switch + settle_time {settle_time:g} s)",
        )
        labels.append("misalignment (deg)")
    return _finish(fig, axes, labels)


def _distinct_curves(curves: list[tuple[str, np.ndarray, dict]], sel: np.ndarray, tolerance: float):
    """The curves that differ from every earlier one (RMS over ``sel`` > tolerance); a coinciding curve's name
    joins the label of the one it coincides with (so three equal angles are one line, and the legend says so)."""
    kept: list[list] = []
    for label, y, style in curves:
        for other in kept:
            both = sel & np.isfinite(y) & np.isfinite(other[1])
            if not both.any() or np.sqrt(np.mean((y[both] - other[1][both]) ** 2)) <= tolerance:
                other[0] += f" = {label}"
                break
        else:
            kept.append([label, y, style])
    return kept


def _fig_contact(d: _Log, title: str, settle_time: float | None = 2.0):
    """Contact quality: push and normal force against f_des, the force axis and tilt angles, the task-plane path
    error; with a settled window, its errors at their own scale in a second column."""
    from drake_hfp.metrics import angle_between_deg, task_plane_path_error

    inward = -d.get("surface_normal_T", (3,))
    F = d.get("contact_force_T", (3,))
    axis = d.get("force_axis_T", (3,)) if d.has("force_axis_T") else d.get("tool_z_T", (3,))
    with np.errstate(invalid="ignore"):
        normal_force = -np.sum(F * inward, axis=1)
    f_des, push = d.get("f_des", ()), d.get("push_true", ())
    touching = d.in_contact
    force_curves = [
        ("push along the force axis (ground truth)", push, _ACTUAL),
        ("normal force F·n", normal_force, dict(_ACTUAL, color="tab:purple", linestyle="-.")),
    ]
    angles = (
        [
            (
                "misalignment ∠(tool z, −n)",
                angle_between_deg(d.get("tool_z_T", (3,)), inward),
                dict(_ACTUAL, color="tab:green"),
            )
        ]
        if d.has("tool_z_T")
        else []
    )
    angles += [
        ("∠(force axis, −n)", angle_between_deg(axis, inward), dict(_ACTUAL, color="tab:olive", linestyle="--")),
        (
            "∠(contact force, force axis)",
            angle_between_deg(-F, axis),
            dict(_ACTUAL, color="tab:brown", linestyle=(0, (4, 1, 1, 1))),
        ),
    ]
    angle_curves = angles
    forces, angles = _distinct_curves(force_curves, touching, 0.01), _distinct_curves(angle_curves, touching, 0.05)
    path = None
    if all(d.has(k) for k in ("y_des", "p_TC")):
        pose = {"y_des": d.get("y_des", (6,)), "p_TC": d.get("p_TC", (3,))}
        path = 1e3 * np.where(touching[:, None], task_plane_path_error(pose, np.array([0.0, 0.0, 1.0])), np.nan)
    settled = _settled(d, settle_time)
    cols = 2 if settled else 1
    fig, axes = _new_figure(
        3,
        cols,
        "contact: force, angles to the inward normal −n, the path error in the task plane",
        title,
        size=(15.0, 9.0) if settled else (10.0, 9.0),
        sharex="col",
        top_in=0.8,
        wspace=0.22,
    )
    ax = axes[0, 0]
    _plot(ax, d, f_des, _DESIRED, "desired push f_des")
    for label, y, style in forces:
        _plot(ax, d, y, style, label)
    for label, y, style in angles:
        _plot(axes[1, 0], d, y, style, label)
    if path is not None:
        _plot(axes[2, 0], d, path[:, 0], dict(_ACTUAL, color="tab:blue"), "path error along task x")
        _plot(axes[2, 0], d, path[:, 1], dict(_ACTUAL, color="tab:cyan", linestyle="--"), "path error along task y")
    for ax in axes[:, 0]:
        _events(ax, d)
    labels = ["force (N)", "angle (deg)", "task-plane path error\nwhile in contact (mm)"]
    if settled:
        start, index = settled
        window = d.t >= start  # the curves that coincide there are drawn once
        forces, angles = _distinct_curves(force_curves, window, 0.001), _distinct_curves(angle_curves, window, 0.05)
        axes[0, 0].set_title("whole run", fontsize="medium")
        _settled_title(axes[0, 1], start, settle_time)
        for label, y, style in forces:
            _plot_window(axes[0, 1], d, index, f_des - y, style, f"f_des − {label.split(' (')[0]}")
        axes[0, 1].axhline(0.0, color="k", linewidth=0.5)
        for label, y, style in angles:
            _plot_window(axes[1, 1], d, index, y, style, label)
        if path is not None:
            _plot_window(axes[2, 1], d, index, path[:, 0], dict(_ACTUAL, color="tab:blue"), "path error along task x")
            _plot_window(
                axes[2, 1],
                d,
                index,
                path[:, 1],
                dict(_ACTUAL, color="tab:cyan", linestyle="--"),
                "path error along task y",
            )
        _finish(fig, axes, [])
        for row, text in enumerate(labels):
            axes[row, 0].set_ylabel(text)
        for row, text in enumerate(["force error (N)", "angle (deg)", "path error (mm)"]):
            axes[row, 1].set_ylabel(text)
        return fig
    return _finish(fig, axes, labels)


def _fig_profile(d: _Log, title: str, parabola):
    a, b, R, p = parabola
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    fig, axes = _new_figure(
        1,
        1,
        f"x–z profile in the task frame: tool tip against z = {a:g} x² {'−' if b < 0 else '+'} {abs(b):g} x",
        title,
        size=(9.0, 7.0),
        sharex=False,
    )
    ax = axes[0, 0]
    xs = ((tip - p) @ R)[:, 0]  # the path's abscissa along the surface's own x axis
    xs = xs[np.isfinite(xs)]
    lo, hi = (float(xs.min()), float(xs.max())) if xs.size else (-0.05, 0.55)
    pad = max(0.05, 0.1 * (hi - lo))
    x_S = np.linspace(lo - pad, hi + pad, 400)
    curve_S = np.stack([x_S, np.zeros_like(x_S), a * x_S**2 + b * x_S], axis=1)
    curve_T = curve_S @ R.T + p
    ax.plot(curve_T[:, 0], curve_T[:, 2], **dict(_DESIRED, color="k"), label="surface z = a x² + b x")
    if np.isfinite(cp).any():
        ax.plot(
            d.dec(cp[:, 0]),
            d.dec(cp[:, 2]),
            color="tab:green",
            linewidth=0.8,
            linestyle=":",
            marker=d.marker,
            label="contact point",
        )
    ax.plot(d.dec(tip[:, 0]), d.dec(tip[:, 2]), marker=d.marker, **_ACTUAL, label="tool tip p_TC (ball centre)")
    ax.set_aspect("equal", adjustable="datalim")
    return _finish(fig, axes, ["task z (m)"], xlabel="task x (m)")


def _fig_sphere(d: _Log, title: str, sphere):
    c, r = sphere
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    at_origin = np.allclose(c, 0.0)
    expr = "x² + y² + z²" if at_origin else "|p − c|²"
    fig, axes = _new_figure(
        1, 1, f"sphere metric m = {expr} against r² = {r * r:g} m²", title, size=(10.0, 5.0), sharex=False
    )
    ax = axes[0, 0]
    has_cp = np.isfinite(cp).all(axis=1)
    m_tip = np.sum((tip - c) ** 2, axis=1)
    ax.axhline(r * r, **dict(_DESIRED, color="k"), label=f"r² = {r * r:g} m² (surface)")
    if has_cp.any():
        m = np.where(has_cp, np.sum((np.where(has_cp[:, None], cp, 0.0) - c) ** 2, axis=1), m_tip)
        _plot(ax, d, m, _ACTUAL, "m of the contact point (tool tip where there is none)")
        _plot(ax, d, m_tip, dict(color="tab:purple", linestyle=":", linewidth=0.8), "m of the tool tip p_TC")
    else:
        _plot(ax, d, m_tip, _ACTUAL, "m of the tool tip p_TC (no contact point)")
    _events(ax, d)
    return _finish(fig, axes, ["m (m²)"])


# ---------------------------------------------------------------------------
# Surfaces
# ---------------------------------------------------------------------------


def _candidates(surface):
    if surface is None:
        return []
    items = list(surface) if isinstance(surface, (list, tuple)) else [surface]
    out = []
    for s in items:
        out.append(s)
        inner = getattr(s, "surface", None)  # a SurfaceHandle
        if inner is not None:
            out.append(inner)
        geometry = getattr(s, "geometry", None)
        if geometry is not None:
            out.append(geometry)
    return out


def _is_parabola(s) -> bool:
    return hasattr(s, "a") and hasattr(s, "b")


def _is_sphere(s) -> bool:
    return hasattr(s, "radius") and hasattr(s, "center")


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Drake's RollPitchYaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _parabola_params(s):
    """(a, b, R_TS, p_TS) of a parabola-like object (thesis values for None)."""
    if s is None:
        return (*_THESIS_PARABOLA, np.eye(3), np.zeros(3))
    R, p = np.eye(3), np.zeros(3)
    X = getattr(s, "X_TS", None)
    if X is not None:
        R, p = np.asarray(X.rotation().matrix(), dtype=float), np.asarray(X.translation(), dtype=float)
    elif getattr(s, "pose", None) is not None:
        pose = np.asarray(s.pose, dtype=float).reshape(-1)
        if pose.size == 6:
            R, p = _rpy_matrix(*pose[3:6]), pose[:3]
    return float(s.a), float(s.b), R, p


def _surface_figures(kind: str, surface):
    """(parabola params or None, (centre, radius) or None) for the surface figures."""
    cands = _candidates(surface)
    par = next((s for s in cands if _is_parabola(s)), None)
    sph = next((s for s in cands if _is_sphere(s)), None)
    want_par = kind == "parabola" or (kind == "auto" and par is not None)
    want_sph = kind == "sphere" or (kind == "auto" and sph is not None)
    parabola = _parabola_params(par) if want_par else None
    sphere = None
    if want_sph:
        sphere = (
            (np.asarray(sph.center, dtype=float).reshape(3), float(sph.radius)) if sph is not None else _THESIS_SPHERE
        )
    return parabola, sphere
