#!/usr/bin/env python3
"""What a simulation step, a run's parts and a whole run cost, system by system.

Three measurements, each printed as a table and written to ``--out`` (default
``benchmarks/results/step_cost.json``). Nothing here asserts a time.

``systems`` — µs per 1 ms step of every system besides the plant, in the run
of a scenario (default ``table_tool_hybrid``, the window 1.5–3.5 s: pressing
10 N after the impact at 1.06 s), the medians of ``--reps`` windows:

* the Python callbacks of each system, timed in the simulation by a wrapper
  on the class's method (set before the diagram is built, so Drake calls the
  wrapper) reading the thread's CPU time (the wrapper's own cost, measured,
  subtracted), plus Drake's own cost of calling into Python once
  (``dispatch``, measured below) per call. A callback's time includes the
  plant outputs its first read makes Drake compute (the contact results for
  the ground truth, the reaction forces for the sensor): the sensor (its
  update, or the reader of its C++ diagram), the contact ground truth, the
  trajectory and force sources (Python only for an Analytic segment or a
  user's profile class), the run monitor (``drake_hfp.run.monitor.RunMonitor``, or
  the previous closure monitor), and for scale the controller's update (the
  control law, not this module's subject) and its ``mode`` port;
* ``dispatch``: a Python output port read once per step by a C++ logger,
  minus the same with a C++ source, in a diagram whose only other content is
  a 1 ms ZeroOrderHold (µs per Python call);
* ``loggers``: one VectorLogSink sampling a 12-vector every step, in the same
  kind of diagram (µs per logger and step), times the scenario's loggers;
* ``step``: the whole step of the same window without the wrappers — the
  reference every share is taken against, in the same run.

All in CPU time (the process's or the thread's): the machine's 2 cores are
shared, and a process waiting for a CPU is not what a system costs.

``parts`` — the whole ``drake-hfp run NAME --no-meshcat`` command in fresh
processes (default ``table_tool_hybrid``, full length): the process's wall
time from outside, and the parts the run records in metrics.json
``timing_s`` (imports, load, build, simulation, log arrays, and side by side
the figures in their processes, the log's compression in its thread and the
metrics, then the waits); the output share is the run's ``outputs_s`` (from
the log's arrays to the last file) over the process.

``circle`` — the whole ``drake-hfp run circle_tool_ct --no-meshcat`` process
against a C++ process for the same 16 s on the same model: Drake's
InverseDynamicsController (kp 400, kd 40) driving the project's PUMA 560
along the circle run's logged joint path (``step_cost.py idc-process --log
LOG``; it imports pydrake and ``drake_hfp.robots.puma560.model`` only), run in turn
A B A B, the ratio per pair and its median, and the parts of both.

    python -m benchmarks.step_cost systems [--scenario NAME] [--reps 5]
    python -m benchmarks.step_cost parts [--scenario NAME] [--reps 3]
    python -m benchmarks.step_cost circle [--reps 5]
    python -m benchmarks.step_cost all
    python -m benchmarks.step_cost profile [--reps 3]   # and rewrite docs/performance.md's "Profile" section

``profile`` — the numbers of docs/performance.md's "Profile" section, in one
command: ``systems`` on the table press, the start-up of
``benchmarks/startup.py`` (``drake-hfp --help``, ``list`` and a run to its
first step, whole processes, with py-spy's split of the first step's
process), and the section between its markers rewritten.

Compare two versions of the code by running this file as a script from
outside the checkout with ``PYTHONPATH`` pointing at the other version's
checkout (``cd /tmp && PYTHONPATH=OTHER python CHECKOUT/benchmarks/step_cost.py
systems``); the ``systems`` measurement finds either version's classes.
"""

import argparse
import contextlib
import importlib
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

BENCH_DIR = pathlib.Path(__file__).resolve().parent
# CPU time of this thread: a callback's cost without the time the process waited for a CPU (2 shared cores).
CLOCK = time.thread_time
DEFAULT_OUT = BENCH_DIR / "results" / "step_cost.json"

