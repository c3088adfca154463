"""compute_metrics against values worked out by hand on a synthetic log (no simulation).

The log is sampled every 1/64 s (exact binary times, so no window edge depends on rounding) for 256
samples, t = 0 to 3.984375 s. The controller switches at t = 1 s (sample 64); settle_time 0.5 s puts
the settled stretch at samples 96 to 255. Piecewise-constant signals make every metric a count:

* force error f_des − push_true: 5 N before the settled stretch (excluded), 0.5 N on samples 96-159,
  −1 N on 160-255;
* contact (ground truth) from sample 64, lost on samples 80-87 (before settling) and 200-203;
* tool z tilted 2° from −n on 96-159 and 4° on 160-255 (90° while the contact is lost: no normal then);
* the normal force F·n 9.8 N, then 10.6 N from sample 160 (errors 0.2 N, −0.6 N);
* the path error 5 mm in the task plane (with 2 cm along the approach axis, not counted), then 1 mm.
"""

import math

import numpy as np
import pytest

from drake_hfp.analysis.metrics import compute_metrics
from drake_hfp.scenario.loading import load_scenario

N = 256
DT = 1 / 64
F_DES = 10.0
LOST = [range(80, 88), range(200, 204)]


def _samples(ranges) -> np.ndarray:
    mask = np.zeros(N, dtype=bool)
    for r in ranges:
        mask[list(r)] = True
    return mask


def _tilted_tool_z(angle_deg: np.ndarray) -> np.ndarray:
    """Tool z at angle_deg from task −z (the inward normal of a surface facing +z), tilted about task y."""
    a = np.radians(angle_deg)
    return np.stack([np.sin(a), np.zeros_like(a), -np.cos(a)], axis=1)


def _rotations(tool_z: np.ndarray) -> np.ndarray:
    """R_TC with the given tool z (columns x, y, z; y = task y)."""
    y = np.tile([0.0, 1.0, 0.0], (N, 1))
    x = np.cross(y, tool_z)
    return np.stack([x, y, tool_z], axis=2)


def synthetic_log() -> dict:
    k = np.arange(N)
    t = k * DT
    mode = (k >= 64).astype(float)
    in_contact = (k >= 64) & ~_samples(LOST)
    late = k >= 160
    force_error = np.where(k < 96, 5.0, np.where(late, -1.0, 0.5))
    tilt = np.where(in_contact, np.where(late, 4.0, 2.0), 90.0)
    tool_z = _tilted_tool_z(tilt)
    normal = np.where(in_contact[:, None], [0.0, 0.0, 1.0], np.nan)
    contact_force = np.where(in_contact[:, None], np.outer(np.where(late, 10.6, 9.8), [0, 0, 1]) + [0.3, 0, 0], 0.0)
    p = np.tile([0.4, 0.5, 0.16], (N, 1))
    offset = np.where(late[:, None], [0.0, 1e-3, -0.01], [3e-3, 4e-3, 0.02])  # 1 mm, 5 mm in the plane
    y_des = np.concatenate([p + offset, np.tile([-1.6, 0.0, 0.0], (N, 1))], axis=1)
    return {
        "t": t,
        "mode": mode,
        "in_contact": in_contact,
        "y_des": y_des,
        "p_TC": p,
        "R_TC": _rotations(tool_z),
        "tool_z_T": tool_z,
        "force_axis_T": tool_z,
        "surface_normal_T": normal,
        "contact_force_T": contact_force,
        "f_des": np.full(N, F_DES),
        "push_true": F_DES - force_error,
        "push": F_DES - force_error - 0.1,  # the sensor reads 0.1 N less: its error is 0.1 N larger
        "tau": np.zeros((N, 6)),
        "torque_clipped": np.zeros(N),
    }


@pytest.fixture(scope="module")
def metrics():
    scenario = load_scenario(
        "table_tool_hybrid",
        ["outputs.metrics.settle_time=0.5", "outputs.metrics.windows=[[2.0, 3.0]]", "outputs.metrics.segments=[2]"],
    )
    # segment 2 spans 2.5 s to 5 s: the log ends first, so the segment ends with it
    segment_times = np.array([0.0, 1.0, 2.5, 5.0, 6.0, 7.0])
    return compute_metrics(synthetic_log(), scenario, [], wall_time=2.0, segment_times=segment_times)


def rms(*parts) -> float:
    """RMS of ``count`` samples of ``value`` for each (count, value)."""
    return math.sqrt(sum(n * v * v for n, v in parts) / sum(n for n, _ in parts))


def test_switch_and_first_contact(metrics):
    assert metrics["t_switch_s"] == 1.0 and metrics["t_first_contact_s"] == 1.0
    assert metrics["duration_s"] == 255 / 64
    assert metrics["real_time_factor"] == pytest.approx(255 / 64 / 2.0)


def test_settled_force_error(metrics):
    """160 settled samples: 64 at 0.5 N, 96 at −1 N (the losses included: the force error is over every
    settled sample); the 5 N before settling is left out."""
    assert metrics["force_error_rms_N"] == pytest.approx(rms((64, 0.5), (96, 1.0)), rel=1e-12)
    assert metrics["force_error_rms_N"] == pytest.approx(math.sqrt(0.7), rel=1e-12)
    assert metrics["force_error_max_N"] == 1.0
    assert metrics["force_error_mean_abs_N"] == pytest.approx(0.8, rel=1e-12)
    assert metrics["sensed_force_error_max_N"] == pytest.approx(0.9, rel=1e-12)  # 0.1 N on top of 0.5 N and −1 N
    assert metrics["sensed_force_error_rms_N"] == pytest.approx(rms((64, 0.6), (96, 0.9)), rel=1e-12)


