# Beyond the thesis: a saddle crossed along its diagonal, where the surface normal does not pitch
# along the path but rolls about it (the path's geodesic torsion). z = x²/(2R) − y²/(2R) with
# R = 8 cm; the slide runs 8 cm from (−28, −28) mm to (28, 28) mm of the saddle's frame at up to
# 5 cm/s (slopes up to 26°), at the saddle point's height.
description: "saddle (8 cm radii) crossed diagonally, tool-space hybrid: the normal rolls about the path"
duration: 7.6
task_frame:
  offset: [-0.1281, -0.0861, -0.4222]
  yaw: 1.6341  # drake-hfp place: margin 0.871 rad
start:
  pose: [0.472, 0.397, 0.21, -1.6, 0.0, 0.0]
surfaces:
  - !HeightField
    relief: !Saddle {radius_x: 0.08, radius_y: 0.08}
    x_range: [-0.045, 0.045]
    y_range: [-0.045, 0.045]
    pose: [0.5, 0.425, 0.18, 0.0, 0.0, 0.0]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.472, 0.397, 0.16, -1.6, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 1.5}
  - !Line {target: [0.528, 0.453, 0.18, -1.6, 0.0, 0.0], max_speed: 0.05}
  - !Hold {duration: 0.5}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
