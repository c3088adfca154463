"""The processes that draw a run's figures (:func:`drake_hfp.analysis.plots.make_figures`) while the run goes on.

Drawing a figure is mostly matplotlib's ticks and text (≈ 0.2 s each, the
lines little), and importing matplotlib takes ≈ 0.8 s. :class:`FigureProcesses`
are forked processes that import it at once and draw the figures when given
the log (a run starts them before its simulation); :func:`drawing_figures`
draws in them, or in processes forked then, while the caller goes on (a run:
its metrics and the log's compression), on the platforms that fork.
"""

import contextlib
import multiprocessing
import os
import pathlib
import sys
import warnings
from collections.abc import Mapping

import numpy as np

from drake_hfp.analysis.plots.make import FIGURE_NAMES, make_figures

__all__ = ["FigureProcesses", "drawing_figures"]


def _fork_context():
    """multiprocessing's fork context where forking is the platform's way (Linux), else None.

    None also in a daemonic process (a pool's or a cluster's worker), which may not have children.
    """
    if not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods():
        return None
    if multiprocessing.current_process().daemon:
        return None
    return multiprocessing.get_context("fork")


def _available_cpus() -> int:
    with contextlib.suppress(AttributeError, OSError):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class FigureProcesses:
    """Forked processes that import matplotlib now and draw a run's figures when given its log.

    Start them before the work that makes the log (a run: before its
    simulation, which leaves the second CPU free), so that matplotlib's import
    is done when the figures are wanted; :meth:`draw` sends each process the
    log and its share of the figures. Where the platform does not fork, or
    with one CPU, there are no processes and :func:`drawing_figures` draws in
    the calling process. :meth:`close` ends unused processes.

    Args:
        processes: how many (default: the CPUs this process may use, at most 2).
    """

    def __init__(self, processes: int | None = None):
        context = _fork_context()
        n = min(2, _available_cpus()) if processes is None else processes
        self._workers = []
        if context is None or n < 2:
            return
        for _ in range(n):
            here, there = context.Pipe()
            worker = context.Process(target=_figure_process, args=(there,), daemon=True)
            worker.start()
            there.close()
            self._workers.append((here, worker))
        self._groups: list[list[str]] = []

    def __bool__(self) -> bool:
        return bool(self._workers)

    def draw(self, log: Mapping[str, np.ndarray], out_dir: pathlib.Path, **kwargs) -> None:
        """Sends each process the log and its figures (of :data:`FIGURE_NAMES`, split between them)."""
        n = len(self._workers)
        self._groups = [list(FIGURE_NAMES[i::n]) for i in range(n)]  # the heavy 2×3 figures in different groups
        data = {key: log[key] for key in (log.keys() if hasattr(log, "keys") else log)}
        for (connection, _), group in zip(self._workers, self._groups):
            try:
                connection.send((data, pathlib.Path(out_dir), kwargs, group))
            except (OSError, ValueError):
                pass  # a dead process: its figures are drawn again in wait()

    def wait(self) -> list[str]:
        """Waits for the processes; returns the figure names that were not drawn (a process failed)."""
        failed = []
        for (connection, worker), group in zip(self._workers, self._groups):
            try:
                ok = connection.recv()
            except (EOFError, OSError):
                ok = False
            if not ok:
                failed += group
            worker.join()
        self._workers = []
        return failed

    def close(self) -> None:
        """Ends processes that were not given a log."""
        for connection, worker in self._workers:
            with contextlib.suppress(OSError, ValueError):
                connection.send(None)
            worker.join(timeout=5)
            if worker.is_alive():
                worker.terminate()
        self._workers = []


def _figure_process(connection) -> None:
    """A drawing process: import matplotlib, wait for the log, draw its figures, report, exit."""
    ok = False
    try:
        import matplotlib.backends.backend_agg  # noqa: F401 (what this process is for: the import, ahead of time)
        import matplotlib.figure  # noqa: F401

        job = connection.recv()
        if job is not None:
            log, out_dir, kwargs, names = job
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the parent's own drawing of a failed group warns once
                make_figures(log, out_dir, only=set(names), **kwargs)
            ok = True
            connection.send(True)
    except BaseException:
        with contextlib.suppress(BaseException):
            connection.send(False)
    os._exit(0 if ok else 1)


@contextlib.contextmanager
def drawing_figures(
    log: Mapping[str, np.ndarray],
    out_dir: pathlib.Path,
    *,
    processes: int | None = None,
    workers: FigureProcesses | None = None,
    **kwargs,
):
    """Writes the figures of :func:`make_figures` while the ``with`` block runs; waits for them at its end.

    In ``workers`` (started earlier, see :class:`FigureProcesses`) or in
    ``processes`` processes forked now, which share the log without a copy;
    without any (no fork on this platform, one CPU) they are drawn in this
    process when the block ends. A figure whose process failed is drawn again
    here, so its error is raised here. The files are the same either way.
    Fork before starting threads of your own: only the forking thread lives on
    in the children.

    Args:
        log, out_dir, **kwargs: as :func:`make_figures` (``kind``, ``title``, ``surface``, ``size``,
            ``torque_limits``, ``controller``; picklable, for the processes).
        processes: how many processes to fork now (default: the CPUs this process may use, at most 2).
        workers: processes started earlier; they draw instead (and are used up).
    """
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if workers:
        workers.draw(log, out_dir, **kwargs)
        try:
            yield
        finally:
            failed = workers.wait()
        if failed:
            make_figures(log, out_dir, only=set(failed), **kwargs)
        return
    context = _fork_context()
    n = min(2, _available_cpus()) if processes is None else processes
    if context is None or n < 2:
        yield
        make_figures(log, out_dir, **kwargs)
        return
    groups = [FIGURE_NAMES[i::n] for i in range(n)]  # the heavy 2×3 figures land in different groups
    children = [
        context.Process(target=_draw_group, args=(log, out_dir, kwargs, group), daemon=True) for group in groups
    ]
    for child in children:
        child.start()
    try:
        yield
    finally:
        for child in children:
            child.join()
    failed = [name for child, group in zip(children, groups) if child.exitcode != 0 for name in group]
    if failed:
        make_figures(log, out_dir, only=set(failed), **kwargs)


def _draw_group(log, out_dir, kwargs, names) -> None:
    """A process forked by :func:`drawing_figures`: the figures ``names`` (exit status 1 on any error)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the parent's own drawing of a failed group warns once
            make_figures(log, out_dir, only=set(names), **kwargs)
    except BaseException:
        os._exit(1)
