# Beyond the thesis: a sharp convex crease the controller does not know. A flat face, then at the
# crease line a face falling at 25°, with no fillet; the tool presses 10 N and slides
# across it along task +x at 4 cm/s at the quintic's peak (about 3.9 cm/s at the crease). The
# ball rounds the edge by its radius: the normal under it turns 25° over 4.4 mm of path.
# The metrics' true normal is the ball's (docs/surfaces.md, "Creases and edges").
description: "convex crease (flat, then a face falling at 25°, no fillet), tool-space hybrid: slide across it at 4 cm/s"
duration: 9.0
task_frame:
  offset: [0.4152, -0.2259, -0.4222]
  yaw: -3.2289  # drake-hfp place: margin 0.906 rad
start:
  pose: [0.47, 0.45, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !HeightField
    relief: !Crease {angle_deg: 25.0, concave: false}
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
  - !Line {target: [0.56, 0.45, 0.15, -1.6, 0.1, -0.1], max_speed: 0.04}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 1.0
    segments: [3]
