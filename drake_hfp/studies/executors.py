"""Running a sweep's points: one point (:func:`run_point`, plain data in and out), a local process pool, Dask.

Each executor calls ``on_done(point name, result dict)`` as points finish.
"""

import concurrent.futures
import json
import multiprocessing
import os
import pathlib
import time
import traceback

from drake_hfp.common.errors import DrakeHfpError
from drake_hfp.scenario.loading import load_scenario

__all__ = ["run_point", "default_workers", "run_local", "import_distributed", "run_dask"]


def run_point(scenario: str, overrides: list[str], out_dir: str) -> dict:
    """Simulates one point into its run folder ``out_dir``; never raises for a failing run.

    Args:
        scenario: a scenario name or an absolute scenario file path.
        overrides: the point's ``key=value`` overrides.
        out_dir: the run folder to create.

    Returns:
        ``{"status", "reason", "metrics", "wall_time_s"}``: status "completed",
        "aborted" (a safety limit) or "error" (an exception; reason is its
        message, ``out_dir/error.txt`` the traceback).
    """
    start = time.perf_counter()
    try:
        from drake_hfp.run.simulate import simulate

        result = simulate(load_scenario(scenario, overrides), out_dir, quiet=True, meshcat=False)
        status, reason, metrics = result.status, result.reason, json.loads(json.dumps(result.metrics))
    except Exception as error:  # a failing point is a row of the table, not the end of the sweep
        status, reason, metrics = "error", f"{type(error).__name__}: {error}", {}
        folder = pathlib.Path(out_dir)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "error.txt").write_text(traceback.format_exc())
    return {"status": status, "reason": reason, "metrics": metrics, "wall_time_s": time.perf_counter() - start}


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_local(jobs: dict, workers: int, on_done) -> str:
    """A process pool with the spawn context (each worker imports drake_hfp afresh)."""
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_point, *args): name for name, args in jobs.items()}
        try:
            for future in concurrent.futures.as_completed(futures):
                on_done(futures[future], _future_result(future))
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return f"local process pool, {workers} workers (spawn)"


def _future_result(future) -> dict:
    """The point's result; a worker that died (or a lost Dask task) is an error row."""
    try:
        return future.result()
    except Exception as error:
        return {
            "status": "error",
            "reason": f"worker failed: {type(error).__name__}: {error}",
            "metrics": {},
            "wall_time_s": None,
        }


def import_distributed():
    try:
        import distributed
    except ImportError:
        raise DrakeHfpError(
            "--scheduler needs Dask: pip install 'drake_hfp[sweep]' "
            "(dask[distributed]); without --scheduler the sweep uses a local process pool"
        ) from None
    return distributed


def run_dask(jobs: dict, scheduler: str, workers: int, on_done) -> str:
    """Submits run_point to a Dask cluster: an address, or "local" for a LocalCluster of processes."""
    import logging

    distributed = import_distributed()
    cluster = None
    try:
        if scheduler == "local":
            cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = distributed.Client(cluster)
            where = f"Dask LocalCluster, {workers} worker processes"
        else:
            client = distributed.Client(scheduler)
            where = f"Dask scheduler {scheduler}"
    except OSError as error:
        if cluster is not None:
            cluster.close()
        raise DrakeHfpError(f"cannot reach the Dask scheduler {scheduler}: {error}") from None
    try:
        futures = {
            client.submit(run_point, *args, key=f"drake-hfp-{name}-{os.getpid()}-{time.time_ns()}", pure=False): name
            for name, args in jobs.items()
        }
        for future in distributed.as_completed(list(futures)):
            on_done(futures[future], _future_result(future))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return where
