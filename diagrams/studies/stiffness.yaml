# Contact stiffness: the §5.4 parabola with the ball's hydroelastic modulus over
# three decades (the parabolic cylinder is rigid, so the ball's modulus sets the
# contact stiffness), for three proportional force gains Kpf. Shortened to the
# approach (impact t_sw ≈ 1.6 s), a hold on the 71.6° slope to 7 s and the first
# 6 s of the slide toward the nadir: 13 s per point.
description: "parabola: force error and alignment vs ball modulus and Kpf"
scenario: parabola
overrides:
  - duration=13.0
  - trajectory[2].duration=3.5          # hold on the slope until 7 s, then slide
  - outputs.metrics.settle_time=2.0     # force/alignment metrics from t_sw + 2 s (≈ 3.6 s)
  - outputs.metrics.windows=[[3.6, 7.0], [8.0, 13.0]]   # window_0: hold, window_1: slide
seed: 0
grid:
  ball.hydroelastic_modulus: [1e5, 1e6, 1e7, 1e8]
  controller.force.kpf: [0.15, 0.3, 0.6]
metrics:
  - force_error_rms_N
  - force_error_max_N
  - misalignment_rms_deg
  - misalignment_max_deg
  - contact_losses
  - position_error_rms_m
  - penetration_variation_m
  - t_switch_s
  - window_0.force_error_rms_N
  - window_1.force_error_rms_N
figures:
  - {x: ball.hydroelastic_modulus, y: force_error_rms_N, group_by: controller.force.kpf, logx: true, logy: true}
  - {x: ball.hydroelastic_modulus, y: force_error_max_N, group_by: controller.force.kpf, logx: true, logy: true}
  - {x: ball.hydroelastic_modulus, y: misalignment_max_deg, group_by: controller.force.kpf, logx: true}
  - {x: ball.hydroelastic_modulus, y: penetration_variation_m, group_by: controller.force.kpf, logx: true, logy: true}
# the figures' axis and legend labels, with units
labels:
  ball.hydroelastic_modulus: "ball hydroelastic modulus (Pa)"
  controller.force.kpf: "force gain kpf"
  force_error_rms_N: "RMS force error, settled (N)"
  force_error_max_N: "max force error, settled (N)"
  misalignment_max_deg: "max misalignment, settled (°)"
  penetration_variation_m: "penetration variation in contact (m)"
