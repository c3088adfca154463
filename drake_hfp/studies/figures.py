"""A sweep's summary figures: a metric against a varied value, one line per group (matplotlib, no pyplot)."""

import math
import pathlib

from drake_hfp.analysis.plots.make import save_figure
from drake_hfp.studies.points import columns_of
from drake_hfp.studies.spec import Sweep, SweepError, SweepFigure, figure_name
from drake_hfp.studies.tables import read_summary

__all__ = ["metric_label", "summary_figure", "LEGEND_LINE_IN", "redraw_figures", "write_figures"]


def _as_float(value) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan


#: Units of the metric keys' suffixes (metrics.json's naming: force_error_rms_N, misalignment_max_deg, ...).
_METRIC_UNITS = {"N": "N", "deg": "°", "m": "m", "s": "s", "rad": "rad", "Nm": "N m"}

_METRIC_STATS = {"rms": "RMS", "max": "max", "mean_abs": "mean |·| of", "mean": "mean"}


def metric_label(key: str) -> str:
    """A readable label with the unit for a metric key: segment_3.misalignment_max_deg -> 'max misalignment,
    trajectory[3] (°)'."""
    window, _, name = key.rpartition(".")
    words, unit = name.split("_"), ""
    if len(words) > 1 and words[-1] in _METRIC_UNITS:
        unit = _METRIC_UNITS[words.pop()]
    stat = ""
    for short in ("mean_abs", "rms", "max", "mean"):
        part = short.split("_")
        if words[-len(part) :] == part and len(words) > len(part):
            stat, words = _METRIC_STATS[short], words[: -len(part)]
            break
    text = " ".join(([stat] if stat else []) + words)
    if window.startswith("segment_"):
        text += f" over trajectory[{window.removeprefix('segment_')}]"
    elif window.startswith("window_"):
        text += f" in window {window.removeprefix('window_')}"
    elif window:
        text += f", {window}"
    return f"{text} ({unit})" if unit else text


def _label(key: str, labels: dict, metric: bool = False) -> str:
    return labels.get(key) or (metric_label(key) if metric else key)


def _value_text(key: str, value, labels: dict, value_labels: dict | None = None) -> str:
    """'convex' (``value_labels``), 'surface following on', 'peak slide speed (m/s) = 0.05': a group's or a
    selection's value."""
    for known, text in (value_labels or {}).get(key, {}).items():
        if _same_value(known, value):
            return text
    if isinstance(value, bool) and key in labels:
        return f"{labels[key]} {'on' if value else 'off'}"
    return f"{_label(key, labels)} = {value}"


def _same_value(known, value) -> bool:
    """A value_labels key (as YAML read it: true, 0.5, or text) names this summary value: the same boolean,
    the same number (1 and 1.0, never True), or the same text ("true" for True)."""
    if isinstance(known, str):
        return known.lower() == str(value).lower()
    if isinstance(known, bool) or isinstance(value, bool):
        return type(known) is type(value) and known == value
    numbers = all(isinstance(v, (int, float)) for v in (known, value))
    return numbers and float(known) == float(value)


def _one_line_title(fig, ax, text: str, size_pt: float) -> None:
    """``text`` as the title, cut at a word (with an ellipsis) until it fits one line of the figure's width."""
    renderer = fig.canvas.get_renderer()
    words = text.split()
    for n in range(len(words), 0, -1):
        title = ax.set_title(" ".join(words[:n]) + (" …" if n < len(words) else ""), fontsize=size_pt)
        if n == 1 or title.get_window_extent(renderer).width <= 0.88 * fig.bbox.width:
            return


