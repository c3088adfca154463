"""A run's simulator loop: the simulator advanced to the scenario's duration under the run's monitor.

:func:`run_simulation` advances in chunks (:func:`advance_times`) so that the
progress line (:func:`run_progress_text`) is updated and a safety limit
(:class:`drake_hfp.run.monitor.RunMonitor`) stops the run; it records Meshcat when
the built diagram has one (:func:`headless_meshcat`).
"""

import logging
import math
import time
import typing

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context

from drake_hfp.run.monitor import RunMonitor
from drake_hfp.run.progress import Progress, format_duration, time_left
from drake_hfp.scenario.schema import Scenario
from drake_hfp.station import Station

__all__ = ["RunOutcome", "advance_times", "run_progress_text", "make_simulator", "run_simulation", "headless_meshcat"]


class RunOutcome(typing.NamedTuple):
    """How a run ended, and the context its loggers' data live in."""

    status: str  # "completed", "aborted" (a safety limit) or "interrupted" (Ctrl-C)
    reason: str  # why it was aborted ("" when completed)
    wall: float  # wall time of the simulation, s (from the end of the initialisation to the last advance)
    context: Context  # the simulator's root context


def advance_times(duration: float, max_chunk: float = 0.5) -> list[float]:
    """The times the simulator advances to: at most ``max_chunk`` s apart, landing on every tenth of the run."""
    per_tenth = math.ceil(duration / 10 / max_chunk - 1e-9)
    steps = 10 * per_tenth
    return [duration * k / steps for k in range(1, steps)] + [duration]


def run_progress_text(t: float, duration: float, wall: float) -> str:
    """The run's progress line: simulated and wall time, the real-time factor and the wall time left."""
    left = time_left(t, duration, wall)
    return f"  t = {t:6.2f} / {duration:.2f} s   wall {wall:6.1f} s   ({t / max(wall, 1e-9):.2f}x real time)" + (
        f"   about {format_duration(left)} left" if left is not None and t < duration else ""
    )


def make_simulator(built: Station, scenario: Scenario) -> Simulator:
    """The run's simulator with the scenario's settings; its context starts at the plant's default, q0."""
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    return simulator


def run_simulation(
    built: Station,
    scenario: Scenario,
    *,
    simulator: Simulator | None = None,
    quiet: bool = False,
    timing: dict | None = None,
) -> RunOutcome:
    """Runs the simulator to the scenario's duration.

    Args:
        built: the built station.
        scenario: its scenario (duration, simulator, safety and progress settings).
        simulator: the run's simulator (:func:`make_simulator`; made here when None). A caller that
            keeps it reads the logs from its context even when the run is interrupted.
        quiet: no progress line.
        timing: gets ``initialize_s``, the wall time of ``Simulator.Initialize`` (s), which compiles the
            control step on a first run (numba's cache cold).

    Returns:
        The status, the reason, the wall time of the simulation (s) and the context: the wall time runs
        from the end of the initialisation to the last advance, the clock of the progress line, so that
        simulated time over it is the simulation's own real-time factor, the compile apart.
    """
    simulator = simulator if simulator is not None else make_simulator(built, scenario)
    context = simulator.get_mutable_context()
    monitor = RunMonitor(built, scenario.safety)
    reason = monitor.reasons
    simulator.set_monitor(monitor)
    if built.meshcat is not None:
        built.meshcat.StartRecording(frames_per_second=32.0, set_visualizations_while_recording=False)
    start = time.perf_counter()
    simulator.Initialize()
    initialized = time.perf_counter()
    if timing is not None:
        timing["initialize_s"] = initialized - start
    duration = scenario.duration
    progress = Progress(duration) if scenario.outputs.progress and not quiet else None
    status = "completed"
    wall = 0.0
    for t in advance_times(duration):
        result = simulator.AdvanceTo(t)
        wall = time.perf_counter() - initialized
        if progress is not None:
            progress.update(context.get_time(), run_progress_text(context.get_time(), duration, wall))
        if result.reason() == result.ReturnReason.kReachedTerminationCondition or reason:
            status = "aborted"
            break
    if progress is not None:
        progress.close()
    if built.meshcat is not None:
        built.meshcat.StopRecording()
        built.meshcat.PublishRecording()
    return RunOutcome(status, (reason[0] if reason else ""), wall, context)


def headless_meshcat() -> Meshcat:
    """A Meshcat used only to record (its 'listening at' notice is not shown)."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        logger.setLevel(level)
