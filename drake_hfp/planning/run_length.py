"""How long a scenario's path and force profile really are, and the warning when the run ends first.

A Line given a ``max_speed`` lasts 1.875 · L / v (the quintic's peak speed is
1.875 times its mean, docs/scenarios.md "Trajectory segments"), so the end of a
path is easy to misjudge; ``drake-hfp run NAME --path`` prints the table of
:func:`path_table`, and a run whose ``duration`` ends before the path or the
force profile warns (:func:`run_length_warnings`).
"""

import numpy as np

__all__ = ["segment_summaries", "path_table", "run_length_warnings"]

#: Samples per segment for its length (the speed is smooth within a segment).
_SAMPLES = 401


def _speed(trajectory, times: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(trajectory.eval(float(t))[1][:3]) for t in times])


def _length(trajectory, t0: float, t1: float) -> float:
    """The tool-tip path length between t0 and t1, m (trapezoidal rule on the desired speed)."""
    if t1 <= t0:
        return 0.0
    times = np.linspace(t0, t1, _SAMPLES)
    return float(np.trapezoid(_speed(trajectory, times), times))


def segment_summaries(scenario, trajectory) -> list[dict]:
    """Per trajectory segment: its index, kind, start and end (s), length (m) and peak speed (m/s)."""
    times = trajectory.segment_times
    rows = []
    for i, segment in enumerate(scenario.trajectory):
        t0, t1 = float(times[i]), float(times[i + 1])
        peak = float(np.max(_speed(trajectory, np.linspace(t0, t1, _SAMPLES)))) if t1 > t0 else 0.0
        rows.append(
            {
                "index": i,
                "kind": type(segment).__name__,
                "t0_s": t0,
                "t1_s": t1,
                "length_m": _length(trajectory, t0, t1),
                "peak_speed_m_s": peak,
            }
        )
    return rows


def path_table(scenario, trajectory) -> str:
    """The path as a table: one line per segment, then the totals and the run's duration."""
    rows = segment_summaries(scenario, trajectory)
    lines = [f"{'segment':16s} {'from s':>8s} {'to s':>8s} {'length m':>9s} {'peak m/s':>9s}"]
    for r in rows:
        name = f"[{r['index']}] {r['kind']}"
        lines.append(f"{name:16s} {r['t0_s']:8.3f} {r['t1_s']:8.3f} {r['length_m']:9.4f} {r['peak_speed_m_s']:9.4f}")
    total = sum(r["length_m"] for r in rows)
    lines.append(f"path: {total:.4f} m in {trajectory.end_time:.3f} s; the run's duration is {scenario.duration:g} s")
    lines.extend(run_length_warnings(scenario, trajectory))
    return "\n".join(lines)


def _force_end(force) -> float:
    """The time of the force profile's last change, s (0 for a constant; a Sine never ends)."""
    breaks = force.breaks()
    return max(breaks) if breaks else 0.0


def run_length_warnings(scenario, trajectory) -> list[str]:
    """A line when ``duration`` ends before the trajectory (saying where the cut falls) or the force profile."""
    duration, end = float(scenario.duration), float(trajectory.end_time)
    lines = []
    if duration < end - 1e-9:
        times = trajectory.segment_times
        i = int(np.searchsorted(times, duration, side="right")) - 1
        t0, t1 = float(times[i]), float(times[i + 1])
        kind = type(scenario.trajectory[i]).__name__
        length, done = _length(trajectory, t0, t1), _length(trajectory, t0, duration)
        total = _length(trajectory, 0.0, end)
        later = len(scenario.trajectory) - i - 1
        rest = (
            f", and the {later} segments after it are not played"
            if later > 1
            else ", and the segment after it is not played"
            if later
            else ""
        )
        lines.append(
            f"duration = {duration:g} s ends before the trajectory, which ends at {end:.3f} s: "
            f"trajectory[{i}] ({kind}, {length:.4f} m from {t0:.3f} to {t1:.3f} s) is cut at {done:.4f} m"
            f"{rest}; the whole path is {total:.4f} m; set duration >= {end:.3f} s to run all of it "
            f"(drake-hfp run NAME --path shows every segment)"
        )
    force_end = _force_end(scenario.force)
    if duration < force_end - 1e-9:
        lines.append(
            f"duration = {duration:g} s ends before the force profile, whose last change is at "
            f"{force_end:.3f} s (force: !{type(scenario.force).__name__})"
        )
    return lines
