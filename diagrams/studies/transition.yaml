# Contact transition: the §5.3 table's approach and first seconds of the press,
# the thesis's hard switch (approach at the trajectory's speed, force PID from
# t_sw) against the soft transition (approach speed from the expected
# stiffness 2e4 N/m for 0.5 N overshoot, 0.3 s impedance phase), for a ball
# softer and stiffer than the default 1 MPa (the table is rigid).
description: "table: impact overshoot, settling: hard switch vs soft transition"
scenario: table_tool_hybrid
overrides:
  - duration=4.0
  - outputs.metrics.settle_time=1.0
  - outputs.metrics.windows=[]
seed: 0
grid:
  ball.hydroelastic_modulus: [3e5, 1e6, 3e6, 1e7]
  controller.approach.enabled: [false, true]
metrics:
  - impact_overshoot_N
  - impact_peak_N
  - force_settle_time_s
  - t_first_contact_s
  - switch_delay_s
  - force_error_rms_N
  - contact_losses
figures:
  - {x: ball.hydroelastic_modulus, y: impact_overshoot_N, group_by: controller.approach.enabled, logx: true}
  - {x: ball.hydroelastic_modulus, y: force_settle_time_s, group_by: controller.approach.enabled, logx: true}
# the figures' axis and legend labels, with units
labels:
  ball.hydroelastic_modulus: "ball hydroelastic modulus (Pa)"
  controller.approach.enabled: "soft transition (speed-limited approach)"
  impact_overshoot_N: "impact overshoot over f_des (N)"
  force_settle_time_s: "force settling time after the first contact (s)"
# legend names of the varied values
value_labels:
  controller.approach.enabled: {true: "soft transition", false: "hard switch"}
