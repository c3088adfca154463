"""Thesis-style figures of a run (Goradia, ch. 5), written as PNG, SVG or PDF files.

:func:`make_figures` takes a log with the keys of
:data:`drake_hfp.run.simulate.LOG_KEYS` (N samples, 1 kHz) and writes one file per
figure (:data:`FORMATS`; PNG at ``dpi``); :func:`build_figures` returns the same figures as
:class:`matplotlib.figure.Figure` objects without saving them (for tests and
notebooks).

Figures (file name: content):

* ``pose.png``: desired (dashed) and actual (solid) x, y, z (m) and O, A, T
  (rad) of the tool in the task frame T (thesis Fig. 5.1, 5.15, 5.25, 5.34).
* ``pose_error.png``: y_des − y in mm and mrad, angles wrapped to (−π, π] (Fig. 5.3, 5.17);
  the coordinates the controller's selection does not control by position after the impact
  switch (:func:`not_position_controlled`) are drawn grey on a grey panel, labelled
  "force-controlled" or "alignment-controlled".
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
* ``torques.png``: commanded joint torques, one panel per column of ``tau`` (any number of
  joints), the limits ±τ_max dashed (``torque_limits``); every stretch where a joint's torque was
  clipped at its limit is a red band (at least 0.5 % of the run wide) with a ▼ at the top, on
  that joint only.
* ``alignment.png`` (only when the ball touches a surface): x, y, z of tool z
  (solid) against the *inward* surface normal −n (dashed; ``surface_normal_T``
  is the outward one), and the angle between them in degrees (Fig. 5.29, 5.38);
  a last panel shows the angle over the settled window alone.
* ``contact.png`` (the same): push and normal force against f_des, the angles
  ∠(z, −n), ∠(d, −n), ∠(F, d) of tool z, the force axis d and the contact force F, the
  task-plane path error; a second column shows f_des − push, the angles and the path error over
  the settled window (t ≥ t_sw + ``settle_time``, what metrics.json measures) at their own
  scale. Curves that coincide there are drawn once, with both names.
* ``profile.png`` (parabolic cylinder): the x–z path of the tool tip p_TC and of the contact
  point (on top) against the surface z = a x² + b x (a wide grey band), in T (Fig. 5.28).
* ``sphere_metric.png`` (hollow sphere): m = |p − c|² of the contact point
  (the tool tip where there is no contact point) against r² (dashed)
  (Fig. 5.37; the thesis sphere has c = 0, r² = 0.25 m²).

Limits and legends: y limits follow the data (no padding for a legend). In the whole-run
panels of forces, angles and pose errors they come from the samples outside the first second
after the impact switch when the impact's peak would flatten them (:func:`_steady_ylim`); the
cut peak is a ▲ or ▼ at the panel's edge, its value in the legend. A signal too dense for a
line is its min–max band over :data:`_BINS` bins with its mean. Each panel has its own legend
where it covers the fewest points (a panel with the same entries as an earlier one has none);
no axis uses offset notation.

Sizes and styles: without ``size`` each figure has its own screen size (10 pt text, a title).
With ``size`` (inches) every figure has that size in the paper style (:data:`PAPER_RC`: 8 pt
text, thin lines, no title, constrained layout, one legend above the panels, two columns of
panels under 6 in wide, no settled-window panels under :data:`NARROW_IN`). PDF and PS files embed TrueType (Type 42) fonts, never Type 3
(:data:`COMMON_RC`).

Only the object-oriented matplotlib API is used (``Figure`` with an Agg
canvas, never pyplot), so the module changes no global matplotlib state and
runs headless. Lines are decimated to at most :data:`MAX_POINTS` points.

Drawing a figure is mostly matplotlib's ticks and text (≈ 0.2 s each, the
lines little), and importing matplotlib takes ≈ 0.8 s (done at the first
figure, not at this module's import). The processes that draw a run's
figures beside its other work are :mod:`drake_hfp.analysis.figure_processes`'s.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from drake_hfp.common.figure_files import DEFAULT_DPI, check_format, check_size
from drake_hfp.math.oat import wrap_angle

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "make_figures",
    "build_figures",
    "KINDS",
    "MAX_POINTS",
    "FIGURE_NAMES",
    "save_figure",
    "COMMON_RC",
    "PAPER_RC",
    "NARROW_IN",
    "not_position_controlled",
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


_SAMPLE_PERIOD = 1e-3  # s, used only when the log has no "t"
_THESIS_PARABOLA = (6.0, -3.0)  # z = 6x² − 3x (§5.4)
_THESIS_SPHERE = (np.zeros(3), 0.5)  # centre, radius (§5.5)
_POSE_LABELS = ("x (m)", "y (m)", "z (m)", "O (rad)", "A (rad)", "T (rad)")
_AXES = ("x", "y", "z")
_DESIRED = dict(linestyle="--", color="tab:orange")
_ACTUAL = dict(linestyle="-", color="tab:blue")

#: rcParams of every figure: TrueType (Type 42) fonts in PDF and PS files (journals refuse Type 3), fixed SVG ids.
COMMON_RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "svg.hashsalt": "drake_hfp", "axes.formatter.useoffset": False}

#: The figures' own sizes (no ``size``): matplotlib's 10 pt text.
SCREEN_RC = {"lines.linewidth": 1.0, "legend.fontsize": "small"}

#: The paper style of figures drawn at a given ``size``: 8 pt text (9 pt titles), thin lines, compact legends.
PAPER_RC = {
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "figure.titlesize": 9.0,
    "lines.linewidth": 0.7,
    "lines.markersize": 3.0,
    "axes.linewidth": 0.5,
    "grid.linewidth": 0.4,
    "xtick.major.width": 0.5,
    "ytick.major.width": 0.5,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "xtick.major.pad": 2.0,
    "ytick.major.pad": 2.0,
    "axes.labelpad": 2.0,
    "legend.handlelength": 1.5,
    "legend.borderpad": 0.3,
    "legend.labelspacing": 0.2,
    "legend.handletextpad": 0.4,
    "legend.borderaxespad": 0.3,
}

#: Paper figures narrower than this (inches, e.g. one 3.5 in column) leave out the settled-window column of
#: contact.png and the last panel of alignment.png; their whole-run panels have steady-state limits anyway.
NARROW_IN = 5.0


#: A signal denser than this many bins (more local extrema than half of them) is drawn as its mean per bin
#: with a min–max band instead of a line that would fill the panel.
_BINS = 800
_TRANSIENT = 1.0  # s after the impact switch left out of the steady-state y limits (at most; settle_time if shorter)
_SHARE = 0.25  # a pose coordinate with more than this share along the force axis is not position-controlled
_OFF_SCALE = 3.0  # the whole range must exceed the steady range this many times to be cut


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
    size: tuple[float, float] | None = None,
    torque_limits=None,
    controller=None,
) -> list[pathlib.Path]:
    """Write the thesis-style figures of a run (PNG, SVG or PDF files); returns their paths.

    Args:
        log: signals keyed as :data:`drake_hfp.run.simulate.LOG_KEYS` (a dict or an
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
        size: (width, height) of every figure, inches: the paper style (8 pt text, thin lines, no
            title; :data:`PAPER_RC`). None: each figure's own screen size and style.
        torque_limits: the joints' torque limits, N m (one per column of ``tau``): drawn as lines in
            torques.png. None: no lines; a clipped joint is then found as the one at its largest |τ|.
        controller: the run's controller config (``scenario.controller``): pose_error.png greys the
            coordinates its selection does not control by position after the impact switch. None:
            every coordinate is drawn as position-controlled.

    Raises:
        ValueError: ``kind``, ``fmt``, ``dpi`` or ``size`` is not valid.
    """
    check_format(fmt, dpi)
    size = check_size(size)
    out_dir = pathlib.Path(out_dir)
    paths = []
    with _style(size):
        figures = build_figures(
            log,
            kind=kind,
            title=title,
            surface=surface,
            only=only,
            settle_time=settle_time,
            size=size,
            torque_limits=torque_limits,
            controller=controller,
        )
        out_dir.mkdir(parents=True, exist_ok=True)
        for name, fig in figures.items():
            path = out_dir / f"{name}.{fmt}"
            save_figure(fig, path, fmt, dpi)
            paths.append(path)
    return paths


def save_figure(fig: Figure, path: pathlib.Path, fmt: str, dpi: float) -> None:
    """Saves a figure as ``fmt`` (PNG at ``dpi``); SVG and PDF without a date and with fixed ids, so the same
    data give the same bytes, and PDF and PS with TrueType (Type 42) fonts, never Type 3."""
    import matplotlib

    with matplotlib.rc_context(COMMON_RC):  # restored on exit
        fig.savefig(path, format=fmt, dpi=dpi, metadata=_file_metadata(fmt))


def _file_metadata(fmt: str) -> dict:
    """No creation date in SVG and PDF files, so the same log gives the same file."""
    return {"Date": None} if fmt == "svg" else {"CreationDate": None} if fmt == "pdf" else {}


def _style(size):
    """The rcParams the figures are drawn in (restored on exit): :data:`PAPER_RC` with a size, else the screen's."""
    import matplotlib

    return matplotlib.rc_context({**COMMON_RC, **(PAPER_RC if size is not None else SCREEN_RC)})


@dataclasses.dataclass(frozen=True)
class _Options:
    """What every figure builder may need besides the log and the title."""

    size: tuple[float, float] | None = None
    settle_time: float | None = 2.0
    torque_limits: np.ndarray | None = None
    controller: object = None

    @property
    def paper(self) -> bool:
        return self.size is not None

    @property
    def narrow(self) -> bool:
        """A paper figure under :data:`NARROW_IN` wide: no room for the settled-window column or panel."""
        return self.paper and self.size[0] < NARROW_IN


def build_figures(
    log: Mapping[str, np.ndarray],
    *,
    kind: str = "auto",
    title: str = "",
    surface=None,
    only=None,
    settle_time: float | None = 2.0,
    size: tuple[float, float] | None = None,
    torque_limits=None,
    controller=None,
) -> dict[str, Figure]:
    """The figures :func:`make_figures` writes, by name (without the suffix), unsaved.

    Same arguments as :func:`make_figures`. Each figure has an Agg canvas.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
    size = check_size(size)
    data = _Log(log)
    limits = None if torque_limits is None else np.asarray(torque_limits, dtype=float).reshape(-1)
    opts = _Options(size=size, settle_time=settle_time, torque_limits=limits, controller=controller)
    parabola, sphere = _surface_figures(kind, surface)
    builders = [
        ("pose", ("y", "y_des"), _fig_pose),
        ("pose_error", ("y", "y_des"), _fig_pose_error),
        ("force_task", ("f_T",), lambda d, t, o: _fig_force(d, t, o, "f_T", "task")),
        ("force_tool", ("f_C",), lambda d, t, o: _fig_force(d, t, o, "f_C", "tool")),
        ("torques", ("tau",), _fig_torques),
    ]
    if data.has("in_contact") and data.in_contact.any():
        builders.append(("alignment", ("tool_z_T", "surface_normal_T"), _fig_alignment))
        builders.append(("contact", ("push_true", "f_des", "contact_force_T", "surface_normal_T"), _fig_contact))
    if parabola is not None:
        builders.append(("profile", ("p_TC",), lambda d, t, o: _fig_profile(d, t, o, parabola)))
    if sphere is not None:
        builders.append(("sphere_metric", (), lambda d, t, o: _fig_sphere(d, t, o, sphere)))
    if only is not None:
        builders = [b for b in builders if b[0] in only]
    figures = {}
    with _style(size):
        for name, required, build in builders:
            missing = [k for k in required if not data.has(k)]
            if missing:
                warnings.warn(
                    f"drake_hfp.analysis.plots: log has no {', '.join(missing)}; {name}.png skipped", stacklevel=3
                )
                continue
            fig = build(data, title, opts)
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

    def width(self, key: str) -> int:
        """Columns of a per-sample array (the joints of ``tau``: never assumed to be 6)."""
        shape = np.shape(self._raw[key])
        return int(np.prod(shape[1:])) if len(shape) > 1 else 1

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


def _grid_shape(n: int, opts: _Options, cols: int = 3) -> tuple[int, int]:
    """(rows, cols) for ``n`` panels: ``cols`` columns, fewer in a narrow paper figure (2 under 6 in, 1 under 2.5)."""
    if opts.paper:
        width = opts.size[0]
        cols = min(cols, 1 if width < 2.5 else 2 if width < 6.0 else cols)
    cols = max(1, min(cols, n))
    return math.ceil(n / cols), cols


def _new_figure(
    rows: int,
    cols: int,
    name: str,
    title: str,
    opts: _Options,
    *,
    size=(12.0, 7.0),
    sharex=True,
    top_em=4.0,
    wspace=0.4,
    panels: int | None = None,
    hspace: float | None = None,
):
    """A figure of ``rows`` × ``cols`` panels at ``opts.size`` (else ``size``); the first ``panels`` are used,
    the others hidden (the lowest visible panel of a column gets the x ticks).

    At its own size: fixed margins in units of the font size (constrained layout costs about half of each
    savefig) and a title. At a given size (the paper style): constrained layout, which fits the tick labels of
    a small figure, and no title (a caption names the figure).
    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # here: importing matplotlib takes ≈ 0.8 s
    from matplotlib.figure import Figure

    w, h = opts.size if opts.paper else size
    if opts.paper:  # a small figure: the layout engine fits the labels and the legend above the panels
        fig = Figure(figsize=(w, h), layout="constrained")
        fig.get_layout_engine().set(w_pad=0.02, h_pad=0.02, hspace=0.02, wspace=0.02)
        FigureCanvasAgg(fig)
        axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    else:
        em = float(matplotlib.rcParams["font.size"]) / 72.0  # inches
        fig = Figure(figsize=(w, h))
        FigureCanvasAgg(fig)
        axes = fig.subplots(
            rows,
            cols,
            sharex=sharex,
            squeeze=False,
            gridspec_kw=dict(
                left=7.2 * em / w,
                right=1.0 - 2.2 * em / w,
                top=1.0 - top_em * em / h,
                bottom=5.4 * em / h,
                wspace=wspace if cols > 1 else 0.0,
                hspace=hspace if hspace is not None else 0.12 if sharex else 0.3,
            ),
        )
    if panels is not None:
        for ax in axes.ravel()[panels:]:
            ax.set_visible(False)
        for c in range(cols):
            column = [ax for ax in axes[:, c] if ax.get_visible()]
            if column:
                column[-1].tick_params(labelbottom=True)
    if not opts.paper:
        title = title.replace("$", r"\$")  # no mathtext from a run name
        fig.suptitle(f"{title} — {name}" if title else name)
    return fig, axes


def _bottom_panels(axes):
    """The lowest visible panel of each column."""
    out = []
    for c in range(axes.shape[1]):
        column = [ax for ax in axes[:, c] if ax.get_visible()]
        if column:
            out.append(column[-1])
    return out


def _finish(fig: Figure, axes, ylabels, *, xlabel="time (s)", panels=None):
    """Labels, grids, plain tick labels (no offset notation) and one legend per panel.

    ``panels``: the panels in the order of ``ylabels`` (default: ``axes`` row by row).
    """
    flat = list(axes.ravel()) if panels is None else list(panels)
    paper = fig.get_layout_engine() is not None
    for ax, label in zip(flat, ylabels):
        ax.set_ylabel(_fitted_label(fig, axes.shape[0], label) if paper else label)
    for ax in flat:
        ax.grid(True, alpha=0.3)
        _plain_ticks(ax)
    for ax in _bottom_panels(axes):
        ax.set_xlabel(xlabel)
    visible = [ax for ax in axes.ravel() if ax.get_visible()]
    if fig.get_layout_engine() is not None:  # the paper style: one legend above the panels
        _figure_legend(fig, visible)
    else:
        _panel_legends(visible)
    fig.align_ylabels()
    return fig


def _fitted_label(fig: Figure, rows: int, label: str) -> str:
    """A y label broken into lines no longer than a panel is high (a small figure's labels would run into
    the next panel's)."""
    import textwrap

    import matplotlib
    from matplotlib.font_manager import FontProperties

    size = FontProperties(size=matplotlib.rcParams["axes.labelsize"]).get_size_in_points()
    chars = max(6, int(72.0 * fig.get_figheight() * 0.8 / rows / (0.6 * size)))
    lines = label.split("\n")
    return "\n".join(textwrap.fill(line, chars, break_long_words=False, break_on_hyphens=False) for line in lines)


def _figure_legend(fig: Figure, axes) -> None:
    """One legend above the panels (outside them: it covers no curve) with each entry once, in as many
    columns as fit the figure's width."""
    entries = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    if not entries:
        return
    import textwrap

    import matplotlib
    from matplotlib.font_manager import FontProperties

    renderer = fig.canvas.get_renderer()
    size = FontProperties(size=matplotlib.rcParams["legend.fontsize"]).get_size_in_points()
    for ncols in range(min(len(entries), 4), 0, -1):  # long labels wrap onto a second line to fit two columns
        chars = max(12, int(72.0 * fig.get_figwidth() / ncols / (0.55 * size)) - 5)
        labels = [textwrap.fill(label, chars, break_long_words=False) for label in entries]
        legend = fig.legend(list(entries.values()), labels, loc="outside upper center", ncols=ncols, frameon=False)
        if ncols == 1 or legend.get_window_extent(renderer).width <= 0.98 * fig.bbox.width:
            return
        legend.remove()


def _plain_ticks(ax) -> None:
    """Tick labels as plain numbers: no '+2e-1' offset (a linear axis's ScalarFormatter only)."""
    from matplotlib.ticker import ScalarFormatter

    for axis in (ax.xaxis, ax.yaxis):
        formatter = axis.get_major_formatter()
        if isinstance(formatter, ScalarFormatter):
            formatter.set_useOffset(False)


def _panel_legends(axes) -> None:
    """A legend in each panel that has labelled lines (each label once: one "min–max per bin" for all its bands),
    where it covers the fewest points ("best"), without padding the y limits; panels with the same entries as an
    earlier one have none."""
    seen = set()
    for ax in axes:
        entries = {}
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)  # each label once, with its first handle
        labels, handles = list(entries), list(entries.values())
        if labels and tuple(labels) not in seen:
            seen.add(tuple(labels))
            ax.legend(handles, labels, loc="best", framealpha=0.8)


