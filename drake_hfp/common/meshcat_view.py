"""Meshcat: the camera framed on the work cell, and screenshots of a recording.

:func:`frame_work_cell` points Meshcat's camera at the robot and the surfaces
it works on, from the scene itself: the robot's geometry at the start, the
tool's path, and the surfaces within the robot's reach. The pose is part of
the scene tree, so ``meshcat.html`` (``Meshcat.StaticHtml``) keeps it and the
recording opens on the work cell.

:func:`screenshot` renders a saved ``meshcat.html`` in headless Chromium (the
page holds its own three.js; it needs no network).
"""

import dataclasses
import math
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Meshcat, Role, Sphere

__all__ = [
    "frame_work_cell",
    "WorkCell",
    "work_cell",
    "view_heading",
    "view_elevation",
    "camera_pose",
    "shape_points",
    "find_chromium",
    "screenshot",
    "VERTICAL_FOV_DEG",
]

#: Vertical field of view of Meshcat's default perspective camera, degrees.
VERTICAL_FOV_DEG = 75.0
#: The framing fits windows at least this wide (width / height).
MIN_ASPECT = 4.0 / 3.0
#: Share of the view's half-angles the work cell may fill.
FILL = 0.85
#: Beside the robot: the camera's direction turned from the line base → work, degrees.
AZIMUTH_DEG = -60.0
#: Across an elongated surface: turned from its short axis, degrees.
ACROSS_AZIMUTH_DEG = -40.0
#: Across an elongated surface: the camera's elevation, degrees. From this high the robot behind the surface
#: stands above its far edge; from 35° the parabola's trough framed the robot's pedestal, 0.26 m beyond the
#: slab, as if it stood inside it (tests/test_meshcat_view.py counts the pedestal's pixels the slab encloses).
ACROSS_ELEVATION_DEG = 60.0
#: A surface is elongated when its horizontal spread one way is this many times the other's.
ELONGATION = 1.3
#: The camera's elevation above the horizontal, degrees.
ELEVATION_DEG = 35.0


def shape_points(shape) -> np.ndarray | None:
    """Points (n, 3) whose convex hull holds the shape, in its geometry frame; None if unbounded.

    Box corners; rings around cylinders and capsules; a latitude–longitude
    grid on spheres and ellipsoids; the convex hull's vertices of a mesh (its origin alone for a mesh
    format Drake cannot hull, such as a UR's COLLADA visuals).
    """
    if isinstance(shape, Box):
        return _unit_corners() * np.array([shape.width(), shape.depth(), shape.height()]) / 2
    if isinstance(shape, (Sphere, Ellipsoid)):
        radii = np.full(3, shape.radius()) if isinstance(shape, Sphere) else np.array([shape.a(), shape.b(), shape.c()])
        return _sphere_grid() * radii
    if isinstance(shape, (Cylinder, Capsule)):
        r, half = shape.radius(), shape.length() / 2
        angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
        ring = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros_like(angles)], axis=1)
        caps = [ring + [0.0, 0.0, z] for z in (-half, half)]
        if isinstance(shape, Capsule):
            caps.append(np.array([[0.0, 0.0, -half - r], [0.0, 0.0, half + r]]))
        return np.vstack(caps)
    if isinstance(shape, (Mesh, Convex)):
        try:
            hull = shape.GetConvexHull()
        except RuntimeError:  # a format Drake cannot hull (a COLLADA .dae visual): its frame's origin stands in
            return np.zeros((1, 3))
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    return None  # a HalfSpace (its visual stand-in is a Box), or a shape without extent


def _unit_corners() -> np.ndarray:
    return np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def _sphere_grid(n_lat: int = 9, n_lon: int = 16) -> np.ndarray:
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat)[:, None]
    lon = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)[None, :]
    grid = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat) + 0 * lon], axis=-1)
    return grid.reshape(-1, 3) / np.cos(np.pi / n_lon)  # the polygon of n_lon sides holds the circle


def _geometry_points_W(plant, inspector, plant_context, bodies) -> list[np.ndarray]:
    """World-frame hull points of each illustration geometry on the given bodies."""
    clouds = []
    for geometry in inspector.GetAllGeometryIds(Role.kIllustration):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry))
        if body is None or body.index() not in bodies:
            continue
        points = shape_points(inspector.GetShape(geometry))
        if points is None:
            continue
        X_WG = plant.EvalBodyPoseInWorld(plant_context, body) @ inspector.GetPoseInFrame(geometry)
        clouds.append(points @ X_WG.rotation().matrix().T + X_WG.translation())
    return clouds


