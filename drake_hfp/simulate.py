"""Run a scenario: simulate, log every control step, compute metrics, write the run folder.

A run folder holds ``log.npz`` (keys documented in :data:`LOG_KEYS`),
``metrics.json``, the thesis-style PNG figures, ``meshcat.html`` (a recorded,
replayable 3-D animation) and ``scenario.yaml`` (the file that produced it, with
the overrides applied listed at its top). It is written into a temporary
folder beside the target and renamed into place only when complete; a run
stopped by a safety limit is still complete (``"status": "aborted"``); an
interrupted one (Ctrl-C) is renamed to ``<out>.incomplete`` with what was
logged.
"""

import concurrent.futures
import contextlib
import dataclasses
import hashlib
import json
import logging
import math
import os
import pathlib
import shutil
import time

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

import drake_hfp
from drake_hfp.diagram import BuiltDiagram, build_diagram
from drake_hfp.exceptions import DrakeHfpError
from drake_hfp.contact_loss_events import contact_loss_events, describe_loss
from drake_hfp.joint_limits import describe_event, joint_limit_events
from drake_hfp.log_file import write_npz
from drake_hfp.null_metrics import null_reasons, null_warnings
from drake_hfp.run_length import run_length_warnings
from drake_hfp.run_record import copy_user_meshes, git_revision, scenario_tree, tagged_scenario_yaml
from drake_hfp.progress import Progress, format_duration, time_left
from drake_hfp.safety import RunMonitor, TorqueSaturationWatch  # noqa: F401 (TorqueSaturationWatch: re-exported)
from drake_hfp.systems.controller_config import TASK_HYBRID
from drake_hfp.systems.hybrid_common import is_hybrid_config
from drake_hfp.systems.tool_hybrid_options import force_axis_of
from drake_hfp.oat import oat_rates_from_omega_along, oat_track
from drake_hfp.scenario import Scenario

__all__ = ["LOG_KEYS", "LOG_STORED_DTYPES", "RunResult", "simulate", "run_simulation", "make_log", "save_log"]

#: Where a run's warnings go (the reach check before it, the joint-limit events after it);
#: ``drake-hfp`` prints them to stderr as ``drake-hfp: warning: ...``.
LOGGER = logging.getLogger("drake_hfp")

LOG_KEYS = {
    "t": "(N,) float64 sample times, s (every control period)",
    "q": "(N, 6) float32 joint angles, rad",
    "v": "(N, 6) float32 joint rates, rad/s",
    "tau": "(N, 6) float32 commanded joint torques (held, clipped), N m",
    "torque_clipped": "(N,) bool: True where the controller clipped a torque",
    "p_TC": "(N, 3) float32 tool_tip position in the task frame, m",
    "R_TC": "(N, 3, 3) float32 tool_tip orientation in the task frame",
    "y": "(N, 6) float32 tool pose (x, y, z, O, A, T) in T, m and rad (OAT on the branch nearest y_des)",
    "y_des": "(N, 6) float32 desired tool pose in T",
    "ydot": "(N, 6) float32 tool rates (v, O', A', T') in T",
    "ydot_des": "(N, 6) float32 desired tool rates",
    "f_C": "(N, 3) float32 measured force of the environment on the tool, in the tool frame C, N "
           "(pressing: f_z < 0)",
    "tau_C": "(N, 3) float32 measured moment about C, in C, N m",
    "f_T": "(N, 3) float32 the measured force expressed in the task frame, N",
    "wrench_S": "(N, 6) float32 raw sensor output (f, tau) at S in S",
    "f_des": "(N,) float32 desired push of the tool along tool z (or the push direction), N, >= 0",
    "push": "(N,) float32 measured push along the controlled axis (-f_C,z for tool-frame control), N",
    "push_true": "(N,) float32 ground-truth push along the controlled axis (from the plant's contact results), N",
    "mode": "(N,) int8 controller mode: 0 free, 1 contact, 2 contact lost (0 for non-hybrid controllers)",
    "contact_force_T": "(N, 3) float32 ground truth: total contact force on the ball from the plant, in T, N",
    "contact_point_T": "(N, 3) float32 ground truth: force-weighted contact centroid, in T, m (NaN without contact)",
    "in_contact": "(N,) bool ground truth: the ball touches a surface",
    "surface_normal_T": "(N, 3) float32 analytic outward surface normal at the contact point, in T "
                        "(NaN without contact)",
    "tool_z_T": "(N, 3) float32 tool z axis (approach vector a) in T",
    "force_axis_T": "(N, 3) float32 the tool's force-controlled axis d in T (= tool_z_T unless force_axis is set)",
    "f_des_T": "(N, 3) float32 desired push of the tool on the environment in T: f_des along the controlled axis "
               "(the push direction or force_axis_T), N (NaN for controllers without force control)",
}

