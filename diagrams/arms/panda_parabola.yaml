# Thesis §5.4 on a Franka Panda (7 joints, example-robot-data; the null-space posture task holds the start posture): a parabolic cylinder z = 6x^2 - 3x (axis along task y) the
# controller knows nothing about. The thesis's point tool starts on the curve at
# (0, 0.2, 0); our ball (r = 1 cm) starts with its centre 5 cm above that point
# (1.6 cm clear of the 71.6° slope), tool down (O = -pi/2, A = T = 0), and
# approaches along -z. The tool-space hybrid controller aligns tool z with the
# sensed force (71.6° from vertical), holds 10 N, and at 10 s follows the
# straight lines to (0.25, 0.2, -0.375) (the nadir, reached at 40 s as in the
# thesis) and to (0.5, 0.2, 0) (70 s): 30 s each, peak 0.028 m/s.
description: "§5.4 parabolic cylinder on a Franka Panda, tool-space hybrid: 10 N along the unknown normal"
duration: 72.0
robot: !UserArm
  file: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  base: panda_link0
  flange: panda_hand_tcp   # the sensor and the ball tool beyond the hand (held between its fingers)
task_frame:
  offset: [0.8034, -0.2488, 0.323]
  yaw: 1.4399  # drake-hfp place: margin 0.557 rad
start:
  pose: [0.0, 0.2, 0.05, -1.5707963267948966, 0.0, 0.0]
surfaces:
  - !ParabolicCylinder
    a: 6.0
    b: -3.0
    x_range: [-0.05, 0.55]
    y_range: [0.0, 0.4]
    thickness: 0.05
    facet: 0.0025
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach along -z: the ball meets the slope after about 2 cm
  - !Line {target: [0.0, 0.2, -0.03, -1.5707963267948966, 0.0, 0.0], duration: 3.0}
  - !Hold {duration: 6.5}
  - !Line {target: [0.25, 0.2, -0.375, -1.5707963267948966, 0.0, 0.0], duration: 30.0}
  - !Line {target: [0.5, 0.2, 0.0, -1.5707963267948966, 0.0, 0.0], duration: 30.0}
  - !Hold {duration: 2.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
