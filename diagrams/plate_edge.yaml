# Beyond the thesis: running off the edge of a part. A flat plate whose edge the controller does
# not know; the tool presses 10 N and slides along task +x on a path that goes on 4 cm past the
# edge (5 cm/s at the quintic's peak, reached as the ball nears the edge). When the ball leaves
# the plate the controller declares the contact lost, freezes the alignment, searches at most
# contact_loss.search_distance (2 cm) along its approach at the approach speed, and holds its pose
# there; metrics.json lists the loss in contact_loss_events (docs/contact_loss.md).
description: "plate edge: slide 4 cm past the edge at 5 cm/s, contact loss, bounded search and hold"
duration: 8.5
task_frame:
  offset: [-0.0745, -0.0315, -0.4222]
  yaw: 1.693  # as tilted_plane (drake-hfp place: margin 0.858 rad there)
start:
  pose: [0.50, 0.45, 0.22, -1.6, 0.1, -0.1]
surfaces:
  - !Box
    # plate top at z = 0.175 m in T, its edge at x = 0.55 m
    size: [0.2, 0.3, 0.05]
    pose: [0.45, 0.45, 0.15, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {}
trajectory:
  - !Hold {duration: 0.5}
  # approach: down to 1.5 cm under the ball's height on the plate (the impact switches to force control)
  - !Line {target: [0.50, 0.45, 0.17, -1.6, 0.1, -0.1], duration: 2.0}
  - !Hold {duration: 1.0}
  # the slide: 9 cm along +x, the last 4 cm past the edge, 5 cm/s peak
  - !Line {target: [0.59, 0.45, 0.17, -1.6, 0.1, -0.1], max_speed: 0.05}
  - !Hold {duration: 1.5}
force: !Constant {value_N: 10.0}
sensor:
  gravity_compensation: true
outputs:
  metrics:
    settle_time: 1.0
    segments: [3]
