"""Run a scenario: simulate, log every control step, compute metrics, write the run folder.

A run folder holds ``log.npz`` (keys documented in :data:`LOG_KEYS`),
``metrics.json``, the thesis-style PNG figures, ``meshcat.html`` (a recorded,
replayable 3-D animation) and ``scenario.yaml`` (the file that produced it, with
the overrides applied listed at its top). It is written into a temporary
folder beside the target and renamed into place only when complete; a run
stopped by a safety limit is still complete (``"status": "aborted"``); an
interrupted one (Ctrl-C) is renamed to ``<out>.incomplete`` with what was
logged.

The run plans, then builds its station (:func:`drake_hfp.station.build_diagram`), and the parts have
modules of their own: the simulator loop (:mod:`drake_hfp.run.loop`), the log's arrays and log.npz
(:mod:`drake_hfp.run.log`), the run folder's files (:mod:`drake_hfp.run.outputs`)
and its atomic writing (:mod:`drake_hfp.run.folder`). The wall time of each
part is threaded through them in one ``timing`` dict (:func:`simulate`).
"""

import contextlib
import dataclasses
import logging
import pathlib
import time

from drake_hfp.run.folder import atomic_output_folder
from drake_hfp.run.loop import RunOutcome, headless_meshcat, make_simulator, run_simulation
from drake_hfp.run.outputs import figure_processes, write_metrics, write_outputs
from drake_hfp.scenario.schema import Scenario
from drake_hfp.station import build_diagram

__all__ = ["RunResult", "simulate"]

#: Where a run's warnings go (the reach check before it, the joint-limit events after it);
#: ``drake-hfp`` prints them to stderr as ``drake-hfp: warning: ...``.
LOGGER = logging.getLogger("drake_hfp")


@dataclasses.dataclass
class RunResult:
    """What a run produced."""

    out_dir: pathlib.Path
    status: str
    reason: str
    metrics: dict
    # Wall time of the run's parts, s (as metrics.json's "timing_s"; see :func:`simulate`).
    timing: dict = dataclasses.field(default_factory=dict)


def _warn(lines, quiet: bool) -> None:
    for line in [] if quiet else lines:
        LOGGER.warning(line)


def _outputs_warnings(scenario: Scenario) -> list[str]:
    """A resolution set for vector figures (outputs.figure_dpi with svg or pdf): it is ignored."""
    from drake_hfp.common.figure_files import DEFAULT_DPI, ignored_dpi_warning

    outputs = scenario.outputs
    if not outputs.figures or outputs.figure_dpi == DEFAULT_DPI:
        return []
    warning = ignored_dpi_warning(outputs.figure_format, outputs.figure_dpi, "outputs.figure_dpi")
    return [warning] if warning else []


def simulate(
    scenario: Scenario,
    out_dir,
    *,
    overwrite: bool = False,
    quiet: bool = False,
    progress: bool = True,
    meshcat: bool | None = None,
    timing: dict | None = None,
) -> RunResult:
    """Simulates a scenario and writes its run folder (see the module docstring).

    Args:
        scenario: a loaded scenario (:func:`drake_hfp.scenario.loading.load_scenario`).
        out_dir: the run folder to create.
        overwrite: replace an existing folder.
        quiet: no progress output, and no warnings (they are in metrics.json's ``warnings`` all the same;
            otherwise they go to the ``drake_hfp`` logger).
        progress: False: no progress output, the warnings on the logger all the same (``drake-hfp run
            --quiet``).
        meshcat: record Meshcat (None: the scenario's ``outputs.meshcat``).
        timing: the caller's own timings to record with the run's (``drake-hfp run`` gives its
            ``imports_s``); not changed.

    Returns:
        The folder, the status ("completed" or "aborted" by a safety limit),
        the reason, the metrics, and the wall time of the run's parts, s
        (``timing``, also metrics.json's ``timing_s``): ``build_s`` (the
        diagram), ``initialize_s`` (``Simulator.Initialize``: the control step's
        compile on a first run), ``simulation_s`` (from there to the run's end:
        metrics.json's ``wall_time_s``, over which ``real_time_factor`` is taken), ``log_s`` (the log's arrays from the
        loggers), then, side by side, ``figures_s`` (drawn in other processes
        where the platform forks, :func:`drake_hfp.analysis.figure_processes.drawing_figures`),
        ``log_write_s`` (compressing log.npz, in a thread), ``metrics_s`` and
        ``meshcat_html_s`` (here); ``log_wait_s`` and ``figures_wait_s`` (the
        waits for the thread and the figures at the end), ``outputs_s`` (from
        the log's arrays to the last file) and ``total_s`` (this call); the
        caller's entries first.
    """
    start = time.perf_counter()
    timing = dict(timing or {})
    out_dir = pathlib.Path(out_dir)
    with atomic_output_folder(out_dir, overwrite) as folder, contextlib.ExitStack() as stack:
        use_meshcat = scenario.outputs.meshcat if meshcat is None else meshcat
        built = build_diagram(scenario, meshcat=headless_meshcat() if use_meshcat else None)
        timing["build_s"] = time.perf_counter() - start
        # Started after the build (numba's first use included), so that their import of matplotlib overlaps
        # the simulation and not the start-up.
        figures = stack.enter_context(figure_processes(scenario))
        warnings = list(built.warnings) + _outputs_warnings(scenario)
        _warn(warnings, quiet)
        simulator = make_simulator(built, scenario)
        try:
            outcome = run_simulation(built, scenario, simulator=simulator, quiet=quiet or not progress, timing=timing)
        except KeyboardInterrupt:
            stopped = RunOutcome("interrupted", "interrupted by the user", 0.0, simulator.get_context())
            metrics = write_outputs(folder.tmp, built, scenario, stopped, out_dir.name, timing, warnings, figures)
            write_metrics(folder.tmp, metrics, timing)
            folder.keep_if_interrupted = True
            raise
        timing["simulation_s"] = outcome.wall
        metrics = write_outputs(folder.tmp, built, scenario, outcome, out_dir.name, timing, warnings, figures)
        timing["total_s"] = time.perf_counter() - start
        write_metrics(folder.tmp, metrics, timing)
    _warn(metrics["warnings"][len(warnings) :], quiet)  # the joint-limit events, once the run is done
    status, reason = outcome.status, outcome.reason
    return RunResult(out_dir, status, reason, metrics, timing)
