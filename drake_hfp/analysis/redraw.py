"""A run folder's figures drawn again from its log.npz (``drake-hfp plot``), in the run's own settings or others.

The run's scenario.yaml gives the surface, the figure format, resolution and size and the settled window;
``fmt``, ``dpi`` and ``size`` override them. A mistake is one DrakeHfpError naming the ``drake-hfp plot``
option (``--format``, ``--dpi``, ``--size``).
"""

import logging
import pathlib

import numpy as np

from drake_hfp.analysis.plots.make import make_figures
from drake_hfp.common.errors import DrakeHfpError
from drake_hfp.common.figure_files import DEFAULT_DPI, FORMATS, check_format, ignored_dpi_warning, parse_size
from drake_hfp.robots.config import Puma560
from drake_hfp.robots.loading import make_arm_plant
from drake_hfp.scenario.loading import load_scenario

__all__ = ["redraw_run_figures", "effort_limits_for_log"]


def redraw_run_figures(
    folder: pathlib.Path, *, fmt: str | None = None, dpi: float | None = None, size: str | None = None
) -> list[pathlib.Path]:
    """The figures of the run folder ``folder`` written again; returns their paths.

    Args:
        folder: a run folder (its log.npz; its scenario.yaml when there).
        fmt: png, svg or pdf (None: the run's).
        dpi: the PNG resolution (None: the run's).
        size: ``WxH`` in inches, the paper style (None: the run's).
    """
    log_path = folder / "log.npz"
    if not log_path.is_file():
        raise DrakeHfpError(f"{folder} has no log.npz (is it a run folder?)")
    with np.load(log_path) as data:
        log = {key: data[key] for key in data.files}
    surface, run_fmt, run_dpi, settle_time, run_size, controller = None, "png", 100.0, 2.0, None, None
    scenario = None
    if (folder / "scenario.yaml").is_file():  # the run's own surface, figure format and settled window
        scenario = load_scenario(folder / "scenario.yaml")
        surface = scenario.surfaces[0] if scenario.surfaces else None
        outputs, controller = scenario.outputs, scenario.controller
        run_fmt, run_dpi, settle_time = outputs.figure_format, outputs.figure_dpi, outputs.metrics.settle_time
        run_size = tuple(outputs.figure_size) or None
    fmt = fmt or run_fmt
    setting = "--dpi" if dpi is not None else "outputs.figure_dpi"
    dpi = dpi if dpi is not None else run_dpi
    try:
        check_format(fmt, dpi)
    except ValueError as error:
        raise DrakeHfpError(f"--dpi: {error}" if fmt in FORMATS else f"--format: {error}") from None
    if setting == "--dpi" or dpi != DEFAULT_DPI:
        warning = ignored_dpi_warning(fmt, dpi, setting)
        if warning:
            logging.getLogger("drake_hfp").warning(warning)
    if size is not None:
        try:
            run_size = parse_size(size)
        except ValueError as error:
            raise DrakeHfpError(f"--size: {error}") from None
    return make_figures(
        log,
        folder,
        title=folder.name,
        surface=surface,
        fmt=fmt,
        dpi=dpi,
        settle_time=settle_time,
        size=run_size,
        torque_limits=effort_limits_for_log(scenario, np.shape(log.get("tau", ()))),
        controller=controller,
    )


def effort_limits_for_log(scenario, tau_shape: tuple) -> list[float] | None:
    """The run's arm's joint effort limits, N m (the PUMA's without a scenario), when the log's ``tau`` has
    one column per joint (else None)."""
    robot = scenario.robot if scenario is not None else Puma560()
    folder = scenario.source_path.parent if scenario is not None and scenario.source_path is not None else None
    limits = [float(v) for v in make_arm_plant(robot, source_dir=folder).effort_limits()]
    return limits if len(tau_shape) == 2 and tau_shape[1] == len(limits) else None
