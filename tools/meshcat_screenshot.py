#!/usr/bin/env python3
"""A PNG of a scenario's Meshcat view at one moment of its run (the README's picture).

    python tools/meshcat_screenshot.py parabola --time 20 --out docs/figures/meshcat.png

Runs the scenario to ``--time`` with the camera framed as in ``meshcat.html``
(drake_hfp.meshcat_view.frame_work_cell), keeps that moment without the
animation, and renders it in headless Chromium (``apt-get install chromium``).
"""

import argparse
import pathlib
import tempfile

from drake_hfp.diagram import build_diagram
from drake_hfp.meshcat_view import screenshot
from drake_hfp.run_loop import headless_meshcat, run_simulation
from drake_hfp.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", help="a scenario name or YAML file")
    parser.add_argument("--time", type=float, default=20.0, help="the moment shown, s of simulated time")
    parser.add_argument("--out", default="docs/figures/meshcat.png", help="the PNG to write")
    parser.add_argument("--size", type=int, nargs=2, default=(1200, 800), metavar=("W", "H"), help="pixels")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario, [f"duration={args.time}", "outputs.figures=false"])
    meshcat = headless_meshcat()
    built = build_diagram(scenario, meshcat=meshcat)
    status, reason, _ = run_simulation(built, scenario)
    if status != "completed":
        raise SystemExit(f"the run stopped: {reason}")
    meshcat.DeleteRecording()  # the page shows this moment, not the animation from the start
    built.diagram.ForcedPublish(built.context)
    with tempfile.TemporaryDirectory() as folder:
        html = pathlib.Path(folder) / "meshcat.html"
        html.write_text(meshcat.StaticHtml())
        print(screenshot(html, pathlib.Path(args.out), size=tuple(args.size)))


if __name__ == "__main__":
    main()
