"""Scenario runs through ``drake_hfp.run.simulate``: contact, output size, resolution sweeps.

* contact — ``table_tool_hybrid``, ``parabola`` and ``sphere``, full length:
  the whole ``drake-hfp run NAME --no-meshcat`` command in a fresh process
  (figures and log included), with the force and alignment metrics next to the
  time, each paired with its contact floor: the same plant and surfaces
  replaying the run's logged torque, no Python.
* output — log.npz bytes per simulated second, and the cost of the Meshcat
  recording (the same short run with and without it).
* sweep — wall time against the ball's hydroelastic resolution hint (table)
  and against the surface facet size (parabola).
"""

import gc
import math
import pathlib
import statistics
import time

import numpy as np

from benchmarks.contenders import build_floor, make_free_setup, run_free
from benchmarks.measure import UpdateTimer, bench_scenario, fmt, load_average, median, note, stats
from benchmarks.step_cost import cli_command, run_process

# Accuracy limits a speed-up must keep. Provisional: the limits the scenario
# smoke tests assert (tests/test_scenarios.py, short runs); replace them with
# the scenarios issue's acceptance limits when those are written down.
ACCEPTANCE = {
    "table_tool_hybrid": {
        "force_error_mean_abs_N": ("<", 0.2),
        "misalignment_max_deg": ("<", 1.0),
        "contact_losses": ("==", 0),
        "switch_delay_s": ("<=", 0.05),
    },
    "parabola": {"force_error_rms_N": ("<", 0.5), "misalignment_rms_deg": ("<", 2.0), "contact_losses": ("==", 0)},
    "sphere": {"force_error_rms_N": ("<", 0.5), "misalignment_rms_deg": ("<", 2.0), "contact_losses": ("==", 0)},
}

# Metrics copied next to the times.
METRIC_KEYS = (
    "status",
    "t_switch_s",
    "switch_delay_s",
    "force_error_rms_N",
    "force_error_max_N",
    "force_error_mean_abs_N",
    "misalignment_rms_deg",
    "misalignment_max_deg",
    "contact_losses",
    "contact_lost_time_s",
    "position_error_rms_m",
    "torque_clipped_samples",
)

CONTACT_SCENARIOS = ("table_tool_hybrid", "parabola", "sphere")


class MachineProbe:
    """The machine's speed right now: µs per step of the floor contender (a) over 1 s simulated.

    On a shared machine (two vCPUs that may share a physical core, neighbours on
    the host) the speed drifts by tens of percent within minutes; the probe,
    taken before every scenario run, shows it next to the times.
    """

    def __init__(self):
        self._setup = self._floor = None

    def measure(self, duration: float = 1.0) -> float | None:
        try:
            if self._floor is None:
                self._setup = make_free_setup(joint_trajectory=False)
                self._floor = build_floor(self._setup)
            result = run_free(self._floor, self._setup, duration)
        except Exception:
            return None
        return result["wall_s"] / round(duration / self._setup.plant_config.time_step) * 1e6


PROBE = MachineProbe()


def run_scenario(name: str, overrides: list[str], out_dir: pathlib.Path, *, meshcat: bool = False) -> dict:
    """One run through simulate(): simulation wall time (metrics) and the total with outputs."""
    from drake_hfp.run.simulate import simulate

    scenario = bench_scenario(name, overrides)
    probe = PROBE.measure()
    gc.collect()
    cpu = time.process_time()
    start = time.perf_counter()
    result = simulate(scenario, out_dir, overwrite=True, quiet=True, meshcat=meshcat)
    total = time.perf_counter() - start
    cpu = time.process_time() - cpu
    m = result.metrics
    out = {
        "status": result.status,
        "reason": result.reason,
        "duration_s": scenario.duration,
        "simulated_s": m.get("duration_s"),
        "wall_sim_s": m["wall_time_s"],
        "wall_total_s": total,
        "cpu_total_s": cpu,
        "probe_us_per_step": probe,
        "rtf": m.get("real_time_factor"),
        "metrics": {k: m.get(k) for k in METRIC_KEYS},
    }
    log = out_dir / "log.npz"
    if log.is_file():
        out["log_npz_bytes"] = log.stat().st_size
        out["log_npz_bytes_per_s"] = log.stat().st_size / max(scenario.duration, 1e-9)
    html = out_dir / "meshcat.html"
    if html.is_file():
        out["meshcat_html_bytes"] = html.stat().st_size
    return out


