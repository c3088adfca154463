# Beyond the thesis: over the top of a dome the controller does not know. A spherical cap of
# radius 8 cm (the surface turns in every direction); the tool starts 3 cm above the crest's side,
# approaches along task −z and slides 8 cm across the crest at up to 5 cm/s (slopes up to 30° at
# the ends) on a straight path 1 cm under the crest.
description: "dome (8 cm radius, slopes to 30°), tool-space hybrid: slide across the crest at 5 cm/s"
duration: 7.5
task_frame:
  offset: [0.382, -0.223, -0.4222]
  yaw: -3.2289  # drake-hfp place: margin 0.717 rad
start:
  pose: [0.465, 0.41, 0.22, -1.6, 0.0, 0.0]
surfaces:
  - !HeightField
    relief: !Dome {radius: 0.08}
    x_range: [-0.05, 0.05]
    y_range: [-0.05, 0.05]
    pose: [0.5, 0.425, 0.18, 0.0, 0.0, 0.0]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.465, 0.41, 0.165, -1.6, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 1.5}
  - !Line {target: [0.535, 0.44, 0.17, -1.6, 0.0, 0.0], max_speed: 0.05}
  - !Hold {duration: 0.5}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
