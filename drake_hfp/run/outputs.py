"""A run folder's files: log.npz, metrics.json (with the events and warnings), figures, scenario.yaml, meshcat.html.

:func:`write_outputs` writes them from a finished run's built diagram, each
part's wall time into the run's ``timing`` (see :func:`drake_hfp.run.simulate.simulate`):
the figures are drawn in other processes (:func:`figure_processes`, started
before the run) and log.npz is compressed in a thread while the metrics are
computed; :func:`write_metrics` writes metrics.json last, with that timing.
:func:`results_block` is the console's summary of metrics.json at the end of ``drake-hfp run``.
"""

import contextlib
import hashlib
import json
import pathlib
import time

import drake_hfp
from drake_hfp.analysis.contact_loss_events import describe_loss, run_loss_events
from drake_hfp.analysis.figure_processes import FigureProcesses, drawing_figures
from drake_hfp.analysis.joint_limit_events import describe_event, joint_limit_events
from drake_hfp.analysis.metrics import compute_metrics
from drake_hfp.analysis.null_reasons import null_reasons, null_warnings
from drake_hfp.run.log import make_log, saving_log
from drake_hfp.run.loop import RunOutcome
from drake_hfp.scenario.record import (
    copy_user_meshes,
    git_revision,
    record_user_arm,
    scenario_tree,
    tagged_scenario_yaml,
)
from drake_hfp.scenario.schema import Scenario
from drake_hfp.station import Station

__all__ = ["write_outputs", "write_metrics", "figure_processes", "scenario_sha256", "versions", "results_block"]


def _limit_events_and_warnings(built: Station, log: dict, warnings) -> dict:
    """metrics.json's ``joint_limit_events`` and ``warnings`` (the run's before it, then one line per event)."""
    events = joint_limit_events(log["t"], log["q"], *built.robot.position_limits())
    return {"joint_limit_events": events, "warnings": list(warnings) + [describe_event(e) for e in events]}


def _add_contact_loss_events(metrics: dict, log: dict, scenario: Scenario) -> None:
    """metrics.json's ``contact_loss_events`` (hybrid controllers, one per loss episode), and one warning line each."""
    events = run_loss_events(log, scenario.controller)
    if events is None:
        return
    metrics["contact_loss_events"] = events
    metrics["warnings"].extend(describe_loss(e) for e in events)


def versions() -> dict:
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
    """The run folder's scenario.yaml, which re-runs from any folder (:mod:`drake_hfp.scenario.record`)."""
    tree = scenario_tree(scenario)
    notes = record_user_arm(scenario, tree) + copy_user_meshes(scenario, tree, tmp)
    text = _scenario_header(scenario) + "".join(f"{line}\n" for line in notes) + tagged_scenario_yaml(tree)
    (tmp / "scenario.yaml").write_text(text, encoding="utf-8")


def write_outputs(
    tmp: pathlib.Path,
    built: Station,
    scenario: Scenario,
    outcome: RunOutcome,
    title: str,
    timing: dict,
    warnings=(),
    figure_processes=None,
) -> dict:
    """Writes the run folder's files; adds the wall time of each part to ``timing`` (see :func:`simulate`).

    ``warnings``: the run's warnings before it started (its plan's and its outputs'), metrics.json's first.
    """
    start = time.perf_counter()
    status, reason, wall, context = outcome
    log = make_log(built, scenario, context)
    timing["log_s"] = time.perf_counter() - start
    limits = built.controller.model.effort_limits
    with _drawing_figures(log, tmp, scenario, title, timing, figure_processes, limits):  # before the log's thread
        with saving_log(tmp / "log.npz", log, timing):
            clock = time.perf_counter()
            resolved = _resolved_yaml(scenario)
            _write_scenario_record(tmp, scenario)
            metrics = {
                "status": status,
                "reason": reason,
                "scenario": scenario.source_path and str(scenario.source_path),
                "scenario_sha256": scenario_sha256(scenario, resolved),
                "seed": scenario.seed,
                "versions": versions(),
            }
            computed = compute_metrics(
                log, scenario, built.surfaces, wall_time=wall, segment_times=built.trajectory.segment_times
            )
            metrics.update(computed)
            metrics.update(_limit_events_and_warnings(built, log, warnings))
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
def _drawing_figures(
    log: dict, tmp: pathlib.Path, scenario: Scenario, title: str, timing: dict, workers, torque_limits=None
):
    """The figures drawn in other processes while the block runs (none without ``outputs.figures``).

    ``workers``: :class:`drake_hfp.analysis.figure_processes.FigureProcesses` started before the simulation (or None).
    ``torque_limits``: the joints' effort limits, N m (torques.png draws them).
    ``timing`` gets ``figures_s``: from the start of the drawing to the last figure written.
    """
    if not scenario.outputs.figures:
        yield
        return
    start = time.perf_counter()
    surface = scenario.surfaces[0] if scenario.surfaces else None
    outputs = scenario.outputs
    with drawing_figures(
        log,
        tmp,
        workers=workers,
        title=title,
        surface=surface,
        fmt=outputs.figure_format,
        dpi=outputs.figure_dpi,
        settle_time=outputs.metrics.settle_time,
        size=tuple(outputs.figure_size) or None,
        torque_limits=torque_limits,
        controller=scenario.controller,
    ):
        yield
    timing["figures_s"] = time.perf_counter() - start