def run_command(name: str, overrides: list[str], out_dir: pathlib.Path) -> dict:
    """The whole ``drake-hfp run NAME --no-meshcat`` command in a fresh process (figures and log included).

    Returns the process's wall time from outside (``wall_total_s``, :func:`step_cost.run_process`), the
    simulation's wall time from the run's ``metrics.json`` (``wall_sim_s``), the real-time factor of the
    whole command (``rtf_command``: simulated time over the process's wall time) and the run's metrics.
    """
    import json

    args = cli_command() + ["run", name, "--no-meshcat", "--quiet", "--overwrite", "--out", str(out_dir)]
    for item in overrides:
        args += ["--set", item]
    probe = PROBE.measure()
    done = run_process(args)
    metrics_file = out_dir / "metrics.json"
    if not metrics_file.is_file():
        raise RuntimeError(f"drake-hfp run {name} exited {done['returncode']}: {done.get('stderr', '')[-500:]}")
    m = json.loads(metrics_file.read_text())
    duration, wall = float(m["duration_s"]), done["wall_s"]
    out = {
        "status": m.get("status"),
        "reason": m.get("reason"),
        "duration_s": duration,
        "simulated_s": duration,
        "exit_code": done["returncode"],
        "wall_sim_s": m["wall_time_s"],
        "wall_total_s": wall,
        "rtf": m.get("real_time_factor"),
        "rtf_command": duration / wall,
        "probe_us_per_step": probe,
        "timing_s": m.get("timing_s"),
        "metrics": {k: m.get(k) for k in METRIC_KEYS},
    }
    log = out_dir / "log.npz"
    if log.is_file():
        out["log_npz_bytes"] = log.stat().st_size
        out["log_npz_bytes_per_s"] = log.stat().st_size / max(duration, 1e-9)
    return out


def time_scenario_controller(name: str, overrides: list[str]) -> dict:
    """A separate run (build_diagram + run_simulation, no outputs) with the controller's update timed."""
    from drake_hfp.run.loop import run_simulation
    from drake_hfp.station import build_diagram

    scenario = bench_scenario(name, overrides)
    built = build_diagram(scenario)
    timer = UpdateTimer(built.controller)
    try:
        status, _, wall, _ = run_simulation(built, scenario, quiet=True)
    finally:
        timer.remove()
    return {"status": status, "wall_s_with_timer": wall, **timer.summary()}


# The floor's contact check: the contact results are evaluated every this many
# simulated seconds (each evaluation costs about half a step of the plant).
FLOOR_CONTACT_SAMPLE_S = 1.0


def add_torque_replay(builder, plant, robot, log, period: float) -> None:
    """Drives the robot with a run's logged torque, held as the run held it, plus a PD on the logged state.

    The run's plant stepping from t_k applied the torque held at t_k, the
    logged ``tau`` sample k (computed by the controller at t_(k−1): one sample
    of delay, TorqueController); a zero-order hold of the samples, each from
    half a period before its time, gives the same. From the run's initial
    state the plant then takes the run's steps (to the log's float32 precision),
    and the PD on (q, q̇) of the log (first-order hold), Kp = 400 and Kd = 40
    times the diagonal of D(q0), only acts if the two ever part. Drake
    primitives, no continuous state.
    """
    from pydrake.systems.primitives import Adder, MatrixGain, Multiplexer, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from drake_hfp.robots.puma560.model import make_robot_plant

    model = make_robot_plant().plant
    context = model.CreateDefaultContext()
    model.SetPositions(context, log["q"][0])
    scale = np.diag(model.CalcMassMatrix(context))
    K = np.hstack([np.diag(400.0 * scale), np.diag(40.0 * scale)])
    t = log["t"]
    desired = builder.AddNamedSystem(
        "logged_state", TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, np.hstack([log["q"], log["v"]]).T))
    )
    torque = builder.AddNamedSystem(
        "logged_torque", TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t - 0.5 * period, log["tau"].T))
    )
    states = builder.AddNamedSystem("logged_and_estimated_state", Multiplexer([12, 12]))
    feedback = builder.AddNamedSystem("pd", MatrixGain(np.hstack([K, -K])))
    total = builder.AddNamedSystem("torque", Adder(2, 6))
    builder.Connect(desired.get_output_port(), states.get_input_port(0))
    builder.Connect(plant.get_state_output_port(robot.instance), states.get_input_port(1))
    builder.Connect(states.get_output_port(), feedback.get_input_port())
    builder.Connect(torque.get_output_port(), total.get_input_port(0))
    builder.Connect(feedback.get_output_port(), total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.get_actuation_input_port(robot.instance))


