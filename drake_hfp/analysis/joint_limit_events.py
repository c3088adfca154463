"""Joint position limits during a run: the stretches a joint spends at a limit, and the safety stop.

A joint is *at its limit* when it is within :data:`JOINT_LIMIT_BAND` (1°) of a
position limit of the model (the plant's limits, the real PUMA's; see
:func:`drake_hfp.robots.puma560.kinematics.qlim`). The same definition serves three
places:

* ``metrics.json``'s ``joint_limit_events`` (:func:`joint_limit_events`, from
  the log's q), with one warning line each at the end of a run
  (:func:`describe_event`);
* the safety stop ``safety.stop_at_joint_limit`` (:class:`JointLimitWatch`,
  in the run's monitor);
* the reach check before a hybrid run and ``drake-hfp place``
  (:mod:`drake_hfp.planning.search`).
"""

import math

import numpy as np

from drake_hfp.robots.limits import JOINT_LIMIT_BAND, nearest_limit

__all__ = ["joint_limit_events", "describe_event", "JointLimitWatch", "true_runs"]


def joint_limit_events(
    t: np.ndarray, q: np.ndarray, lower: np.ndarray, upper: np.ndarray, *, band: float = JOINT_LIMIT_BAND
) -> list[dict]:
    """One event per stretch a joint spends within ``band`` of a position limit, in time order.

    Args:
        t: (N,) sample times, s (evenly sampled, as the run's log).
        q: (N, 6) joint angles, rad.
        lower, upper: (n,) position limits, rad.
        band: how near a limit counts as at it, rad.

    Returns:
        Dicts ``{joint (1–6), t_start_s, duration_s, limit ("lower"/"upper"), limit_deg,
        closest_deg}``: the stretch lasts from its first sample to the first sample
        after it (one sample period for the last sample of the log), and
        ``closest_deg`` is the smallest distance to the limit in it, ° (negative: beyond).
    """
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    if len(t) == 0:
        return []
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    distance, at_upper = nearest_limit(q, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
    events = []
    for j in range(q.shape[1]):
        for start, stop in true_runs(distance[:, j] < band):
            t_stop = t[stop] if stop < len(t) else t[-1] + dt
            upper_side = bool(at_upper[start, j])
            events.append(
                {
                    "joint": j + 1,
                    "t_start_s": float(t[start]),
                    "duration_s": float(t_stop - t[start]),
                    "limit": "upper" if upper_side else "lower",
                    "limit_deg": math.degrees(float((upper if upper_side else lower)[j])),
                    "closest_deg": math.degrees(float(np.min(distance[start:stop, j]))),
                }
            )
    return sorted(events, key=lambda e: (e["t_start_s"], e["joint"]))


def describe_event(event: dict) -> str:
    """The warning line of one joint-limit event."""
    return (
        f"joint {event['joint']} within {math.degrees(JOINT_LIMIT_BAND):g}° of its {event['limit']} limit "
        f"{event['limit_deg']:.1f}° for {event['duration_s']:.3f} s from t = {event['t_start_s']:.3f} s "
        f"(closest {event['closest_deg']:.2f}°)"
    )


class JointLimitWatch:
    """The safety stop ``stop_at_joint_limit``: a reason once a joint comes within the band of a limit."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, band: float = JOINT_LIMIT_BAND):
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        self.band = band

    def update(self, q: np.ndarray) -> str | None:
        """The stop reason for joint angles q (rad), or None while every joint is clear of its limits."""
        distance, at_upper = nearest_limit(np.asarray(q, dtype=float), self.lower, self.upper)
        j = int(np.argmin(distance))
        if distance[j] >= self.band:
            return None
        side = "upper" if at_upper[j] else "lower"
        limit = (self.upper if at_upper[j] else self.lower)[j]
        return (
            f"joint {j + 1} at {math.degrees(q[j]):.2f}° is within {math.degrees(self.band):g}° of its {side} "
            f"limit {math.degrees(limit):.1f}° (safety.stop_at_joint_limit)"
        )


def true_runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[(start, stop)) index ranges where a boolean array is True."""
    edges = np.diff(np.concatenate(([0], flags.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))