# (module, class, method, the system's name in the table); absent ones are skipped (the other version).
CALLBACKS = [
    ("drake_hfp.systems.sensors.ft_sensor", "ForceTorqueSensor", "_update", "ft_sensor"),
    ("drake_hfp.systems.sensors.ft_sensor", "WeldReader", "_calc_reading", "ft_sensor"),
    ("drake_hfp.systems.sensors.contact_truth", "ContactGroundTruth", "_calc", "contact_truth"),
    ("drake_hfp.systems.sources.trajectory_source", "TaskSpaceTrajectorySource", "_calc_y", "trajectory"),
    ("drake_hfp.systems.sources.trajectory_source", "TaskSpaceTrajectorySource", "_calc_ydot", "trajectory"),
    ("drake_hfp.systems.sources.trajectory_source", "TaskSpaceTrajectorySource", "_calc_yddot", "trajectory"),
    ("drake_hfp.systems.sources.trajectory_source", "TrajectoryLeaf", "_calc_y", "trajectory"),
    ("drake_hfp.systems.sources.trajectory_source", "TrajectoryLeaf", "_calc_ydot", "trajectory"),
    ("drake_hfp.systems.sources.trajectory_source", "TrajectoryLeaf", "_calc_yddot", "trajectory"),
    ("drake_hfp.systems.sources.force_profile", "ForceProfileSource", "_calc_value", "force_profile"),
    ("drake_hfp.systems.sources.force_profile", "ForceProfileSource", "_calc_rate", "force_profile"),
    ("drake_hfp.systems.sources.force_profile", "ProfileLeaf", "_calc_value", "force_profile"),
    ("drake_hfp.systems.sources.force_profile", "ProfileLeaf", "_calc_rate", "force_profile"),
    ("drake_hfp.systems.controllers.base", "ControllerCore", "_on_periodic", "controller (for scale)"),
    ("drake_hfp.systems.controllers.base", "TorqueController", "_on_periodic", "controller (for scale)"),
]
MY_SYSTEMS = ("ft_sensor", "contact_truth", "trajectory", "force_profile", "monitor", "loggers")


