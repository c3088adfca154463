"""Closed loop on surfaces the controller does not know: surface following and the alignment feed-forward.

Short runs of the whole diagram (plant, sensor, controller); the metrics are the ground truth's (the
plant's contact results, the surfaces' exact geometry).
"""

import textwrap

import numpy as np
import pytest

from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario

# A plane tilted 20° about task y (a box's top face), the table's placement; the ball meets it at
# z ≈ 0.235 m at (0.4, 0.5). The approach ends 2 cm under the surface; the slide that follows is given at
# the height set by the test (the user does not know the surface's height).
TILTED_PLANE = textwrap.dedent("""\
    description: "tilted plane 20 deg, the path under or over the surface"
    duration: 5.0
    task_frame: {offset: [0.1, 0.1, -0.2], yaw: 2.1363}
    start: {pose: [0.4, 0.5, 0.265, -1.6, 0.1, -0.1]}
    surfaces:
      - !Box {size: [1.2, 1.2, 0.1], pose: [0.5, 0.4, 0.135, 0.0, 0.3490658503988659, 0.0]}
    controller: !ToolHybridConfig {}
    trajectory:
      - !Hold {duration: 0.5}
      - !Line {target: [0.4, 0.5, 0.215, -1.6, 0.1, -0.1], duration: 1.5}
      - !Hold {duration: 1.0}
      - !Line {target: [0.45, 0.44, 0.215, -1.6, 0.1, -0.1], duration: 1.5}
      - !Hold {duration: 0.5}
    force: !Constant {value_N: 10.0}
    sensor: {gravity_compensation: true}
    outputs: {figures: false, meshcat: false, progress: false, metrics: {settle_time: 1.0, segments: [3]}}
    """)


def run_tilted_plane(tmp_path, name, overrides):
    path = tmp_path / "tilted_plane.yaml"
    path.write_text(TILTED_PLANE)
    result = simulate(load_scenario(path, overrides), tmp_path / name)
    assert result.status == "completed", result.reason
    with np.load(tmp_path / name / "log.npz") as log:
        return result.metrics, log["p_TC"].copy()


def slide_at(z):
    return f"trajectory[3].target=[0.45, 0.44, {z}, -1.6, 0.1, -0.1]"


