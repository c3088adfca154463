# Thesis §5.3, task-space hybrid controller on a horizontal table: tool straight
# down (O = A = T = 0) 5 mm above the table top, approach along task -z under
# position control; the impact switches task z to force control. At 10 s slide
# to (0.5, 0.35) in 4 s; at 12 s the push is ramped from 10 N to 13 N within 1 s.
description: "§5.3 table, task-space hybrid: tool down, 10 N -> 13 N at 12 s while sliding"
duration: 20.0
# The same placement as table_tool_hybrid (the two tables are one experiment).
task_frame:
  offset: [0.1, 0.1, -0.2]
  yaw: 2.1363
start:
  pose: [0.4, 0.5, 0.2, 0.0, 0.0, 0.0]
surfaces:
  - !Box
    # table top at z = 0.185 m in T (ball bottom starts 5 mm above it)
    size: [1.2, 1.2, 0.1]
    pose: [0.5, 0.4, 0.135, 0.0, 0.0, 0.0]
controller: !TaskHybridConfig
  selection: [0.0, 0.0, 1.0]
  push_direction: [0.0, 0.0, -1.0]
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.4, 0.5, 0.16, 0.0, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 7.5}
  - !Line {target: [0.5, 0.35, 0.16, 0.0, 0.0, 0.0], duration: 4.0}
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