def note(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def load_average():
    with contextlib.suppress(OSError):
        return [round(x, 2) for x in os.getloadavg()]
    return None


# ---------------------------------------------------------------------------
# systems: µs per step in the simulation


class CallbackTimers:
    """perf_counter accumulators on class methods (patched before the diagram is built; removed on exit)."""

    def __init__(self):
        self.totals: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._patched = []

    def __enter__(self):
        for module_name, class_name, method, key in CALLBACKS:
            cls = getattr(importlib.import_module(module_name), class_name, None)
            if cls is None or method not in vars(cls):
                continue
            self._wrap(cls, method, key)
        self._wrap_mode_port()
        return self

    def _wrap(self, owner, method, key):
        original = getattr(owner, method)
        totals, calls, clock = self.totals, self.calls, CLOCK
        totals.setdefault(key, 0.0)
        calls.setdefault(key, 0)

        def timed(*args, **kwargs):
            start = clock()
            try:
                return original(*args, **kwargs)
            finally:
                totals[key] += clock() - start
                calls[key] += 1

        setattr(owner, method, timed)
        self._patched.append((owner, method, original))

    def _wrap_mode_port(self):
        """The hybrid controllers' ``mode`` output (a Python calc the mode logger reads every step)."""
        module = importlib.import_module("drake_hfp.control.hybrid_config")
        name = next((n for n in ("declare_mode_ports", "declare_hybrid_ports") if hasattr(module, n)), None)
        if name is None:  # no Python mode port in this version
            return
        original = getattr(module, name)
        timers = self

        def declare(system):
            declare_vector = system.DeclareVectorOutputPort

            def wrapped_declare(name, size, calc, *args, **kwargs):
                if name == "mode":
                    holder = type("Holder", (), {"calc": staticmethod(calc)})
                    timers._wrap(holder, "calc", "controller mode port (for scale)")
                    calc = holder.calc
                return declare_vector(name, size, calc, *args, **kwargs)

            system.DeclareVectorOutputPort = wrapped_declare
            try:
                return original(system)
            finally:
                del system.DeclareVectorOutputPort

        setattr(module, name, declare)
        self._patched.append((module, name, original))
        for other_name in (
            "drake_hfp.systems.controllers.base",
            "drake_hfp.systems.controllers.tool_hybrid",
            "drake_hfp.systems.controllers.task_hybrid",
        ):
            other = importlib.import_module(other_name)
            if getattr(other, name, None) is original and other is not module:
                setattr(other, name, declare)
                self._patched.append((other, name, original))

    def reset(self):
        for key in self.totals:
            self.totals[key], self.calls[key] = 0.0, 0

    def __exit__(self, *exc):
        for owner, method, original in reversed(self._patched):
            setattr(owner, method, original)
        return False


def _monitor(built, scenario):
    """The run's monitor, as simulate() makes it: (callable, its reasons list)."""
    from drake_hfp.run.monitor import RunMonitor

    monitor = RunMonitor(built, scenario.safety)
    return monitor, monitor.reasons


def _simulator(built, monitor):
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(built.diagram)  # starts at q0, the plant's default
    simulator.set_monitor(monitor)
    simulator.Initialize()
    return simulator


def window_costs(scenario_name: str, start: float, stop: float, timed: bool) -> dict:
    """One window [start, stop] of the scenario's run: µs per step of the whole step and, if timed, per callback."""
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario(scenario_name, ["outputs.figures=false", "outputs.progress=false", f"duration={stop}"])
    with CallbackTimers() if timed else contextlib.nullcontext() as timers:
        built = build_diagram(scenario)
        monitor, _ = _monitor(built, scenario)
        spent = [0.0, 0]
        clock = CLOCK

        def timed_monitor(context):
            begin = clock()
            try:
                return monitor(context)
            finally:
                spent[0] += clock() - begin
                spent[1] += 1

        simulator = _simulator(built, timed_monitor if timed else monitor)
        simulator.AdvanceTo(start)
        if timers is not None:
            timers.reset()
        spent[:] = [0.0, 0]
        steps = simulator.get_num_steps_taken()
        cpu, wall = time.process_time(), time.perf_counter()
        simulator.AdvanceTo(stop)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        steps = simulator.get_num_steps_taken() - steps
        out = {
            "steps": steps,
            "step_us": cpu / steps * 1e6,
            "step_wall_us": wall / steps * 1e6,
            "cpu_over_wall": cpu / wall,
            "loggers": len(built.loggers),
        }
        if timers is not None:
            overhead = wrapper_overhead_us() * 1e-6
            per_step = {
                key: (timers.totals[key] - overhead * timers.calls[key]) / steps * 1e6
                for key in timers.totals
                if timers.calls[key]
            }
            calls = {key: timers.calls[key] / steps for key in timers.calls if timers.calls[key]}
            per_step["monitor"] = (spent[0] - overhead * spent[1]) / steps * 1e6
            calls["monitor"] = spent[1] / steps
            out.update(callback_us=per_step, calls_per_step=calls)
    return out


def _zoh_diagram(add):
    """A diagram stepped every 1 ms by a ZeroOrderHold, plus what ``add(builder)`` adds."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(np.arange(12.0)))
    hold = builder.AddSystem(ZeroOrderHold(1e-3, 12))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    add(builder, hold)
    return builder.Build()


def _run_steps(diagram, duration: float) -> float:
    """CPU µs per 1 ms step of simulating ``diagram`` for ``duration`` s."""
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(diagram)
    simulator.Initialize()
    start = time.process_time()
    simulator.AdvanceTo(duration)
    return (time.process_time() - start) / (duration / 1e-3) * 1e6


def wrapper_overhead_us(n: int = 20000) -> float:
    """The cost of one timing wrapper (two CLOCK reads and the sums) around a call, µs."""

    def bare():
        return None

    totals = [0.0]

    def timed():
        start = CLOCK()
        try:
            return bare()
        finally:
            totals[0] += CLOCK() - start

    def loop(f):
        start = time.perf_counter()
        for _ in range(n):
            f()
        return time.perf_counter() - start

    return max(0.0, (loop(timed) - loop(bare)) / n * 1e6)


def dispatch_and_logger_costs(duration: float = 4.0) -> dict:
    """µs per call of a Python output port (read by a C++ logger) over a C++ one, and per logger sample."""
    from pydrake.systems.framework import LeafSystem
    from pydrake.systems.primitives import LogVectorOutput, MatrixGain

    class PythonGain(LeafSystem):  # y = u, in Python
        def __init__(self):
            super().__init__()
            self._u = self.DeclareVectorInputPort("u", 12)
            self.DeclareVectorOutputPort("y", 12, self._calc)

        def _calc(self, context, output):
            output.SetFromVector(self._u.Eval(context))

    def with_logged(make):
        def add(builder, hold):
            system = builder.AddSystem(make())
            builder.Connect(hold.get_output_port(), system.get_input_port(0))
            LogVectorOutput(system.get_output_port(0), builder, 1e-3)

        return add

    def with_loggers(n):
        def add(builder, hold):
            for _ in range(n):
                LogVectorOutput(hold.get_output_port(), builder, 1e-3)

        return add

    cases = {
        "python": _zoh_diagram(with_logged(PythonGain)),
        "cpp": _zoh_diagram(with_logged(lambda: MatrixGain(np.eye(12)))),
        "loggers_0": _zoh_diagram(with_loggers(0)),
        "loggers_10": _zoh_diagram(with_loggers(10)),
    }
    us = {name: _run_steps(diagram, duration) for name, diagram in cases.items()}
    return {
        "dispatch_us": us["python"] - us["cpp"],
        "logger_us": (us["loggers_10"] - us["loggers_0"]) / 10,
        "raw_us": us,
    }


def bench_systems(scenario: str, start: float, stop: float, reps: int) -> dict:
    """The systems table: reps windows with wrappers and without, alternated; medians."""
    timed, plain, base = [], [], []
    load_before = load_average()
    for rep in range(reps):
        note(f"systems: {scenario} window {start}-{stop} s, repetition {rep + 1}/{reps}")
        order = (True, False) if rep % 2 == 0 else (False, True)
        for with_timers in order:
            (timed if with_timers else plain).append(window_costs(scenario, start, stop, with_timers))
        base.append(dispatch_and_logger_costs())
    dispatch = median([b["dispatch_us"] for b in base])
    logger = median([b["logger_us"] for b in base])
    step = median([p["step_us"] for p in plain])
    keys = sorted({k for t in timed for k in t["callback_us"]})
    rows = {}
    for key in keys:
        inside = median([t["callback_us"].get(key, 0.0) for t in timed])
        calls = median([t["calls_per_step"].get(key, 0.0) for t in timed])
        total = inside + calls * dispatch
        rows[key] = {
            "python_us": inside,
            "calls_per_step": calls,
            "with_dispatch_us": total,
            "share_of_step": total / step,
            "ratio_to_dispatch": total / dispatch if dispatch > 0 else None,
        }
    n_loggers = timed[0]["loggers"]
    rows["loggers"] = {
        "python_us": 0.0,
        "calls_per_step": 0.0,
        "with_dispatch_us": logger * n_loggers,
        "share_of_step": logger * n_loggers / step,
        "count": n_loggers,
    }
    mine = sum(rows[k]["with_dispatch_us"] for k in rows if k in MY_SYSTEMS)
    return {
        "scenario": scenario,
        "window_s": [start, stop],
        "reps": reps,
        "step_us": step,
        "step_us_with_timers": median([t["step_us"] for t in timed]),
        "dispatch_us": dispatch,
        "logger_us_each": logger,
        "systems": rows,
        "python_systems_without_controller_us": mine,
        "cpu_over_wall": median([p["cpu_over_wall"] for p in plain]),
        "load": [load_before, load_average()],
    }


def systems_markdown(result: dict) -> str:
    lines = [
        f"**Per step** ({result['scenario']}, window {result['window_s'][0]}–{result['window_s'][1]} s, "
        f"{result['reps']} repetitions, medians; load {result['load'][0]} → {result['load'][1]})",
        "",
        "| system | Python µs/step | calls/step | + dispatch µs/step | share of the step |",
        "|---|---:|---:|---:|---:|",
    ]
    for key, row in result["systems"].items():
        lines.append(
            f"| {key} | {row['python_us']:.1f} | {row['calls_per_step']:.2f} | "
            f"{row['with_dispatch_us']:.1f} | {100 * row['share_of_step']:.1f} % |"
        )
    lines += [
        "",
        f"Whole step: {result['step_us']:.1f} µs (with the wrappers {result['step_us_with_timers']:.1f}); "
        f"one C++→Python call: {result['dispatch_us']:.2f} µs; one logger sample: "
        f"{result['logger_us_each']:.2f} µs. The systems besides the controller "
        f"({', '.join(MY_SYSTEMS)}): {result['python_systems_without_controller_us']:.1f} µs per step.",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# parts and circle: whole processes


def cli_command() -> list[str]:
    """The drake-hfp command as this interpreter runs it (a fresh process)."""
    return [sys.executable, "-m", "drake_hfp.cli"]


def run_process(command: list[str], metrics_path: pathlib.Path | None = None) -> dict:
    """One fresh process: wall time from outside, and the run's metrics.json timing_s if it wrote one."""
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - start
    out = {"wall_s": wall, "returncode": done.returncode}
    if done.returncode not in (0, 3):
        out["stderr"] = done.stderr[-2000:]
    if metrics_path is not None and metrics_path.is_file():
        metrics = json.loads(metrics_path.read_text())
        out["timing_s"] = metrics.get("timing_s")
        out["sim_wall_s"] = metrics.get("wall_time_s")
    elif done.stdout.strip().startswith("{"):
        out["timing_s"] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


def output_share(timing: dict, process_wall: float) -> float | None:
    """The run's outputs (from the log's arrays to the last file written: ``outputs_s``) / the whole process."""
    if not timing or timing.get("outputs_s") is None:
        return None
    return timing["outputs_s"] / process_wall


def run_scenario_process(name: str, folder: pathlib.Path, extra=()) -> dict:
    out = folder / name
    result = run_process(
        cli_command() + ["run", name, "--no-meshcat", "--quiet", "--overwrite", "--out", str(out), *extra],
        out / "metrics.json",
    )
    result["output_share"] = output_share(result.get("timing_s"), result["wall_s"])
    return result


def _parts_summary(runs: list[dict]) -> dict:
    timing_keys = sorted({k for r in runs for k in (r.get("timing_s") or {})})
    return {
        "wall_s": median([r["wall_s"] for r in runs]),
        "timing_s": {k: median([(r.get("timing_s") or {}).get(k) for r in runs]) for k in timing_keys},
        "output_share": median([r.get("output_share") for r in runs]),
        "log_bytes": median([r.get("log_bytes") for r in runs]),
        "runs": runs,
    }


def bench_parts(name: str, reps: int, extra=()) -> dict:
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(reps):
            note(f"parts: drake-hfp run {name} --no-meshcat, process {rep + 1}/{reps}")
            run = run_scenario_process(name, pathlib.Path(tmp), extra)
            log = pathlib.Path(tmp) / name / "log.npz"
            run["log_bytes"] = log.stat().st_size if log.is_file() else None
            runs.append(run)
    return {"scenario": name, "reps": reps, "load": load_average(), **_parts_summary(runs)}


def parts_markdown(result: dict) -> str:
    t = result["timing_s"]
    order = [
        "imports_s",
        "load_s",
        "build_s",
        "simulation_s",
        "log_s",
        "metrics_s",
        "figures_s",
        "log_write_s",
        "log_wait_s",
        "figures_wait_s",
        "outputs_s",
        "total_s",
    ]
    cells = " | ".join(f"{t[k]:.2f}" if t.get(k) is not None else "–" for k in order)
    share = result["output_share"]
    return "\n".join(
        [
            f"**Parts of `drake-hfp run {result['scenario']} --no-meshcat`** ({result['reps']} processes, medians, s)",
            "",
            "| process | " + " | ".join(k[:-2] for k in order) + " | output share |",
            "|---:|" + "---:|" * (len(order) + 1),
            f"| {result['wall_s']:.2f} | {cells} | {100 * share:.1f} % |"
            if share is not None
            else f"| {result['wall_s']:.2f} | {cells} | – |",
        ]
    )


def idc_process(log_path: pathlib.Path) -> dict:
    """The C++ process: Drake's InverseDynamicsController driving the same robot model along a run's joint path.

    The joint path is the run's logged q every 10 ms as a C2 spline (q, q̇ and
    the reference acceleration q̈ from it), kp = 400, kd = 40, ki = 0: Drake
    primitives on a plant built with the project's model (``add_puma560``,
    the default ball), for the run's simulated time. Only pydrake and
    ``drake_hfp.robots.puma560.model`` are imported (no scenario loader, no controllers).
    """
    clock = time.perf_counter
    start = clock()
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from drake_hfp.robots.puma560.model import add_puma560, make_robot_plant

    imports = clock() - start
    clock_path = clock()
    with np.load(log_path) as log:
        t, q = np.asarray(log["t"], dtype=float), np.asarray(log["q"], dtype=float)
    every = max(1, int(round(0.01 / float(np.median(np.diff(t))))))
    path = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t[::every], q[::every].T, np.zeros(6), np.zeros(6))
    path_s = clock() - clock_path
    clock_build = clock()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=1e-3, discrete_contact_approximation="sap", contact_model="hydroelastic_with_fallback"
        ),
        builder,
    )
    robot = add_puma560(plant)
    plant.Finalize()
    model = make_robot_plant()
    idc = builder.AddSystem(
        InverseDynamicsController(
            model.plant, kp=np.full(6, 400.0), ki=np.zeros(6), kd=np.full(6, 40.0), has_reference_acceleration=True
        )
    )
    desired = builder.AddSystem(TrajectorySource(path, output_derivative_order=1))
    acceleration = builder.AddSystem(TrajectorySource(path.MakeDerivative(2)))
    builder.Connect(plant.get_state_output_port(robot.instance), idc.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(), idc.get_input_port_desired_state())
    builder.Connect(acceleration.get_output_port(), idc.get_input_port_desired_acceleration())
    builder.Connect(idc.get_output_port_generalized_force(), plant.get_actuation_input_port(robot.instance))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant.SetPositions(plant.GetMyContextFromRoot(simulator.get_mutable_context()), robot.instance, q[0])
    build_s = clock() - clock_build
    clock_sim = clock()
    simulator.Initialize()
    simulator.AdvanceTo(float(t[-1]))
    return {
        "imports_s": imports,
        "path_s": path_s,
        "build_s": build_s,
        "simulation_s": clock() - clock_sim,
        "total_s": clock() - start,
        "simulated_s": float(t[-1]),
    }


