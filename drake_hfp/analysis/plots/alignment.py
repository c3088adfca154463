"""alignment.png: tool z against the inward surface normal, and the angle between them."""

from __future__ import annotations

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
    plot_window,
    settled_title,
    settled_window,
    steady_ylim,
    transient_mask,
)

__all__ = ["fig_alignment"]


def fig_alignment(d: FigureLog, title: str, opts: Options):
    from drake_hfp.analysis.metrics import angle_between_deg

    z = d.get("tool_z_T", (3,))
    inward = -d.get("surface_normal_T", (3,))
    angle = angle_between_deg(z, inward)
    settle_time = opts.settle_time
    settled = None if opts.narrow else settled_window(d, settle_time, opts.settled_end)
    rows = 5 if settled else 4
    fig, axes = new_figure(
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
        plot(ax, d, inward[:, i], DESIRED, "inward normal −n")
        plot(ax, d, z[:, i], ACTUAL, "tool z")
    plot(axes[3, 0], d, angle, dict(ACTUAL, color="tab:green"), "misalignment ∠(tool z, −n)")
    for ax in axes[:4, 0]:
        events(ax, d)
    steady_ylim(axes[3, 0], d, [angle], transient_mask(d, settle_time), "°")
    angle_label = "∠ (°)" if opts.paper else "misalignment (°)"
    labels = [f"{a} component" if not opts.paper else a for a in AXES] + [angle_label]
    if settled:
        start, index = settled
        plot_window(axes[4, 0], d, index, angle, dict(ACTUAL, color="tab:green"), "misalignment ∠(tool z, −n)")
        settled_title(axes[4, 0], start, settle_time, opts.settled_end)
        labels.append(angle_label)
    for ax in axes[3:, 0]:
        ax.set_xlabel("time (s)")
    return finish(fig, axes, labels)
