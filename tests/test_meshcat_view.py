"""Meshcat opens on the work cell: the camera framing, checked by geometry and in a headless Chromium render."""

import base64
import math
import os
import re
import struct

import matplotlib.image
import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Meshcat, Sphere

from drake_hfp.common.meshcat_view import (
    ACROSS_AZIMUTH_DEG,
    ACROSS_ELEVATION_DEG,
    AZIMUTH_DEG,
    ELEVATION_DEG,
    VERTICAL_FOV_DEG,
    WorkCell,
    camera_pose,
    find_chromium,
    frame_work_cell,
    screenshot,
    shape_points,
    view_elevation,
    view_heading,
    work_cell,
)
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.station import build_diagram

CHROMIUM = find_chromium()
#: Set by .ci/run: a missing Chromium fails the rendered tests instead of skipping them.
REQUIRE_CHROMIUM = "DRAKE_HFP_REQUIRE_CHROMIUM"


def needs_chromium(test):
    """Skips ``test`` without a headless Chromium, or fails it when REQUIRE_CHROMIUM is set to 1."""
    if CHROMIUM is not None:
        return test
    missing = "no headless Chromium on this machine (apt-get install chromium)"
    if os.environ.get(REQUIRE_CHROMIUM) == "1":

        def fails(*args, **kwargs):
            pytest.fail(f"{missing}, and {REQUIRE_CHROMIUM}=1 requires the rendered tests")

        fails.__name__, fails.__doc__ = test.__name__, test.__doc__
        return fails
    return pytest.mark.skip(reason=f"{missing}: the rendered framing of meshcat.html is not checked")(test)


def view_tangents(points, camera, target):
    """Tangents (x right, y up) of the points' view angles from a camera looking at target, z up."""
    forward = (target - camera) / np.linalg.norm(target - camera)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = np.asarray(points) - camera
    depth = rel @ forward
    assert np.all(depth > 0), "a point is behind the camera"
    return rel @ right / depth, rel @ up / depth


@pytest.mark.parametrize("heading", [0.0, 1.0, -2.5])
def test_camera_fits_the_points_tightly_and_centred(heading):
    """Every point lies within the fill of the view, and the points touch both edges of the tighter direction."""
    rng = np.random.default_rng(3)
    points = rng.uniform([-0.3, -0.6, 0.0], [0.9, 0.4, 1.1], (200, 3))
    fill, aspect = 0.85, 4 / 3
    camera, target = camera_pose(points, heading, fill=fill, aspect=aspect)
    x, y = view_tangents(points, camera, target)
    tan_v = math.tan(math.radians(VERTICAL_FOV_DEG) / 2)
    limits = {"x": (x, fill * aspect * tan_v), "y": (y, fill * tan_v)}
    for axis, (t, limit) in limits.items():
        assert np.max(np.abs(t)) <= limit + 1e-9, axis
    tight = max(limits, key=lambda a: np.max(np.abs(limits[a][0])) / limits[a][1])
    t, limit = limits[tight]
    assert t.max() == pytest.approx(limit) and t.min() == pytest.approx(-limit)  # both edges: no closer camera fits
    back = camera - target
    assert math.degrees(math.asin(back[2] / np.linalg.norm(back))) == pytest.approx(ELEVATION_DEG)
    assert math.atan2(back[1], back[0]) == pytest.approx(heading)