def bench_circle(reps: int) -> dict:
    """The whole circle command and the C++ IDC process for the same 16 s, A B A B; ratio per pair."""
    pairs = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        first = run_scenario_process("circle_tool_ct", folder)  # warm-up (file cache, numba's cache); its log
        if first["returncode"] != 0:
            raise RuntimeError(f"drake-hfp run circle_tool_ct failed: {first.get('stderr')}")
        replay_log = folder / "idc_path.npz"
        (folder / "circle_tool_ct" / "log.npz").rename(replay_log)
        idc = [sys.executable, str(pathlib.Path(__file__).resolve()), "idc-process", "--log", str(replay_log)]
        run_process(idc)  # warm-up
        for rep in range(reps):
            note(f"circle: the whole command and the C++ process, pair {rep + 1}/{reps}")
            a = run_scenario_process("circle_tool_ct", folder)
            b = run_process(idc)
            pairs.append({"circle": a, "idc": b, "ratio": a["wall_s"] / b["wall_s"]})
    circle = _parts_summary([p["circle"] for p in pairs])
    idc_parts = {
        k: median([(p["idc"].get("timing_s") or {}).get(k) for p in pairs])
        for k in ("imports_s", "path_s", "build_s", "simulation_s", "total_s")
    }
    return {
        "reps": reps,
        "load": load_average(),
        "ratio": median([p["ratio"] for p in pairs]),
        "ratios": [p["ratio"] for p in pairs],
        "circle": circle,
        "idc": {"wall_s": median([p["idc"]["wall_s"] for p in pairs]), "timing_s": idc_parts},
    }


