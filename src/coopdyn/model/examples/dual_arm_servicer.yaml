# Dual-arm servicer: a 500 kg spacecraft bus with two 7-DoF arms (30 kg each) on its
# front face, holding a 50 kg module between their grippers. Free-floating, no gravity.
#
# Frames: base x points forward (out of the arm face), z up. Each arm's frame 0 has z
# along base +x. The arms are a 1.6x scaled Panda-like kinematic design in modified DH
# (Craig); masses, COMs and inertias are the designer's estimates for a space arm.
name: dual-arm servicer
gravity: [0, 0, 0]
base:
  fixed: false
  mass: 500.0
  com: [0.02, -0.01, 0.03]
  inertia: {ixx: 92.1, iyy: 110.4, izz: 101.7, ixy: 1.5, ixz: -0.8, iyz: 0.6}
arms:
  - name: left
    mount: {xyz: [0.6, 0.35, 0.2], rpy: [0, 1.5707963267948966, 0]}
    tool: {xyz: [0, 0, 0.2512]}
    links: &servicer_arm
      - name: joint1
        joint: revolute
        dh: {alpha: 0, a: 0, d: 0.5328}
        mass: 7.0
        com: [0.0062, 0.0033, -0.2800]
        inertia: {ixx: 0.1267, iyy: 0.1267, izz: 0.01715}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 150.0}
      - name: joint2
        joint: revolute
        dh: {alpha: -1.5707963267948966, a: 0, d: 0}
        mass: 5.0
        com: [-0.0050, -0.0460, 0.0056]
        inertia: {ixx: 0.03217, iyy: 0.01225, izz: 0.03217}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 150.0}
      - name: joint3
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0, d: 0.5056}
        mass: 5.0
        com: [0.0440, 0.0628, -0.1064]
        inertia: {ixx: 0.0905, iyy: 0.0905, izz: 0.01225}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 150.0}
      - name: joint4
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0.132, d: 0}
        mass: 4.5
        com: [-0.0851, 0.1671, 0.0439]
        inertia: {ixx: 0.03926, iyy: 0.01103, izz: 0.03926}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 150.0}
      - name: joint5
        joint: revolute
        dh: {alpha: -1.5707963267948966, a: -0.132, d: 0.6144}
        mass: 3.5
        com: [-0.0191, 0.0657, -0.0615]
        inertia: {ixx: 0.0772, iyy: 0.0772, izz: 0.00858}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 60.0}
      - name: joint6
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0, d: 0}
        mass: 3.0
        com: [0.0962, -0.0226, -0.0168]
        inertia: {ixx: 0.01368, iyy: 0.00735, izz: 0.01368}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 60.0}
      - name: joint7
        joint: revolute
        dh: {alpha: 1.5707963267948966, a: 0.1408, d: 0}
        mass: 2.0
        com: [0.0168, -0.0068, 0.0986]
        inertia: {ixx: 0.00912, iyy: 0.00912, izz: 0.0049}
        limits: {lower: -2.9, upper: 2.9, velocity: 1.5, effort: 60.0}
  - name: right
    mount: {xyz: [0.6, -0.35, 0.2], rpy: [0, 1.5707963267948966, 0]}
    tool: {xyz: [0, 0, 0.2512]}
    links: *servicer_arm
payload:
  mass: 50.0                      # a 0.4 x 0.6 x 0.4 m module
  inertia: {ixx: 2.167, iyy: 1.333, izz: 2.167}
  grasps:                         # grippers on the module's side handles, z into the module
    - {arm: left, xyz: [0, 0.3, 0], rpy: [1.5707963267948966, 0, 0]}
    - {arm: right, xyz: [0, -0.3, 0], rpy: [-1.5707963267948966, 0, 0]}
home:                             # grasp pose: the module 1.85 m ahead of the base origin
  left: [-1.011311, 0.629023, -0.291894, 1.557059, -0.547973, 0.639941, -0.276153]
  right: [1.011311, 0.629023, 0.291894, 1.557059, 0.547973, 0.639941, 0.276153]
