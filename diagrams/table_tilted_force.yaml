# Beyond the thesis: pressing at 15° to the normal (as a polishing tool is
# held). The force axis d is 15° from tool z in the tool's x-z plane; the
# controller regulates the push along d and turns d onto the sensed force, so
# on the frictionless table the tool stands 15° off the normal while the force
# stays normal to the table. Metrics: tilt_mean_deg (achieved tool tilt),
# axis_misalignment_* (d vs the normal), force_off_axis_* (force vs d).
description: "table, tool-space hybrid pressing with the tool 15° off the normal"
duration: 20.0
# With the task frame at the shoulder the wrist (q5) reaches its limit when the
# tilted tool aligns; this placement (found by searching translation and yaw for
# the largest joint-limit margin over the path, tilted and aligned) leaves
# 0.55 rad. The table and the path are unchanged in T.
task_frame:
  offset: [0.1, 0.1, -0.2]
  yaw: 2.1363
start:
  pose: [0.4, 0.5, 0.2, -1.6, 0.1, -0.1]
surfaces:
  - !Box
    # table top at z = 0.185 m in T (ball bottom starts 5 mm above it)
    size: [1.2, 1.2, 0.1]
    pose: [0.5, 0.4, 0.135, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig
  # d = (sin 15°, 0, cos 15°) in the tool frame
  force_axis: {direction: [0.25881904510252074, 0.0, 0.9659258262890683]}
trajectory:
  - !Hold {duration: 0.5}
  # approach: 4 cm down in 2 s (the force loop takes over at the impact)
  - !Line {target: [0.4, 0.5, 0.16, -1.6, 0.1, -0.1], duration: 2.0}
  - !Hold {duration: 7.5}
  - !Line {target: [0.6, 0.35, 0.16, -1.6, 0.1, -0.1], duration: 4.0}
  - !Hold {duration: 6.0}
force: !Sum
  terms:
    - !Constant {value_N: 10.0}
    - !Ramp {start: 0.0, end: 3.0, t_start: 12.0, duration: 1.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    # the steady holds: 2 s after the switch (t_sw ≈ 1.06 s) to 10 s, and 13.5 s to 20 s
    windows: [[3.1, 10.0], [13.5, 20.0]]
