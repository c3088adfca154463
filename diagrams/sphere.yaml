# Thesis §5.5: the inner face of a hollow sphere (r = 0.5 m, centred at the task
# origin), the robot inside. The thesis's point tool starts on the sphere at
# (0, 0.4, -0.3) with O = -pi/2, A = -0.321751, T = 0.901832 (tool z 11.3° off
# the normal); our ball starts on the same radius 1.5 cm inside (centre at 0.485
# of the way, 5 mm clear), approaches along tool z, aligns, holds 10 N, and at
# 10 s follows the straight line to (0.4, 0.25, -0.1658) in 15 s (peak 0.06 m/s).
description: "§5.5 inside a hollow sphere, tool-space hybrid: 3-D contour at 10 N"
duration: 28.0
# Placement from the task-frame search (largest joint-limit margin over the
# path, tool along the inward normal): 1.18 rad for the contact poses of the
# thesis's law; with surface following (the default: the ball traces the
# path's projection along task z) `drake-hfp place sphere` reports 1.020 rad.
# The sphere stays centred at the task origin.
task_frame:
  offset: [0.317, -0.3, 0.089]
  yaw: -1.9635
start:
  pose: [0.0, 0.388, -0.291, -1.5707963267948966, -0.321751, 0.901832]
surfaces:
  - !HollowSphere
    center: [0.0, 0.0, 0.0]
    radius: 0.5
    thickness: 0.05
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach 4 cm along tool z in 2 s
  - !Line {target: [0.00784466, 0.41937858, -0.31453394, -1.5707963267948966, -0.321751, 0.901832], duration: 2.0}
  - !Hold {duration: 7.5}
  - !Line {target: [0.4, 0.25, -0.1658, -1.5707963267948966, -0.321751, 0.901832], duration: 15.0}
  - !Hold {duration: 3.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
