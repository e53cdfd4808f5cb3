# The default scenario (`coopdyn run`): the dual-arm free-floating servicer carries its
# 50 kg module 0.5 m back and up while turning it 30° about the world y axis, in 10 s.
# No thrust acts on the 500 kg bus: it reacts to every arm motion (the total momentum
# stays zero). The grippers squeeze the module with 20 N throughout.
name: servicer_transfer
title: dual-arm servicer — free-floating payload transfer
system: dual_arm_servicer            # an example model (coopdyn info lists them)
initial:
  joints: home                       # the model's home; the grasps are closed from the left arm
base:
  mode: free-floating
controller:
  type: payload_tracking
  bandwidth: 2.0                     # rad/s, position loop
  squeeze: 20.0                      # N, each gripper toward the module's COM
  path:
    frame: relative                  # offsets from the initial payload pose, world axes
    waypoints:
      - {t: 10.0, xyz: [-0.3, 0.0, 0.4], rpy: [0.0, 0.5235987755982988, 0.0]}
simulation:
  duration: 10.0
  dt: 0.001                          # RK4 step, s
  integrator: rk4
  control_period: 0.005              # the controller runs at 200 Hz, held between calls
outputs:
  sample_period: 0.01                # keep a row every 10 ms (1001 rows)
  gif: {frames: 100, fps: 10, view: [25, 60]}   # seen from the front left, above
