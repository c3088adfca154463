# Beyond the thesis: the contact transition under control. In free motion the
# speed toward the surface along tool z is limited to the speed that keeps the
# impact overshoot under 0.5 N on a surface up to 2e4 N/m stiff (about
# 4.6 mm/s with the default gains); for 0.3 s after the impact the force loop
# runs without its integral, with extra damping, on a reference ramped from
# the impact force to f_des. Compare with table_tool_hybrid (the thesis's hard
# switch): metrics impact_overshoot_N and force_settle_time_s.
description: "table, tool-space hybrid with a speed-limited approach and an impedance phase"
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
  approach: {enabled: true, expected_stiffness: 20000.0, max_overshoot: 0.5}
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
