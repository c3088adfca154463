# Beyond the thesis: across a ridge the controller does not know. z = H exp(−x²/(2w²)) with
# H = 3 cm, w = 4.5 cm: crest radius of curvature 6.75 cm, slopes up to 22°. The slide crosses
# it over 16 cm at up to 5 cm/s on a straight path at the ridge's mid-height.
description: "ridge (6.75 cm crest, slopes to 22°), tool-space hybrid: slide across it at 5 cm/s"
duration: 10.7
task_frame:
  offset: [-0.1922, -0.1365, -0.4222]
  yaw: 1.4028  # drake-hfp place: margin 0.932 rad
start:
  pose: [0.436, 0.473, 0.215, -1.6, 0.0, 0.0]
surfaces:
  - !HeightField
    relief: !Ridge {height: 0.03, width: 0.045}
    x_range: [-0.12, 0.12]
    y_range: [-0.06, 0.06]
    # the ridge's crest runs across the slide, (0.436, 0.473) -> (0.564, 0.377) in T
    pose: [0.5, 0.425, 0.155, 0.0, 0.0, -0.6435011087932844]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.436, 0.473, 0.14, -1.6, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 1.5}
  - !Line {target: [0.564, 0.377, 0.17, -1.6, 0.0, 0.0], max_speed: 0.05}
  - !Hold {duration: 0.5}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
