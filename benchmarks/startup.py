#!/usr/bin/env python3
"""How long a ``drake-hfp`` process takes to start: ``--help``, ``list``, and a run up to its first step.

Each measurement is a whole fresh process, timed from just before it is
started (``time.monotonic``, the same clock in every process of the machine):

* ``help``: ``drake-hfp --help`` to its exit;
* ``list``: ``drake-hfp list`` to its exit;
* ``first_step``: ``drake-hfp run NAME --no-meshcat --quiet`` up to the end of
  its first simulation step (after numba's cache is warm: one run first). The
  process is this file's ``first-step`` command, which runs ``drake-hfp``'s own
  ``main`` with the run's monitor wrapped: at the first step it records the
  times and stops the run (no outputs are written). Its parts: ``python`` (to
  the first statement of the script: the interpreter and ``site``),
  ``imports`` (the modules ``drake-hfp run`` imports), ``setup`` (loading the
  scenario, building the diagram, starting the figure processes, the
  simulator's ``Initialize``) and ``step`` (the first step); and the
  process's own CPU time to its first step (less sensitive to a busy machine
  than the wall time; its children's not included).

The processes run in turn (help, list, first step, help, ...), ``--reps``
times; the minimum and median of each are printed and written to ``--out``
(default ``benchmarks/results/startup.json``). ``--profile`` also records the
first step's process with py-spy (``pip install py-spy``) and prints where its
time went: each module's import (inclusive), and the functions with the most
time of their own. Nothing here asserts a time.

    python benchmarks/startup.py [--reps 7] [--scenario table_tool_hybrid] [--profile]
"""

import argparse
import collections
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

_STARTED = time.monotonic()

BENCH_DIR = pathlib.Path(__file__).resolve().parent
DEFAULT_OUT = BENCH_DIR / "results" / "startup.json"


class _FirstStepDone(BaseException):
    """Raised by the wrapped monitor at the first step: ends the run through its own clean-up."""


def first_step_process(name: str, out_dir: str, extra: list[str]) -> dict:
    """Runs ``drake-hfp run NAME`` in this process until its first step; returns the times (monotonic s)."""
    times = {"python": _STARTED}
    from drake_hfp import cli
    from drake_hfp.run import loop as run_loop
    from drake_hfp.run import simulate

    times["imports"] = time.monotonic()
    monitor_class = run_loop.RunMonitor

    class FirstStepMonitor(monitor_class):
        def __call__(self, context):
            if context.get_time() > 0.0:
                times["step"] = time.monotonic()
                times["cpu"] = time.process_time()  # this process's CPU time (not its children's)
                raise _FirstStepDone
            times["setup"] = time.monotonic()  # Initialize() calls the monitor once at t = 0
            return super().__call__(context)

    run_loop.RunMonitor = FirstStepMonitor
    del simulate
    try:
        cli.main(["run", name, "--no-meshcat", "--quiet", "--overwrite", "--out", out_dir, *extra])
    except _FirstStepDone:
        pass
    return times


def _drake_hfp() -> list[str]:
    """The ``drake-hfp`` console script beside this interpreter, else ``python -m drake_hfp.cli``."""
    script = pathlib.Path(sys.executable).with_name("drake-hfp")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "drake_hfp.cli"]


def _first_step_command(name: str, out_dir: pathlib.Path, extra: list[str]) -> list[str]:
    return [
        sys.executable,
        str(pathlib.Path(__file__).resolve()),
        "first-step",
        name,
        "--run-out",
        str(out_dir),
        *extra,
    ]


def time_process(command: list[str]) -> tuple[float, str]:
    """Wall time of one process from just before its start to its exit (s), and its stdout."""
    start = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.monotonic() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} exited with {done.returncode}: {done.stderr[-2000:]}")
    return wall, done.stdout


