"""run_sweep: a sweep file's points run, its outputs written (the file format: drake_hfp.studies)."""

import pathlib
import time

from drake_hfp.common.errors import DrakeHfpError
from drake_hfp.run.folder import atomic_output_folder
from drake_hfp.run.progress import Progress
from drake_hfp.studies.console import format_table, show_point_done
from drake_hfp.studies.executors import default_workers, import_distributed, run_dask, run_local
from drake_hfp.studies.figures import write_figures
from drake_hfp.studies.loading import load_sweep
from drake_hfp.studies.spec import (
    Sweep,
    SweepResult,
)
from drake_hfp.studies.tables import summary_row, write_csv, write_sweep_json

__all__ = ["run_sweep"]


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
