# Fixed-base dual arm: a ground test bench with two 6-DoF arms (UR5-like, 17 kg each) bolted
# 0.7 m apart, carrying a 4 kg box between their grippers under gravity.
#
# Frames: world = bench frame, x forward, z up; the base is fixed at the world origin. Each
# arm's frame 0 sits on the bench with z up. The links are the UR5's kinematics (standard-DH
# lengths d1 0.089159, a2 0.425, a3 0.39225, d4 0.10915, d5 0.09465, d6 0.0823) written in
# modified DH (Craig); masses follow the UR5 description, COMs and inertias are the
# designer's estimates in these link frames; a 0.12 m gripper makes the tool.
# Home: the elbow-up inverse-kinematics solution (largest smallest singular value of each
# arm's Jacobian, 0.178) that puts each gripper on a side face of the box, 0.45 m ahead of
# the bench origin and 0.4 m above it, gripper z into the box, gripper x up; the grasps are
# the end-effector poses of that configuration in the box frame (COM, bench axes).
name: fixed-base dual arm
gravity: [0, 0, -9.81]
base:
  fixed: true
arms:
  - name: left
    mount: {xyz: [0.0, 0.35, 0.0]}
    tool: {xyz: [0, 0, 0.12]}
    links: &ur_arm
      - name: shoulder_pan
        joint: revolute
        dh: {alpha: 0, a: 0, d: 0.089159}
        mass: 3.7
        com: [0.0, 0.0, -0.02]
        inertia: {ixx: 0.0103, iyy: 0.0103, izz: 0.00666}
        limits: {lower: -6.2, upper: 6.2, velocity: 3.15, effort: 150.0}
      - name: shoulder_lift
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0, d: 0}
        mass: 8.393
        com: [-0.2125, 0.0, 0.136]
        inertia: {ixx: 0.0151, iyy: 0.2269, izz: 0.2269}
        limits: {lower: -6.2, upper: 6.2, velocity: 3.15, effort: 150.0}
      - name: elbow
        joint: revolute
        dh: {alpha: 0, a: -0.425, d: 0}
        mass: 2.275
        com: [-0.196, 0.0, 0.0165]
        inertia: {ixx: 0.0041, iyy: 0.0494, izz: 0.0494}
        limits: {lower: -3.1, upper: 3.1, velocity: 3.15, effort: 150.0}
      - name: wrist_1
        joint: revolute
        dh: {alpha: 0, a: -0.39225, d: 0.10915}
        mass: 1.219
        com: [0.0, 0.0, 0.0]
        inertia: {ixx: 0.00256, iyy: 0.00256, izz: 0.00219}
        limits: {lower: -6.2, upper: 6.2, velocity: 3.2, effort: 28.0}
      - name: wrist_2
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0, d: 0.09465}
        mass: 1.219
        com: [0.0, 0.0, 0.0]
        inertia: {ixx: 0.00256, iyy: 0.00256, izz: 0.00219}
        limits: {lower: -6.2, upper: 6.2, velocity: 3.2, effort: 28.0}
      - name: wrist_3
        joint: revolute
        dh: {alpha: -1.5707963267948966, a: 0, d: 0.0823}
        mass: 0.8                 # flange and gripper
        com: [0.0, 0.0, 0.04]
        inertia: {ixx: 0.0012, iyy: 0.0012, izz: 0.0008}
        limits: {lower: -6.2, upper: 6.2, velocity: 3.2, effort: 28.0}
  - name: right
    mount: {xyz: [0.0, -0.35, 0.0]}
    tool: {xyz: [0, 0, 0.12]}
    links: *ur_arm
payload:
  mass: 4.0                       # a 0.2 x 0.3 x 0.2 m box (x, y, z)
  inertia: {ixx: 0.04333, iyy: 0.02667, izz: 0.04333}
  grasps:
    - {arm: left, xyz: [0, 0.15, 0], rpy: [0, -1.5707963267948966, 1.5707963267948966]}
    - {arm: right, xyz: [0, -0.15, 0], rpy: [0, -1.5707963267948966, -1.5707963267948966]}
home:                             # the box COM at [0.45, 0, 0.4] m, aligned with the bench
  left: [0.250107008, -1.802592497, -1.866481789, 0.527481632, -0.250107008, -1.570796327]
  right: [2.891485646, -1.339000156, 1.866481789, 2.614111021, 0.250107008, -1.570796327]
