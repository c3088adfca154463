# Beyond the thesis: table_tool_hybrid with Coulomb friction 0.3 on the ball
# and the table (Drake combines the two as 2 m1 m2 / (m1 + m2) = 0.3). While
# sliding (10-14 s) the sensed force leans atan 0.3 = 16.7° from the normal;
# the controller's friction estimator removes the component along the tool
# velocity, so tool z stays on the normal and the loop holds the normal force.
# Compare with --set controller.friction_estimator.enabled=false.
description: "table with friction 0.3, tool-space hybrid with the normal-force estimator"
duration: 20.0
# With the task frame at the shoulder the wrist (q5) reaches its limit when the
# tilted tool aligns; this placement (found by searching translation and yaw for
# the largest joint-limit margin over the path, tilted and aligned) leaves
# 0.55 rad. The table and the path are unchanged in T.
task_frame:
  offset: [0.1, 0.1, -0.2]
  yaw: 2.1363
ball:
  friction: 0.3
start:
  pose: [0.4, 0.5, 0.2, -1.6, 0.1, -0.1]
surfaces:
  - !Box
    # table top at z = 0.185 m in T (ball bottom starts 5 mm above it)
    size: [1.2, 1.2, 0.1]
    pose: [0.5, 0.4, 0.135, 0.0, 0.0, 0.0]
    material: {friction: 0.3}
# the tool-space hybrid at its defaults (the normal-force estimator is on by default)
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
