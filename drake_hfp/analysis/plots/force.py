"""force_task.png and force_tool.png: the force the tool exerts, in T and in C, against the desired push."""

from __future__ import annotations

import numpy as np

from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.panels import (
    ACTUAL,
    AXES,
    DESIRED,
    events,
    finish,
    new_figure,
    plot,
    steady_ylim,
    transient_mask,
)

__all__ = ["fig_force"]


def _desired_force(d: FigureLog, frame: str) -> np.ndarray | None:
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


def fig_force(d: FigureLog, title: str, opts: Options, key: str, frame: str):
    """−f (the tool's force on the environment) per axis of ``frame``, with the desired force dashed; y limits
    from the steady state, the impact peak marked where it is cut."""
    f = -d.get(key, (3,))
    desired = _desired_force(d, frame)
    fig, axes = new_figure(
        3, 1, f"force of the tool on the environment, {frame} frame (= −{key})", title, opts, size=(10.0, 8.0)
    )
    transient = transient_mask(d, opts.settle_time)
    for i, ax in enumerate(axes[:, 0]):
        shown = [f[:, i]]
        if desired is not None and np.isfinite(desired[:, i]).any():
            plot(ax, d, desired[:, i], DESIRED, "desired push f_des" if frame == "tool" else "desired force")
            shown.append(desired[:, i])
        plot(ax, d, f[:, i], ACTUAL, "measured −f")
        events(ax, d)
        steady_ylim(ax, d, shown, transient, "N")
    return finish(fig, axes, [f"{frame} {a} force (N)" for a in AXES])
