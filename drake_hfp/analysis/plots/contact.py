"""contact.png: push and normal force, the angles of tool z, the force axis and the contact force, the path error."""

from __future__ import annotations

import numpy as np

from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.panels import (
    ACTUAL,
    DESIRED,
    events,
    finish,
    new_figure,
    plot,
    plot_window,
    settled_title,
    settled_window,
    steady_ylim,
    transient_mask,
)

__all__ = ["fig_contact"]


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


def _contact_curves(d: FigureLog):
    """(force curves, angle curves, path error (N, 3) mm or None) of contact.png: name, per-sample values, style."""
    from drake_hfp.analysis.metrics import angle_between_deg, task_plane_path_error

    inward = -d.get("surface_normal_T", (3,))
    F = d.get("contact_force_T", (3,))
    axis = d.get("force_axis_T", (3,)) if d.has("force_axis_T") else d.get("tool_z_T", (3,))
    with np.errstate(invalid="ignore"):
        normal_force = -np.sum(F * inward, axis=1)
    forces = [
        ("push (true)", d.get("push_true", ()), ACTUAL),
        ("normal force F·n", normal_force, dict(ACTUAL, color="tab:purple", linestyle="-.")),
    ]
    angles = []
    if d.has("tool_z_T"):
        angles.append(("∠(z, −n)", angle_between_deg(d.get("tool_z_T", (3,)), inward), dict(ACTUAL, color="tab:green")))
    angles += [
        ("∠(d, −n)", angle_between_deg(axis, inward), dict(ACTUAL, color="tab:olive", linestyle="--")),
        ("∠(F, d)", angle_between_deg(-F, axis), dict(ACTUAL, color="tab:brown", linestyle=(0, (4, 1, 1, 1)))),
    ]
    path = None
    if all(d.has(k) for k in ("y_des", "p_TC")):
        pose = {"y_des": d.get("y_des", (6,)), "p_TC": d.get("p_TC", (3,))}
        path = 1e3 * np.where(d.in_contact[:, None], task_plane_path_error(pose, np.array([0.0, 0.0, 1.0])), np.nan)
    return forces, angles, path


_PATH_STYLES = (
    ("path error along task x", dict(ACTUAL, color="tab:blue")),
    ("path error along task y", dict(ACTUAL, color="tab:cyan", linestyle="--")),
)


def fig_contact(d: FigureLog, title: str, opts: Options):
    """Contact quality: push and normal force against f_des, the angles of tool z (z), the force axis (d) and
    the contact force (F), the task-plane path error; with a settled window, its errors at their own scale in
    a second column. The whole-run panels' y limits leave the impact transient out (its peak marked)."""
    force_curves, angle_curves, path = _contact_curves(d)
    f_des = d.get("f_des", ())
    forces = _distinct_curves(force_curves, d.in_contact, 0.01)
    angles = _distinct_curves(angle_curves, d.in_contact, 0.05)
    settle_time = opts.settle_time
    settled = None if opts.narrow else settled_window(d, settle_time, opts.settled_end)
    cols = 2 if settled else 1
    fig, axes = new_figure(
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
    transient = transient_mask(d, settle_time)
    plot(axes[0, 0], d, f_des, DESIRED, "f_des")
    for label, y, style in forces:
        plot(axes[0, 0], d, y, style, label)
    steady_ylim(axes[0, 0], d, [f_des] + [y for _, y, _ in forces], transient, "N")
    for label, y, style in angles:
        plot(axes[1, 0], d, y, style, label)
    steady_ylim(axes[1, 0], d, [y for _, y, _ in angles], transient, "°")
    if path is not None:
        for k, (label, style) in enumerate(_PATH_STYLES):
            plot(axes[2, 0], d, path[:, k], style, label)
        steady_ylim(axes[2, 0], d, [path[:, 0], path[:, 1]], transient, "mm")
    for ax in axes[:, 0]:
        events(ax, d)
    labels = (
        ["force (N)", "∠ (°)", "path (mm)"] if opts.paper else ["force (N)", "angle to −n, d (°)", "path error (mm)"]
    )
    if settled:
        start, index = settled
        window = d.t >= start  # the curves that coincide there are drawn once
        forces = _distinct_curves(force_curves, window, 0.001)
        angles = _distinct_curves(angle_curves, window, 0.05)
        axes[0, 0].set_title("whole run", fontsize="medium")
        settled_title(axes[0, 1], start, settle_time, opts.settled_end)
        for label, y, style in forces:
            plot_window(axes[0, 1], d, index, f_des - y, style, f"f_des − {label}")
        axes[0, 1].axhline(0.0, color="k", linewidth=0.5)
        for label, y, style in angles:
            plot_window(axes[1, 1], d, index, y, style, label)
        if path is not None:
            for k, (label, style) in enumerate(_PATH_STYLES):
                plot_window(axes[2, 1], d, index, path[:, k], style, label)
        right = (
            ["error (N)", "∠ (°)", "path (mm)"] if opts.paper else ["force error (N)", "angle (°)", "path error (mm)"]
        )
        labels = [lab for pair in zip(labels, right) for lab in pair]
    return finish(fig, axes, labels)
