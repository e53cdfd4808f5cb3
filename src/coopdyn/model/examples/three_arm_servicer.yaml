# Three-arm servicer: an 800 kg spacecraft bus with three 7-DoF arms (30 kg each) on its
# front face, 120° apart around the line through the payload, holding a 60 kg cylindrical
# module. Free-floating, no gravity.
#
# Frames: base x points forward (out of the arm face), z up. Each arm is the dual-arm
# servicer's left arm (same modified-DH links) turned about the payload axis (the line
# y = 0, z = 0.2 m of the base frame, along x) by phi = 90° (top), 210° (right) and 330°
# (left): mount xyz = (0.6, 0.35 cos phi, 0.2 + 0.35 sin phi), mount R = Rx(phi) Ry(90°);
# grasp xyz = (0, 0.3 cos phi, 0.3 sin phi), grasp R = Rx(phi + 90°). The servicer's left
# home configuration then closes every grasp; `home` is that configuration after
# close_chain (the module 1.85 m ahead of the base origin, aligned with the base).
name: three-arm servicer
gravity: [0, 0, 0]
base:
  fixed: false
  mass: 800.0
  com: [0.03, 0.0, 0.05]
  inertia: {ixx: 140.2, iyy: 162.5, izz: 151.8, ixy: 1.1, ixz: -2.3, iyz: 0.4}
arms:
  - name: top
    mount: {xyz: [0.6, 0.0, 0.55], rpy: [1.5707963267948966, 0.0, 1.5707963267948966]}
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
    mount: {xyz: [0.6, -0.30310889132455353, 0.025], rpy: [-1.5707963267948966, -1.0471975511965979, -1.5707963267948966]}
    tool: {xyz: [0, 0, 0.2512]}
    links: *servicer_arm
  - name: left
    mount: {xyz: [0.6, 0.30310889132455353, 0.025], rpy: [-1.5707963267948966, 1.0471975511965979, -1.5707963267948966]}
    tool: {xyz: [0, 0, 0.2512]}
    links: *servicer_arm
payload:
  mass: 60.0                      # a cylinder, radius 0.3 m, length 0.5 m, axis along x
  inertia: {ixx: 2.7, iyy: 2.6, izz: 2.6}
  grasps:                         # grippers on handles around the rim, z toward the axis
    - {arm: top, xyz: [0, 0.0, 0.3], rpy: [3.141592653589793, 0, 0]}
    - {arm: right, xyz: [0, -0.2598076211353316, -0.15], rpy: [-1.0471975511965979, 0, 0]}
    - {arm: left, xyz: [0, 0.2598076211353316, -0.15], rpy: [1.0471975511965979, 0, 0]}
home:                             # the servicer's left home for the top arm; the others closed to it
  top: [-1.011311, 0.629023, -0.291894, 1.557059, -0.547973, 0.639941, -0.276153]
  right: [-1.0113116242, 0.6290229686, -0.2918929601, 1.5570586067, -0.5479731719, 0.6399411881, -0.2761548149]
  left: [-1.0113111257, 0.629021454, -0.2918935712, 1.5570572904, -0.5479733139, 0.6399400876, -0.2761539422]
