# Thesis §5.3 on a UR5 (6 joints), tool-space hybrid controller on a horizontal table.
# Start tilted (O -1.6, A 0.1, T -0.1) 5 mm above the table top, approach along
# task -z under position control; impact switches tool z to force control and
# the tool turns itself normal to the table. At 10 s slide to (0.6, 0.35) in
# 4 s (peak 0.12 m/s); at 12 s the push is ramped from 10 N to 13 N within 1 s.
description: "§5.3 table on a UR5 (example-robot-data), tool-space hybrid: tilted start, 10 N -> 13 N at 12 s while sliding"
duration: 20.0
robot: !UserArm
  file: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  base: base_link
  flange: tool0
task_frame:
  offset: [1.4098, -0.0309, -0.2812]
  yaw: 2.3562  # drake-hfp place: margin 1.835 rad
start:
  pose: [0.4, 0.5, 0.2, -1.6, 0.1, -0.1]
surfaces:
  - !Box
    # table top at z = 0.185 m in T (ball bottom starts 5 mm above it), 50 cm square under the path
    size: [0.5, 0.5, 0.1]
    pose: [0.5, 0.42, 0.135, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {}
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
