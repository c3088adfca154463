# Beyond the thesis: a noisy "scanned" surface. The waves scenario's surface, gentler
# (A = 10 mm, λ = 20 cm: slopes ±17°, 10 cm crests), with every vertex of its 2.5 mm grid moved
# by a seeded normal draw of 0.1 mm along z, as a scanner would report it. The metrics measure
# against that mesh (it is the truth): its facets tilt by about 3°, which the ball's contact patch
# averages.
description: "scanned waves (0.1 mm vertex noise), tool-space hybrid: slide at 5 cm/s over a noisy mesh"
duration: 15.0
task_frame:
  offset: [-0.1712, -0.1255, -0.4222]
  yaw: 1.381  # drake-hfp place: margin 0.843 rad
start:
  pose: [0.4, 0.5, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !HeightField
    relief: !Waves {amplitude: 0.01, wavelength: 0.2}
    x_range: [-0.2, 0.2]
    y_range: [-0.1, 0.1]
    noise_std: 0.0001
    noise_seed: 7
    pose: [0.5, 0.425, 0.165, 0.0, 0.0, -0.6435011087932844]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.4, 0.5, 0.16, -1.6, 0.1, -0.1], duration: 2.5}
  - !Hold {duration: 1.5}
  - !Line {target: [0.6, 0.35, 0.165, -1.6, 0.1, -0.1], max_speed: 0.05}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
