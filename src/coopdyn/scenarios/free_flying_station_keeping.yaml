# Free-flying: the dual-arm servicer carries its module along the default transfer path
# while its thrusters keep the bus on station. A disturbance (a stuck thruster: 6 N along
# base y and 1.5 N·m about base z from t = 2 s to t = 5 s) acts on the bus; the station
# keeping (a saturated PD on the base pose) fights it and the arms' reaction, and the
# payload tracking accounts for the thrust it commands.
name: free_flying_station_keeping
title: dual-arm servicer — free-flying, station keeping under a disturbance
system: dual_arm_servicer
base:
  mode: free-flying
  wrench:                            # the disturbance, [n; f] in the base frame (N·m, N)
    interpolation: hold              # piecewise constant
    times: [0.0, 2.0, 5.0]
    values:
      - [0, 0, 0, 0, 0, 0]
      - [0, 0, 1.5, 0, 6.0, 0]
      - [0, 0, 0, 0, 0, 0]
  station_keeping:                   # holds the initial base pose
    bandwidth: 1.0                   # rad/s
    max_force: 40.0                  # N per axis
    max_torque: 10.0                 # N·m per axis
controller:
  type: payload_tracking
  bandwidth: 2.0
  squeeze: 20.0
  path:
    frame: relative
    waypoints:
      - {t: 10.0, xyz: [-0.3, 0.0, 0.4], rpy: [0.0, 0.5235987755982988, 0.0]}
simulation:
  duration: 10.0
  dt: 0.001
  control_period: 0.005
outputs:
  sample_period: 0.01