def test_contact_losses(metrics):
    """Two losses after the first contact: 8 and 4 samples, 12/64 s in all."""
    assert metrics["contact_losses"] == 2
    assert metrics["contact_lost_time_s"] == pytest.approx(12 / 64, rel=1e-12)


def test_misalignment_over_the_settled_contact(metrics):
    """64 samples at 2°, 92 at 4° (the 4 lost samples have no normal)."""
    assert metrics["misalignment_rms_deg"] == pytest.approx(rms((64, 2.0), (92, 4.0)), rel=1e-9)
    assert metrics["misalignment_max_deg"] == pytest.approx(4.0, rel=1e-9)
    assert metrics["axis_misalignment_max_deg"] == pytest.approx(4.0, rel=1e-9)  # force axis = tool z
    assert metrics["tilt_mean_deg"] == pytest.approx((64 * 2 + 92 * 4) / 156, rel=1e-9)


def test_normal_force_error(metrics):
    """F·n ignores the 0.3 N tangential part: 0.2 N on 64 samples, −0.6 N on 92."""
    assert metrics["normal_force_error_rms_N"] == pytest.approx(rms((64, 0.2), (92, 0.6)), rel=1e-9)
    assert metrics["normal_force_error_max_N"] == pytest.approx(0.6, rel=1e-9)


def test_path_error_in_the_task_plane(metrics):
    """5 mm on 64 samples, 1 mm on 92; the offsets along the approach axis (2 cm, 1 cm) do not count."""
    assert metrics["path_error_rms_m"] == pytest.approx(rms((64, 5e-3), (92, 1e-3)), rel=1e-9)
    assert metrics["path_error_max_m"] == pytest.approx(5e-3, rel=1e-9)


def test_window(metrics):
    """[2, 3] s: samples 128-192, 32 early (0.5 N, 2°, 0.2 N, 5 mm) and 33 late (−1 N, 4°, −0.6 N, 1 mm)."""
    w = metrics["window_0"]
    assert (w["t0_s"], w["t1_s"]) == (2.0, 3.0)
    assert w["force_error_rms_N"] == pytest.approx(rms((32, 0.5), (33, 1.0)), rel=1e-12)
    assert w["force_error_max_N"] == 1.0
    assert w["misalignment_rms_deg"] == pytest.approx(rms((32, 2.0), (33, 4.0)), rel=1e-9)
    assert w["normal_force_error_rms_N"] == pytest.approx(rms((32, 0.2), (33, 0.6)), rel=1e-9)
    assert w["path_error_rms_m"] == pytest.approx(rms((32, 5e-3), (33, 1e-3)), rel=1e-9)


def test_segment_cut_at_the_end_of_the_run(metrics):
    """Segment 2, 2.5 s to 5 s, ends with the log (3.984375 s): samples 160-255, 96 at −1 N, of which 92 in
    contact at 4°, −0.6 N, 1 mm."""
    s = metrics["segment_2"]
    assert (s["t0_s"], s["t1_s"]) == (2.5, 255 / 64)
    assert s["force_error_rms_N"] == pytest.approx(1.0, rel=1e-12)
    assert s["force_error_mean_abs_N"] == pytest.approx(1.0, rel=1e-12)
    assert s["misalignment_rms_deg"] == pytest.approx(4.0, rel=1e-9)
    assert s["normal_force_error_rms_N"] == pytest.approx(0.6, rel=1e-9)
    assert s["path_error_max_m"] == pytest.approx(1e-3, rel=1e-9)
    assert "segment_1" not in metrics and "window_1" not in metrics


def _lost_from(log: dict, first: int, regained_at: int | None = None) -> dict:
    """The log with the controller's mode 2 (contact lost) from sample ``first``, the ball off the surface
    and pushing nothing there; back in contact (mode 1) from ``regained_at`` when given."""
    log = {key: np.array(value, copy=True) for key, value in log.items()}
    lost = np.arange(N) >= first
    if regained_at is not None:
        lost &= np.arange(N) < regained_at
    log["mode"][lost] = 2.0
    log["in_contact"][lost] = False
    log["push_true"][lost] = 0.0
    log["surface_normal_T"][lost] = np.nan
    return log


def test_the_settled_window_ends_where_the_contact_is_lost_for_good():
    """A loss episode never regained (mode 2 from sample 224 to the end) ends the settled window at its
    start, 3.5 s: the force error is over samples 96-223 (64 at 0.5 N, 64 at −1 N), not the 10 N of the
    lost stretch; a loss regained for longer than contact_loss.close_time leaves the window as it was."""
    scenario = load_scenario("table_tool_hybrid", ["outputs.metrics.settle_time=0.5"])
    lost = compute_metrics(_lost_from(synthetic_log(), 224), scenario, [], wall_time=2.0)
    assert lost["settled_end_s"] == 224 / 64
    assert lost["force_error_rms_N"] == pytest.approx(rms((64, 0.5), (64, 1.0)), rel=1e-12)
    assert lost["force_error_max_N"] == 1.0
    regained = compute_metrics(_lost_from(synthetic_log(), 224, regained_at=230), scenario, [], wall_time=2.0)
    assert "settled_end_s" not in regained
    assert regained["force_error_max_N"] == 10.0  # the 6 lost samples are in the window