def contact_floor(name: str, overrides: list[str], log_path: pathlib.Path) -> dict:
    """The same scene without Python: the plant replays a run's logged torque (:func:`add_torque_replay`).

    The scenario's plant, ball and surfaces, built as the run builds them, from
    the run's initial state: the plant takes the run's steps, so every step pays
    the run's hydroelastic query and SAP solve with the same contact. No
    sensor, ground truth, controller, loggers or monitor. Returns the wall time,
    the fraction of samples (every FLOOR_CONTACT_SAMPLE_S) in contact with the
    run's at the same times, and the largest joint-angle difference to the run
    at those samples: the floor a Python controller adds to.
    """
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_hfp.planning.plan import prepare_scenario_surfaces, task_frame_placement
    from drake_hfp.robots.puma560.model import add_puma560
    from drake_hfp.surfaces.registration import register_surface

    scenario = bench_scenario(name, overrides)
    log = np.load(log_path)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(scenario.plant, builder)
    X_ST, X_WT = task_frame_placement(scenario)
    robot = add_puma560(plant, X_ST=X_ST, ball=scenario.ball)
    for prepared in prepare_scenario_surfaces(scenario, X_WT):
        register_surface(plant, prepared)
    plant.Finalize()
    add_torque_replay(builder, plant, robot, log, scenario.plant.time_step)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, robot.instance, log["q"][0])
    plant.SetVelocities(plant_context, robot.instance, log["v"][0])
    simulator.Initialize()
    duration = float(log["t"][-1])
    touching, run_touching, deviation, wall, t = [], [], 0.0, 0.0, 0.0
    gc.collect()
    while t < duration - 1e-9:
        t = min(t + FLOOR_CONTACT_SAMPLE_S, duration)
        start = time.perf_counter()
        simulator.AdvanceTo(t)
        wall += time.perf_counter() - start
        results = plant.get_contact_results_output_port().Eval(plant_context)
        touching.append(results.num_hydroelastic_contacts() + results.num_point_pair_contacts() > 0)
        k = min(np.searchsorted(log["t"], t - 1e-9), len(log["t"]) - 1)
        run_touching.append(bool(log["in_contact"][k]))
        q = plant.GetPositions(plant_context, robot.instance)
        deviation = max(deviation, float(np.max(np.abs(q - log["q"][k]))))
    del simulator, diagram
    return {
        "wall_s": wall,
        "duration_s": duration,
        "rtf": duration / wall,
        "in_contact_fraction": float(np.mean(touching)),
        "run_in_contact_fraction": float(np.mean(run_touching)),
        "max_joint_deviation_rad": deviation,
        "num_continuous_states": 0,
    }


def check_acceptance(name: str, metrics: dict) -> dict:
    """Compares a run's metrics with the (provisional) limits: within True/False, None if not measurable."""
    limits = ACCEPTANCE.get(name, {})
    failed, missing = [], []
    for key, (op, limit) in limits.items():
        value = metrics.get(key)
        if value is None:
            missing.append(key)
        elif not {"<": value < limit, "<=": value <= limit, "==": value == limit}[op]:
            failed.append(f"{key} = {value:.4g} (limit {op} {limit:g})")
    if metrics.get("status") not in (None, "completed"):
        failed.insert(0, f"status {metrics.get('status')}")
    within = False if failed else (None if missing else True)
    return {"within": within, "failed": failed, "missing": missing}


