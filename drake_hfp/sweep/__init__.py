"""Sweeps and studies: many runs of one scenario, one summary table.

A sweep file is one YAML mapping of the typed fields of :class:`SweepSpec`,
loaded with Drake's ``yaml_load_typed`` after the same strict schema check as a
scenario (an unknown key or a wrong type is one :class:`SweepError` naming the
file and the field)::

    description: "force error vs the ball's stiffness"
    scenario: parabola                 # a scenario name, or a path relative to this file
    overrides: [duration=13.0]         # applied to every point
    seed: 0                            # the sweep seed (each point's seed derives from it)
    grid:                              # the Cartesian product of these lists
      ball.hydroelastic_modulus: [1e5, 1e6, 1e7]
      controller.force.kpf: [0.1, 0.2]
    monte_carlo:                       # and/or random draws
      points: 50
      vary:
        controller_model.tool_mass_scale: {uniform: [0.8, 1.2]}
        controller_model.link_mass_scale: {uniform_each: [0.8, 1.2]}
    metrics: [force_error_rms_N, misalignment_max_deg, window_0.force_error_rms_N]
    figures:
      - {x: ball.hydroelastic_modulus, y: force_error_rms_N, group_by: controller.force.kpf, logx: true}

Points, in order: the grid's Cartesian product with the keys in file order and
the *last* key varying fastest (as :func:`itertools.product`); with Monte Carlo
as well, every grid point is repeated for the ``points`` draws (draw j varies
fastest). Point i is named ``point_{i:04d}``. Grid values are numbers, booleans
or strings; a string is YAML text given verbatim to the override, so a list
value is written as a string: ``sensor.noise_std: ["[0.1, 0.1, 0.2, 0, 0, 0]"]``.
Numbers are written as Python's float() reads them (``1e5``, ``2.5e-3``) for a
float field.
A grid key ``a+b`` links keys: each value is given to both (e.g.
``ball.friction+surfaces[0].material.friction: [0.1, 0.3]``, so that Drake's
combined friction 2 μ₁μ₂ / (μ₁ + μ₂) is the value itself).

Monte Carlo draw j of every key comes from ``numpy.random.default_rng([seed,
j])`` (keys in file order): ``uniform: [lo, hi]``, ``normal: [mean, std]``, and
``uniform_each`` / ``normal_each`` drawing every entry of a list-valued key
independently (the list's length is that of the scenario's value).

Each point's scenario gets ``seed`` and ``sensor.seed`` set to
``SeedSequence([sweep seed, i]).generate_state(1)[0]`` (before the sweep's
overrides, so ``overrides`` or the grid can fix them), ``outputs.progress`` and
``outputs.meshcat`` off and ``outputs.figures`` as ``point_figures``. Every
point's scenario is loaded and checked before anything runs. Results therefore
depend on the spec only, not on the executor or the order points finish in.

The output folder holds ``points/point_XXXX/`` (normal run folders),
``summary.csv`` (one row per point: ``point``, ``seed``, the varied values,
``status``, the chosen metrics, ``reason``; floats written with ``repr``, so
equal runs give byte-identical files), ``timing.csv`` (wall times: machine
dependent, kept out of the summary), ``sweep.json`` (spec, points, versions,
executor) and one PNG per entry of ``figures``. It is written into a temporary
folder beside the target and renamed into place when complete.

A point's status is ``completed``, ``aborted`` (a safety limit stopped it: a
result) or ``error`` (an exception; its message is the row's ``reason`` and
``error.txt`` in its folder has the traceback); no point stops the sweep.

Executors: a local process pool (``spawn``: Drake is not fork-safe, each worker
imports drake_hfp itself), or Dask (``scheduler``: an address given to
``distributed.Client``, or ``"local"`` for a ``LocalCluster``). The point
function :func:`run_point` takes plain data only, so it pickles to Dask
workers; a remote cluster's workers must see ``out_dir`` (shared file system).

The package's modules, whose names this one re-exports: the file's typed fields
(:mod:`~drake_hfp.sweep.spec`), loading and checking it
(:mod:`~drake_hfp.sweep.loading`), the points (:mod:`~drake_hfp.sweep.points`),
the executors (:mod:`~drake_hfp.sweep.executors`), summary.csv, timing.csv and
sweep.json (:mod:`~drake_hfp.sweep.tables`), the summary figures
(:mod:`~drake_hfp.sweep.figures`) and the console (:mod:`~drake_hfp.sweep.console`);
:func:`run_sweep` is here.
"""

import pathlib
import time

