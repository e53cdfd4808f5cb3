# One arm on a light free-floating bus: resolved-rate control through the generalized
# Jacobian (Eq. 6-7) moves the 20 kg module 0.3 m up and back to the middle; the 200 kg
# bus reacts (the total momentum stays zero).
name: single_arm_free_floating
title: single-arm servicer — free-floating, resolved rate
system: single_arm_servicer
controller:
  type: resolved_rate
  gain: 2.0                          # 1/s, pose feedback
  velocity_gain: 30.0                # 1/s, inner velocity loop
  path:
    frame: relative
    waypoints:
      - {t: 5.0, xyz: [0.0, 0.0, 0.3]}
      - {t: 10.0, xyz: [-0.2, 0.0, 0.1]}
simulation:
  duration: 10.0
  dt: 0.002
  control_period: 0.004
outputs:
  sample_period: 0.02