@dataclasses.dataclass
class WorkCell:
    """What the camera frames, in W: hull points of the robot at its start, the tool path and nearby surfaces.

    Attributes:
        points: (n, 3) what must be in view; surface points clipped to the
            box the robot can reach (from the floor of its base to its reach
            around the shoulder), so a large floor or plane does not push the
            robot into the distance.
        base: origin of the robot's base body.
        surface_points: (m, 3) the surfaces' hull points, unclipped (empty without surfaces).
    """

    points: np.ndarray
    base: np.ndarray
    surface_points: np.ndarray


def work_cell(built) -> WorkCell:
    """The :class:`WorkCell` of a built diagram (``drake_hfp.station.Station``)."""
    plant, robot = built.plant, built.robot
    inspector = built.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot.instance, built.q0)
    robot_bodies = {index for instance in robot.instances for index in plant.GetBodyIndices(instance)}
    clouds = _geometry_points_W(plant, inspector, context, robot_bodies)
    trajectory = built.trajectory
    times = np.linspace(0.0, trajectory.end_time, max(2, int(trajectory.end_time / 0.05) + 1))
    path_T = np.array([trajectory.eval(t)[0][:3] for t in times])
    clouds.append(path_T @ built.X_WT.rotation().matrix().T + built.X_WT.translation())
    surfaces = _geometry_points_W(plant, inspector, context, {plant.world_body().index()})
    surface_points = np.vstack(surfaces) if surfaces else np.empty((0, 3))
    shoulder, reach = _reach(plant, robot, context)
    base = plant.EvalBodyPoseInWorld(context, robot.base.body()).translation()
    lo = np.array([*(shoulder[:2] - reach), base[2]])
    hi = shoulder + reach
    clouds.append(np.clip(surface_points, lo, hi))
    return WorkCell(points=np.vstack(clouds), base=base, surface_points=surface_points)


def _reach(plant, robot, context) -> tuple[np.ndarray, float]:
    """(shoulder position in W, the farthest the tool tip can be from it, m) of the robot at ``context``.

    The shoulder is the origin of the second joint's frames; the reach is the
    length of the chain of joint origins from there to the tool tip (no pose
    of the arm is longer).
    """
    joints = robot.joints
    chain = [
        plant.CalcPointsPositions(context, joint.frame_on_child(), np.zeros(3), plant.world_frame()).ravel()
        for joint in joints[1:]
    ]
    chain.append(plant.CalcPointsPositions(context, robot.tool_tip, np.zeros(3), plant.world_frame()).ravel())
    return chain[0], float(sum(np.linalg.norm(b - a) for a, b in zip(chain, chain[1:])))


def _across_axis(cell: WorkCell) -> np.ndarray | None:
    """The horizontal short axis of surfaces longer one way than the other, pointing away from the robot; or None.

    Elongated: the ratio of the surfaces' horizontal spreads is over :data:`ELONGATION` (e.g. the parabolic
    cylinder).
    """
    if len(cell.surface_points) < 3:
        return None
    xy = cell.surface_points[:, :2] - cell.surface_points[:, :2].mean(axis=0)
    spread, axes = np.linalg.eigh(xy.T @ xy / len(xy))
    if not spread[1] > ELONGATION**2 * max(spread[0], 1e-12):
        return None
    away = cell.surface_points[:, :2].mean(axis=0) - cell.base[:2]  # from the robot to the surfaces
    return axes[:, 0] if axes[:, 0] @ away >= 0 else -axes[:, 0]


def view_heading(cell: WorkCell) -> float:
    """The horizontal direction from the work cell's centre toward the camera, rad (atan2 in W).

    Elongated surfaces (:func:`_across_axis`) are seen across their short
    axis, from the side away from the robot and turned
    :data:`ACROSS_AZIMUTH_DEG`: an extruded profile shows, with the robot
    reaching in behind it. Otherwise the camera stands beside the robot,
    turned :data:`AZIMUTH_DEG` from the line base → centre.
    """
    short = _across_axis(cell)
    if short is not None:
        return math.atan2(short[1], short[0]) + math.radians(ACROSS_AZIMUTH_DEG)
    centre = (np.min(cell.points, axis=0) + np.max(cell.points, axis=0)) / 2
    toward = (centre - cell.base)[:2]
    heading = math.atan2(toward[1], toward[0]) if np.linalg.norm(toward) > 1e-6 else 0.0
    return heading + math.radians(AZIMUTH_DEG)


