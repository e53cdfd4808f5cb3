# Dual-Panda servicer: a 400 kg spacecraft bus with two Franka Emika Panda arms (URDF) on its
# front face, holding a 15 kg module between their grippers. Free-floating, no gravity.
#
# Frames: base x points forward (out of the arm face), z up. Each Panda's panda_link0 has z
# along base +x and x towards the other arm. The arms run from panda_link0 to panda_hand_tcp
# (the point between the fingertips, 0.1034 m beyond the hand): the finger joints branch off
# panda_hand and are not part of the chain. panda.urdf is the Panda description of
# example-robot-data (licences beside it: LICENSE-panda, Apache-2.0, and
# LICENSE-example-robot-data, BSD-2-Clause); its meshes are not shipped and not needed.
name: dual-panda servicer
gravity: [0, 0, 0]
base:
  fixed: false
  mass: 400.0
  com: [0.02, -0.01, 0.03]
  inertia: {ixx: 92.4, iyy: 98.1, izz: 95.3, ixy: 1.2, ixz: -0.6, iyz: 0.4}
arms:
  - name: left
    urdf: panda.urdf
    root_link: panda_link0
    tip_link: panda_hand_tcp
    mount: {xyz: [0.6, 0.45, 0.1], rpy: [-1.5707963267948966, 0, -1.5707963267948966]}
  - name: right
    urdf: panda.urdf
    root_link: panda_link0
    tip_link: panda_hand_tcp
    mount: {xyz: [0.6, -0.45, 0.1], rpy: [1.5707963267948966, 0, 1.5707963267948966]}
payload:
  mass: 15.0                      # a 0.3 m cube
  inertia: {ixx: 0.225, iyy: 0.225, izz: 0.225}
  grasps:                         # TCPs on the side faces, hand z into the module, fingers along ±z
    - {arm: left, xyz: [0, 0.15, 0], rpy: [1.5707963267948966, 0, 0]}
    - {arm: right, xyz: [0, -0.15, 0], rpy: [-1.5707963267948966, 0, 0]}
home:                             # the module 0.8 m ahead of the arm face (1.4 m from the base origin)
  left: [-0.068369682, -1.173240045, 0.047148784, -2.474390213, 0.187601067, 2.86998237, 0.648046548]
  right: [-0.068369682, -1.173240045, 0.047148784, -2.474390213, 0.187601067, 2.86998237, 0.648046548]