@pytest.fixture(scope="module")
def tilted_plane_runs(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("tilted")
    follow = "controller.surface_following.enabled=true"
    thesis = ["controller.surface_following.enabled=false", "controller.alignment.feedforward=false"]
    return {
        "thesis": run_tilted_plane(tmp_path, "thesis", thesis),
        "below": run_tilted_plane(tmp_path, "below", [follow, slide_at(0.205)]),  # 3 cm under the surface
        "above": run_tilted_plane(tmp_path, "above", [follow, slide_at(0.265)]),  # 3 cm over it
    }


def test_thesis_law_leaks_the_paths_height_into_the_task_plane(tilted_plane_runs):
    """Eq. 4.3.2 on a 20° plane with the path 2 cm under it: the ball rests millimetres off the user's x–y."""
    metrics, _ = tilted_plane_runs["thesis"]
    assert metrics["path_error_max_m"] > 4e-3
    assert metrics["contact_losses"] == 0


@pytest.mark.parametrize("name", ["below", "above"])
def test_surface_following_traces_the_path_whatever_its_height(tilted_plane_runs, name):
    """Surface following: task-plane path error RMS < 0.5 mm, max < 2 mm, with the path 3 cm under or over."""
    metrics, _ = tilted_plane_runs[name]
    assert metrics["path_error_rms_m"] < 5e-4
    assert metrics["path_error_max_m"] < 2e-3
    assert metrics["contact_losses"] == 0
    assert metrics["force_error_rms_N"] < 0.3
    assert metrics["misalignment_max_deg"] < 1.0


def test_surface_following_gives_the_same_task_plane_motion_for_any_path_height(tilted_plane_runs):
    """The ball's x–y in T is the same (to rounding) whether the path runs 3 cm under or 3 cm over the plane."""
    _, below = tilted_plane_runs["below"]
    _, above = tilted_plane_runs["above"]
    np.testing.assert_allclose(above[:, :2], below[:, :2], rtol=0, atol=1e-9)


def test_segment_metrics_cover_the_slide(tilted_plane_runs):
    """outputs.metrics.segments: [3] reports the slide (trajectory[3], 3.0–4.5 s) as segment_3."""
    metrics, _ = tilted_plane_runs["thesis"]
    slide = metrics["segment_3"]
    assert (slide["t0_s"], slide["t1_s"]) == (3.0, 4.5)
    assert 0 < slide["path_error_max_m"] <= metrics["path_error_max_m"]
    assert slide["misalignment_max_deg"] <= metrics["misalignment_max_deg"] + 1e-12


# The waves scenario (slopes ±30°, 6 cm crests), hold shortened, 3 s into its 5 cm/s slide, with the slide
# given 3 cm under or over the waves' mean height: the path is then 1 to 5 cm off the surface.
WAVES_SLIDE = [
    "duration=7.5",
    "trajectory[2].duration=0.5",
    "trajectory[3].max_speed=null",
    "trajectory[3].duration=9.375",
    "outputs.figures=false",
    "outputs.meshcat=false",
    "outputs.progress=false",
    "outputs.metrics.settle_time=1.0",
]


def run_waves(tmp_path, name, overrides):
    result = simulate(load_scenario("waves", WAVES_SLIDE + overrides), tmp_path / name)
    assert result.status == "completed", result.reason
    with np.load(tmp_path / name / "log.npz") as log:
        return result.metrics, log["p_TC"].copy()


@pytest.fixture(scope="module")
def waves_runs(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("waves")
    return {
        z: run_waves(tmp_path, f"z{z}", [f"trajectory[3].target=[0.6, 0.35, {z}, -1.6, 0.1, -0.1]"])
        for z in (0.145, 0.205)
    }


def test_waves_at_either_path_height_meet_the_unknown_surface_limits(waves_runs):
    """Both options on (the defaults): no loss, force RMS < 0.3 N / max < 1.5 N, misalignment RMS < 1.5° /
    max < 4°, task-plane path error RMS < 0.5 mm / max < 2 mm, with the path 3 cm under or over."""
    for metrics, _ in waves_runs.values():
        assert metrics["contact_losses"] == 0
        assert metrics["force_error_rms_N"] < 0.3 and metrics["force_error_max_N"] < 1.5
        assert metrics["misalignment_rms_deg"] < 1.5 and metrics["misalignment_max_deg"] < 4.0
        assert metrics["path_error_rms_m"] < 5e-4 and metrics["path_error_max_m"] < 2e-3


def test_a_segment_the_run_did_not_finish_ends_with_the_run(waves_runs):
    """The runs stop 4 s into the slide (trajectory[3], 3.5 s to 12.875 s as planned): segment_3 spans 3.5–7.5 s."""
    for metrics, _ in waves_runs.values():
        assert metrics["segment_3"]["t0_s"] == pytest.approx(3.5, abs=1e-12)
        assert metrics["segment_3"]["t1_s"] == pytest.approx(7.5, abs=1e-9)


def test_waves_give_the_same_task_plane_motion_for_any_path_height(waves_runs):
    """On a curved surface too, the ball's x–y in T does not depend on the path's height (to rounding)."""
    (_, low), (_, high) = waves_runs.values()
    np.testing.assert_allclose(high[:, :2], low[:, :2], rtol=0, atol=1e-9)


def test_feedforward_holds_with_the_noise_studys_largest_sensor_noise(tmp_path):
    """Sensor noise (fx, fy, fz) = (0.2, 0.2, 0.4) N, torques 0.01 N m, unfiltered: the filtered normal rate keeps
    the tool within 4° of the normal on the waves (misalignment RMS < 1.5°), no loss, force RMS < 0.3 N."""
    metrics, _ = run_waves(tmp_path, "noisy", ["sensor.noise_std=[0.2, 0.2, 0.4, 0.01, 0.01, 0.01]"])
    assert metrics["contact_losses"] == 0 and metrics["force_error_rms_N"] < 0.3
    assert metrics["misalignment_rms_deg"] < 1.5 and metrics["misalignment_max_deg"] < 4.0
