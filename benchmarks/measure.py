"""How the benchmark measures: the machine, the load, medians, a controller's cost per update.

Shared by the contenders (free motion), the scenario runs and the report.
"""

import contextlib
import datetime
import hashlib
import math
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np

# Every scenario the benchmark runs: no figures, no progress line.
SCENARIO_BASE = ["outputs.figures=false", "outputs.progress=false"]


def bench_scenario(name: str, overrides=()):
    """A named scenario as the benchmark runs it (SCENARIO_BASE, then ``overrides``)."""
    from drake_hfp.scenario.loading import load_scenario

    return load_scenario(name, SCENARIO_BASE + list(overrides))


def note(message: str, quiet: bool = False) -> None:
    """A progress line on stderr (none when ``quiet``)."""
    if not quiet:
        print(message, file=sys.stderr, flush=True)


def median(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.median(xs) if xs else None


def stats(xs) -> dict:
    xs = [float(x) for x in xs]
    if not xs:
        return {"median": None, "min": None, "max": None, "n": 0}
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "n": len(xs)}


# ---------------------------------------------------------------------------
# Machine and code identification


def machine_info() -> dict:
    from importlib.metadata import version

    import drake_hfp

    cpu_model = ""
    with contextlib.suppress(OSError):
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    try:
        drake_version = version("drake")
    except Exception:
        import pydrake

        drake_version = getattr(pydrake, "__version__", "unknown")
    return {
        "processor": platform.processor(),
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "drake": drake_version,
        "numpy": np.__version__,
        "drake_hfp": drake_hfp.__version__,
        "drake_hfp_source_sha256": source_digest(pathlib.Path(drake_hfp.__file__).parent),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def source_digest(package_dir: pathlib.Path) -> str:
    """sha256 over the package's .py files: which version of the controllers was measured."""
    h = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py")):
        h.update(str(path.relative_to(package_dir)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def load_average() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


# ---------------------------------------------------------------------------
# Controller cost per update: a perf_counter accumulator on one instance


class UpdateTimer:
    """Wraps a controller instance's ``_update`` (the work of its periodic discrete update).

    ``TorqueController._on_periodic`` (and the initialisation event) call
    ``self._update``; setting an attribute of that name on the instance shadows
    the class method for this instance only. :meth:`remove` restores it.
    """

    METHOD = "_update"

    def __init__(self, controller):
        controller = getattr(controller, "core", controller)  # an earlier version's controller Diagram: its core
        self.controller = controller
        self.samples: list[float] = []
        if not callable(getattr(controller, self.METHOD, None)):
            raise AttributeError(f"{type(controller).__name__} has no {self.METHOD}() to time")
        original = getattr(controller, self.METHOD)
        samples, clock = self.samples, time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return original(*args, **kwargs)
            finally:
                samples.append(clock() - t0)

        setattr(controller, self.METHOD, timed)

    def remove(self) -> None:
        with contextlib.suppress(AttributeError):
            delattr(self.controller, self.METHOD)

    def summary(self) -> dict:
        if not self.samples:
            return {
                "count": 0,
                "note": f"{type(self.controller).__name__}.{self.METHOD} was never called: "
                "the controller's update path changed; update UpdateTimer",
            }
        us = np.asarray(self.samples) * 1e6
        return {
            "count": int(us.size),
            "mean_us": float(us.mean()),
            "median_us": float(np.median(us)),
            "p90_us": float(np.percentile(us, 90)),
            "max_us": float(us.max()),
            "total_s": float(us.sum() * 1e-6),
        }


def timer_overhead_us(n: int = 20000) -> float:
    """Cost of the UpdateTimer wrapper itself (two perf_counter calls and a list append), µs."""

    class Dummy:
        def _update(self, *args):
            return None

    d = Dummy()
    bare = d._update
    t0 = time.perf_counter()
    for _ in range(n):
        bare(None)
    plain = time.perf_counter() - t0
    timer = UpdateTimer(d)
    wrapped = d._update
    t0 = time.perf_counter()
    for _ in range(n):
        wrapped(None)
    timed = time.perf_counter() - t0
    timer.remove()
    return max(0.0, (timed - plain) / n * 1e6)


def fmt(x, spec=".2f", none="–"):
    """x formatted with ``spec``, or ``none`` for None and non-finite numbers."""
    if x is None:
        return none
    if isinstance(x, float) and not math.isfinite(x):
        return none
    return format(x, spec)