#: How log.npz stores the keys that are not float32 (see LOG_KEYS). float32 keeps 7 significant
#: digits (0.06 µm at 1 m, 0.2 µrad at π, 1 µN at 10 N), below what a figure shows; metrics.json
#: is computed from the full-precision signals before they are stored. Sample times stay exact.
LOG_STORED_DTYPES = {"t": np.float64, "torque_clipped": np.bool_, "mode": np.int8, "in_contact": np.bool_}


@dataclasses.dataclass
class RunResult:
    """What a run produced."""

    out_dir: pathlib.Path
    status: str
    reason: str
    metrics: dict
    # Wall time of the run's parts, s (as metrics.json's "timing_s"; see :func:`simulate`).
    timing: dict = dataclasses.field(default_factory=dict)


def _joint_limits(plant) -> tuple[np.ndarray, np.ndarray]:
    """The robot's position limits in the plant (its six joints come first, as for the velocity limits)."""
    return plant.GetPositionLowerLimits()[:6], plant.GetPositionUpperLimits()[:6]


def _limit_events_and_warnings(built: BuiltDiagram, log: dict) -> dict:
    """metrics.json's ``joint_limit_events`` and ``warnings`` (the build's, then one line per event)."""
    events = joint_limit_events(log["t"], log["q"], *_joint_limits(built.plant))
    return {"joint_limit_events": events, "warnings": list(built.warnings) + [describe_event(e) for e in events]}


def _add_contact_loss_events(metrics: dict, log: dict, scenario: Scenario) -> None:
    """metrics.json's ``contact_loss_events`` (hybrid controllers), and one warning line per event."""
    if not is_hybrid_config(scenario.controller):
        return
    events = contact_loss_events(log["t"], log["mode"], log["p_TC"])
    metrics["contact_loss_events"] = events
    metrics["warnings"].extend(describe_loss(e) for e in events)


def _warn(lines, quiet: bool) -> None:
    for line in [] if quiet else lines:
        LOGGER.warning(line)


def advance_times(duration: float, max_chunk: float = 0.5) -> list[float]:
    """The times the simulator advances to: at most ``max_chunk`` s apart, landing on every tenth of the run."""
    per_tenth = math.ceil(duration / 10 / max_chunk - 1e-9)
    steps = 10 * per_tenth
    return [duration * k / steps for k in range(1, steps)] + [duration]


def run_progress_text(t: float, duration: float, wall: float) -> str:
    """The run's progress line: simulated and wall time, the real-time factor and the wall time left."""
    left = time_left(t, duration, wall)
    return (f"  t = {t:6.2f} / {duration:.2f} s   wall {wall:6.1f} s   ({t / max(wall, 1e-9):.2f}x real time)"
            + (f"   about {format_duration(left)} left" if left is not None and t < duration else ""))


def run_simulation(built: BuiltDiagram, scenario: Scenario, *, quiet: bool = False) -> tuple[str, str, float]:
    """Runs the simulator to the scenario's duration; returns (status, reason, wall time)."""
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    built.context = context  # the loggers' data live here, also when the run is interrupted
    plant_context = built.plant.GetMyContextFromRoot(context)
    built.plant.SetPositions(plant_context, built.robot.instance, built.q0)
    monitor = RunMonitor(built, scenario.safety)
    reason = monitor.reasons
    simulator.set_monitor(monitor)
    if built.meshcat is not None:
        built.meshcat.StartRecording(frames_per_second=32.0, set_visualizations_while_recording=False)
    start = time.perf_counter()
    simulator.Initialize()
    duration = scenario.duration
    progress = Progress(duration) if scenario.outputs.progress and not quiet else None
    status = "completed"
    for t in advance_times(duration):
        result = simulator.AdvanceTo(t)
        if progress is not None:
            progress.update(context.get_time(), run_progress_text(context.get_time(), duration, progress.elapsed()))
        if result.reason() == result.ReturnReason.kReachedTerminationCondition or reason:
            status = "aborted"
            break
    if progress is not None:
        progress.close()
    wall = time.perf_counter() - start
    if built.meshcat is not None:
        built.meshcat.StopRecording()
        built.meshcat.PublishRecording()
    return status, (reason[0] if reason else ""), wall


