# Three arms, free-floating: the three-arm servicer pulls its 60 kg module 0.3 m toward the
# bus and rolls it 30° about its own axis, the arms squeezing it with 20 N each.
name: three_arm_transfer
title: three-arm servicer — free-floating pull and roll
system: three_arm_servicer
controller:
  type: payload_tracking
  bandwidth: 2.0
  squeeze: 20.0
  path:
    frame: payload                   # offsets in the module's own (initial) axes
    waypoints:
      - {t: 10.0, xyz: [-0.3, 0.0, 0.0], rpy: [0.5235987755982988, 0.0, 0.0]}
simulation:
  duration: 10.0
  dt: 0.001
  control_period: 0.005
outputs:
  sample_period: 0.01
