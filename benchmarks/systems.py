"""Seeded DH systems for the scaling sweeps: m arms of n joints holding one payload.

The links are random but well conditioned: twists near ±90°, link lengths scaled so that
every arm reaches about ``reach`` metres whatever its joint count, masses summing to about
``arm_mass`` per arm, rod-like inertias. The arms sit on a circle on the base's front face,
pointing forward. Closure is by construction: the joints are sampled first, the
end-effector poses computed with the payload removed, and the grasps chosen so every loop
closes there; the sampled joints become the model's ``home``, so
``cd.State.at_rest(system)`` is a closed state.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import coopdyn as cd
from coopdyn.model.description import (
    DH, Arm, Base, Description, Grasp, Inertia, Link, Payload, Pose,
)


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of ``R = Rz(y) Ry(p) Rx(r)`` (not at gimbal lock)."""
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    return (float(np.arctan2(R[2, 1], R[2, 2])), pitch, float(np.arctan2(R[1, 0], R[0, 0])))


def _rod_inertia(mass: float, length: float, radius: float) -> Inertia:
    side = mass * (3.0 * radius ** 2 + length ** 2) / 12.0
    return Inertia(ixx=side, iyy=side, izz=0.5 * mass * radius ** 2)


def dh_arm(rng, name: str, n_joints: int, mount: Pose, *, reach: float = 1.6,
           arm_mass: float = 30.0) -> Arm:
    """A revolute DH arm of ``n_joints`` links, about ``reach`` m long and ``arm_mass`` kg."""
    L = reach / n_joints
    links = []
    for k in range(n_joints):
        d = rng.uniform(0.6, 1.0) * L
        a = rng.uniform(0.0, 0.3) * L
        mass = arm_mass / n_joints * rng.uniform(0.7, 1.3)
        links.append(Link(
            joint="revolute",
            dh=DH(alpha=(np.pi / 2 if k % 2 else -np.pi / 2) + rng.normal(0.0, 0.1),
                  a=a, d=d, theta=rng.uniform(-0.5, 0.5)),
            mass=mass,
            com=(rng.uniform(-0.2, 0.2) * L, rng.uniform(-0.2, 0.2) * L,
                 -rng.uniform(0.2, 0.8) * d),
            inertia=_rod_inertia(mass, d, 0.04)))
    return Arm(name=name, links=tuple(links), mount=mount, tool=Pose(xyz=(0.0, 0.0, 0.1)))


def _mount(k: int, n_arms: int) -> Pose:
    if n_arms == 1:
        return Pose(xyz=(0.6, 0.0, 0.0), rpy=(0.0, np.pi / 2, 0.0))
    phi = 2.0 * np.pi * k / n_arms + np.pi / 2
    return Pose(xyz=(0.6, 0.4 * np.cos(phi), 0.4 * np.sin(phi)), rpy=(0.0, np.pi / 2, 0.0))


def closed_system(n_arms: int, n_joints: int, *, seed: int = 0) -> cd.System:
    """``n_arms`` DH arms of ``n_joints`` joints on a 500 kg free-floating base, all holding
    a 50 kg payload; closed at its home configuration."""
    rng = np.random.default_rng(1_000 * n_arms + n_joints + 100_000 * seed)
    arms = tuple(dh_arm(rng, f"arm{k}", n_joints, _mount(k, n_arms)) for k in range(n_arms))
    q = {arm.name: tuple(rng.uniform(-1.0, 1.0, n_joints)) for arm in arms}
    desc = Description(
        name=f"{n_arms} arms x {n_joints} joints",
        base=Base(mass=500.0, com=(0.02, -0.01, 0.03),
                  inertia=Inertia(ixx=92.1, iyy=110.4, izz=101.7, ixy=1.5, ixz=-0.8, iyz=0.6)),
        arms=arms, home=q)
    open_system = cd.System(desc)
    ee = cd.forward_kinematics(open_system, cd.State.at_rest(open_system)).ee_poses
    T_o = np.eye(4)
    T_o[:3, 3] = ee[:, :3, 3].mean(axis=0)
    grasps = []
    for arm, T_e in zip(arms, ee):
        G = np.linalg.solve(T_o, T_e)
        grasps.append(Grasp(arm=arm.name, xyz=tuple(G[:3, 3]), rpy=_rpy(G[:3, :3])))
    payload = Payload(mass=50.0, inertia=Inertia(ixx=2.167, iyy=1.333, izz=2.167),
                      grasps=tuple(grasps))
    return cd.System(replace(desc, payload=payload))


def closed_state(system: cd.System, *, seed: int = 0, speed: float = 0.3) -> "cd.State":
    """A closed state with random closure-consistent rates (kinetic-metric projection)."""
    rng = np.random.default_rng(seed)
    state = cd.close_chain(system, cd.State.at_rest(system))
    return cd.project_velocity(system, state.replace(
        qd=rng.normal(size=system.n_joints) * speed, base_twist=rng.normal(size=6) * 0.05 * speed))


def joint_sweep(joints=(7, 14, 28, 70), n_arms: int = 2) -> list[tuple[int, cd.System]]:
    """(joints per arm, system) for 2 arms of each joint count."""
    return [(n, closed_system(n_arms, n)) for n in joints]


def arm_sweep(arms=range(1, 9), n_joints: int = 7) -> list[tuple[int, cd.System]]:
    """(arm count, system) for 1…8 arms of 7 joints."""
    return [(m, closed_system(m, n_joints)) for m in arms]


__all__ = ["arm_sweep", "closed_state", "closed_system", "dh_arm", "joint_sweep"]
