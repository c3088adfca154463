# Unknown surfaces: curvature x sliding speed x the two options of the tool-space hybrid.
# The waves scenario (z = A sin(2πx/λ), λ = 21.8 cm, the 25 cm slide on a path at the waves' mean
# height, 1 to 2 cm above or below the surface) with the amplitude A = 5, 10, 15, 20 mm (crest
# radius of curvature 24, 12, 8.0, 6.0 cm; slopes up to 8.2°, 16°, 23°, 30°), the slide's peak speed
# 2, 3.5, 5 cm/s, and surface following and the alignment feed-forward each off and on (the thesis
# law is off/off). Metrics over the slide (segment_3, whatever its duration); the run lasts as long
# as the slowest slide, the others hold at the end.
description: "waves: slide metrics vs amplitude and speed, both options off/on"
scenario: waves
overrides:
  - duration=29.0
seed: 0
grid:
  surfaces[0].relief.amplitude: [0.005, 0.01, 0.015, 0.02]
  trajectory[3].max_speed: [0.02, 0.035, 0.05]
  controller.surface_following.enabled: [false, true]
  controller.alignment.feedforward: [false, true]
metrics:
  - segment_3.misalignment_rms_deg
  - segment_3.misalignment_max_deg
  - segment_3.force_error_rms_N
  - segment_3.force_error_max_N
  - segment_3.path_error_rms_m
  - segment_3.path_error_max_m
  - contact_losses
figures:
  - {x: "surfaces[0].relief.amplitude", y: segment_3.misalignment_max_deg, group_by: controller.alignment.feedforward,
     group_by_also: [controller.surface_following.enabled], where: {"trajectory[3].max_speed": 0.05}}
  - {x: "surfaces[0].relief.amplitude", y: segment_3.misalignment_rms_deg, group_by: controller.alignment.feedforward,
     group_by_also: [controller.surface_following.enabled], where: {"trajectory[3].max_speed": 0.05}}
  - {x: "surfaces[0].relief.amplitude", y: segment_3.path_error_max_m, group_by: controller.surface_following.enabled,
     group_by_also: [controller.alignment.feedforward], where: {"trajectory[3].max_speed": 0.05}, logy: true}
  - {x: "surfaces[0].relief.amplitude", y: segment_3.force_error_max_N, group_by: controller.alignment.feedforward,
     group_by_also: [controller.surface_following.enabled], where: {"trajectory[3].max_speed": 0.05}}
  - {x: "trajectory[3].max_speed", y: segment_3.misalignment_max_deg, group_by: controller.alignment.feedforward,
     group_by_also: [controller.surface_following.enabled], where: {"surfaces[0].relief.amplitude": 0.02},
     name: misalignment_max_vs_speed}
  - {x: "trajectory[3].max_speed", y: segment_3.path_error_max_m, group_by: controller.surface_following.enabled,
     group_by_also: [controller.alignment.feedforward], where: {"surfaces[0].relief.amplitude": 0.02}, logy: true,
     name: path_error_max_vs_speed}
# the figures' axis and legend labels, with units
labels:
  surfaces[0].relief.amplitude: "wave amplitude A (m)"
  trajectory[3].max_speed: "peak slide speed (m/s)"
  controller.surface_following.enabled: "surface following"
  controller.alignment.feedforward: "alignment feed-forward"
  segment_3.misalignment_max_deg: "max misalignment during the slide (°)"
  segment_3.misalignment_rms_deg: "RMS misalignment during the slide (°)"
  segment_3.force_error_max_N: "max force error during the slide (N)"
  segment_3.path_error_max_m: "max task-plane path error during the slide (m)"
# legend names of the varied values
value_labels:
  trajectory[3].max_speed: {0.05: "5 cm/s"}
  surfaces[0].relief.amplitude: {0.02: "A = 2 cm"}
