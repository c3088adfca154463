# Beyond the thesis: a sharp concave crease the controller does not know. A flat face, then at the
# crease line a face rising at 25°, with no fillet; the tool presses 10 N and slides
# across it along task +x at 4 cm/s at the quintic's peak (about 3.9 cm/s at the crease). The
# ball touches both faces at once in the groove: the normal under it jumps by 25°.
# The metrics' true normal is the ball's (docs/surfaces.md, "Creases and edges").
description: "concave crease (flat, then a face rising at 25°, no fillet), tool-space hybrid: slide across it at 4 cm/s"
duration: 9.0
task_frame:
  # crease_convex's placement (drake-hfp place: margin 0.906 rad there); place's own best (margin 0.910 rad)
  # starts q5 at 37° and the tool's 25° tilt onto the rising face takes it to the wrist singularity q5 = 0
  offset: [0.4152, -0.2259, -0.4222]
  yaw: -3.2289
start:
  pose: [0.47, 0.45, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !HeightField
    relief: !Crease {angle_deg: 25.0, concave: true}
    # 48 facets along x: the crease line x = 0 of S is a grid line (an exact mesh)
    x_range: [-0.06, 0.06]
    y_range: [-0.05, 0.05]
    # the flat face at z = 0.175 m in T, the crease line at x = 0.52 m, across the slide
    pose: [0.52, 0.45, 0.175, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach: down to 1.5 cm under the ball's height on the flat face (the impact switches to force control)
  - !Line {target: [0.47, 0.45, 0.17, -1.6, 0.1, -0.1], duration: 2.0}
  - !Hold {duration: 1.0}
  # the slide: 9 cm along +x across the crease (5 cm before it, 4 cm after), 4 cm/s peak
  - !Line {target: [0.56, 0.45, 0.19, -1.6, 0.1, -0.1], max_speed: 0.04}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 1.0
    segments: [3]
