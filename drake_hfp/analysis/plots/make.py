"""The figures of a run: which are drawn, in what style, and their files (the figures: drake_hfp.analysis.plots)."""

from __future__ import annotations

import pathlib
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from drake_hfp.analysis.metrics import settled_end
from drake_hfp.analysis.plots.alignment import fig_alignment
from drake_hfp.analysis.plots.contact import fig_contact
from drake_hfp.analysis.plots.force import fig_force
from drake_hfp.analysis.plots.log_view import FigureLog
from drake_hfp.analysis.plots.options import Options
from drake_hfp.analysis.plots.pose import fig_pose, fig_pose_error
from drake_hfp.analysis.plots.surfaces import fig_profile, fig_sphere, surface_figures
from drake_hfp.analysis.plots.torques import fig_torques
from drake_hfp.common.figure_files import DEFAULT_DPI, check_format, check_size

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["make_figures", "build_figures", "KINDS", "FIGURE_NAMES", "save_figure", "COMMON_RC", "PAPER_RC"]

#: Accepted values of ``kind``: "auto" decides from ``surface``; "none" adds no surface figure.
KINDS = ("auto", "parabola", "sphere", "none")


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
    data = FigureLog(log)
    limits = None if torque_limits is None else np.asarray(torque_limits, dtype=float).reshape(-1)
    end = settled_end(log, controller) if all(key in log for key in ("mode", "p_TC", "in_contact")) else None
    opts = Options(size=size, settle_time=settle_time, torque_limits=limits, controller=controller, settled_end=end)
    parabola, sphere = surface_figures(kind, surface)
    builders = [
        ("pose", ("y", "y_des"), fig_pose),
        ("pose_error", ("y", "y_des"), fig_pose_error),
        ("force_task", ("f_T",), lambda d, t, o: fig_force(d, t, o, "f_T", "task")),
        ("force_tool", ("f_C",), lambda d, t, o: fig_force(d, t, o, "f_C", "tool")),
        ("torques", ("tau",), fig_torques),
    ]
    if data.has("in_contact") and data.in_contact.any():
        builders.append(("alignment", ("tool_z_T", "surface_normal_T"), fig_alignment))
        builders.append(("contact", ("push_true", "f_des", "contact_force_T", "surface_normal_T"), fig_contact))
    if parabola is not None:
        builders.append(("profile", ("p_TC",), lambda d, t, o: fig_profile(d, t, o, parabola)))
    if sphere is not None:
        builders.append(("sphere_metric", (), lambda d, t, o: fig_sphere(d, t, o, sphere)))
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
