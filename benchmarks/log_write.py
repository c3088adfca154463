#!/usr/bin/env python3
"""What writing log.npz costs: :func:`drake_hfp.run.log_file.write_npz` on the arrays of a run's log.

Reads a run folder's ``log.npz`` (the stored arrays), writes them again with
one compressing thread and with the default pool, alternated ``--reps`` times,
and prints the wall and CPU time of each (min and median, s) and the file's
size. Nothing here asserts a time.

    python benchmarks/log_write.py runs/parabola/log.npz [--reps 5]
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

import numpy as np

from drake_hfp.run.log_file import default_workers, write_npz


def time_write(arrays: dict, path: pathlib.Path, workers: int) -> tuple[float, float]:
    """(wall, CPU) seconds of one write_npz."""
    wall, cpu = time.perf_counter(), time.process_time()
    write_npz(path, arrays, workers=workers)
    return time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log", type=pathlib.Path, help="a run folder's log.npz")
    parser.add_argument("--reps", type=int, default=5)
    args = parser.parse_args(argv)
    with np.load(args.log) as data:
        arrays = {key: data[key] for key in data.files}
    raw = sum(a.nbytes for a in arrays.values())
    counts = sorted({1, default_workers()})
    runs = {n: [] for n in counts}
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "log.npz"
        for _ in range(args.reps):
            for n in counts:
                runs[n].append(time_write(arrays, path, n))
        size = path.stat().st_size
    print(f"{args.log}: {raw / 1e6:.1f} MB of arrays -> {size / 1e6:.2f} MB; load {os.getloadavg()[0]:.2f}")
    for n, times in runs.items():
        walls, cpus = [w for w, _ in times], [c for _, c in times]
        print(
            f"  {n} thread(s): wall {min(walls):.2f} s min, {statistics.median(walls):.2f} median; "
            f"CPU {min(cpus):.2f} s min, {statistics.median(cpus):.2f} median"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
