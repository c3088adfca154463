# Creases and edges: the crease_convex scenario (a flat face, then at the crease line a face at an
# angle, no fillet; docs/surfaces.md, "Creases and edges") with the crease angle 15, 30, 45°, convex
# (the face falls) and concave (it rises), the slide's peak speed 2 and 4 cm/s, and Coulomb friction
# 0 and 0.5 on the ball and the surface (linked: Drake's combined coefficient is the value itself).
# Shortened: start 2 cm before the crease, hold 0.5 s after the impact, a 5 cm slide (2 cm before
# the crease, 3 cm after; the crease is crossed near the quintic's peak speed). Metrics over the
# slide (segment_3) against the ball's true normal; the run lasts as long as the slower slide.
description: "creases: misalignment, force error and contact losses vs crease angle, convex/concave, speed, friction"
scenario: crease_convex
overrides:
  - duration=8.3
  - start.pose=[0.50, 0.45, 0.22, -1.6, 0.1, -0.1]
  - trajectory[1].target=[0.50, 0.45, 0.17, -1.6, 0.1, -0.1]
  - trajectory[2].duration=0.5
  - trajectory[3].target=[0.55, 0.45, 0.17, -1.6, 0.1, -0.1]
seed: 0
grid:
  surfaces[0].relief.angle_deg: [15.0, 30.0, 45.0]
  surfaces[0].relief.concave: [false, true]
  trajectory[3].max_speed: [0.02, 0.04]
  ball.friction+surfaces[0].material.friction: [0.0, 0.5]
metrics:
  - segment_3.misalignment_max_deg
  - segment_3.misalignment_rms_deg
  - segment_3.force_error_max_N
  - segment_3.normal_force_error_max_N
  - segment_3.path_error_max_m
  - contact_losses
figures:
  - {x: "surfaces[0].relief.angle_deg", y: segment_3.misalignment_max_deg, group_by: "surfaces[0].relief.concave",
     group_by_also: ["trajectory[3].max_speed"], where: {"ball.friction+surfaces[0].material.friction": 0.0}}
  - {x: "surfaces[0].relief.angle_deg", y: segment_3.force_error_max_N, group_by: "surfaces[0].relief.concave",
     group_by_also: ["trajectory[3].max_speed"], where: {"ball.friction+surfaces[0].material.friction": 0.0}}
  - {x: "surfaces[0].relief.angle_deg", y: segment_3.misalignment_max_deg, group_by: "surfaces[0].relief.concave",
     group_by_also: ["ball.friction+surfaces[0].material.friction"], where: {"trajectory[3].max_speed": 0.04},
     name: misalignment_max_vs_angle_friction}
  - {x: "surfaces[0].relief.angle_deg", y: segment_3.force_error_max_N, group_by: "surfaces[0].relief.concave",
     group_by_also: ["ball.friction+surfaces[0].material.friction"], where: {"trajectory[3].max_speed": 0.04},
     name: force_error_max_vs_angle_friction}
# the figures' axis and legend labels, with units
labels:
  "surfaces[0].relief.angle_deg": "crease angle (°)"
  surfaces[0].relief.concave: "concave crease"
  trajectory[3].max_speed: "peak slide speed (m/s)"
  ball.friction+surfaces[0].material.friction: "Coulomb friction coefficient μ (ball and surface)"
  segment_3.misalignment_max_deg: "max misalignment during the slide (°)"
  segment_3.misalignment_rms_deg: "RMS misalignment during the slide (°)"
  segment_3.force_error_max_N: "max force error during the slide (N)"
  segment_3.normal_force_error_max_N: "max true normal-force error during the slide (N)"
  segment_3.path_error_max_m: "max task-plane path error during the slide (m)"
# legend names of the varied values
value_labels:
  surfaces[0].relief.concave: {true: "concave", false: "convex"}
  trajectory[3].max_speed: {0.02: "2 cm/s", 0.04: "4 cm/s"}
  ball.friction+surfaces[0].material.friction: {0.0: "no friction", 0.5: "friction μ = 0.5"}
