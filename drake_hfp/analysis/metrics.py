"""Run metrics from a log (metrics.json), as the scenarios' acceptance limits need them.

Definitions (all from the log of :mod:`drake_hfp.run.simulate`):

* position error: |p_des − p| in the task frame over the position-controlled
  directions — all three before the impact switch and for the non-hybrid
  controllers; after the switch only the directions orthogonal to the
  force-controlled one (tool x, y for the tool-space hybrid, task axes not
  selected for the task-space hybrid). Excluded: the first
  ``position_settle_time`` seconds.
* orientation error: the angle of R_TCᵀ R_des (non-hybrid controllers).
* the settled window: from t_sw + ``settle_time`` to the run's end, or to ``settled_end_s``, the
  start of a contact-loss episode never regained (:func:`settled_end`).
* force error: f_des − the ground-truth push along the controlled axis (from
  the plant's contact results), over the settled window (mean absolute,
  RMS, max), also per extra window (``window_i``) and per listed trajectory
  segment (``segment_i``, e.g. the slide); ``sensed_force_error`` the same with the
  sensor's reading.
* misalignment: angle between tool z and the inward surface normal (−n) at the
  ground-truth contact point, after t_sw + ``settle_time``.
* force off axis: angle between the ground-truth contact force and the
  controlled axis (the tool's force axis — tool z by default — or the task
  hybrid's push direction), and the
  largest contact force — where a controller holds its axis force but the
  surface pushes elsewhere (the task-space hybrid on a slope).
* contact loss: ground truth ``in_contact`` false after the first contact
  following t_sw: number of losses and their total time.
* penetration variation: spread (max − min) of the signed distance of the ball
  centre to the surface while in contact after settling.
* normal force error: f_des − the ground-truth normal force F·n (what the
  friction estimator is for: with friction the push along the tool axis and
  the normal force differ), after t_sw + ``settle_time``.
* force axis: ``axis_misalignment`` the angle between the tool's force axis d
  and −n (0 when d is aligned with the normal; equals the misalignment for
  d = tool z); ``tilt_mean_deg`` the mean angle between tool z and −n (the
  tilt achieved when pressing with d at an angle to z).
* drift: the position error on the two position-controlled axes of the force
  frame (tool x, y for d = z) while in contact after settling: RMS, max, per
  axis, and ``drift_within_bound`` (max ≤ ``drift_bound``). With surface
  following it is measured against the followed target (the path projected
  along the approach axis onto the tangent plane), as the controller regulates it.
* path error: the distance, in the plane normal to the approach axis (the task
  plane for task z), between the ball centre and the user's path while in contact
  after settling (``path_error_rms_m``, ``path_error_max_m``): how well the
  tool traces the path's projection onto the surface, whatever the path's height.
* contact transition: ``impact_overshoot_N`` = the largest push − f_des in the
  ``impact_window`` after the first contact (ground truth; negative when the
  push never exceeds f_des), ``impact_peak_N`` that push, and
  ``force_settle_time_s`` the time from the first contact until the push stays
  within ``settle_band`` of f_des for the rest of the window (None if it
  does not).
"""

import math

import numpy as np

from drake_hfp.analysis.contact_loss_events import run_loss_events
from drake_hfp.control.config import TASK_HYBRID
from drake_hfp.control.hybrid_config import is_hybrid_config
from drake_hfp.control.tool_options import approach_axis_of, followed_axis, force_axis_of, rotation_to_axis
from drake_hfp.math.oat import R_from_oat

__all__ = ["compute_metrics", "force_frame_position_error", "angle_between_deg", "task_plane_path_error"]


def _stats(x: np.ndarray, prefix: str, unit: str) -> dict:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {f"{prefix}_rms_{unit}": None, f"{prefix}_max_{unit}": None, f"{prefix}_mean_abs_{unit}": None}
    return {
        f"{prefix}_rms_{unit}": float(np.sqrt(np.mean(x**2))),
        f"{prefix}_max_{unit}": float(np.max(np.abs(x))),
        f"{prefix}_mean_abs_{unit}": float(np.mean(np.abs(x))),
    }


