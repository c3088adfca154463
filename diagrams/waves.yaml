# Beyond the thesis: a surface the controller does not know, with curvature. Sinusoidal waves
# z = A sin(2πx/λ), A = 20 mm, λ = 21.8 cm: slopes up to ±30°, 6.0 cm radius of curvature at the
# crests. The tool starts tilted 3 cm above the surface, approaches along task −z, then slides
# 25 cm along the waves at up to 5 cm/s on a path at the waves' mean height: the path is up to
# 2 cm above or below the surface, which the controller does not know.
description: "waves (slopes ±30°, 6 cm crests), tool-space hybrid: slide at 5 cm/s over an unknown surface"
duration: 15.0
task_frame:
  offset: [-0.1928, -0.1507, -0.4222]
  yaw: 1.3526  # drake-hfp place: margin 0.846 rad
start:
  pose: [0.4, 0.5, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !HeightField
    relief: !Waves {amplitude: 0.02, wavelength: 0.2177}
    x_range: [-0.2, 0.2]
    y_range: [-0.1, 0.1]
    # the waves run along the slide, (0.4, 0.5) -> (0.6, 0.35) in T
    pose: [0.5, 0.425, 0.165, 0.0, 0.0, -0.6435011087932844]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach: down to 2 cm under the surface at the start point (the impact switches to force control)
  - !Line {target: [0.4, 0.5, 0.165, -1.6, 0.1, -0.1], duration: 2.5}
  - !Hold {duration: 1.5}
  # the slide, 25 cm at up to 5 cm/s, at the waves' mean height
  - !Line {target: [0.6, 0.35, 0.175, -1.6, 0.1, -0.1], max_speed: 0.05}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
