# Beyond the thesis: a plane tilted 20° whose height the user does not know. The path is given
# 2 cm under the plane; the tool presses 10 N and slides 10 cm up the slope and across it. With
# the thesis law (surface_following off) the path's height leaks into the tool's x, y once the tool
# tilts: the ball rests about 7 mm off the commanded x; with it, on the path.
description: "plane tilted 20°, path 2 cm under it, tool-space hybrid: the tool traces the user's x-y"
duration: 9.0
task_frame:
  offset: [-0.0745, -0.0315, -0.4222]
  yaw: 1.693  # drake-hfp place: margin 0.858 rad
start:
  pose: [0.45, 0.45, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !HeightField
    relief: !TiltedPlane {slope_deg: 20.0}
    x_range: [-0.15, 0.15]
    y_range: [-0.15, 0.15]
    pose: [0.5, 0.4, 0.175, 0.0, 0.0, 0.0]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.45, 0.45, 0.14, -1.6, 0.1, -0.1], duration: 2.0}
  - !Hold {duration: 2.5}
  - !Line {target: [0.53, 0.39, 0.17, -1.6, 0.1, -0.1], duration: 3.0}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
