"""pose.png and pose_error.png: the tool's pose in T against the desired one, and the pose error."""

from __future__ import annotations

import numpy as np

from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.panels import (
    ACTUAL,
    DESIRED,
    POSE_LABELS,
    finish,
    grid_shape,
    min_span,
    new_figure,
    plot,
    steady_ylim,
    transient_mask,
)
from drake_hfp.math.oat import wrap_angle

__all__ = ["fig_pose", "fig_pose_error", "not_position_controlled"]


_SHARE = 0.25  # a pose coordinate with more than this share along the force axis is not position-controlled


def _oat_panels(axes, rows: int, cols: int):
    """The six pose panels in x, y, z, O, A, T order: row by row in 2 × 3, column by column in 3 × 2."""
    return list(axes.ravel(order="F")) if (rows, cols) == (3, 2) else list(axes.ravel())


def fig_pose(d: FigureLog, title: str, opts: Options):
    y, y_des = d.get("y", (6,)), d.get("y_des", (6,))
    rows, cols = grid_shape(6, opts)
    fig, axes = new_figure(rows, cols, "tool pose in the task frame (desired dashed, actual solid)", title, opts)
    panels = _oat_panels(axes, rows, cols)
    for i, ax in enumerate(panels):
        plot(ax, d, y_des[:, i], DESIRED, "desired")
        plot(ax, d, y[:, i], ACTUAL, "actual")
        min_span(ax, 0.01)  # 1 cm, 0.01 rad: a held coordinate is a flat line (pose_error.png has the error)
    return finish(fig, axes, POSE_LABELS, panels=panels)


def fig_pose_error(d: FigureLog, title: str, opts: Options):
    err = d.get("y_des", (6,)) - d.get("y", (6,))
    with np.errstate(invalid="ignore"):  # NaN rows (no data) stay NaN
        err[:, 3:] = wrap_angle(err[:, 3:])
    err *= 1e3  # mm and mrad: the errors are small
    rows, cols = grid_shape(6, opts)
    fig, axes = new_figure(
        rows, cols, "pose error y_des − y in the task frame (angles wrapped to (−π, π])", title, opts
    )
    panels = _oat_panels(axes, rows, cols)
    free = not_position_controlled(opts.controller, d)
    after = d.mode >= 1
    transient = transient_mask(d, opts.settle_time)
    for i, ax in enumerate(panels):
        ax.axhline(0.0, color="k", linewidth=0.5)
        if i in free:
            plot(ax, d, np.where(after, np.nan, err[:, i]), ACTUAL, "error y_des − y")
            plot(ax, d, np.where(after, err[:, i], np.nan), dict(ACTUAL, color="0.6"), free[i])
            ax.set_facecolor("0.95")
        else:
            plot(ax, d, err[:, i], ACTUAL, "error y_des − y")
        steady_ylim(ax, d, [err[:, i]], transient, "mm" if i < 3 else "mrad")
    labels = [f"error {lab.replace('(m)', '(mm)').replace('(rad)', '(mrad)')}" for lab in POSE_LABELS]
    return finish(fig, axes, labels, panels=panels)


def not_position_controlled(controller, d: FigureLog) -> dict[int, str]:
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
