# Friction: the §5.4 parabola with Coulomb friction on the ball and the surface
# (linked, so Drake's combined coefficient 2 m1 m2 / (m1 + m2) is the value
# itself), with and without the controller's normal-force estimator. Shortened
# to the approach, the hold on the 71.6° slope to 10 s and 12 s of the slide
# toward the nadir (about 0.035 m/s); window_0 is the slide after its start.
description: "parabola: alignment and normal-force error vs friction, estimator on/off"
scenario: parabola
overrides:
  - duration=22.0
  - trajectory[3].duration=12.0
  - outputs.metrics.settle_time=2.0
  - outputs.metrics.windows=[[12.0, 22.0]]
seed: 0
grid:
  ball.friction+surfaces[0].material.friction: [0.0, 0.1, 0.3]
  controller.friction_estimator.enabled: [false, true]
metrics:
  - window_0.misalignment_rms_deg
  - window_0.misalignment_max_deg
  - window_0.normal_force_error_rms_N
  - window_0.force_error_rms_N
  - misalignment_rms_deg
  - normal_force_error_rms_N
  - drift_max_m
  - contact_losses
figures:
  - {x: "ball.friction+surfaces[0].material.friction", y: window_0.misalignment_rms_deg, group_by: controller.friction_estimator.enabled}
  - {x: "ball.friction+surfaces[0].material.friction", y: window_0.normal_force_error_rms_N, group_by: controller.friction_estimator.enabled}
# the figures' axis and legend labels, with units
labels:
  ball.friction+surfaces[0].material.friction: "Coulomb friction coefficient μ (ball and surface)"
  controller.friction_estimator.enabled: "friction estimator"
  window_0.misalignment_rms_deg: "RMS misalignment during the slide, 12-22 s (°)"
  window_0.normal_force_error_rms_N: "RMS normal-force error during the slide, 12-22 s (N)"
# legend names of the varied values
value_labels:
  controller.friction_estimator.enabled: {true: "friction estimator on", false: "friction estimator off"}