def write_metrics(tmp: pathlib.Path, metrics: dict, timing: dict) -> None:
    """metrics.json, written last so that it holds the timing of every part (``timing_s``)."""
    metrics["timing_s"] = dict(timing)
    (tmp / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")


@contextlib.contextmanager
def figure_processes(scenario: Scenario):
    """The processes that will draw the figures, started now so that matplotlib's import overlaps the run.

    None without ``outputs.figures``; ended at the exit if unused (an error before the outputs).
    """
    if not scenario.outputs.figures:
        yield None
        return
    processes = FigureProcesses()
    try:
        yield processes
    finally:
        processes.close()


def _rms_max(metrics: dict, prefix: str, unit: str, scale: float = 1.0, shown: str | None = None) -> str:
    """'RMS a, max b' of metrics.json's ``<prefix>_rms_<unit>`` and ``_max_``, or 'none' when null."""
    rms, peak = metrics.get(f"{prefix}_rms_{unit}"), metrics.get(f"{prefix}_max_{unit}")
    if rms is None or peak is None:
        return "none"
    shown = f" {unit if shown is None else shown}".replace(" °", "°")
    return f"RMS {rms * scale:.3g}{shown}, max {peak * scale:.3g}{shown}"


def _null_notes(metrics: dict, keys: list[str]) -> list[str]:
    """One line per distinct reason (null_reasons) why these metrics are null."""
    reasons = metrics.get("null_reasons", {})
    return [f"  (none: {why})" for why in dict.fromkeys(reasons[k] for k in keys if k in reasons)]


def _events(events: list[dict], joint: bool = False) -> str:
    """'none', or the count and when the first few start (with the joint of a joint-limit event)."""
    if not events:
        return "none"
    starts = ", ".join((f"joint {e['joint']} " if joint else "") + f"at t = {e['t_start_s']:.3f} s" for e in events[:3])
    return f"{len(events)} ({starts}{', ...' if len(events) > 3 else ''})"


def results_block(metrics: dict) -> str:
    """The console's summary of a finished run: the headline metrics of metrics.json, as it holds them.

    Hybrids: the force error (settled), misalignment and path error (settled, in contact) and the
    contact-loss events; the other controllers: the position error. Then the joint-limit events and the
    speed: the simulation's own real-time factor (``real_time_factor`` over ``wall_time_s``) with the
    initialisation (the control step's compile on a first run, ``timing_s.initialize_s``) apart.
    """
    hybrid = "contact_loss_events" in metrics
    if not hybrid:
        lines = [f"  position error   {_rms_max(metrics, 'position_error', 'm', 1e3, 'mm')}"]
        lines += _null_notes(metrics, ["position_error_rms_m"])
    else:  # the settled metrics: none without the switch to contact
        lines = [
            f"  force error      {_rms_max(metrics, 'force_error', 'N')} (settled)",
            f"  misalignment     {_rms_max(metrics, 'misalignment', 'deg', shown='°')}",
            f"  path error       {_rms_max(metrics, 'path_error', 'm', 1e3, 'mm')}",
        ]
        keys = ["t_switch_s", "force_error_rms_N", "misalignment_rms_deg", "path_error_rms_m"]
        lines += _null_notes(metrics, keys)
    if hybrid:
        lines.append(f"  contact losses   {_events(metrics['contact_loss_events'])}")
    lines.append(f"  joint limits     {_events(metrics['joint_limit_events'], joint=True)}")
    lines.append(f"  speed            {_speed(metrics)}")
    return "\n".join(lines)


def _speed(metrics: dict) -> str:
    """Simulated time, its wall time and their ratio; the initialisation apart."""
    rate, wall = metrics.get("real_time_factor"), metrics.get("wall_time_s")
    initialize = metrics.get("timing_s", {}).get("initialize_s")
    text = (
        f"{metrics['duration_s']:.2f} s simulated in {wall:.2f} s wall: {rate:.2f}x real time"
        if rate is not None
        else "not measured (an interrupted run)"
    )
    if initialize is not None:
        text += f"; initialisation {initialize:.2f} s apart (a first run compiles the control step there)"
    return text