def circle_markdown(result: dict) -> str:
    c, i = result["circle"], result["idc"]
    ct, it = c["timing_s"], i["timing_s"]
    sim = ct.get("simulation_s") or 0.0
    rest = c["wall_s"] - sim
    return "\n".join(
        [
            f"**`drake-hfp run circle_tool_ct --no-meshcat` against the C++ IDC process** (16 s simulated, "
            f"{result['reps']} pairs A B, medians)",
            "",
            "| | process s | imports | build (+ path) | simulation | outputs | rest |",
            "|---|---:|---:|---:|---:|---:|---:|",
            f"| circle_tool_ct | {c['wall_s']:.2f} | {ct.get('imports_s', 0):.2f} | {ct.get('build_s', 0):.2f} | "
            f"{sim:.2f} | {ct.get('outputs_s', 0):.2f} | "
            f"{c['wall_s'] - sum(ct.get(k, 0) for k in ('imports_s', 'build_s', 'simulation_s', 'outputs_s')):.2f} |",
            f"| C++ IDC | {i['wall_s']:.2f} | {it.get('imports_s', 0):.2f} | "
            f"{(it.get('build_s') or 0) + (it.get('path_s') or 0):.2f} | {it.get('simulation_s', 0):.2f} | – | "
            f"{i['wall_s'] - (it.get('total_s') or 0):.2f} |",
            "",
            f"Ratio (per pair, median): **{result['ratio']:.2f}** (pairs: "
            f"{', '.join(f'{r:.2f}' for r in result['ratios'])}); of the circle's {c['wall_s']:.2f} s, "
            f"{sim:.2f} s simulate and {rest:.2f} s are imports, build and output.",
        ]
    )


