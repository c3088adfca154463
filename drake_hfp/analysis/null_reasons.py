"""Why a metric is null: metrics.json's ``null_reasons`` and the run's warning (docs/log_keys.md, "Metrics").

A metric is null (``None``) when its window holds no sample to compute it
from. The windows are those of :mod:`drake_hfp.analysis.metrics`: the settled window
from the impact switch t_sw + ``settle_time`` to the run's end (or to a contact lost for good,
``settled_end_s``), the position
window from ``position_settle_time``, the impact window after the first
contact, and the listed windows and segments.
"""

import numpy as np

from drake_hfp.control.hybrid_config import is_hybrid_config

__all__ = ["null_reasons", "null_warnings"]

_POSITION = ("position_error_", "orientation_error_")
_TRANSITION = ("impact_overshoot_N", "impact_peak_N")


def _settled_reason(log: dict, m: dict, cfg, t0: float, t1: float, what: str) -> str:
    """Why a window [t0, t1] of the settled metrics has nothing to measure."""
    end = m["duration_s"]
    if t0 > end:
        return f"{what} starts at {t0:.3f} s, after the run's end at {end:.3f} s"
    t = log["t"]
    sel = (t >= t0) & (t <= t1)
    if not np.any(log["in_contact"][sel]):
        return f"the tool does not touch a surface in {what} ({t0:.3f}-{min(t1, end):.3f} s)"
    return f"no contact normal at the contact points in {what} ({t0:.3f}-{min(t1, end):.3f} s)"


def _reason(key: str, log: dict, m: dict, scenario) -> str:
    cfg = scenario.outputs.metrics
    end = m["duration_s"]
    if key.startswith(_POSITION):
        return (
            f"the position window starts at position_settle_time = {cfg.position_settle_time:g} s, "
            f"at or after the run's end at {end:.3f} s"
        )
    if key in ("t_first_contact_s", *_TRANSITION) or (
        key in ("switch_delay_s", "force_settle_time_s") and m.get("t_first_contact_s") is None
    ):
        return f"the tool never touches a surface before the run's end at {end:.3f} s"
    if key in ("t_switch_s", "switch_delay_s"):
        return f"the controller never switches to contact before the run's end at {end:.3f} s"
    if key == "force_settle_time_s":
        return (
            f"the push does not stay within settle_band = {cfg.settle_band:g} N of f_des by the end of the "
            f"impact_window ({cfg.impact_window:g} s after the first contact at {m['t_first_contact_s']:.3f} s)"
        )
    if key == "real_time_factor":
        return "no wall time was measured (an interrupted run)"
    if m.get("t_switch_s") is not None:
        start = m["t_switch_s"] + cfg.settle_time
        lost = m.get("settled_end_s")
        if lost is not None and lost <= start:
            return (
                f"the contact is lost for good at {lost:.3f} s (a loss episode never regained), before the settled "
                f"window starts (the switch at {m['t_switch_s']:.3f} s + settle_time {cfg.settle_time:g} s)"
            )
        return _settled_reason(
            log,
            m,
            cfg,
            start,
            lost if lost is not None else end,
            f"the settled window (the switch at {m['t_switch_s']:.3f} s + settle_time {cfg.settle_time:g} s)",
        )
    return "no sample to compute it from"


def _span_reason(name: str, log: dict, m: dict, scenario) -> str:
    span = m[name]
    what = f"{name} ({'outputs.metrics.windows' if name.startswith('window') else 'the trajectory segment'})"
    return _settled_reason(log, m, scenario.outputs.metrics, span["t0_s"], span["t1_s"], what)


def null_reasons(m: dict, log: dict, scenario) -> dict:
    """{metric key (dotted for windows and segments): why it is null} for every null metric of ``m``."""
    reasons = {}
    for key, value in m.items():
        if value is None:
            reasons[key] = _reason(key, log, m, scenario)
        elif isinstance(value, dict) and key.startswith(("window_", "segment_")):
            for sub, sub_value in value.items():
                if sub_value is None:
                    reasons[f"{key}.{sub}"] = _span_reason(key, log, m, scenario)
    if is_hybrid_config(scenario.controller) and m.get("t_switch_s") is None and "force_error_rms_N" not in m:
        reasons["force_error_*"] = (
            f"not computed: the controller never switches to contact before the run's end "
            f"at {m['duration_s']:.3f} s (so are the alignment and contact metrics)"
        )
    return reasons


def null_warnings(reasons: dict, scenario) -> list[str]:
    """One warning line per reason, naming the metrics it leaves null.

    Contact metrics warn only where a contact is expected: a hybrid controller with a surface.
    """
    by_reason: dict[str, list[str]] = {}
    for key, reason in reasons.items():
        by_reason.setdefault(reason, []).append(key)
    contact_expected = is_hybrid_config(scenario.controller) and bool(scenario.surfaces)
    lines = []
    for reason, keys in by_reason.items():
        if not contact_expected and not any(k.startswith(_POSITION) for k in keys):
            continue  # no force control, or nothing to touch: null contact metrics are no surprise
        shown = ", ".join(keys[:4]) + (f" and {len(keys) - 4} more" if len(keys) > 4 else "")
        lines.append(
            f"metrics.json: {shown} {'is' if len(keys) == 1 else 'are'} null: {reason} (null_reasons lists each)"
        )
    return lines