def _min_span(ax, span: float) -> None:
    """Widens the y range to at least ``span`` about its middle (a flat line stays a flat line, not noise)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _transient(d: _Log, settle_time: float | None) -> np.ndarray:
    """True on the samples of the impact: from the first contact or the impact switch, whichever is first, for
    :data:`_TRANSIENT` (or ``settle_time`` if shorter) after the switch."""
    t_sw = d.impact_time()
    if t_sw is None:
        return np.zeros(d.n, dtype=bool)
    touching = np.flatnonzero(d.in_contact)
    start = min(t_sw, float(d.t[touching[0]])) if touching.size else t_sw
    span = _TRANSIENT if settle_time is None else min(_TRANSIENT, settle_time)
    return (d.t >= start) & (d.t < t_sw + span)


def _steady_ylim(ax, d: _Log, values: list[np.ndarray], transient: np.ndarray, unit: str) -> None:
    """y limits from the samples outside the impact transient (0.1–99.9 percentiles), when the transient's
    peak would flatten them (the whole range over :data:`_OFF_SCALE` times theirs); the cut peak is marked with
    a ▲ or ▼ at the panel's edge, its value in the legend."""
    every = np.concatenate([np.asarray(v, dtype=float).reshape(-1) for v in values])
    steady = np.concatenate([np.asarray(v, dtype=float)[~transient].reshape(-1) for v in values])
    every, steady = every[np.isfinite(every)], steady[np.isfinite(steady)]
    if steady.size < 2 or every.size == 0:
        return
    lo, hi = np.percentile(steady, [0.1, 99.9])
    full = float(every.max() - every.min())
    span = float(hi - lo)
    if span <= 0.0 or full <= _OFF_SCALE * span:
        return
    pad = 0.08 * span
    ax.set_ylim(lo - pad, hi + pad)
    stacked = np.stack([np.asarray(v, dtype=float).reshape(d.n, -1) for v in values], axis=1).reshape(d.n, -1)
    cut = []
    for sign, edge in ((1.0, hi + pad), (-1.0, lo - pad)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows
            extreme = np.nanmax(sign * stacked, axis=1)
        extreme = np.where(np.isfinite(extreme), extreme, -np.inf)
        if extreme.max() > sign * edge:
            k = int(np.argmax(extreme))
            cut.append((d.t[k], 1.0 if sign > 0 else 0.0, "^" if sign > 0 else "v", f"{sign * extreme[k]:.3g}"))
    sep = "" if unit == "°" else " "
    paper = ax.figure.get_layout_engine() is not None  # the paper style: the value beside its mark, no entry
    for i, (t, y, marker, _) in enumerate(cut):
        text = " / ".join(v for *_, v in cut)
        label = f"off scale: {text}{sep}{unit}" if i == 0 and not paper else None
        ax.plot(
            [t],
            [y],
            marker=marker,
            color="tab:red",
            linestyle="none",
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=label,
        )
        if paper and i == 0:
            ax.annotate(
                f"{text}{sep}{unit}",
                (t, y),
                xycoords=ax.get_xaxis_transform(),
                xytext=(4.0, -1.0 if y > 0.5 else 1.0),
                textcoords="offset points",
                va="top" if y > 0.5 else "bottom",
                color="tab:red",
            )


def _events(ax, d: _Log, *, impact=True, lost=True):
    """Impact line (first mode >= 1) and shading of contact-lost samples (mode == 2)."""
    t_sw = d.impact_time() if impact else None
    if t_sw is not None:
        ax.axvline(t_sw, color="tab:red", linestyle=":", label="impact switch")
    if lost and d.n and (d.mode == 2).any():
        _shade(ax, d, d.mode == 2, "contact lost (mode 2)", "tab:gray")


def _shade(ax, d: _Log, mask: np.ndarray, label: str, color: str):
    # Shade each run of True samples from its first to its last sample time, plus one period.
    starts, ends = _runs(mask)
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


def _dense(t: np.ndarray, y: np.ndarray) -> bool:
    """More local extrema than half of :data:`_BINS`, and a min–max range per bin over 2 % of the signal's
    2–98 percentile range in a tenth of the bins at least: drawn as a line, the signal would fill the panel (rounding noise alone does not)."""
    finite = np.isfinite(y)
    if np.count_nonzero(finite) <= 2 * _BINS:
        return False
    slope = np.sign(np.diff(y[finite]))
    slope = slope[slope != 0]
    if int(np.count_nonzero(slope[1:] != slope[:-1])) <= _BINS // 2:
        return False
    _, lo, hi, _ = _bin_envelope(t, y, _BINS)
    lo_all, hi_all = np.percentile(y[finite], [2.0, 98.0])  # without a short impact peak
    if hi_all - lo_all <= 1e-9 * np.max(np.abs(y[finite])):  # a constant, up to rounding
        return False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return bool(np.nanpercentile(hi - lo, 90) > 0.02 * (hi_all - lo_all))


def _bin_envelope(t: np.ndarray, y: np.ndarray, bins: int):
    """(bin centre time, min, max, mean) of ``y`` over ``bins`` equal runs of samples (all-NaN bins: NaN)."""
    k = math.ceil(len(t) / bins)
    m = math.ceil(len(t) / k) * k
    tp = np.concatenate([t, np.full(m - len(t), t[-1])]).reshape(-1, k)
    yp = np.concatenate([y, np.full(m - len(y), np.nan)]).reshape(-1, k)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN bins (no contact) stay NaN
        return tp.mean(axis=1), np.nanmin(yp, axis=1), np.nanmax(yp, axis=1), np.nanmean(yp, axis=1)


def _running_mean(y: np.ndarray, width: int) -> np.ndarray:
    """Mean over ``width`` neighbouring values (fewer at the ends and beside NaNs, which stay NaN)."""
    finite = np.isfinite(y)
    kernel = np.ones(width)
    total = np.convolve(np.where(finite, y, 0.0), kernel, mode="same")
    count = np.convolve(finite.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(finite, total / count, np.nan)


def _draw(ax, t: np.ndarray, y: np.ndarray, style: dict, label: str, marker=None):
    """A signal over sample times ``t``: its line, decimated to :data:`MAX_POINTS`; a dense one (:func:`_dense`)
    as its min–max band over :data:`_BINS` bins and its mean (per bin, averaged over 9 bins)."""
    if _dense(t, y):
        tb, lo, hi, mean = _bin_envelope(t, y, _BINS)
        (line,) = ax.plot(tb, _running_mean(mean, 9), label=label, **style)
        ax.fill_between(tb, lo, hi, color=line.get_color(), alpha=0.3, linewidth=0, label="min–max per bin")
        return
    step = max(1, math.ceil(len(t) / MAX_POINTS))
    index = np.arange(0, len(t), step)
    if len(t) and index[-1] != len(t) - 1:
        index = np.append(index[:-1] if len(index) >= MAX_POINTS else index, len(t) - 1)
    ax.plot(t[index], y[index], marker=marker, label=label, **style)


def _plot(ax, d: _Log, y: np.ndarray, style: dict, label: str):
    _draw(ax, d.t, y, style, label, marker=d.marker)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) sample index of each run of True samples."""
    m = np.concatenate([[False], mask, [False]])
    return np.flatnonzero(~m[:-1] & m[1:]), np.flatnonzero(m[:-1] & ~m[1:]) - 1


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------


def _oat_panels(axes, rows: int, cols: int):
    """The six pose panels in x, y, z, O, A, T order: row by row in 2 × 3, column by column in 3 × 2."""
    return list(axes.ravel(order="F")) if (rows, cols) == (3, 2) else list(axes.ravel())


def _fig_pose(d: _Log, title: str, opts: _Options):
    y, y_des = d.get("y", (6,)), d.get("y_des", (6,))
    rows, cols = _grid_shape(6, opts)
    fig, axes = _new_figure(rows, cols, "tool pose in the task frame (desired dashed, actual solid)", title, opts)
    panels = _oat_panels(axes, rows, cols)
    for i, ax in enumerate(panels):
        _plot(ax, d, y_des[:, i], _DESIRED, "desired")
        _plot(ax, d, y[:, i], _ACTUAL, "actual")
        _min_span(ax, 0.01)  # 1 cm, 0.01 rad: a held coordinate is a flat line (pose_error.png has the error)
    return _finish(fig, axes, _POSE_LABELS, panels=panels)


def _fig_pose_error(d: _Log, title: str, opts: _Options):
    err = d.get("y_des", (6,)) - d.get("y", (6,))
    with np.errstate(invalid="ignore"):  # NaN rows (no data) stay NaN
        err[:, 3:] = wrap_angle(err[:, 3:])
    err *= 1e3  # mm and mrad: the errors are small
    rows, cols = _grid_shape(6, opts)
    fig, axes = _new_figure(
        rows, cols, "pose error y_des − y in the task frame (angles wrapped to (−π, π])", title, opts
    )
    panels = _oat_panels(axes, rows, cols)
    free = not_position_controlled(opts.controller, d)
    after = d.mode >= 1
    transient = _transient(d, opts.settle_time)
    for i, ax in enumerate(panels):
        ax.axhline(0.0, color="k", linewidth=0.5)
        if i in free:
            _plot(ax, d, np.where(after, np.nan, err[:, i]), _ACTUAL, "error y_des − y")
            _plot(ax, d, np.where(after, err[:, i], np.nan), dict(_ACTUAL, color="0.6"), free[i])
            ax.set_facecolor("0.95")
        else:
            _plot(ax, d, err[:, i], _ACTUAL, "error y_des − y")
        _steady_ylim(ax, d, [err[:, i]], transient, "mm" if i < 3 else "mrad")
    labels = [f"error {lab.replace('(m)', '(mm)').replace('(rad)', '(mrad)')}" for lab in _POSE_LABELS]
    return _finish(fig, axes, labels, panels=panels)


def not_position_controlled(controller, d: _Log) -> dict[int, str]:
    """{pose coordinate index: why} for the coordinates of (x, y, z, O, A, T) that the controller's selection
    leaves to force or alignment control after the impact switch.

    A task hybrid (``selection``): its force-controlled task axes. A tool hybrid: the task axes with a share of
    the force axis d (``force_axis_T``; |d_i| > :data:`_SHARE`, median over the samples after the switch), and
    the OAT angles whose rate turns d by more than that share of it (the alignment's; from the rate map Φ,
    the same median): on a curved surface both x and z mix force and position. Other controllers, or none: {}.
    """
    kind = type(controller).__name__
    after = np.flatnonzero(d.mode >= 1)
    if kind == "TaskHybridConfig":
        return {i: "force-controlled" for i, s in enumerate(controller.selection) if s == 1}
    if kind != "ToolHybridConfig" or after.size == 0 or not d.has("force_axis_T") and not d.has("tool_z_T"):
        return {}
    from drake_hfp.math.oat import Phi

    axis = d.get("force_axis_T", (3,)) if d.has("force_axis_T") else d.get("tool_z_T", (3,))
    sample = after[:: max(1, after.size // 200)]
    axis = axis[sample]
    ok = np.isfinite(axis).all(axis=1)
    if not ok.any():
        return {}
    axis, sample = axis[ok], sample[ok]
    out = {i: "force-controlled" for i in range(3) if np.median(np.abs(axis[:, i])) > _SHARE}
    oat = d.get("y", (6,))[sample, 3:]
    tilt = np.zeros((len(sample), 3))
    for k, (angles, a) in enumerate(zip(oat, axis)):
        if np.isfinite(angles).all():
            omega = Phi(angles)  # column j: angular velocity per unit rate of angle j
            turning = np.linalg.norm(omega - np.outer(a, a @ omega), axis=0)  # the part that turns d
            tilt[k] = turning > _SHARE * np.linalg.norm(omega, axis=0)
    for j in range(3):
        if np.median(tilt[:, j]) > 0.5:
            out[3 + j] = "alignment-controlled"
    return out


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


def _fig_force(d: _Log, title: str, opts: _Options, key: str, frame: str):
    """−f (the tool's force on the environment) per axis of ``frame``, with the desired force dashed; y limits
    from the steady state, the impact peak marked where it is cut."""
    f = -d.get(key, (3,))
    desired = _desired_force(d, frame)
    fig, axes = _new_figure(
        3, 1, f"force of the tool on the environment, {frame} frame (= −{key})", title, opts, size=(10.0, 8.0)
    )
    transient = _transient(d, opts.settle_time)
    for i, ax in enumerate(axes[:, 0]):
        shown = [f[:, i]]
        if desired is not None and np.isfinite(desired[:, i]).any():
            _plot(ax, d, desired[:, i], _DESIRED, "desired push f_des" if frame == "tool" else "desired force")
            shown.append(desired[:, i])
        _plot(ax, d, f[:, i], _ACTUAL, "measured −f")
        _events(ax, d)
        _steady_ylim(ax, d, shown, transient, "N")
    return _finish(fig, axes, [f"{frame} {a} force (N)" for a in _AXES])


def _fig_torques(d: _Log, title: str, opts: _Options):
    """Commanded torque per joint (as many as ``tau`` has columns), its limits ±τ_max, and the clipped samples
    of the joints that were at their limit."""
    n = d.width("tau")
    tau = d.get("tau", (n,))
    clipped = (np.nan_to_num(d.get("torque_clipped", ())) > 0.5) if d.has("torque_clipped") else np.zeros(d.n, bool)
    limits = opts.torque_limits if opts.torque_limits is not None and len(opts.torque_limits) == n else None
    at_limit = _at_limit(tau, clipped, limits)
    rows, cols = _grid_shape(n, opts)
    fig, axes = _new_figure(rows, cols, "commanded joint torques", title, opts, panels=n)
    panels = list(axes.ravel())[:n]
    for i, ax in enumerate(panels):
        _plot(ax, d, tau[:, i], _ACTUAL, "commanded τ")  # the whole range: how near the peaks come to the limit
        if limits is not None and math.isfinite(limits[i]):
            _limit_lines(ax, limits[i])
        if at_limit[:, i].any():
            _mark_clipped(ax, d, at_limit[:, i])
    return _finish(fig, axes, [f"τ{i + 1} (N m)" for i in range(n)], panels=panels)


def _at_limit(tau: np.ndarray, clipped: np.ndarray, limits: np.ndarray | None) -> np.ndarray:
    """(N, n) True where a torque was clipped and joint i was the one at its limit: |τ_i| within 0.1 % of
    ``limits[i]``, or without limits of its largest |τ| over the run (a clipped torque is held at the limit)."""
    magnitude = np.abs(np.nan_to_num(tau))
    if limits is None:
        bound = magnitude.max(axis=0) if len(tau) else np.zeros(tau.shape[1])
    else:
        bound = np.where(np.isfinite(limits), limits, np.inf)
    return clipped[:, None] & (magnitude >= (1.0 - 1e-3) * bound) & (bound > 0)


def _limit_lines(ax, limit: float) -> None:
    """±limit as grey dashed lines; the y range grows to a line within half its span, so a torque far from its
    limit keeps its own scale; then the limit is written above the panel."""
    lo, hi = ax.get_ylim()
    span, pad = hi - lo, 0.06 * (hi - lo)
    ax.axhline(limit, color="0.35", linestyle="--", label="limit ±τ_max")
    ax.axhline(-limit, color="0.35", linestyle="--")
    upper, lower = limit <= hi + 0.5 * span, -limit >= lo - 0.5 * span
    ax.set_ylim(min(lo, -limit - pad) if lower else lo, max(hi, limit + pad) if upper else hi)
    if not (upper and lower):
        ax.set_title(f"limit ±{limit:.3g} N m", loc="right", fontsize="small", color="0.35", pad=2.0)


def _mark_clipped(ax, d: _Log, clipped: np.ndarray) -> None:
    """Clipped torques, visible at any run length: a red band at least 0.5 % of the run wide and a ▼ at the top."""
    starts, ends = _runs(clipped)
    dt = float(np.median(np.diff(d.t))) if d.n > 1 else _SAMPLE_PERIOD
    span = float(d.t[-1] - d.t[0]) if d.n > 1 else dt
    label = f"at the limit ({int(clipped.sum())} samples, {clipped.sum() * dt * 1e3:.0f} ms)"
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
        markersize=5,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=label,
    )


def _settled(d: _Log, settle_time: float | None):
    """(start s, sample indices) of the settled window t >= t_sw + settle_time, or None."""
    t_sw = d.impact_time()
    if settle_time is None or t_sw is None:
        return None
    start = t_sw + settle_time
    index = np.flatnonzero(d.t >= start)
    if index.size < 2:
        return None
    return start, index


def _plot_window(ax, d: _Log, index: np.ndarray, y: np.ndarray, style: dict, label: str):
    _draw(ax, d.t[index], y[index], style, label)


def _settled_title(ax, start: float, settle_time: float) -> None:
    if ax.figure.get_layout_engine() is not None:  # the paper style: short
        ax.set_title(f"settled, t ≥ {start:.3g} s", fontsize="medium")
        return
    ax.set_title(f"settled: t ≥ {start:.2f} s (impact + {settle_time:g} s)", fontsize="medium")


def _fig_alignment(d: _Log, title: str, opts: _Options):
    from drake_hfp.analysis.metrics import angle_between_deg

    z = d.get("tool_z_T", (3,))
    inward = -d.get("surface_normal_T", (3,))
    angle = angle_between_deg(z, inward)
    settle_time = opts.settle_time
    settled = None if opts.narrow else _settled(d, settle_time)
    rows = 5 if settled else 4
    fig, axes = _new_figure(
        rows,
        1,
        "tool z axis against the inward surface normal −n, task frame",
        title,
        opts,
        size=(10.0, 11.0 if settled else 9.0),
        sharex=False,
        top_em=4.3,
        hspace=0.45,
    )
    for ax in axes[1:4, 0]:
        ax.sharex(axes[0, 0])
    for ax in axes[:3, 0]:
        ax.tick_params(labelbottom=False)
    for i, ax in enumerate(axes[:3, 0]):
        _plot(ax, d, inward[:, i], _DESIRED, "inward normal −n")
        _plot(ax, d, z[:, i], _ACTUAL, "tool z")
    _plot(axes[3, 0], d, angle, dict(_ACTUAL, color="tab:green"), "misalignment ∠(tool z, −n)")
    for ax in axes[:4, 0]:
        _events(ax, d)
    _steady_ylim(axes[3, 0], d, [angle], _transient(d, settle_time), "°")
    angle_label = "∠ (°)" if opts.paper else "misalignment (°)"
    labels = [f"{a} component" if not opts.paper else a for a in _AXES] + [angle_label]
    if settled:
        start, index = settled
        _plot_window(axes[4, 0], d, index, angle, dict(_ACTUAL, color="tab:green"), "misalignment ∠(tool z, −n)")
        _settled_title(axes[4, 0], start, settle_time)
        labels.append(angle_label)
    for ax in axes[3:, 0]:
        ax.set_xlabel("time (s)")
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


def _contact_curves(d: _Log):
    """(force curves, angle curves, path error (N, 3) mm or None) of contact.png: name, per-sample values, style."""
    from drake_hfp.analysis.metrics import angle_between_deg, task_plane_path_error

    inward = -d.get("surface_normal_T", (3,))
    F = d.get("contact_force_T", (3,))
    axis = d.get("force_axis_T", (3,)) if d.has("force_axis_T") else d.get("tool_z_T", (3,))
    with np.errstate(invalid="ignore"):
        normal_force = -np.sum(F * inward, axis=1)
    forces = [
        ("push (true)", d.get("push_true", ()), _ACTUAL),
        ("normal force F·n", normal_force, dict(_ACTUAL, color="tab:purple", linestyle="-.")),
    ]
    angles = []
    if d.has("tool_z_T"):
        angles.append(
            ("∠(z, −n)", angle_between_deg(d.get("tool_z_T", (3,)), inward), dict(_ACTUAL, color="tab:green"))
        )
    angles += [
        ("∠(d, −n)", angle_between_deg(axis, inward), dict(_ACTUAL, color="tab:olive", linestyle="--")),
        ("∠(F, d)", angle_between_deg(-F, axis), dict(_ACTUAL, color="tab:brown", linestyle=(0, (4, 1, 1, 1)))),
    ]
    path = None
    if all(d.has(k) for k in ("y_des", "p_TC")):
        pose = {"y_des": d.get("y_des", (6,)), "p_TC": d.get("p_TC", (3,))}
        path = 1e3 * np.where(d.in_contact[:, None], task_plane_path_error(pose, np.array([0.0, 0.0, 1.0])), np.nan)
    return forces, angles, path


_PATH_STYLES = (
    ("path error along task x", dict(_ACTUAL, color="tab:blue")),
    ("path error along task y", dict(_ACTUAL, color="tab:cyan", linestyle="--")),
)


def _fig_contact(d: _Log, title: str, opts: _Options):
    """Contact quality: push and normal force against f_des, the angles of tool z (z), the force axis (d) and
    the contact force (F), the task-plane path error; with a settled window, its errors at their own scale in
    a second column. The whole-run panels' y limits leave the impact transient out (its peak marked)."""
    force_curves, angle_curves, path = _contact_curves(d)
    f_des = d.get("f_des", ())
    forces = _distinct_curves(force_curves, d.in_contact, 0.01)
    angles = _distinct_curves(angle_curves, d.in_contact, 0.05)
    settle_time = opts.settle_time
    settled = None if opts.narrow else _settled(d, settle_time)
    cols = 2 if settled else 1
    fig, axes = _new_figure(
        3,
        cols,
        "contact: force; angles of tool z, force axis d, contact force F; path error in the task plane",
        title,
        opts,
        size=(15.0, 9.0) if settled else (10.0, 9.0),
        sharex="col",
        top_em=5.8,
        wspace=0.22,
    )
    transient = _transient(d, settle_time)
    _plot(axes[0, 0], d, f_des, _DESIRED, "f_des")
    for label, y, style in forces:
        _plot(axes[0, 0], d, y, style, label)
    _steady_ylim(axes[0, 0], d, [f_des] + [y for _, y, _ in forces], transient, "N")
    for label, y, style in angles:
        _plot(axes[1, 0], d, y, style, label)
    _steady_ylim(axes[1, 0], d, [y for _, y, _ in angles], transient, "°")
    if path is not None:
        for k, (label, style) in enumerate(_PATH_STYLES):
            _plot(axes[2, 0], d, path[:, k], style, label)
        _steady_ylim(axes[2, 0], d, [path[:, 0], path[:, 1]], transient, "mm")
    for ax in axes[:, 0]:
        _events(ax, d)
    labels = (
        ["force (N)", "∠ (°)", "path (mm)"] if opts.paper else ["force (N)", "angle to −n, d (°)", "path error (mm)"]
    )
    if settled:
        start, index = settled
        window = d.t >= start  # the curves that coincide there are drawn once
        forces = _distinct_curves(force_curves, window, 0.001)
        angles = _distinct_curves(angle_curves, window, 0.05)
        axes[0, 0].set_title("whole run", fontsize="medium")
        _settled_title(axes[0, 1], start, settle_time)
        for label, y, style in forces:
            _plot_window(axes[0, 1], d, index, f_des - y, style, f"f_des − {label}")
        axes[0, 1].axhline(0.0, color="k", linewidth=0.5)
        for label, y, style in angles:
            _plot_window(axes[1, 1], d, index, y, style, label)
        if path is not None:
            for k, (label, style) in enumerate(_PATH_STYLES):
                _plot_window(axes[2, 1], d, index, path[:, k], style, label)
        right = (
            ["error (N)", "∠ (°)", "path (mm)"] if opts.paper else ["force error (N)", "angle (°)", "path error (mm)"]
        )
        labels = [lab for pair in zip(labels, right) for lab in pair]
    return _finish(fig, axes, labels)


def _fig_profile(d: _Log, title: str, opts: _Options, parabola):
    a, b, R, p = parabola
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    fig, axes = _new_figure(
        1,
        1,
        f"x–z profile in the task frame: tool tip against z = {a:g} x² {'−' if b < 0 else '+'} {abs(b):g} x",
        title,
        opts,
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
    import matplotlib

    width = 4.0 * float(matplotlib.rcParams["lines.linewidth"])
    ax.plot(curve_T[:, 0], curve_T[:, 2], color="0.75", linewidth=width, solid_capstyle="butt", label="surface")
    ax.plot(d.dec(tip[:, 0]), d.dec(tip[:, 2]), marker=d.marker, **_ACTUAL, label="tool tip (ball centre)")
    if np.isfinite(cp).any():  # on top of the surface band, which it lies on
        ax.plot(d.dec(cp[:, 0]), d.dec(cp[:, 2]), color="tab:green", marker=d.marker, label="contact point", zorder=3)
    ax.set_aspect("equal", adjustable="datalim")
    return _finish(fig, axes, ["task z (m)"], xlabel="task x (m)")


def _fig_sphere(d: _Log, title: str, opts: _Options, sphere):
    c, r = sphere
    tip = d.get("p_TC", (3,))
    cp = d.get("contact_point_T", (3,))
    at_origin = np.allclose(c, 0.0)
    expr = "x² + y² + z²" if at_origin else "|p − c|²"
    fig, axes = _new_figure(
        1, 1, f"sphere metric m = {expr} against r² = {r * r:g} m²", title, opts, size=(10.0, 5.0), sharex=False
    )
    ax = axes[0, 0]
    has_cp = np.isfinite(cp).all(axis=1)
    m_tip = np.sum((tip - c) ** 2, axis=1)
    ax.axhline(r * r, **dict(_DESIRED, color="k"), label="r² (surface)")
    if has_cp.any():
        m = np.where(has_cp, np.sum((np.where(has_cp[:, None], cp, 0.0) - c) ** 2, axis=1), m_tip)
        _plot(ax, d, m, _ACTUAL, "contact point (tool tip if none)")
        _plot(ax, d, m_tip, dict(color="tab:purple", linestyle=":"), "tool tip p_TC")
    else:
        _plot(ax, d, m_tip, _ACTUAL, "tool tip p_TC")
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