# ---------------------------------------------------------------------------


# The windows of the systems measurement in `run.py`'s `steps` group: pressing after the impact.
STEP_WINDOWS = {"table_tool_hybrid": (1.5, 3.5), "parabola": (10.0, 12.0)}


def python_systems_us(result: dict) -> float:
    """All the Python systems of a step together (every row but the C++ loggers), µs, with the calls."""
    return sum(row["with_dispatch_us"] for key, row in result["systems"].items() if key != "loggers")


def bench_steps(items: list[str], quick: bool, reps: int) -> dict:
    """``run.py``'s ``steps`` group: the systems per step, the circle command against C++, the run's parts."""
    out, errors = {}, {}
    parts = {
        "systems": lambda: {
            name: bench_systems(name, start, start + 0.5 if quick else stop, reps)
            for name, (start, stop) in STEP_WINDOWS.items()
            if not quick or name == "table_tool_hybrid"
        },
        "circle": lambda: bench_circle(reps),
        "parts": lambda: bench_parts("table_tool_hybrid", reps, ["--duration", "2"] if quick else []),
    }
    for item in items:
        try:
            out[item] = parts[item]()
        except Exception as error:  # reported; the other measurements go on
            errors[item] = f"{type(error).__name__}: {error}"
            note(f"  steps {item} failed: {errors[item]}")
    return {**out, "errors": errors}


