# Fixed base under gravity: two UR5-like arms on a test bench lift a 4 kg box by 0.15 m,
# bring it 5 cm closer and tilt it 20° about the line between the grippers, squeezing it
# with 15 N so it cannot slip.
name: fixed_base_dual_arm
title: fixed-base dual arm — lift and tilt a box under gravity
system: fixed_dual_arm
base:
  mode: fixed
controller:
  type: payload_tracking
  bandwidth: 4.0
  squeeze: 15.0
  path:
    frame: relative
    waypoints:
      - {t: 6.0, xyz: [-0.05, 0.0, 0.15], rpy: [0.0, -0.3490658503988659, 0.0]}
simulation:
  duration: 8.0
  dt: 0.001
  control_period: 0.005
outputs:
  sample_period: 0.01
