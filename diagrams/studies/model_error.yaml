# Robustness to model error: the §5.4 parabola with the controller's own robot
# model wrong (the plant is exact): every link mass factor drawn independently,
# uniform in [0.8, 1.2], and the tool's mass factor likewise; 60 draws, fixed
# seed. Shortened as in stiffness.yaml: approach, hold on the slope to 7 s, the
# first 6 s of the slide (13 s per point).
description: "parabola: errors vs ±20 % mass errors in the controller's model"
scenario: parabola
overrides:
  - duration=13.0
  - trajectory[2].duration=3.5
  - outputs.metrics.settle_time=2.0
  - outputs.metrics.windows=[[3.6, 7.0], [8.0, 13.0]]
seed: 0
monte_carlo:
  points: 60
  seed: 2026
  vary:
    controller_model.link_mass_scale: {uniform_each: [0.8, 1.2]}
    controller_model.tool_mass_scale: {uniform: [0.8, 1.2]}
metrics:
  - force_error_rms_N
  - force_error_max_N
  - misalignment_rms_deg
  - misalignment_max_deg
  - contact_losses
  - position_error_rms_m
  - position_error_max_m
  - window_0.force_error_rms_N
  - window_1.force_error_rms_N
figures:
  - {x: controller_model.tool_mass_scale, y: force_error_rms_N}
  - {x: controller_model.tool_mass_scale, y: misalignment_max_deg}
  - {x: "controller_model.link_mass_scale[1]", y: force_error_rms_N}
  - {x: "controller_model.link_mass_scale[2]", y: force_error_rms_N}
  - {x: "controller_model.link_mass_scale[1]", y: position_error_rms_m}
# the figures' axis and legend labels, with units
labels:
  controller_model.tool_mass_scale: "tool mass in the controller's model / true mass"
  "controller_model.link_mass_scale[1]": "link 2 mass in the controller's model / true mass"
  "controller_model.link_mass_scale[2]": "link 3 mass in the controller's model / true mass"
  force_error_rms_N: "RMS force error, settled (N)"
  misalignment_max_deg: "max misalignment, settled (°)"
  position_error_rms_m: "RMS position error (m)"