def _logged(built: BuiltDiagram, name: str) -> tuple[np.ndarray, np.ndarray]:
    log = built.loggers[name].FindLog(built.context)
    return log.sample_times(), log.data().T


def _task_pose_and_rates(built: BuiltDiagram, state, y_des):
    """FK of every sample: p_TC, R_TC, y (OAT nearest y_des), ydot = (v, Φ⁻¹ω).

    The plant gives each sample's pose and spatial velocity of the tool tip in
    T; the OAT angles (each on the branch nearest the previous sample's, the
    first nearest y_des) and their rates are computed for all samples at once
    (:func:`drake_hfp.oat.oat_track`); NaN at the OAT singularity.
    """
    plant, robot = built.plant, built.robot
    ctx = plant.CreateDefaultContext()
    n = len(state)
    poses = np.empty((n, 12))  # X_TC as GetAsMatrix34, row-major
    twists = np.empty((n, 6))  # V_TC_T as [ω; v]
    for k in range(n):
        plant.SetPositionsAndVelocities(ctx, robot.instance, state[k])
        poses[k] = plant.CalcRelativeTransform(ctx, robot.task, robot.tool_tip).GetAsMatrix34().ravel()
        twists[k] = robot.tool_tip.CalcSpatialVelocity(ctx, robot.task, robot.task).get_coeffs()
    X = poses.reshape(n, 3, 4)
    p, R = X[:, :, 3].copy(), X[:, :, :3].copy()
    oat = oat_track(R, y_des[0, 3:]) if n else np.empty((0, 3))
    y = np.concatenate([p, oat], axis=1)
    ydot = np.concatenate([twists[:, 3:], oat_rates_from_omega_along(oat, twists[:, :3])], axis=1)
    return p, R, y, ydot


def make_log(built: BuiltDiagram, scenario: Scenario) -> dict:
    """All logged signals as arrays, keys as in :data:`LOG_KEYS`."""
    # an interrupted run can stop between two loggers' publishes: keep the samples all loggers have
    n = min(built.loggers[name].FindLog(built.context).num_samples() for name in built.loggers)
    t, state = (a[:n] for a in _logged(built, "state"))

    def get(name):
        _, data = _logged(built, name)
        return data[:n]

    q, v = state[:, :6], state[:, 6:]
    y_des, ydot_des = get("y_des"), get("ydot_des")
    p, R, y, ydot = _task_pose_and_rates(built, state, y_des)
    wrench_C = get("wrench_C")
    f_C = wrench_C[:, :3]
    f_T = np.einsum("nij,nj->ni", R, f_C)
    contact = get("contact")
    R_TW = built.X_WT.rotation().inverse().matrix()
    p_WT = built.X_WT.translation()
    contact_force_T = contact[:, :3] @ R_TW.T
    contact_point_T = (contact[:, 3:6] - p_WT) @ R_TW.T
    in_contact = contact[:, 6] > 0.5
    located = in_contact & np.all(np.isfinite(contact_point_T), axis=1)  # touching with zero force has no centroid
    mode = get("mode")[:, 0] if "mode" in built.loggers else np.zeros(n)
    d_C = force_axis_of(scenario.controller)  # the tool's force axis in C (tool z unless force_axis is set)
    force_axis_T = R @ d_C
    if scenario.controller.KIND == TASK_HYBRID:  # push along a fixed task direction
        axis_T = np.broadcast_to(np.asarray(scenario.controller.push_direction, dtype=float), (n, 3))
        push = -np.einsum("ni,ni->n", axis_T, f_T)
    else:  # along the tool's force axis d
        axis_T = force_axis_T
        push = -f_C @ d_C
    push_true = -np.einsum("ni,ni->n", axis_T, contact_force_T)
    f_des = get("f_des")[:, 0]
    f_des_T = f_des[:, None] * axis_T if is_hybrid_config(scenario.controller) else np.full((n, 3), np.nan)
    normal = np.full((n, 3), np.nan)
    if built.surfaces:
        pts = contact_point_T[located]
        if len(pts):
            answers = [s.geometry.signed_distance_and_normal(pts) for s in built.surfaces]  # one query per surface
            best = np.argmin(np.abs([d for d, _ in answers]), axis=0)
            normal[located] = np.array([n for _, n in answers])[best, np.arange(len(pts))]
    return {
        "t": t, "q": q, "v": v, "tau": get("tau"), "torque_clipped": get("clipped")[:, 0],
        "p_TC": p, "R_TC": R, "y": y, "y_des": y_des, "ydot": ydot, "ydot_des": ydot_des,
        "f_C": f_C, "tau_C": wrench_C[:, 3:], "f_T": f_T, "wrench_S": get("wrench_S"),
        "f_des": f_des, "push": push, "push_true": push_true, "mode": mode,
        "contact_force_T": contact_force_T, "contact_point_T": contact_point_T, "in_contact": in_contact,
        "surface_normal_T": normal, "tool_z_T": R[:, :, 2], "force_axis_T": force_axis_T,
        "f_des_T": f_des_T,
    }


