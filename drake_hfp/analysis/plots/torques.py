"""torques.png: the commanded joint torques, their limits, the clipped stretches."""

from __future__ import annotations

import math

import numpy as np

from drake_hfp.analysis.plots.log_view import SAMPLE_PERIOD, FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.panels import ACTUAL, finish, grid_shape, new_figure, plot, runs

__all__ = ["fig_torques"]


def fig_torques(d: FigureLog, title: str, opts: Options):
    """Commanded torque per joint (as many as ``tau`` has columns), its limits ±τ_max, and the clipped samples
    of the joints that were at their limit."""
    n = d.width("tau")
    tau = d.get("tau", (n,))
    clipped = (np.nan_to_num(d.get("torque_clipped", ())) > 0.5) if d.has("torque_clipped") else np.zeros(d.n, bool)
    limits = opts.torque_limits if opts.torque_limits is not None and len(opts.torque_limits) == n else None
    at_limit = _at_limit(tau, clipped, limits)
    rows, cols = grid_shape(n, opts)
    fig, axes = new_figure(rows, cols, "commanded joint torques", title, opts, panels=n)
    panels = list(axes.ravel())[:n]
    for i, ax in enumerate(panels):
        plot(ax, d, tau[:, i], ACTUAL, "commanded τ")  # the whole range: how near the peaks come to the limit
        if limits is not None and math.isfinite(limits[i]):
            _limit_lines(ax, limits[i])
        if at_limit[:, i].any():
            _mark_clipped(ax, d, at_limit[:, i])
    return finish(fig, axes, [f"τ{i + 1} (N m)" for i in range(n)], panels=panels)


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


def _mark_clipped(ax, d: FigureLog, clipped: np.ndarray) -> None:
    """Clipped torques, visible at any run length: a red band at least 0.5 % of the run wide and a ▼ at the top."""
    starts, ends = runs(clipped)
    dt = float(np.median(np.diff(d.t))) if d.n > 1 else SAMPLE_PERIOD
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