@pytest.mark.parametrize(
    "shape, inside",
    [
        (Box(0.2, 0.4, 0.6), lambda p: np.all(np.abs(p) <= [0.1, 0.2, 0.3], axis=1)),
        (Sphere(0.3), lambda p: np.linalg.norm(p, axis=1) <= 0.3),
        (Ellipsoid(0.1, 0.2, 0.3), lambda p: np.sum((p / [0.1, 0.2, 0.3]) ** 2, axis=1) <= 1),
        (Cylinder(0.1, 0.5), lambda p: (np.hypot(p[:, 0], p[:, 1]) <= 0.1) & (np.abs(p[:, 2]) <= 0.25)),
        (Capsule(0.1, 0.5), lambda p: np.linalg.norm(p - np.clip(p * [0, 0, 1], -0.25, 0.25), axis=1) <= 0.1),
    ],
)
def test_shape_points_hold_the_shape(shape, inside):
    """The hull points' axis-aligned extent covers every point of the shape (a sample of its inside)."""
    points = shape_points(shape)
    sample = np.random.default_rng(0).uniform(-0.6, 0.6, (20000, 3))
    sample = sample[inside(sample)]
    assert len(sample) > 100
    lo, hi = points.min(axis=0), points.max(axis=0)
    assert np.all(sample >= lo - 1e-12) and np.all(sample <= hi + 1e-12)
    assert np.all(hi - lo <= 1.1 * (sample.max(axis=0) - sample.min(axis=0)))  # and not much more


def test_an_elongated_surface_is_seen_across_from_beyond_it():
    """A long slab in front of the robot: the camera looks along its short axis, from the side away from the robot."""
    slab = np.array([[x, y, z] for x in (0.4, 0.8) for y in (-0.6, 0.6) for z in (0.0, 0.3)])
    cell = WorkCell(points=slab, base=np.zeros(3), surface_points=slab)
    # along +x (the short axis, away from the base at x = 0), turned by the set angle
    assert math.degrees(view_heading(cell)) == pytest.approx(ACROSS_AZIMUTH_DEG)
    assert view_elevation(cell) == ACROSS_ELEVATION_DEG  # from higher: the robot behind stands above its far edge
    square = np.array([[x, y, 0.0] for x in (0.4, 1.0) for y in (-0.3, 0.3)])
    beside = WorkCell(points=square, base=np.zeros(3), surface_points=square)
    assert math.degrees(view_heading(beside)) == pytest.approx(AZIMUTH_DEG)  # no long axis: beside the robot
    assert view_elevation(beside) == ELEVATION_DEG


@pytest.mark.parametrize("name", ["parabola", "table_tool_hybrid", "sphere", "circle_tool_ct"])
def test_the_robot_and_the_surfaces_are_in_view(name):
    """For each kind of scene, the robot at its start, the path and the surfaces fit the view with room to spare."""
    built = build_diagram(load_scenario(name))
    cell = work_cell(built)
    camera, target = camera_pose(cell.points, view_heading(cell), elevation_deg=view_elevation(cell))
    x, y = view_tangents(cell.points, camera, target)
    tan_v = math.tan(math.radians(VERTICAL_FOV_DEG) / 2)
    assert np.max(np.abs(y)) <= 0.86 * tan_v and np.max(np.abs(x)) <= 0.86 * 4 / 3 * tan_v
    reach_box = cell.points.max(axis=0) - cell.points.min(axis=0)
    assert np.all(reach_box < 2.5), reach_box  # a surface far larger than the robot's reach is clipped


