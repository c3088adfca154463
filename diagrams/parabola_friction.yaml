# Beyond the thesis: the §5.4 parabola with Coulomb friction 0.3 on the ball
# and the surface (combined 2 m1 m2 / (m1 + m2) = 0.3). Sliding, the sensed force
# leans atan 0.3 = 16.7° from the normal; the normal-force estimator removes
# its component along the contact point's velocity so tool z stays on the
# normal. Compare with --set controller.friction_estimator.enabled=false, and
# see the friction study (drake-hfp sweep friction) for 0, 0.1 and 0.3.
description: "§5.4 parabola with friction 0.3, tool-space hybrid with the normal-force estimator"
duration: 72.0
# With the task frame at the shoulder the start pose needs q3 0.32 rad beyond
# its limit (docs/scenarios.md); this placement, from the task-frame search
# (largest joint-limit margin over the path, tool along the normal and tool
# down), leaves 0.52 rad (`drake-hfp place parabola_friction`, with this controller's
# contact poses: 0.514 rad). The surface and the path are unchanged in T.
task_frame:
  offset: [0.217, -0.317, 0.044]
  yaw: -2.8143
ball:
  friction: 0.3
start:
  pose: [0.0, 0.2, 0.05, -1.5707963267948966, 0.0, 0.0]
surfaces:
  - !ParabolicCylinder
    a: 6.0
    b: -3.0
    x_range: [-0.05, 0.55]
    y_range: [0.0, 0.4]
    thickness: 0.05
    facet: 0.0025
    material: {friction: 0.3}
# the tool-space hybrid at its defaults (the normal-force estimator is on by default)
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach along -z: the ball meets the slope after about 2 cm
  - !Line {target: [0.0, 0.2, -0.03, -1.5707963267948966, 0.0, 0.0], duration: 3.0}
  - !Hold {duration: 6.5}
  - !Line {target: [0.25, 0.2, -0.375, -1.5707963267948966, 0.0, 0.0], duration: 30.0}
  - !Line {target: [0.5, 0.2, 0.0, -1.5707963267948966, 0.0, 0.0], duration: 30.0}
  - !Hold {duration: 2.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