def bench_contact(
    names: list[str], duration: float | None, reps: int, out: pathlib.Path, timing: bool, quiet: bool
) -> dict:
    """Each scenario: ``reps`` pairs of the whole command (a fresh process) and its C++ replay floor.

    The floor replays the log of the command run just before it, so each pair
    sees the machine at about the same speed; the ratio of the command's
    real-time factor to the floor's is taken per pair and its median reported.
    """
    results = {}
    for name in names:
        load_before = load_average()
        t_group = time.perf_counter()
        overrides = [f"duration={duration}"] if duration else []
        runs, floors, ratios, error = [], [], [], None
        try:
            for rep in range(reps):
                run_dir = out / "runs" / f"{name}-{rep}"
                run = run_command(name, overrides, run_dir)
                runs.append(run)
                floor = contact_floor(name, overrides, run_dir / "log.npz")
                floors.append(floor)
                ratios.append(run["rtf_command"] / floor["rtf"])
                note(
                    f"  {name} rep {rep + 1}: {run['simulated_s']:.1f} s simulated, whole command "
                    f"{run['wall_total_s']:.2f} s ({run['rtf_command']:.2f}x real time; simulation "
                    f"{run['wall_sim_s']:.2f} s), {run['status']}; floor {floor['rtf']:.2f}x real time "
                    f"(in contact {floor['in_contact_fraction']:.0%}, run {floor['run_in_contact_fraction']:.0%}); "
                    f"ratio {ratios[-1]:.3f}",
                    quiet,
                )
        except Exception as error_:
            error = f"{type(error_).__name__}: {error_}"
            note(f"  {name} failed: {error}", quiet)
        entry = {
            "duration_s": runs[0]["duration_s"] if runs else duration,
            "reps": len(runs),
            "runs": runs,
            "error": error,
        }
        if runs:
            sims = [r["wall_sim_s"] for r in runs]
            entry["wall_sim"] = stats(sims)
            entry["wall_total"] = stats([r["wall_total_s"] for r in runs])
            entry["rtf_median"] = runs[0]["duration_s"] / statistics.median(sims)
            entry["rtf_command_median"] = runs[0]["duration_s"] / statistics.median([r["wall_total_s"] for r in runs])
            entry["probe_us_per_step"] = median([r.get("probe_us_per_step") for r in runs])
            entry["metrics"] = runs[-1]["metrics"]
            entry["acceptance"] = check_acceptance(name, runs[-1]["metrics"])
            entry["log_npz_bytes_per_s"] = runs[-1].get("log_npz_bytes_per_s")
        if floors:
            entry["floor"] = {
                **floors[-1],
                "wall": stats([f["wall_s"] for f in floors]),
                "rtf_median": floors[-1]["duration_s"] / statistics.median([f["wall_s"] for f in floors]),
            }
            entry["command_over_floor"] = stats(ratios)
        if timing and error is None:
            try:
                entry["controller_update"] = time_scenario_controller(name, overrides)
                c = entry["controller_update"]
                if c.get("count"):
                    note(
                        f"  {name} timing: {c['mean_us']:.1f} us mean, {c['median_us']:.1f} us median per update", quiet
                    )
            except Exception as error_:
                entry["controller_update"] = {"count": 0, "note": f"{type(error_).__name__}: {error_}"}
        entry["load_before"], entry["load_after"] = load_before, load_average()
        entry["elapsed_s"] = time.perf_counter() - t_group
        results[name] = entry
    return results


def bench_output(duration: float, reps: int, out: pathlib.Path, quiet: bool) -> dict:
    """log.npz per simulated second, and the Meshcat recording's cost (same run with and without, alternated)."""
    name = "table_tool_hybrid"
    overrides = [f"duration={duration}", "outputs.metrics.windows=[]"]
    load_before = load_average()
    plain, recorded = [], []
    for rep in range(reps):
        plain.append(run_scenario(name, overrides, out / "runs" / "output-plain", meshcat=False))
        recorded.append(run_scenario(name, overrides, out / "runs" / "output-meshcat", meshcat=True))
        note(
            f"  output rep {rep + 1}: {name} {duration:g} s: without Meshcat sim {plain[-1]['wall_sim_s']:.2f} s / "
            f"total {plain[-1]['wall_total_s']:.2f} s; with: sim {recorded[-1]['wall_sim_s']:.2f} s / total "
            f"{recorded[-1]['wall_total_s']:.2f} s, meshcat.html "
            f"{(recorded[-1].get('meshcat_html_bytes') or 0) / 1e6:.2f} MB",
            quiet,
        )

    def med(runs, key):
        return statistics.median(r[key] for r in runs)

    summary = {}
    for label, runs in (("without_meshcat", plain), ("with_meshcat", recorded)):
        summary[label] = {
            "runs": runs,
            "wall_sim_s": med(runs, "wall_sim_s"),
            "wall_total_s": med(runs, "wall_total_s"),
            "log_npz_bytes": runs[-1].get("log_npz_bytes"),
            "meshcat_html_bytes": runs[-1].get("meshcat_html_bytes"),
        }
    return {
        "scenario": name,
        "duration_s": duration,
        "reps": reps,
        **summary,
        "log_npz_bytes_per_s": plain[-1].get("log_npz_bytes_per_s"),
        "meshcat_html_bytes_per_s": (recorded[-1].get("meshcat_html_bytes") or 0) / duration,
        "meshcat_extra_sim_s": statistics.median(b["wall_sim_s"] - a["wall_sim_s"] for a, b in zip(plain, recorded)),
        "meshcat_extra_total_s": statistics.median(
            b["wall_total_s"] - a["wall_total_s"] for a, b in zip(plain, recorded)
        ),
        "load_before": load_before,
        "load_after": load_average(),
    }


