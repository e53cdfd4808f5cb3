# Two Franka Panda arms (URDF) on a free-floating 400 kg bus carry a 15 kg module 0.2 m up
# and tilt it 20° about the world y axis.
name: dual_panda_transfer
title: dual-Panda servicer — free-floating payload transfer
system: dual_panda_servicer
controller:
  type: payload_tracking
  bandwidth: 2.0
  squeeze: 10.0
  path:
    frame: relative
    waypoints:
      - {t: 8.0, xyz: [0.0, 0.0, 0.2], rpy: [0.0, 0.3490658503988659, 0.0]}
simulation:
  duration: 8.0
  dt: 0.001
  control_period: 0.005
outputs:
  sample_period: 0.01