def view_elevation(cell: WorkCell) -> float:
    """The camera's elevation above the horizontal, degrees: :data:`ACROSS_ELEVATION_DEG` across an elongated
    surface (the robot behind it then stands above its far edge), else :data:`ELEVATION_DEG`."""
    return ACROSS_ELEVATION_DEG if _across_axis(cell) is not None else ELEVATION_DEG


def camera_pose(
    points,
    heading: float,
    *,
    elevation_deg: float = ELEVATION_DEG,
    fov_deg: float = VERTICAL_FOV_DEG,
    aspect: float = MIN_ASPECT,
    fill: float = FILL,
) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) in W from which the points fill the view.

    The camera looks back along ``heading`` (rad, horizontal, from the target
    toward the camera), raised ``elevation_deg``. It sits at the smallest
    distance at which every point lies within ``fill`` of the view's
    half-angles (vertical ``fov_deg``, horizontal from ``aspect``), moved
    sideways and up or down to where that distance is least (the points then
    touch both edges of the tighter direction).
    """
    points = np.asarray(points, dtype=float)
    elevation = math.radians(elevation_deg)
    back = np.array(
        [math.cos(heading) * math.cos(elevation), math.sin(heading) * math.cos(elevation), math.sin(elevation)]
    )  # from the target toward the camera
    right = np.cross(-back, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -back)
    tan_v = fill * math.tan(math.radians(fov_deg) / 2)
    tan_h = fill * aspect * math.tan(math.radians(fov_deg) / 2)
    origin = (np.min(points, axis=0) + np.max(points, axis=0)) / 2
    rel = points - origin
    depth_along, distance, shift = rel @ back, 0.0, np.zeros(3)
    for axis, tan in ((right, tan_h), (up, tan_v)):
        # The camera at origin + a·axis + D·back sees point p within the view when
        # |p·axis - a| <= tan·(D - p·back): D >= m1 - a / tan and D >= m2 + a / tan, linear in a.
        m1 = np.max(depth_along + (rel @ axis) / tan)
        m2 = np.max(depth_along - (rel @ axis) / tan)
        shift += tan * (m1 - m2) / 2 * axis  # the offset that needs the least distance: both edges touched
        distance = max(distance, (m1 + m2) / 2)
    target = origin + shift
    return target + distance * back, target


def frame_work_cell(meshcat: Meshcat, built) -> tuple[np.ndarray, np.ndarray]:
    """Points Meshcat's camera at the work cell of a built diagram; returns (camera position, target) in W."""
    cell = work_cell(built)
    camera, target = camera_pose(cell.points, view_heading(cell), elevation_deg=view_elevation(cell))
    meshcat.SetCameraPose(camera, target)
    return camera, target


# ----------------------------------------------------------------------------
# Screenshots of a recording.

#: Flags for a headless Chromium that renders a local page and nothing else (no network, no profile state).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--host-resolver-rules=MAP * ~NOTFOUND",
)


def find_chromium() -> str | None:
    """A Chromium or Chrome executable on this machine, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    html: pathlib.Path, png: pathlib.Path, *, size=(1280, 720), chromium: str | None = None, timeout: float = 180.0
) -> pathlib.Path:
    """Renders a saved ``meshcat.html`` in headless Chromium to ``png``, once the page has loaded.

    A recording shows its first frames. Raises FileNotFoundError without a
    Chromium, RuntimeError when it writes no image.
    """
    chromium = chromium or find_chromium()
    if chromium is None:
        raise FileNotFoundError("no chromium, chromium-browser or google-chrome on PATH")
    html, png = pathlib.Path(html).resolve(), pathlib.Path(png).resolve()
    png.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="drake-hfp-chromium-") as profile:
        command = [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            "--timeout=20000",
            f"--screenshot={png}",
            html.as_uri(),
        ]
        result = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if not png.is_file():
        raise RuntimeError(f"chromium wrote no screenshot (exit {result.returncode}): {result.stderr[-2000:]}")
    return png