def summary_figure(
    rows: list[dict],
    fig_spec: SweepFigure,
    title: str,
    *,
    joined: bool = True,
    labels: dict | None = None,
    value_labels: dict | None = None,
):
    """A matplotlib Figure (Agg canvas, no pyplot): y against x, one set of points per group_by value.

    Completed points are dots, joined in x order when ``joined`` (a grid key)
    and the x values of the group are distinct; aborted points are crosses;
    error points (no metrics) are left out. ``labels``: the sweep file's
    ``labels`` (column or metric key -> text with units); ``value_labels``: its
    ``value_labels`` (column -> {value: legend text}). The title is one line:
    ``title`` and the selection (``where``), cut to the figure's width.
    """
    labels = labels or {}
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")  # the layout fits long tick labels and the legend
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    rows = [r for r in rows if all(r.get(key) == value for key, value in fig_spec.where.items())]
    keys = ([fig_spec.group_by] if fig_spec.group_by else []) + list(fig_spec.group_by_also)
    groups = list(dict.fromkeys(tuple(row.get(k) for k in keys) for row in rows))
    any_aborted = False
    for group in groups:
        members = [r for r in rows if tuple(r.get(k) for k in keys) == group]
        members.sort(key=lambda r: _as_float(r.get(fig_spec.x)))
        done = [r for r in members if r["status"] == "completed"]
        x = [_as_float(r.get(fig_spec.x)) for r in done]
        y = [_as_float(r.get(fig_spec.y)) for r in done]
        label = ", ".join(_value_text(k, v, labels, value_labels) for k, v in zip(keys, group)) if keys else None
        style = "o-" if joined and len(set(x)) == len(x) else "o"
        (line,) = ax.plot(x, y, style, ms=4, label=label)
        aborted = [r for r in members if r["status"] == "aborted" and math.isfinite(_as_float(r.get(fig_spec.y)))]
        if aborted:  # in the group's colour; one legend entry for every group's
            ax.plot(
                [_as_float(r.get(fig_spec.x)) for r in aborted],
                [_as_float(r.get(fig_spec.y)) for r in aborted],
                "x",
                color=line.get_color(),
                ms=7,
                label="_aborted",
            )
            any_aborted = True
    if fig_spec.logx:
        ax.set_xscale("log")
    if fig_spec.logy:
        ax.set_yscale("log")
    ax.set_xlabel(_label(fig_spec.x, labels))
    ax.set_ylabel(_label(fig_spec.y, labels, metric=True))
    for axis, log in (("x", fig_spec.logx), ("y", fig_spec.logy)):
        if not log:  # no offset notation ("+2e-1") on a linear axis
            ax.ticklabel_format(axis=axis, style="plain", useOffset=False)
    where = ", ".join(_value_text(k, v, labels, value_labels) for k, v in fig_spec.where.items())
    _one_line_title(fig, ax, f"{title} ({where})" if where else title, 9.0)
    ax.grid(True, alpha=0.3)
    if any_aborted:
        ax.plot([], [], "x", color="0.4", ms=7, label="aborted (× in the group's colour)")
    handles, labels = ax.get_legend_handles_labels()
    fig.set_size_inches(6.4, 4.2 + LEGEND_LINE_IN * len(labels))  # the legend below the axes: it covers no point
    if handles:
        fig.legend(handles, labels, loc="outside lower center", fontsize=8, frameon=False)
    return fig


LEGEND_LINE_IN = 0.2  # height of one legend entry below a summary figure, inches


def redraw_figures(sweep: "Sweep", folder: pathlib.Path, *, fmt: str = "png", dpi: float = 110) -> list[pathlib.Path]:
    """The sweep's figures drawn again from ``folder/summary.csv`` (no point is run), as PNG, SVG or PDF."""
    summary = folder / "summary.csv"
    if not summary.is_file():
        raise SweepError(f"{folder}: no summary.csv to draw the figures from (run the sweep first)")
    return write_figures(folder, sweep, read_summary(summary), fmt=fmt, dpi=dpi)


def write_figures(
    folder: pathlib.Path, sweep: Sweep, rows: list[dict], *, fmt: str = "png", dpi: float = 110
) -> list[pathlib.Path]:
    grid_columns = {c for p in sweep.points for c in columns_of({k: p.values[k] for k in sweep.spec.grid})}
    paths = []
    for fig_spec in sweep.spec.figures:
        path = folder / f"{figure_name(fig_spec)}.{fmt}"
        fig = summary_figure(
            rows,
            fig_spec,
            sweep.name if fig_spec.where else f"{sweep.name}: {sweep.spec.description}",
            joined=fig_spec.x in grid_columns,
            labels=sweep.spec.labels,
            value_labels=sweep.spec.value_labels,
        )
        save_figure(fig, path, fmt, dpi)
        paths.append(path)
    return paths