from drake_hfp.exceptions import DrakeHfpError
from drake_hfp.output_folder import atomic_output_folder
from drake_hfp.progress import Progress
from drake_hfp.resources import STUDIES_DIR
from drake_hfp.sweep.console import format_table, show_point_done, sweep_progress_text
from drake_hfp.sweep.executors import default_workers, import_distributed, run_dask, run_local, run_point
from drake_hfp.sweep.figures import metric_label, redraw_figures, summary_figure, write_figures
from drake_hfp.sweep.loading import load_sweep
from drake_hfp.sweep.points import expand_points, monte_carlo_values, point_seed
from drake_hfp.sweep.spec import (
    DEFAULT_METRICS,
    TIMING_METRICS,
    Distribution,
    MonteCarloConfig,
    Sweep,
    SweepError,
    SweepFigure,
    SweepPoint,
    SweepResult,
    SweepSpec,
    figure_name,
)
from drake_hfp.sweep.tables import read_summary, summary_row, write_csv, write_sweep_json

__all__ = [
    "SweepError",
    "Distribution",
    "MonteCarloConfig",
    "SweepFigure",
    "SweepSpec",
    "SweepPoint",
    "Sweep",
    "DEFAULT_METRICS",
    "TIMING_METRICS",
    "STUDIES_DIR",
    "load_sweep",
    "run_sweep",
    "run_point",
    "SweepResult",
    "expand_points",
    "monte_carlo_values",
    "point_seed",
    "metric_label",
    "summary_figure",
    "redraw_figures",
    "read_summary",
    "write_csv",
    "figure_name",
    "format_table",
    "sweep_progress_text",
    "show_point_done",
]


def run_sweep(
    sweep: Sweep | str | pathlib.Path,
    out_dir,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    overwrite: bool = False,
    quiet: bool = False,
) -> SweepResult:
    """Runs every point of a sweep and writes the sweep folder (module docstring).

    Args:
        sweep: a loaded :class:`Sweep`, or a sweep name or file (:func:`load_sweep`).
        out_dir: the sweep folder to create.
        workers: local processes (pool or LocalCluster); default the usable cores.
        scheduler: None for the local pool; a Dask scheduler address; "local"
            for a Dask LocalCluster of ``workers`` processes.
        overwrite: replace an existing folder.
        quiet: no progress or table on the console.

    Returns:
        The folder and the summary rows, sorted by point.
    """
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    if workers is not None and workers < 1:
        raise DrakeHfpError(f"--workers must be >= 1; got {workers}")
    workers = min(workers or default_workers(), len(sweep.points))
    if scheduler is not None:
        import_distributed()
    out_dir = pathlib.Path(out_dir)
    results: dict[str, dict] = {}
    progress = None if quiet else Progress(len(sweep.points))

    def on_done(name: str, result: dict) -> None:
        results[name] = result
        if progress is not None:
            show_point_done(progress, results, name)

    start = time.perf_counter()
    with atomic_output_folder(out_dir, overwrite) as folder:
        tmp = folder.tmp
        jobs = {p.name: (sweep.scenario, p.overrides, str((tmp / "points" / p.name).resolve())) for p in sweep.points}
        (tmp / "points").mkdir()
        folder.keep_if_interrupted = True  # the points that ran are kept in <out>.incomplete
        if scheduler is None:
            executor = run_local(jobs, workers, on_done)
        else:
            executor = run_dask(jobs, scheduler, workers, on_done)
        if progress is not None:
            progress.close()
        rows = _write_sweep_outputs(tmp, sweep, results, executor, time.perf_counter() - start)
    if not quiet:
        print(format_table(sweep.columns, rows))
    return SweepResult(out_dir, rows)


def _write_sweep_outputs(tmp: pathlib.Path, sweep: Sweep, results: dict, executor: str, wall: float) -> list[dict]:
    """summary.csv, timing.csv, sweep.json and the figures; returns the summary rows."""
    ordered = [p for p in sweep.points if p.name in results]
    rows = [summary_row(sweep, p, results[p.name]) for p in ordered]
    write_csv(tmp / "summary.csv", sweep.columns, rows)
    timing = [
        {
            "point": p.name,
            "wall_time_s": results[p.name]["wall_time_s"],
            "sim_wall_time_s": results[p.name]["metrics"].get("wall_time_s"),
            "real_time_factor": results[p.name]["metrics"].get("real_time_factor"),
        }
        for p in ordered
    ]
    write_csv(tmp / "timing.csv", ["point", "wall_time_s", "sim_wall_time_s", "real_time_factor"], timing)
    by_name = {row["point"]: row for row in rows}
    write_sweep_json(tmp / "sweep.json", sweep, by_name, executor, wall)
    write_figures(tmp, sweep, rows)
    return rows