def stored_log(log: dict) -> dict:
    """Copies of the arrays as log.npz stores them: float32, unless :data:`LOG_STORED_DTYPES` names another type."""
    return {key: np.array(value, dtype=LOG_STORED_DTYPES.get(key, np.float32), order="C")
            for key, value in log.items()}


def save_log(path: pathlib.Path, log: dict) -> None:
    """Writes ``log.npz``: the arrays of :func:`stored_log` as LZMA ``.npz`` members (:mod:`drake_hfp.log_file`).

    ``np.load`` reads it as any ``.npz``; the same log gives the same bytes.
    """
    write_npz(path, stored_log(log))


@contextlib.contextmanager
def saving_log(path: pathlib.Path, log: dict, timing: dict | None = None):
    """Runs :func:`save_log` in a thread while the block runs (LZMA works without the GIL); waits for it.

    ``timing``: if given, gets ``log_write_s``, the thread's own wall time.
    """
    arrays = stored_log(log)  # copies: the block may go on using the log

    def write():
        start = time.perf_counter()
        write_npz(path, arrays)
        if timing is not None:
            timing["log_write_s"] = time.perf_counter() - start

    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as writer:
        saved = writer.submit(write)
        yield
        saved.result()


def _versions() -> dict:
    import pydrake

    try:
        from importlib.metadata import version

        drake_version = version("drake")
    except Exception:  # not installed from a wheel
        drake_version = getattr(pydrake, "__version__", "unknown")
    versions = {"drake_hfp": drake_hfp.__version__, "drake": drake_version}
    revision = git_revision()
    if revision is not None:
        versions["git"] = revision
    return versions


def _resolved_yaml(scenario: Scenario) -> str:
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)


def scenario_sha256(scenario: Scenario, resolved: str | None = None) -> str:
    """SHA-256 of the resolved scenario (every field, overrides applied), not of how its path was typed.

    ``resolved``: its YAML dump when the caller has it already.
    """
    return hashlib.sha256((_resolved_yaml(scenario) if resolved is None else resolved).encode()).hexdigest()


def _scenario_header(scenario: Scenario) -> str:
    """The run folder's scenario.yaml header: where the scenario came from and its overrides."""
    header = ""
    source = scenario.source_path
    if source is not None:
        header = f"# from {source}\n"
    for item in scenario.overrides:
        header += f"# --set {item}\n"
    return header


def _write_scenario_record(tmp: pathlib.Path, scenario: Scenario) -> None:
    """The run folder's scenario.yaml, which re-runs from any folder (:mod:`drake_hfp.run_record`)."""
    tree = scenario_tree(scenario)
    notes = copy_user_meshes(scenario, tree, tmp)
    text = _scenario_header(scenario) + "".join(f"{line}\n" for line in notes) + tagged_scenario_yaml(tree)
    (tmp / "scenario.yaml").write_text(text, encoding="utf-8")