def time_first_step(name: str, extra: list[str]) -> dict:
    """One first-step process: its parts, s (see the module doc)."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.monotonic()
        _, stdout = time_process(_first_step_command(name, pathlib.Path(tmp) / "run", extra))
    times = json.loads(stdout.strip().splitlines()[-1])
    if "step" not in times:
        raise RuntimeError(f"the run of {name} stopped before its first step")
    marks = ["python", "imports", "setup", "step"]
    parts, previous = {}, start
    for mark in marks:
        parts[f"{mark}_s"] = times[mark] - previous
        previous = times[mark]
    parts["first_step_s"] = times["step"] - start
    parts["first_step_cpu_s"] = times["cpu"]
    return parts


def summary(xs: list[float]) -> dict:
    return {"min": min(xs), "median": statistics.median(xs), "max": max(xs), "runs": xs}


def bench_startup(name: str, reps: int, extra: list[str]) -> dict:
    """``--help``, ``list`` and the first step, ``reps`` processes each in turn, after one warm-up of each."""
    help_runs, list_runs, step_runs = [], [], []
    time_process(_drake_hfp() + ["--help"])
    time_process(_drake_hfp() + ["list"])
    time_first_step(name, extra)  # numba's cache and the OS's file cache warm
    for rep in range(reps):
        print(f"[startup] round {rep + 1}/{reps}", file=sys.stderr, flush=True)
        help_runs.append(time_process(_drake_hfp() + ["--help"])[0])
        list_runs.append(time_process(_drake_hfp() + ["list"])[0])
        step_runs.append(time_first_step(name, extra))
    parts = {key: summary([run[key] for run in step_runs]) for key in step_runs[0]}
    return {
        "scenario": name,
        "extra": extra,
        "reps": reps,
        "load": os.getloadavg(),
        "help_s": summary(help_runs),
        "list_s": summary(list_runs),
        "first_step": parts,
    }


def startup_markdown(result: dict) -> str:
    """The start-up table of docs/performance.md."""
    rows = [
        ("`drake-hfp --help`", result["help_s"]),
        ("`drake-hfp list`", result["list_s"]),
        (f"`drake-hfp run {result['scenario']}` to its first step", result["first_step"]["first_step_s"]),
        ("… its CPU time (the process's own)", result["first_step"]["first_step_cpu_s"]),
    ]
    rows += [
        (f"… {label}", result["first_step"][key])
        for key, label in [
            ("python_s", "the interpreter"),
            ("imports_s", "imports"),
            ("setup_s", "load, build, Initialize"),
            ("step_s", "the first step"),
        ]
    ]
    load = ", ".join(f"{x:.2f}" for x in result["load"])
    lines = [
        f"Start-up, whole processes ({result['reps']} each, in turn, warm caches; load {load}):",
        "",
        "| process | min s | median s |",
        "|---|---:|---:|",
    ]
    lines += [f"| {label} | {s['min']:.3f} | {s['median']:.3f} |" for label, s in rows]
    return "\n".join(lines)


def _stack_frames(line: str) -> tuple[list[str], int]:
    stack, _, count = line.rpartition(" ")
    return stack.split(";"), int(count)


def _frame_file(frame: str) -> str:
    """The file of a py-spy frame ``function (path:line)``."""
    return frame.partition(" (")[2].rpartition(":")[0]


# Where a first-step process's time goes: the first category whose test a sample's frames pass.
PROFILE_CATEGORIES = [
    ("scipy.linalg, imported by numba's BLAS check on its first use", lambda f: _in_module(f, "scipy/")),
    ("numba's first use: its target context and the cached kernels loaded", lambda f: _calls(f, "_compile_for_args")),
    ("import numba", lambda f: _in_module(f, "numba/")),
    ("import pydrake", lambda f: _in_module(f, "pydrake/")),
    ("the other imports (drake_hfp, numpy, yaml, ...)", lambda f: any(x.startswith("<module> (") for x in f[1:])),
    ("Drake parsing the robot's SDF (twice: the scene and the controllers' model)", lambda f: _calls(f, "add_puma560")),
    ("the rest of the diagram's build, loading the scenario", lambda f: _calls(f, "build_diagram", "load_scenario")),
    ("Simulator, Initialize, the first step", lambda f: _calls(f, "run_simulation")),
    ("the rest (argument parsing, the figure processes' start, the run folder)", lambda f: True),
]


def _in_module(frames: list[str], prefix: str) -> bool:
    return any(f.startswith("<module> (") and _frame_file(f).startswith(prefix) for f in frames)


def _calls(frames: list[str], *names: str) -> bool:
    return any(f.partition(" (")[0].rpartition(".")[2] in names for f in frames)


def profile_first_step(name: str, extra: list[str], rate: int = 500, top: int = 10) -> dict:
    """py-spy's samples of the main thread of one first-step process: its time by category, and the busiest
    functions (their own time)."""
    py_spy = shutil.which("py-spy") or str(pathlib.Path(sys.executable).with_name("py-spy"))
    with tempfile.TemporaryDirectory() as tmp:
        raw = pathlib.Path(tmp) / "samples.txt"
        command = [py_spy, "record", "--nonblocking", "--rate", str(rate), "--format", "raw", "--output", str(raw)]
        command += ["--", *_first_step_command(name, pathlib.Path(tmp) / "run", extra)]
        subprocess.run(command, check=True, capture_output=True, text=True)
        lines = [line for line in raw.read_text().splitlines() if line.strip()]
    categories, own = collections.Counter(), collections.Counter()
    total = 0
    for line in lines:
        frames, count = _stack_frames(line)
        if not frames[0]:  # a thread without Python frames (Drake's or numba's, waiting)
            continue
        total += count
        own[frames[-1]] += count
        label = next(label for label, test in PROFILE_CATEGORIES if test(frames))
        categories[label] += count
    return {
        "samples": total,
        "rate_hz": rate,
        "categories": {label: categories[label] / total for label, _ in PROFILE_CATEGORIES},
        "own": {k: v / total for k, v in own.most_common(top)},
    }


def profile_markdown(profile: dict) -> str:
    """The py-spy table of a first-step process."""
    seconds = profile["samples"] / profile["rate_hz"]
    lines = [
        f"Where the start-up goes (py-spy, {profile['samples']} samples at {profile['rate_hz']} Hz of one "
        f"first-step process's main thread, ≈ {seconds:.2f} s; py-spy slows the process a little):",
        "",
        "| part | share |",
        "|---|---:|",
    ]
    lines += [f"| {label} | {100 * share:.1f} % |" for label, share in profile["categories"].items()]
    return "\n".join(lines)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", nargs="?", default="bench", choices=["bench", "first-step"])
    parser.add_argument("scenario_arg", nargs="?", help=argparse.SUPPRESS)
    parser.add_argument("--scenario", default="table_tool_hybrid")
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--set", action="append", default=[], help="--set overrides for the run")
    parser.add_argument("--profile", action="store_true", help="also profile a first-step process with py-spy")
    parser.add_argument("--run-out", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    return parser


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    extra = [x for item in args.set for x in ("--set", item)]
    if args.what == "first-step":
        print(json.dumps(first_step_process(args.scenario_arg or args.scenario, args.run_out, extra)))
        return 0
    result = bench_startup(args.scenario, args.reps, extra)
    text = [startup_markdown(result)]
    if args.profile:
        result["profile"] = profile_first_step(args.scenario, extra)
        text.append(profile_markdown(result["profile"]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print("\n\n".join(text))
    return 0


if __name__ == "__main__":
    sys.exit(main())