def steps_markdown(result: dict) -> str:
    text = [
        systems_markdown(r) + f" All the Python systems together: **{python_systems_us(r):.1f} µs** per step."
        for r in result.get("systems", {}).values()
    ]
    if "circle" in result:
        text.append(circle_markdown(result["circle"]))
    if "parts" in result:
        text.append(parts_markdown(result["parts"]))
    text += [f"steps {item} failed: {error}" for item, error in result.get("errors", {}).items()]
    return "\n\n".join(text) + "\n"


# ---------------------------------------------------------------------------
# profile: the systems and the start-up, docs/performance.md's "Profile" section

PERFORMANCE_DOC = BENCH_DIR.parent / "docs" / "performance.md"
DOC_START, DOC_END = "<!-- profile:start (python -m benchmarks.step_cost profile) -->", "<!-- profile:end -->"


def bench_profile(scenario: str, window: list[float], reps: int) -> dict:
    """The systems per step of a window of ``scenario``, and the start-up (with py-spy's split of it)."""
    from benchmarks.startup import bench_startup, profile_first_step

    note("profile: the start-up, whole processes")
    startup = bench_startup(scenario, max(reps, 5), [])
    note("profile: py-spy on a first-step process")
    startup["profile"] = profile_first_step(scenario, [])
    return {"systems": bench_systems(scenario, *window, reps), "startup": startup}


