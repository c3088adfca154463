# Bring your own surface: a closed STL mesh in millimetres, as a CAD or scanning tool writes it
# (models/surfaces/waves_200mm.stl: a 200 x 200 mm slab with an egg-crate top, 6 mm
# high, slopes up to 14°). Copy this file, point surfaces[0].file at your mesh (relative to the
# scenario file, or absolute), set scale and pose, give the path in T at roughly the surface's
# height, then: drake-hfp place FILE --write; drake-hfp run FILE; look at contact.png.
description: "bring your own surface: a user STL mesh (mm), tool-space hybrid slide at 4 cm/s"
duration: 13.7
task_frame:
  offset: [0.4065, -0.3256, -0.4222]
  yaw: -3.2289  # drake-hfp place: margin 0.795 rad
start:
  pose: [0.42, 0.33, 0.21, -1.6, 0.0, 0.0]
surfaces:
  - !UserMesh
    file: package://drake_hfp/models/surfaces/waves_200mm.stl
    scale: 0.001
    pose: [0.5, 0.4, 0.174, 0.0, 0.0, 0.0]
# the tool-space hybrid at its defaults: surface following and the alignment feed-forward on
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  - !Line {target: [0.42, 0.33, 0.17, -1.6, 0.0, 0.0], duration: 2.0}
  - !Hold {duration: 1.5}
  # a diagonal over the egg-crate, 18 cm
  - !Line {target: [0.56, 0.45, 0.18, -1.6, 0.0, 0.0], max_speed: 0.04}
  - !Hold {duration: 1.0}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 2.0
    segments: [3]