# The sweeps: shortened runs that still slide over the surface (the resolution
# shows in the force ripple and the misalignment while sliding, not in a static
# press). table: the 7.5 s hold before the slide cut to 1.5 s, so the whole 4 s
# slide (4-8 s) is in the run; parabola: the 6.5 s hold cut to 2.5 s, so the run
# ends after 10 s of the (unchanged, thesis-speed) slide toward the nadir.
SWEEPS = {
    "sweep_table": {
        "title": "table_ball_resolution_hint",
        "scenario": "table_tool_hybrid",
        "key": "ball.resolution_hint",
        "factors_of_radius": (2.0, 1.0, 0.5, 0.25),
        "overrides": ["trajectory[2].duration=1.5", "outputs.metrics.windows=[]"],
        "duration": 8.5,
        "quick_duration": 5.0,
    },
    "sweep_parabola": {
        "title": "parabola_surface_facet",
        "scenario": "parabola",
        "key": "surfaces[0].facet",
        "values": (0.01, 0.005, 0.0025, 0.00125),
        "overrides": ["trajectory[2].duration=2.5"],
        "duration": 16.0,
        "quick_duration": 7.0,
    },
}


def bench_sweep(which: list[str], quick: bool, reps: int, out: pathlib.Path, quiet: bool) -> dict:
    results = {}
    for item in which:
        spec = SWEEPS[item]
        base = bench_scenario(spec["scenario"], [])
        if "factors_of_radius" in spec:  # the ball's resolution hint (None = radius)
            radius = base.ball.radius
            default = base.ball.resolution_hint or radius
            points = [(spec["key"], radius * f, f"radius x {f:g}") for f in spec["factors_of_radius"]]
        else:
            default = base.surfaces[0].facet
            points = [(spec["key"], v, f"{v * 1e3:g} mm") for v in spec["values"]]
        duration = spec["quick_duration"] if quick else spec["duration"]
        results[spec["title"]] = _sweep(
            spec["scenario"], duration, points, default, reps, out, quiet, extra=spec["overrides"]
        )
    return results


def _sweep(name, duration, points, default, reps, out, quiet, extra=()) -> dict:
    """Every point once per repetition, the order reversed every other repetition (drift affects all)."""
    load_before = load_average()
    runs = {i: [] for i in range(len(points))}
    errors = {}
    for rep in range(reps):
        order = range(len(points)) if rep % 2 == 0 else reversed(range(len(points)))
        for i in order:
            key, value, label = points[i]
            if i in errors:
                continue
            overrides = [f"duration={duration}", f"{key}={value!r}", *extra]
            try:
                run = run_scenario(name, overrides, out / "runs" / f"sweep-{name}-{label}".replace(" ", ""))
            except Exception as error:
                errors[i] = f"{type(error).__name__}: {error}"
                note(f"  sweep {name} {key}={value:g} failed: {errors[i]}", quiet)
                continue
            runs[i].append(run)
            m = run["metrics"]
            note(
                f"  sweep {name} {key}={value:g} ({label}): sim {run['wall_sim_s']:.2f} s, {run['rtf']:.2f}x real "
                f"time (probe {fmt(run.get('probe_us_per_step'), '.1f')} us/step), force err rms "
                f"{fmt(m.get('force_error_rms_N'), '.4f')} N, misalignment rms {fmt(m.get('misalignment_rms_deg'))} deg",
                quiet,
            )
    rows = []
    for i, (key, value, label) in enumerate(points):
        if i in errors or not runs[i]:
            rows.append({"key": key, "value": value, "label": label, "error": errors.get(i, "no run")})
            continue
        sims = [r["wall_sim_s"] for r in runs[i]]
        rows.append(
            {
                "key": key,
                "value": value,
                "label": label,
                "default": math.isclose(value, default),
                "wall_sim": stats(sims),
                "rtf_median": duration / statistics.median(sims),
                "probe_us_per_step": median([r.get("probe_us_per_step") for r in runs[i]]),
                "runs": runs[i],
                "metrics": runs[i][-1]["metrics"],
                "acceptance": check_acceptance(name, runs[i][-1]["metrics"]),
            }
        )
    ok = [r for r in rows if "error" not in r and r["acceptance"]["within"] is True]
    fastest_ok = max(ok, key=lambda r: r["rtf_median"]) if ok else None
    return {
        "scenario": name,
        "duration_s": duration,
        "overrides": list(extra),
        "reps": reps,
        "default": default,
        "points": rows,
        "fastest_within_limits": fastest_ok
        and {"key": fastest_ok["key"], "value": fastest_ok["value"], "rtf_median": fastest_ok["rtf_median"]},
        "load_before": load_before,
        "load_after": load_average(),
    }