def profile_markdown(result: dict) -> str:
    """docs/performance.md's "Profile" section: the date, the systems per step, the start-up and its split."""
    from benchmarks.startup import profile_markdown as startup_profile_markdown
    from benchmarks.startup import startup_markdown

    systems = result["systems"]
    return "\n\n".join(
        [
            f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {os.cpu_count()} cores, Python "
            f"{sys.version.split()[0]}; CPU time for the steps, wall time for the processes. Regenerate with "
            "`python -m benchmarks.step_cost profile` (≈ 3 min).",
            systems_markdown(systems) + f" All the Python systems together: **{python_systems_us(systems):.1f} µs**.",
            startup_markdown(result["startup"]),
            startup_profile_markdown(result["startup"]["profile"]),
        ]
    )


def update_doc(text: str, path: pathlib.Path = PERFORMANCE_DOC) -> None:
    """Replaces what is between the section's markers in ``path`` with ``text``."""
    doc = path.read_text(encoding="utf-8")
    head, start, rest = doc.partition(DOC_START)
    _, end, tail = rest.partition(DOC_END)
    if not start or not end:
        raise SystemExit(f"{path} has no {DOC_START} ... {DOC_END} markers")
    path.write_text(f"{head}{start}\n{text}\n{end}{tail}", encoding="utf-8")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["systems", "parts", "circle", "all", "profile", "idc-process"])
    parser.add_argument("--scenario", default="table_tool_hybrid")
    parser.add_argument("--window", type=float, nargs=2, default=[1.5, 3.5], metavar=("START", "STOP"))
    parser.add_argument("--reps", type=int, default=None)
    parser.add_argument("--log", type=pathlib.Path, help="idc-process: the log.npz whose joint path to follow")
    parser.add_argument("--set", action="append", default=[], help="parts: --set overrides for the run")
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    return parser


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    if args.what == "idc-process":
        print(json.dumps(idc_process(args.log)))
        return 0
    results, text = {}, []
    if args.what == "profile":
        results["profile"] = bench_profile(args.scenario, args.window, args.reps or 3)
        text.append(profile_markdown(results["profile"]))
        update_doc(text[-1])
    if args.what in ("systems", "all"):
        results["systems"] = bench_systems(args.scenario, *args.window, args.reps or 5)
        text.append(systems_markdown(results["systems"]))
    if args.what in ("parts", "all"):
        extra = [x for item in args.set for x in ("--set", item)]
        results["parts"] = bench_parts(args.scenario, args.reps or 3, extra)
        text.append(parts_markdown(results["parts"]))
    if args.what in ("circle", "all"):
        results["circle"] = bench_circle(args.reps or 5)
        text.append(circle_markdown(results["circle"]))
    results["machine"] = {"cpu_count": os.cpu_count(), "python": sys.version.split()[0]}
    if args.what == "profile" and args.out == DEFAULT_OUT:
        args.out = DEFAULT_OUT.with_name("profile.json")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print("\n\n".join(text))
    return 0


if __name__ == "__main__":
    # appended: a PYTHONPATH checkout's drake_hfp comes first (to measure another version of the code)
    sys.path.append(str(BENCH_DIR.parent))
    sys.exit(main())
