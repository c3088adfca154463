"""Contact losses during a run: metrics.json's ``contact_loss_events``, their warnings, the safety stop.

A loss is a stretch of the controller's mode 2 ("contact lost", declared by the tool hybrid's loss
test, :class:`~drake_hfp.systems.controllers.tool_hybrid.ContactLossConfig`; docs/contact_loss.md) after the tool
touched a surface (ground truth) since the previous one: a force that switched the controller into
contact without a surface (the wrist at its joint stop) makes no loss when it goes. Losses make
*episodes*: a loss opens one, and it closes once contact has been held for ``close_time`` after a
regain; a loss before that is part of the same episode (the controller goes on with the same search
budget). The same definitions serve:

* ``metrics.json``'s ``contact_loss_events``, one per episode (:func:`contact_loss_events`, from the
  log's mode, contact and tool position), with one warning line each at the end of a run
  (:func:`describe_loss`);
* the safety stop ``safety.stop_on_contact_loss`` (:class:`ContactLossWatch`, in the run's monitor).
"""

import numpy as np

from drake_hfp.analysis.joint_limit_events import true_runs as _runs
from drake_hfp.control.hybrid import CONTACT, LOST
from drake_hfp.control.hybrid_config import is_hybrid_config

__all__ = ["contact_loss_events", "run_loss_events", "describe_loss", "ContactLossWatch"]

#: ``ContactLossConfig.close_time``'s default, s: the contact after a regain that closes an episode.
CLOSE_TIME = 0.2


def _episodes(mode: np.ndarray, dt: float, close_time: float) -> list[list[tuple[int, int]]]:
    """The stretches of mode 2 grouped by episode: a stretch joins the one before it when only mode 1 lies
    between them, for less than ``close_time`` (the controller's count, to half a period)."""
    episodes = []
    for start, stop in _runs(mode == LOST):
        if episodes:
            previous = episodes[-1][-1][1]
            gap = mode[previous:start]
            if np.all(gap == CONTACT) and (start - previous) * dt < close_time - 0.5 * dt:
                episodes[-1].append((start, stop))
                continue
        episodes.append([(start, stop)])
    return episodes


def run_loss_events(log, controller_config) -> list[dict] | None:
    """A run's :func:`contact_loss_events` from its log, with its controller's ``contact_loss.close_time``;
    None for a controller that has no contact mode (not a hybrid)."""
    if controller_config is None or not is_hybrid_config(controller_config):
        return None
    loss = getattr(controller_config, "contact_loss", None)
    close_time = loss.close_time if loss is not None else CLOSE_TIME
    return contact_loss_events(log["t"], log["mode"], log["p_TC"], log["in_contact"], close_time)


def contact_loss_events(
    t: np.ndarray, mode: np.ndarray, p_TC: np.ndarray, in_contact: np.ndarray, close_time: float = CLOSE_TIME
) -> list[dict]:
    """One event per loss episode preceded by a contact, in time order.

    Args:
        t: (N,) sample times, s (evenly sampled, as the run's log).
        mode: (N,) the controller's mode (0 free, 1 contact, 2 contact lost).
        p_TC: (N, 3) tool position in the task frame, m.
        in_contact: (N,) the ground truth: the ball touches a surface. An episode counts when it touched at
            a sample after the previous episode (or since the start) and before this one.
        close_time: the contact after a regain that closes an episode, s (``contact_loss.close_time``).

    Returns:
        Dicts ``{t_start_s, duration_s, recovered, position_T, losses, regains}``: the episode lasts from
        its first sample of mode 2 to the first sample after its last one (to one period past the log's
        end when the run ends in it); ``recovered`` is True when it ended in contact (mode 1 after its
        last loss); ``position_T`` is the tool position at its first sample, m; ``losses`` counts its
        stretches of mode 2 and ``regains`` the contacts regained in it.
    """
    t, mode = np.asarray(t, dtype=float), np.asarray(mode)
    if len(t) == 0:
        return []
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    events = []
    touched_before = np.cumsum(np.asarray(in_contact, dtype=bool))  # contacts up to each sample
    since = 0  # the contacts counted when the previous episode ended
    for stretches in _episodes(mode, dt, close_time):
        start, stop = stretches[0][0], stretches[-1][1]
        touched = start > 0 and touched_before[start - 1] > since
        since = touched_before[stop - 1]
        if not touched:
            continue
        recovered = stop < len(t) and mode[stop] == CONTACT
        t_stop = t[stop] if stop < len(t) else t[-1] + dt
        events.append(
            {
                "t_start_s": float(t[start]),
                "duration_s": float(t_stop - t[start]),
                "recovered": bool(recovered),
                "position_T": [float(v) for v in p_TC[start]],
                "losses": len(stretches),
                "regains": len(stretches) - 1 + int(recovered),
            }
        )
    return events


def describe_loss(event: dict) -> str:
    """The warning line of one contact-loss episode."""
    x, y, z = event["position_T"]
    outcome = "contact regained" if event["recovered"] else "not regained"
    return (
        f"contact lost at t = {event['t_start_s']:.3f} s at ({x:.4f}, {y:.4f}, {z:.4f}) m in T for "
        f"{event['duration_s']:.3f} s ({outcome}; {event['losses']} loss(es), {event['regains']} regain(s) "
        "in the episode); "
        "the tool searched along its approach and held its pose"
    )


class ContactLossWatch:
    """The safety stop ``stop_on_contact_loss``: a reason once the controller declares a contact loss after a
    contact (as :func:`contact_loss_events` counts them)."""

    def __init__(self):
        self._touched = False

    def update(self, t: float, mode: float, touching: bool) -> str | None:
        """The stop reason at time t (s), or None: mode is the controller's, touching the ground truth."""
        if mode != LOST:
            self._touched = self._touched or touching
            return None
        if not self._touched:
            return None
        return f"contact lost at t = {t:.3f} s (safety.stop_on_contact_loss)"