def _prepare_out_dir(out_dir: pathlib.Path, overwrite: bool) -> pathlib.Path:
    out_dir = pathlib.Path(out_dir)
    if out_dir.exists() and not overwrite:
        raise DrakeHfpError(f"output folder {out_dir} exists; choose another --out or pass --overwrite")
    parent = out_dir.parent if str(out_dir.parent) else pathlib.Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = parent / f".{out_dir.name}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
    except OSError as error:
        raise DrakeHfpError(f"cannot write the output folder {out_dir}: {error.strerror}") from None
    return tmp


class OutputFolder:
    """A run's output folder written atomically (see :func:`atomic_output_folder`)."""

    def __init__(self, tmp: pathlib.Path):
        self.tmp = tmp  # where to write
        self.keep_if_interrupted = False  # set once there is something worth keeping


@contextlib.contextmanager
def atomic_output_folder(out_dir, overwrite: bool):
    """Yields an :class:`OutputFolder` whose ``tmp`` sits beside ``out_dir``.

    On success ``tmp`` is renamed to ``out_dir`` (replacing it with
    ``overwrite``); on Ctrl-C it becomes ``<out_dir>.incomplete`` if
    ``keep_if_interrupted`` was set, else it is removed; on any other error it
    is removed. An existing ``out_dir`` without ``overwrite`` is refused.
    """
    out_dir = pathlib.Path(out_dir)
    folder = OutputFolder(_prepare_out_dir(out_dir, overwrite))
    try:
        yield folder
    except KeyboardInterrupt:
        if folder.keep_if_interrupted:
            incomplete = out_dir.with_name(out_dir.name + ".incomplete")
            shutil.rmtree(incomplete, ignore_errors=True)
            folder.tmp.rename(incomplete)
        else:
            shutil.rmtree(folder.tmp, ignore_errors=True)
        raise
    except BaseException:
        shutil.rmtree(folder.tmp, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    folder.tmp.rename(out_dir)


def _write_outputs(tmp: pathlib.Path, built: BuiltDiagram, scenario: Scenario, status: str, reason: str,
                   wall: float, title: str, timing: dict, figure_processes=None) -> dict:
    """Writes the run folder's files; adds the wall time of each part to ``timing`` (see :func:`simulate`)."""
    from drake_hfp.metrics import compute_metrics

    start = time.perf_counter()
    log = make_log(built, scenario)
    timing["log_s"] = time.perf_counter() - start
    with _drawing_figures(log, tmp, scenario, title, timing, figure_processes):  # before the log's thread
        with saving_log(tmp / "log.npz", log, timing):
            clock = time.perf_counter()
            resolved = _resolved_yaml(scenario)
            _write_scenario_record(tmp, scenario)
            metrics = {"status": status, "reason": reason, "scenario": scenario.source_path and
                       str(scenario.source_path), "scenario_sha256": scenario_sha256(scenario, resolved),
                       "seed": scenario.seed, "versions": _versions()}
            computed = compute_metrics(log, scenario, built.surfaces, wall_time=wall,
                                       segment_times=built.trajectory.segment_times)
            metrics.update(computed)
            metrics.update(_limit_events_and_warnings(built, log))
            _add_contact_loss_events(metrics, log, scenario)
            metrics["null_reasons"] = null_reasons(computed, log, scenario)
            metrics["warnings"] += null_warnings(metrics["null_reasons"], scenario)
            timing["metrics_s"] = time.perf_counter() - clock
            if built.meshcat is not None:
                clock = time.perf_counter()
                (tmp / "meshcat.html").write_text(built.meshcat.StaticHtml())
                timing["meshcat_html_s"] = time.perf_counter() - clock
            clock = time.perf_counter()
        timing["log_wait_s"] = time.perf_counter() - clock
        clock = time.perf_counter()
    if scenario.outputs.figures:
        timing["figures_wait_s"] = time.perf_counter() - clock
    timing["outputs_s"] = time.perf_counter() - start
    return metrics


@contextlib.contextmanager
def _drawing_figures(log: dict, tmp: pathlib.Path, scenario: Scenario, title: str, timing: dict, workers):
    """The figures drawn in other processes while the block runs (none without ``outputs.figures``).

    ``workers``: :class:`drake_hfp.plots.FigureProcesses` started before the simulation (or None).
    ``timing`` gets ``figures_s``: from the start of the drawing to the last figure written.
    """
    if not scenario.outputs.figures:
        yield
        return
    from drake_hfp.plots import drawing_figures

    start = time.perf_counter()
    surface = scenario.surfaces[0] if scenario.surfaces else None
    outputs = scenario.outputs
    with drawing_figures(log, tmp, workers=workers, title=title, surface=surface, fmt=outputs.figure_format,
                         dpi=outputs.figure_dpi, settle_time=outputs.metrics.settle_time):
        yield
    timing["figures_s"] = time.perf_counter() - start


def _write_metrics(tmp: pathlib.Path, metrics: dict, timing: dict) -> None:
    """metrics.json, written last so that it holds the timing of every part (``timing_s``)."""
    metrics["timing_s"] = dict(timing)
    (tmp / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")


@contextlib.contextmanager
def _figure_processes(scenario: Scenario):
    """The processes that will draw the figures, started now so that matplotlib's import overlaps the run.

    None without ``outputs.figures``; ended at the exit if unused (an error before the outputs).
    """
    if not scenario.outputs.figures:
        yield None
        return
    from drake_hfp.plots import FigureProcesses

    processes = FigureProcesses()
    try:
        yield processes
    finally:
        processes.close()


def _headless_meshcat() -> Meshcat:
    """A Meshcat used only to record (its 'listening at' notice is not shown)."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        logger.setLevel(level)


def simulate(scenario: Scenario, out_dir, *, overwrite: bool = False, quiet: bool = False,
             meshcat: bool | None = None, timing: dict | None = None) -> RunResult:
    """Simulates a scenario and writes its run folder (see the module docstring).

    Args:
        scenario: a loaded scenario (:func:`drake_hfp.scenario.load_scenario`).
        out_dir: the run folder to create.
        overwrite: replace an existing folder.
        quiet: no progress output, and no warnings (they are in metrics.json's ``warnings`` all the same;
            otherwise they go to the ``drake_hfp`` logger).
        meshcat: record Meshcat (None: the scenario's ``outputs.meshcat``).
        timing: the caller's own timings to record with the run's (``drake-hfp run`` gives its
            ``imports_s``); not changed.

    Returns:
        The folder, the status ("completed" or "aborted" by a safety limit),
        the reason, the metrics, and the wall time of the run's parts, s
        (``timing``, also metrics.json's ``timing_s``): ``build_s`` (the
        diagram), ``simulation_s``, ``log_s`` (the log's arrays from the
        loggers), then, side by side, ``figures_s`` (drawn in other processes
        where the platform forks, :func:`drake_hfp.plots.drawing_figures`),
        ``log_write_s`` (compressing log.npz, in a thread), ``metrics_s`` and
        ``meshcat_html_s`` (here); ``log_wait_s`` and ``figures_wait_s`` (the
        waits for the thread and the figures at the end), ``outputs_s`` (from
        the log's arrays to the last file) and ``total_s`` (this call); the
        caller's entries first.
    """
    start = time.perf_counter()
    timing = dict(timing or {})
    out_dir = pathlib.Path(out_dir)
    with atomic_output_folder(out_dir, overwrite) as folder, _figure_processes(scenario) as figures:
        use_meshcat = scenario.outputs.meshcat if meshcat is None else meshcat
        built = build_diagram(scenario, meshcat=_headless_meshcat() if use_meshcat else None)
        timing["build_s"] = time.perf_counter() - start
        built.warnings = list(built.warnings) + run_length_warnings(scenario, built.trajectory)
        _warn(built.warnings, quiet)
        try:
            status, reason, wall = run_simulation(built, scenario, quiet=quiet)
        except KeyboardInterrupt:
            metrics = _write_outputs(folder.tmp, built, scenario, "interrupted", "interrupted by the user", 0.0,
                                     out_dir.name, timing, figures)
            _write_metrics(folder.tmp, metrics, timing)
            folder.keep_if_interrupted = True
            raise
        timing["simulation_s"] = wall
        metrics = _write_outputs(folder.tmp, built, scenario, status, reason, wall, out_dir.name, timing, figures)
        timing["total_s"] = time.perf_counter() - start
        _write_metrics(folder.tmp, metrics, timing)
    _warn(metrics["warnings"][len(built.warnings):], quiet)  # the joint-limit events, once the run is done
    return RunResult(out_dir, status, reason, metrics, timing)