def angle_between_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-row angle between (N, 3) vectors, °; NaN rows (no contact) stay NaN without warnings."""
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ni,ni->n", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _position_error_components(log: dict, scenario) -> np.ndarray:
    """Per-sample position error over the position-controlled directions (m)."""
    e_T = log["y_des"][:, :3] - log["p_TC"]
    contact = log["mode"] >= 1
    controller = type(scenario.controller).__name__
    err = np.linalg.norm(e_T, axis=1)
    if controller == "ToolHybridConfig":
        e_F = force_frame_position_error(log, force_axis_of(scenario.controller), followed_axis(scenario.controller))
        err = np.where(contact, np.linalg.norm(e_F, axis=1), err)
    elif controller == "TaskHybridConfig":
        free_axes = np.asarray(scenario.controller.selection, dtype=float) == 0
        err = np.where(contact, np.linalg.norm(e_T[:, free_axes], axis=1), err)
    return err


def _orientation_error_deg(log: dict) -> np.ndarray:
    out = np.empty(len(log["t"]))
    for k, (R, oat) in enumerate(zip(log["R_TC"], log["y_des"][:, 3:])):
        M = R.T @ R_from_oat(oat)
        out[k] = math.degrees(math.acos(min(1.0, max(-1.0, (np.trace(M) - 1.0) / 2.0))))
    return out


def _contact_losses(t: np.ndarray, in_contact: np.ndarray, start: int) -> tuple[int, float]:
    if start >= len(t):
        return 0, 0.0
    touching = in_contact[start:]
    first = np.flatnonzero(touching)
    if first.size == 0:
        return 0, 0.0
    touching = touching[first[0] :]
    lost = ~touching
    losses = int(np.sum(lost[1:] & ~lost[:-1]))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return losses, float(np.sum(lost) * dt)


def compute_metrics(
    log: dict, scenario, surfaces: list, *, wall_time: float, segment_times: np.ndarray | None = None
) -> dict:
    """The metrics of one run (see the module docstring).

    ``segment_times``: the trajectory's segment boundaries (``TaskTrajectory.segment_times``), for the
    metrics of the segments listed in ``outputs.metrics.segments``.
    """
    t = log["t"]
    cfg = scenario.outputs.metrics
    m: dict = {"duration_s": float(t[-1]) if len(t) else 0.0}
    mode = log["mode"]
    switched = np.flatnonzero(mode >= 1)
    t_sw = float(t[switched[0]]) if switched.size else None
    first_contact = np.flatnonzero(log["in_contact"])
    m["t_first_contact_s"] = float(t[first_contact[0]]) if first_contact.size else None
    m["t_switch_s"] = t_sw
    m["switch_delay_s"] = (t_sw - m["t_first_contact_s"]) if (t_sw is not None and first_contact.size) else None

    pos_err = _position_error_components(log, scenario)
    window = t >= cfg.position_settle_time
    m.update(_stats(pos_err[window], "position_error", "m"))
    if not is_hybrid_config(scenario.controller):
        m.update(_stats(np.radians(_orientation_error_deg(log))[window], "orientation_error", "rad"))

    if t_sw is not None:
        after = t >= t_sw + cfg.settle_time
        end = settled_end(log, scenario.controller)
        if end is not None:  # the key only then: null in metrics.json means a window without samples
            m["settled_end_s"] = end
            after &= t < end
        force_err = log["f_des"] - log["push_true"]
        m.update(_stats(force_err[after], "force_error", "N"))
        m.update(_stats((log["f_des"] - log["push"])[after], "sensed_force_error", "N"))
        spans = {f"window_{i}": (t0, t1) for i, (t0, t1) in enumerate(cfg.windows)}
        if segment_times is not None:  # a segment the run did not finish ends with the run
            spans.update(
                {
                    f"segment_{i}": (float(segment_times[i]), min(float(segment_times[i + 1]), float(t[-1])))
                    for i in cfg.segments
                }
            )
        for name, (t0, t1) in spans.items():
            m[name] = _span_stats(log, scenario, force_err, (t >= t0) & (t <= t1), t0, t1)
        m.update(_alignment_stats(log, after & log["in_contact"]))
        m.update(_force_axis_stats(log, scenario, after & log["in_contact"]))
        losses, lost_time = _contact_losses(t, log["in_contact"], int(switched[0]))
        m["contact_losses"], m["contact_lost_time_s"] = losses, lost_time
        m["penetration_variation_m"] = _penetration_variation(
            log, surfaces, after & log["in_contact"], scenario.ball.radius
        )
        pressing = after & log["in_contact"]
        m.update(_stats(_normal_force_error(log)[pressing], "normal_force_error", "N"))
        m.update(_force_axis_alignment(log, pressing))
        m.update(_path_stats(log, scenario, pressing))
        if type(scenario.controller).__name__ == "ToolHybridConfig":
            m.update(
                _drift_stats(
                    log,
                    pressing,
                    cfg.drift_bound,
                    force_axis_of(scenario.controller),
                    followed_axis(scenario.controller),
                )
            )
    m.update(_transition_stats(log, cfg.impact_window, cfg.settle_band))
    m["max_abs_torque_Nm"] = [float(x) for x in np.max(np.abs(log["tau"]), axis=0)] if len(t) else None
    m["torque_clipped_samples"] = int(np.sum(log["torque_clipped"] > 0.5))
    m["wall_time_s"] = float(wall_time)
    m["real_time_factor"] = float(m["duration_s"] / wall_time) if wall_time > 0 else None
    return m


def settled_end(log, controller_config) -> float | None:
    """Where the settled window ends: the start of a contact-loss episode never regained (s), or None.

    Once the contact is lost for good (the tool hybrid's loss test declared it, its search and hold
    found no admitted contact to the run's end), the force and alignment errors no longer measure the
    force control: the window ends where that episode starts
    (:func:`~drake_hfp.analysis.contact_loss_events.run_loss_events`).
    """
    events = run_loss_events(log, controller_config)
    return events[-1]["t_start_s"] if events and not events[-1]["recovered"] else None


def _span_stats(log: dict, scenario, force_err: np.ndarray, sel: np.ndarray, t0: float, t1: float) -> dict:
    """A window's or segment's force, normal-force, alignment and path metrics."""
    touching = sel & log["in_contact"]
    return {
        "t0_s": t0,
        "t1_s": t1,
        **_stats(force_err[sel], "force_error", "N"),
        **_stats(_normal_force_error(log)[touching], "normal_force_error", "N"),
        **_alignment_stats(log, sel),
        **_path_stats(log, scenario, touching & (log["mode"] >= 1)),
    }


def _alignment_stats(log: dict, sel: np.ndarray) -> dict:
    a = log["tool_z_T"][sel]
    n = -log["surface_normal_T"][sel]
    ok = np.all(np.isfinite(n), axis=1)
    if not np.any(ok):
        return {"misalignment_rms_deg": None, "misalignment_max_deg": None}
    ang = angle_between_deg(a[ok], n[ok])
    return {"misalignment_rms_deg": float(np.sqrt(np.mean(ang**2))), "misalignment_max_deg": float(np.max(ang))}


def _force_axis_stats(log: dict, scenario, sel: np.ndarray) -> dict:
    """How far the contact force is from the controlled axis, and its size (ground truth)."""
    if not np.any(sel):
        return {"force_off_axis_rms_deg": None, "force_off_axis_max_deg": None, "contact_force_max_N": None}
    push = -log["contact_force_T"][sel]  # the tool's force on the surface
    if scenario.controller.KIND == TASK_HYBRID:  # a fixed push direction in T
        axis = np.broadcast_to(np.asarray(scenario.controller.push_direction, dtype=float), push.shape)
    else:
        axis = log["force_axis_T"][sel]
    ang = angle_between_deg(push, axis)
    return {
        "force_off_axis_rms_deg": float(np.sqrt(np.mean(ang**2))),
        "force_off_axis_max_deg": float(np.max(ang)),
        "contact_force_max_N": float(np.max(np.linalg.norm(push, axis=1))),
    }


def _penetration_variation(log: dict, surfaces: list, sel: np.ndarray, radius: float):
    if not surfaces or not np.any(sel):
        return None
    p = log["p_TC"][sel]
    d = np.min(np.array([np.abs(s.geometry.signed_distance(p)) for s in surfaces]), axis=0) - radius
    return float(np.max(d) - np.min(d))


def _normal_force_error(log: dict) -> np.ndarray:
    """f_des − F·n (N): the normal force the surface feels (NaN without a contact normal)."""
    normal_force = np.einsum("ni,ni->n", log["contact_force_T"], log["surface_normal_T"])
    return log["f_des"] - normal_force


def _force_axis_alignment(log: dict, sel: np.ndarray) -> dict:
    n = -log["surface_normal_T"][sel]
    ok = np.all(np.isfinite(n), axis=1)
    if not np.any(ok):
        return {"axis_misalignment_rms_deg": None, "axis_misalignment_max_deg": None, "tilt_mean_deg": None}
    axis = angle_between_deg(log["force_axis_T"][sel][ok], n[ok])
    tilt = angle_between_deg(log["tool_z_T"][sel][ok], n[ok])
    return {
        "axis_misalignment_rms_deg": float(np.sqrt(np.mean(axis**2))),
        "axis_misalignment_max_deg": float(np.max(axis)),
        "tilt_mean_deg": float(np.mean(tilt)),
    }


def force_frame_position_error(log: dict, d_C: np.ndarray, approach_axis: np.ndarray | None = None) -> np.ndarray:
    """(N, 2) position error on the force frame's x, y axes (m): what the tool hybrid's x, y loops regulate.

    The axes are R_TC R_CF's x and y, with R_CF the smallest rotation taking
    tool z onto the force axis (tool x, y when the axis is tool z). Without
    ``approach_axis`` the error is e_T = p_d − p (eq. 4.3.2); with it (surface
    following) it is the target on the plane through the tool normal to the force
    axis m, e* = e_T − (m·e_T / m·u) u, u the approach axis in T.
    """
    e_T = log["y_des"][:, :3] - log["p_TC"]
    R = log["R_TC"]
    R_CF = rotation_to_axis(d_C)
    R_TF = R if R_CF is None else R @ R_CF
    if approach_axis is not None:
        m = R_TF[:, :, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            e_T = e_T - (np.einsum("ni,ni->n", m, e_T) / (m @ approach_axis))[:, None] * approach_axis
    return np.einsum("nji,nj->ni", R_TF, e_T)[:, :2]


def task_plane_path_error(log: dict, u: np.ndarray) -> np.ndarray:
    """(N, 3) the user's path error: p_d − p without its component along the approach axis u (m, in T)."""
    e_T = log["y_des"][:, :3] - log["p_TC"]
    return e_T - np.outer(e_T @ u, u)


def _path_stats(log: dict, scenario, sel: np.ndarray) -> dict:
    """Task-plane distance between the ball centre and the path while pressing (whatever the path's height)."""
    e = np.linalg.norm(task_plane_path_error(log, approach_axis_of(scenario.controller))[sel], axis=1)
    if e.size == 0:
        return {"path_error_rms_m": None, "path_error_max_m": None}
    return {"path_error_rms_m": float(np.sqrt(np.mean(e**2))), "path_error_max_m": float(np.max(e))}


def _drift_stats(log: dict, sel: np.ndarray, bound: float, d_C: np.ndarray, approach_axis) -> dict:
    if not np.any(sel):
        return {
            "drift_rms_m": None,
            "drift_max_m": None,
            "drift_x_rms_m": None,
            "drift_y_rms_m": None,
            "drift_within_bound": None,
        }
    e = force_frame_position_error(log, d_C, approach_axis)[sel]
    norm = np.linalg.norm(e, axis=1)
    return {
        "drift_rms_m": float(np.sqrt(np.mean(norm**2))),
        "drift_max_m": float(np.max(norm)),
        "drift_x_rms_m": float(np.sqrt(np.mean(e[:, 0] ** 2))),
        "drift_y_rms_m": float(np.sqrt(np.mean(e[:, 1] ** 2))),
        "drift_bound_m": float(bound),
        "drift_within_bound": bool(np.max(norm) <= bound),
    }


def _transition_stats(log: dict, window: float, band: float) -> dict:
    """Impact-force overshoot and settling after the first contact (see the module docstring)."""
    t, touching = log["t"], log["in_contact"]
    first = np.flatnonzero(touching)
    empty = {"impact_overshoot_N": None, "impact_peak_N": None, "force_settle_time_s": None}
    if first.size == 0:
        return empty
    t0 = t[first[0]]
    sel = (t >= t0) & (t <= t0 + window)
    push, f_des, ts = log["push_true"][sel], log["f_des"][sel], t[sel]
    k = int(np.argmax(push - f_des))
    outside = np.flatnonzero(np.abs(push - f_des) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] + 1 < len(ts):
        settle = float(ts[outside[-1] + 1] - t0)
    else:
        settle = None
    return {
        "impact_overshoot_N": float(push[k] - f_des[k]),
        "impact_peak_N": float(push[k]),
        "force_settle_time_s": settle,
    }
