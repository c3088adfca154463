# Thesis §5.2: the circle on a plane tilted to XOY with sinusoidal OAT angles,
# free motion, tool-space computed torque (§3.4-3.5).
description: "§5.2 circle in free motion, tool-space computed torque"
duration: 16.0
# With the task frame at the shoulder the outer part of the circle needs q1 or q5
# beyond its limit (docs/scenarios.md); this placement, found by the task-frame
# search (largest joint-limit margin over the whole path), leaves 0.24 rad
# (`drake-hfp place circle_tool_ct`: 0.241 rad). The circle is unchanged in T.
task_frame:
  offset: [-0.15, 0.05, -0.267]
  yaw: -2.5525
start:
  # the circle at t = 0
  pose: [0.57675, 0.3, 0.27675, 0.5, 0.5, 0.5]
controller: !ToolComputedTorqueConfig {}
trajectory:
  - !ThesisCircle {duration: 16.0}
outputs:
  metrics:
    position_settle_time: 1.0
