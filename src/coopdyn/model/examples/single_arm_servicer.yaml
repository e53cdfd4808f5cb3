# Single-arm servicer: a 200 kg spacecraft bus with one 7-DoF arm (30 kg) on its front
# face, holding a 20 kg module by a side handle. Free-floating, no gravity: with a light
# base the whole spacecraft turns visibly when the arm moves.
#
# Frames: base x points forward (out of the arm face), z up. The arm is the dual-arm
# servicer's left arm (same mount, modified-DH links, tool and home); the grasp is the
# servicer's left grasp, so at home the module sits 1.85 m ahead of the base origin,
# aligned with the base. With one arm there is no loop to close.
name: single-arm servicer
gravity: [0, 0, 0]
base:
  fixed: false
  mass: 200.0
  com: [0.01, 0.02, 0.02]
  inertia: {ixx: 24.3, iyy: 28.9, izz: 26.1, ixy: 0.4, ixz: -0.3, iyz: 0.2}
arms:
  - name: arm
    mount: {xyz: [0.6, 0.35, 0.2], rpy: [0, 1.5707963267948966, 0]}
    tool: {xyz: [0, 0, 0.2512]}
    links:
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
payload:
  mass: 20.0                      # a 0.4 m cube with a 0.1 m handle on its +y face
  inertia: {ixx: 0.5333, iyy: 0.5333, izz: 0.5333}
  grasps:
    - {arm: arm, xyz: [0, 0.3, 0], rpy: [1.5707963267948966, 0, 0]}
home:
  arm: [-1.011311, 0.629023, -0.291894, 1.557059, -0.547973, 0.639941, -0.276153]
