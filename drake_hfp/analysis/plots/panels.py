"""What every figure is drawn with: the grid of panels, legends, ticks, steady-state limits, event marks,
dense signals as bands."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from drake_hfp.analysis.plots.log_view import SAMPLE_PERIOD, FigureLog
from drake_hfp.analysis.plots.options import MAX_POINTS, Options

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "POSE_LABELS",
    "AXES",
    "DESIRED",
    "ACTUAL",
    "BINS",
    "grid_shape",
    "new_figure",
    "finish",
    "min_span",
    "transient_mask",
    "steady_ylim",
    "events",
    "plot",
    "runs",
    "settled_window",
    "plot_window",
    "settled_title",
]


POSE_LABELS = ("x (m)", "y (m)", "z (m)", "O (rad)", "A (rad)", "T (rad)")


AXES = ("x", "y", "z")


DESIRED = dict(linestyle="--", color="tab:orange")


ACTUAL = dict(linestyle="-", color="tab:blue")


#: A signal denser than this many bins (more local extrema than half of them) is drawn as its mean per bin
#: with a min–max band instead of a line that would fill the panel.
BINS = 800


_TRANSIENT = 1.0  # s after the impact switch left out of the steady-state y limits (at most; settle_time if shorter)


_OFF_SCALE = 3.0  # the whole range must exceed the steady range this many times to be cut


def grid_shape(n: int, opts: Options, cols: int = 3) -> tuple[int, int]:
    """(rows, cols) for ``n`` panels: ``cols`` columns, fewer in a narrow paper figure (2 under 6 in, 1 under 2.5)."""
    if opts.paper:
        width = opts.size[0]
        cols = min(cols, 1 if width < 2.5 else 2 if width < 6.0 else cols)
    cols = max(1, min(cols, n))
    return math.ceil(n / cols), cols


def new_figure(
    rows: int,
    cols: int,
    name: str,
    title: str,
    opts: Options,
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


def finish(fig: Figure, axes, ylabels, *, xlabel="time (s)", panels=None):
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


def min_span(ax, span: float) -> None:
    """Widens the y range to at least ``span`` about its middle (a flat line stays a flat line, not noise)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def transient_mask(d: FigureLog, settle_time: float | None) -> np.ndarray:
    """True on the samples of the impact: from the first contact or the impact switch, whichever is first, for
    :data:`_TRANSIENT` (or ``settle_time`` if shorter) after the switch."""
    t_sw = d.impact_time()
    if t_sw is None:
        return np.zeros(d.n, dtype=bool)
    touching = np.flatnonzero(d.in_contact)
    start = min(t_sw, float(d.t[touching[0]])) if touching.size else t_sw
    span = _TRANSIENT if settle_time is None else min(_TRANSIENT, settle_time)
    return (d.t >= start) & (d.t < t_sw + span)


def steady_ylim(ax, d: FigureLog, values: list[np.ndarray], transient: np.ndarray, unit: str) -> None:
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


def events(ax, d: FigureLog, *, impact=True, lost=True):
    """Impact line (first mode >= 1) and shading of contact-lost samples (mode == 2)."""
    t_sw = d.impact_time() if impact else None
    if t_sw is not None:
        ax.axvline(t_sw, color="tab:red", linestyle=":", label="impact switch")
    if lost and d.n and (d.mode == 2).any():
        _shade(ax, d, d.mode == 2, "contact lost (mode 2)", "tab:gray")


def _shade(ax, d: FigureLog, mask: np.ndarray, label: str, color: str):
    # Shade each run of True samples from its first to its last sample time, plus one period.
    starts, ends = runs(mask)
    dt = float(np.median(np.diff(d.t))) if d.n > 1 else SAMPLE_PERIOD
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
    """More local extrema than half of :data:`BINS`, and a min–max range per bin over 2 % of the signal's
    2–98 percentile range in a tenth of the bins at least: drawn as a line, the signal would fill the panel (rounding noise alone does not)."""
    finite = np.isfinite(y)
    if np.count_nonzero(finite) <= 2 * BINS:
        return False
    slope = np.sign(np.diff(y[finite]))
    slope = slope[slope != 0]
    if int(np.count_nonzero(slope[1:] != slope[:-1])) <= BINS // 2:
        return False
    _, lo, hi, _ = _bin_envelope(t, y, BINS)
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
    as its min–max band over :data:`BINS` bins and its mean (per bin, averaged over 9 bins)."""
    if _dense(t, y):
        tb, lo, hi, mean = _bin_envelope(t, y, BINS)
        (line,) = ax.plot(tb, _running_mean(mean, 9), label=label, **style)
        ax.fill_between(tb, lo, hi, color=line.get_color(), alpha=0.3, linewidth=0, label="min–max per bin")
        return
    step = max(1, math.ceil(len(t) / MAX_POINTS))
    index = np.arange(0, len(t), step)
    if len(t) and index[-1] != len(t) - 1:
        index = np.append(index[:-1] if len(index) >= MAX_POINTS else index, len(t) - 1)
    ax.plot(t[index], y[index], marker=marker, label=label, **style)


def plot(ax, d: FigureLog, y: np.ndarray, style: dict, label: str):
    _draw(ax, d.t, y, style, label, marker=d.marker)


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) sample index of each run of True samples."""
    m = np.concatenate([[False], mask, [False]])
    return np.flatnonzero(~m[:-1] & m[1:]), np.flatnonzero(m[:-1] & ~m[1:]) - 1


def settled_window(d: FigureLog, settle_time: float | None, end: float | None = None):
    """(start s, sample indices) of the settled window t_sw + settle_time <= t (< end, a contact lost for
    good), or None: the window metrics.json measures."""
    t_sw = d.impact_time()
    if settle_time is None or t_sw is None:
        return None
    start = t_sw + settle_time
    index = np.flatnonzero((d.t >= start) & (d.t < end if end is not None else True))
    if index.size < 2:
        return None
    return start, index


def plot_window(ax, d: FigureLog, index: np.ndarray, y: np.ndarray, style: dict, label: str):
    _draw(ax, d.t[index], y[index], style, label)


def settled_title(ax, start: float, settle_time: float, end: float | None = None) -> None:
    if ax.figure.get_layout_engine() is not None:  # the paper style: short
        span = f"{start:.3g} ≤ t < {end:.3g} s" if end is not None else f"t ≥ {start:.3g} s"
        ax.set_title(f"settled, {span}", fontsize="medium")
        return
    span = f"{start:.2f} s ≤ t < {end:.2f} s" if end is not None else f"t ≥ {start:.2f} s"
    lost = ", to the contact lost for good" if end is not None else ""
    ax.set_title(f"settled: {span} (impact + {settle_time:g} s{lost})", fontsize="medium")