def recorded_vector(html: str, marker: bytes) -> np.ndarray:
    """The 3-vector value of the embedded Meshcat command that holds ``marker`` (msgpack: three float64)."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    (raw,) = [raw for raw in map(base64.b64decode, blobs) if marker in raw]
    value = raw[raw.index(b"value\x93") + 6 :]
    return np.array([struct.unpack(">d", value[1 + 9 * i : 9 + 9 * i])[0] for i in range(3)])


def test_the_camera_pose_is_in_the_static_html():
    """build_diagram frames a given Meshcat, and the pose survives StaticHtml: the saved page opens on it."""
    meshcat = Meshcat()
    built = build_diagram(load_scenario("table_tool_hybrid"), meshcat=meshcat)
    camera, target = frame_work_cell(meshcat, built)
    html = meshcat.StaticHtml()
    to_three_js = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])  # Meshcat's y-up world
    assert np.allclose(recorded_vector(html, b"set_target"), to_three_js @ target, atol=1e-12)
    assert np.allclose(recorded_vector(html, b"/Cameras/default/rotated/<object>"), to_three_js @ camera, atol=1e-12)


# ----------------------------------------------------------------------------
# Rendered in headless Chromium.


def hidden(html: str, *paths: str) -> str:
    """The page with Meshcat paths hidden (the viewer's own set_property, run before the scene loads)."""
    script = "".join(f"viewer.set_property({p.strip('/').split('/')!r}, 'visible', false);" for p in paths)
    assert html.count("</body>") == 1
    return html.replace("</body>", f"<script>{script}</script>\n</body>")


def changed_box(a: np.ndarray, b: np.ndarray) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) of the pixels that differ between two renders."""
    rows, cols = np.nonzero(np.max(np.abs(a - b), axis=2) > 0.1)
    assert rows.size > 100, "the two renders are the same"
    return cols.min(), rows.min(), cols.max(), rows.max()


@pytest.fixture(scope="module")
def parabola_renders(tmp_path_factory):
    """meshcat.html of a short parabola run rendered three times: as saved, without the robot, without the scene."""
    folder = tmp_path_factory.mktemp("meshcat")
    scenario = load_scenario("parabola", ["duration=0.2", "outputs.figures=false"])
    simulate(scenario, folder / "run", meshcat=True, quiet=True)
    html = (folder / "run" / "meshcat.html").read_text()
    renders = {}
    robot, surface, base = "/drake/visual/puma560", "/drake/visual/surface_0_visual", "/drake/visual/puma560/base_link"
    assert robot.encode() in b"".join(map(base64.b64decode, re.findall(r"base64,([A-Za-z0-9+/=]+)", html)))
    for name, page in [
        ("full", html),
        ("no_robot", hidden(html, robot)),
        ("empty", hidden(html, robot, surface)),
        ("no_base", hidden(html, base)),
    ]:
        (folder / f"{name}.html").write_text(page)
        screenshot(folder / f"{name}.html", folder / f"{name}.png", size=(1280, 720), chromium=CHROMIUM)
        renders[name] = matplotlib.image.imread(folder / f"{name}.png")[:, :, :3]
    return renders


@needs_chromium
def test_rendered_robot_fills_a_good_part_of_the_frame(parabola_renders):
    """The robot spans over a third of the frame's height, and neither it nor the surface touches the frame's edge."""
    full = parabola_renders["full"]
    height, width = full.shape[:2]
    left, top, right, bottom = changed_box(full, parabola_renders["no_robot"])
    assert (bottom - top) / height > 0.35 and (right - left) / width > 0.1, (left, top, right, bottom)
    assert left > 2 and top > 2 and right < width - 3 and bottom < height - 3, (left, top, right, bottom)
    left, top, right, bottom = changed_box(full, parabola_renders["empty"])  # robot and surface together
    assert (bottom - top) / height > 0.6 and (right - left) / width > 0.3, (left, top, right, bottom)
    assert left > 2 and top > 2 and right < width - 3 and bottom < height - 3, (left, top, right, bottom)


@needs_chromium
def test_rendered_pedestal_does_not_stand_inside_the_trough(parabola_renders):
    """The robot's base (plate and pedestal, 0.26 m beyond the slab) is not drawn inside the slab's trough: almost
    none of its pixels has slab pixels to its left, to its right and below it (30 % had from the earlier view)."""
    base = np.max(np.abs(parabola_renders["full"] - parabola_renders["no_base"]), axis=2) > 0.1
    slab = np.max(np.abs(parabola_renders["no_robot"] - parabola_renders["empty"]), axis=2) > 0.1
    rows, cols = np.nonzero(base)
    assert rows.size > 1000  # the base is in view
    enclosed = [slab[y, :x].any() and slab[y, x + 1 :].any() and slab[y + 1 :, x].any() for y, x in zip(rows, cols)]
    assert np.mean(enclosed) < 0.05, np.mean(enclosed)
