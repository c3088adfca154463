#!/usr/bin/env python3
"""A PNG of a scenario's Meshcat view at one moment of its run (the README's picture).

    python tools/meshcat_screenshot.py parabola --time 20 --out docs/figures/meshcat.png

Runs the scenario to ``--time``, keeps that moment without the animation, points
the camera at the ball from the side ``meshcat.html`` looks from
(drake_hfp.common.meshcat_view.view_heading), ``--elevation`` degrees up and close
enough that ``--span`` metres around the ball fill the view (the contact and its
force arrow), hides Meshcat's controls panel, and renders the page in headless
Chromium (``apt-get install chromium``).
"""

import argparse
import pathlib
import tempfile

import numpy as np

from drake_hfp.common.meshcat_view import camera_pose, screenshot, view_heading, work_cell
from drake_hfp.run.loop import headless_meshcat, run_simulation
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.station import build_diagram

#: CSS that hides Meshcat's controls panel (dat.GUI's elements, "Open Controls" when closed).
HIDE_CONTROLS = "<style>.dg { display: none !important; }</style>"


def without_controls(html: str) -> str:
    """The page with Meshcat's controls panel hidden (a style rule in its head)."""
    if "</head>" not in html:
        raise ValueError("the Meshcat page has no </head> to add the style to")
    return html.replace("</head>", f"{HIDE_CONTROLS}\n</head>", 1)


def frame_contact(meshcat, built, context, span: float, elevation_deg: float) -> np.ndarray:
    """Points the camera at the ball, from ``elevation_deg`` above the horizontal, so that a cube ``span`` m
    wide around it fills the view; returns the ball centre in W."""
    plant_context = built.plant.GetMyContextFromRoot(context)
    ball = built.robot.tool_tip.CalcPoseInWorld(plant_context).translation()
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    cell = work_cell(built)
    camera, target = camera_pose(ball + 0.5 * span * corners, view_heading(cell), elevation_deg=elevation_deg)
    meshcat.SetCameraPose(camera, target)
    return ball


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", help="a scenario name or YAML file")
    parser.add_argument("--time", type=float, default=20.0, help="the moment shown, s of simulated time")
    parser.add_argument("--out", default="docs/figures/meshcat.png", help="the PNG to write")
    parser.add_argument("--size", type=int, nargs=2, default=(1200, 800), metavar=("W", "H"), help="pixels")
    parser.add_argument("--span", type=float, default=0.45, help="width of the view around the ball, m (> 0)")
    parser.add_argument("--elevation", type=float, default=20.0, help="the camera's elevation, degrees")
    args = parser.parse_args()
    if not args.span > 0:
        parser.error(f"--span must be > 0 m; got {args.span}")
    scenario = load_scenario(args.scenario, [f"duration={args.time}", "outputs.figures=false"])
    meshcat = headless_meshcat()
    built = build_diagram(scenario, meshcat=meshcat)
    status, reason, _, context = run_simulation(built, scenario)
    if status != "completed":
        raise SystemExit(f"the run stopped: {reason}")
    meshcat.DeleteRecording()  # the page shows this moment, not the animation from the start:
    meshcat.PublishRecording()  # an empty animation replaces the run's in the page (DeleteRecording keeps it)
    built.diagram.ForcedPublish(context)
    frame_contact(meshcat, built, context, args.span, args.elevation)
    meshcat.Flush()  # the published moment (the contact force arrow too) is in the page
    with tempfile.TemporaryDirectory() as folder:
        html = pathlib.Path(folder) / "meshcat.html"
        html.write_text(without_controls(meshcat.StaticHtml()))
        print(screenshot(html, pathlib.Path(args.out), size=tuple(args.size)))


if __name__ == "__main__":
    main()
