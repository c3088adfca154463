# Thesis §5.4 surface and path with the task-space hybrid controller of §4.2:
# force controlled only along task z (push direction straight down), the tool
# kept down, position control on task x, y and the OAT angles. On the 71.6°
# slope the contact force is mostly along task x, where this controller has a
# position loop and no force control -- what the thesis says it cannot do.
# Same start, approach, path and placement as parabola.yaml.
description: "§5.4 parabolic cylinder, task-space hybrid: force only along task z (the thesis says it cannot)"
duration: 72.0
# With the task frame at the shoulder the start pose needs q3 0.32 rad beyond
# its limit (docs/scenarios.md); this placement, from the task-frame search
# (largest joint-limit margin over the path, tool along the normal and tool
# down), leaves 0.52 rad (`drake-hfp place parabola_task_hybrid`, with this controller's
# contact poses: 0.461 rad). The surface and the path are unchanged in T.
task_frame:
  offset: [0.217, -0.317, 0.044]
  yaw: -2.8143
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
controller: !TaskHybridConfig
  selection: [0.0, 0.0, 1.0]
  push_direction: [0.0, 0.0, -1.0]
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
