#!/usr/bin/env python3
"""Writes models/puma560/puma560.sdf from the parameter tables below.

Run from the repository root after changing a number:

    python tools/make_puma560_sdf.py

The model file is committed; `tests/test_model.py` checks that it is what this
script writes. Every number here has its source in
`models/puma560/README.md`.

Frames: each link's frame *is* the standard Denavit-Hartenberg frame of that
link (SDFormat lets a joint's frame sit on the parent while the child's pose is
the DH transform at q = 0), so the published centres of mass and inertias,
which are given in the DH link frames, go into the file unchanged.
"""

from __future__ import annotations

import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drake_hfp.robots.puma560.kinematics import DH_TABLE, QLIM_DEG
from drake_hfp.robots.puma560.model import ToolBallConfig
from drake_hfp.robots.tool import (
    DARK,
    GREY,
    BallToolConfig,
    FtSensorBodyConfig,
    cylinder,
    end_effector_links,
    fmt,
    inertial,
    num,
    sphere,
    visual,
)

OUT = ROOT / "models" / "puma560" / "puma560.sdf"

# Link dynamics after Armstrong, Khatib & Burdick (1986), as collected by
# Corke & Armstrong-Helouvry (1994) and Corke's Robotics Toolbox `Puma560`:
# mass (kg), centre of mass in the DH link frame (m), principal inertia about
# the centre of mass in the DH link frame (kg m^2), motor rotor inertia (kg m^2)
# and gear ratio (|G|; the toolbox's sign only encodes the motor direction).
# Two tensors are changed (see README): link 1 (mass unknown, only I_yy
# published) and link 3 (published tensor violates the triangle inequality).
LINKS = [
    # mass, com, (Ixx, Iyy, Izz), Jm, G
    (13.0, (0.0, 0.0, 0.0), (0.18, 0.35, 0.18), 200e-6, 62.6111),
    (17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539), 200e-6, 107.815),
    (4.8, (-0.0203, -0.0141, 0.070), (0.0685, 0.0835, 0.0150), 200e-6, 53.7063),
    (0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3), 33e-6, 76.0364),
    (0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3), 33e-6, 71.923),
    (0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3), 33e-6, 76.686),
]

# Joint torque limits at the joint (N m) and joint speed limits (rad/s).
EFFORT_LIMITS = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
VELOCITY_LIMITS = (1.92, 1.51, 2.40, 5.34, 5.09, 5.74)

# Wrist: wrist centre (DH frame 6 origin) to the tool flange, along z6 (m).
FLANGE_OFFSET = 0.05625

# The F/T sensor and the tool: drake_hfp.robots.tool's defaults (the same for every arm).
SENSOR = FtSensorBodyConfig()
TOOL = BallToolConfig()
# Ball centre 0.12 m from the wrist centre.
assert abs(FLANGE_OFFSET + SENSOR.length + TOOL.length - 0.12) < 1e-15

BEIGE = "0.86 0.83 0.74 1"


def box(x: float, y: float, z: float) -> str:
    return f"<box><size>{fmt(x, y, z)}</size></box>"


HALF_PI = math.pi / 2


def link_visuals(i: int) -> str:
    """Simple shapes, in each DH link frame, that make the arm recognisable."""
    d1 = DH_TABLE[0][0]
    a2 = DH_TABLE[1][1]
    d4 = DH_TABLE[3][0]
    if i == 0:  # pedestal on the floor, frame 0 on the floor
        return visual("plate", (0, 0, 0.01, 0, 0, 0), cylinder(0.22, 0.02), DARK) + visual(
            "pedestal", (0, 0, (d1 - 0.16) / 2, 0, 0, 0), cylinder(0.11, d1 - 0.16), BEIGE
        )
    if i == 1:  # shoulder housing; y1 is the joint-1 axis, z1 the joint-2 axis
        return visual("turret", (0, -0.08, 0, HALF_PI, 0, 0), cylinder(0.12, 0.16), BEIGE) + visual(
            "shoulder", (0, 0, 0.02, 0, 0, 0), cylinder(0.10, 0.22), GREY
        )
    if i == 2:  # upper arm from the shoulder (x = -a2) to the elbow (x = 0)
        return visual("upper_arm", (-a2 / 2, 0, 0.10, 0, 0, 0), box(a2 + 0.12, 0.13, 0.10), BEIGE) + visual(
            "elbow", (0, 0, 0.12, 0, 0, 0), cylinder(0.075, 0.08), GREY
        )
    if i == 3:  # forearm along z3 towards the wrist centre at z3 = d4
        return visual("forearm", (0, 0, (d4 - 0.05) / 2, 0, 0, 0), cylinder(0.055, d4 - 0.05), BEIGE) + visual(
            "elbow_housing", (0, 0, 0, HALF_PI, 0, 0), cylinder(0.07, 0.12), GREY
        )
    if i == 4:  # wrist, joint-5 axis is z4
        return visual("wrist", (0, 0, 0, 0, 0, 0), cylinder(0.045, 0.09), GREY)
    if i == 5:
        return visual("wrist_ball", (0, 0, 0, 0, 0, 0), sphere(0.04), GREY)
    # i == 6: flange disc ending at the flange plane
    return visual("flange", (0, 0, FLANGE_OFFSET - 0.006, 0, 0, 0), cylinder(0.032, 0.012), DARK)


def arm_links() -> str:
    out = [
        '    <link name="base_link">\n',
        inertial(20.0, (0, 0, 0.3), (2.0, 2.0, 0.2)),
        link_visuals(0),
        "    </link>\n",
    ]
    for i in range(1, 7):
        d, a, alpha = DH_TABLE[i - 1]
        mass, com, moments, _, _ = LINKS[i - 1]
        parent = "base_link" if i == 1 else f"link{i - 1}"
        out.append(f'    <link name="link{i}">\n')
        out.append(f'      <pose relative_to="{parent}">{fmt(a, 0, d, alpha, 0, 0)}</pose>\n')
        out.append(inertial(mass, com, moments))
        out.append(link_visuals(i))
        out.append("    </link>\n")
    return "".join(out)


def arm_joints() -> str:
    out = []
    for i in range(1, 7):
        parent = "base_link" if i == 1 else f"link{i - 1}"
        _, _, _, jm, gear = LINKS[i - 1]
        lo, hi = (math.radians(v) for v in QLIM_DEG[i - 1])
        out.append(f"""    <joint name="joint{i}" type="revolute">
      <parent>{parent}</parent>
      <child>link{i}</child>
      <pose relative_to="{parent}">0 0 0 0 0 0</pose>
      <axis>
        <xyz>0 0 1</xyz>
        <limit>
          <lower>{num(lo)}</lower><upper>{num(hi)}</upper>
          <effort>{num(EFFORT_LIMITS[i - 1])}</effort><velocity>{num(VELOCITY_LIMITS[i - 1])}</velocity>
        </limit>
        <dynamics><damping>0</damping><friction>0</friction></dynamics>
      </axis>
      <drake:rotor_inertia>{num(jm)}</drake:rotor_inertia>
      <drake:gear_ratio>{num(gear)}</drake:gear_ratio>
    </joint>
""")
    return "".join(out)


def end_effector() -> str:
    return f"""    <frame name="flange" attached_to="link6">
      <pose>0 0 {num(FLANGE_OFFSET)} 0 0 0</pose>
    </frame>
""" + end_effector_links(SENSOR, TOOL, ToolBallConfig(), mount_link="link6", mount_frame="flange")


def model_sdf() -> str:
    d1 = DH_TABLE[0][0]
    return f"""<?xml version="1.0"?>
<!-- Unimation PUMA 560 with a wrist F/T sensor and a ball-tipped tool.
     Generated by tools/make_puma560_sdf.py; do not edit by hand.
     Sources of every number: README.md in this folder. -->
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="puma560">
{arm_links()}{arm_joints()}{end_effector()}    <frame name="task" attached_to="base_link">
      <pose>0 0 {num(d1)} 0 0 0</pose>
    </frame>
  </model>
</sdf>
"""


def main() -> None:
    OUT.write_text(model_sdf())
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
