"""Synthetic, physically consistent trajectories built without a simulator.

The kinematic fields are exact: arm 0 follows a smooth joint path, :func:`coopdyn.close_chain`
re-closes the other arms at every sample, and a floating base takes the twist that zero
total momentum implies (Eq. 6), integrated on SE(3). Momentum, kinetic energy, closure
error, payload pose and twist come from the public kinematics at each sample. The dynamic
fields (torques, wrenches) are smooth synthetic signals of plausible size: they are for
plotting, not for checking dynamics.

>>> from tests.viz_helpers import synthetic_trajectory
>>> system, traj = synthetic_trajectory(duration=2.0, dt=0.01)
"""

from __future__ import annotations

import copy

import numpy as np

import coopdyn as cd
from coopdyn.simulation import Trajectory
from coopdyn.spatial import quat_multiply, quat_to_rotation, rotation_to_quat, so3_exp

# A minimal two-arm model (as tests/test_model_validation.py's GOOD), without a payload:
# arms of 2 joints (revolute + prismatic) and 1 joint cannot close a grasp loop.
SMALL_FREE_ARMS = {
    "name": "small free arms",
    "base": {"mass": 100.0, "inertia": {"ixx": 10, "iyy": 11, "izz": 12}},
    "arms": [
        {"name": "left", "mount": {"xyz": [0.3, 0.2, 0.0]}, "links": [
            {"joint": "revolute", "dh": {"d": 0.1}, "mass": 2.0, "com": [0.1, 0, 0],
             "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.05},
             "limits": {"effort": 20.0}},
            {"joint": "prismatic", "dh": {"alpha": 1.0, "a": 0.3}, "mass": 1.0,
             "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.05]]}],
         "tool": {"xyz": [0.0, 0.0, 0.2]}},
        {"name": "right", "mount": {"xyz": [0.3, -0.2, 0.0]}, "links": [
            {"joint": "revolute", "dh": {"d": 0.1, "a": 0.2}, "mass": 2.0,
             "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.05}}],
         "tool": {"xyz": [0.25, 0.0, 0.0]}},
    ],
}


def servicer() -> cd.System:
    """The shipped dual-arm servicer (500 kg base, two 7-DoF arms, 50 kg payload)."""
    return cd.examples.load("dual_arm_servicer")


def servicer_fixed_base() -> cd.System:
    """The servicer's arms and payload on a fixed base."""
    d = servicer().to_dict()
    d["base"] = {"fixed": True}
    d["name"] = "dual-arm servicer, fixed base"
    return cd.System.from_dict(d)


def small_free_arms() -> cd.System:
    """Two short arms on a floating base, no payload (mixed revolute/prismatic joints)."""
    return cd.System.from_dict(copy.deepcopy(SMALL_FREE_ARMS))


def _smooth_step(t: np.ndarray, duration: float) -> np.ndarray:
    """0 → 1 with zero slope at both ends."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip(t / duration, 0.0, 1.0)))


def _arm0_path(system, q0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(T, n) joint path: arm 0 moves smoothly from ``q0``; other arms stay (closure moves them)."""
    q = np.repeat(q0[None, :], len(t), axis=0)
    s = system.joint_slice(0)
    n0 = s.stop - s.start
    amplitude = 0.35 * np.cos(np.arange(n0) * 1.3)            # rad (or m for prismatic)
    span = max(float(t[-1]), 1e-9)
    wave = (_smooth_step(t, span) + 0.3 * np.sin(2 * np.pi * t / span) ** 2)[:, None]
    q[:, s] += amplitude[None, :] * wave
    return q


def _integrate_base(position, quaternion, twist, dt):
    """One step of the base pose under a body twist ``[ω; v]`` (explicit, on SE(3))."""
    R = quat_to_rotation(quaternion)
    dq = rotation_to_quat(so3_exp(twist[:3] * dt))
    return position + R @ twist[3:] * dt, quat_multiply(quaternion, dq)


def _kinematic_rows(system, t: np.ndarray, drift: float):
    """Closed joint path, base pose and twist, and the kinematic quantities, row by row."""
    state = cd.State.at_rest(system)
    state = cd.close_chain(system, state)
    q_path = _arm0_path(system, state.q, t)
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    qs = []
    for k in range(len(t)):
        state = cd.close_chain(system, state.replace(q=q_path[k]))
        qs.append(state.q)
    q = np.array(qs)
    qd = np.gradient(q, dt, axis=0) if len(t) > 1 else np.zeros_like(q)
    rows = {key: [] for key in ("base_position", "base_quaternion", "base_twist", "payload_pose",
                                "payload_twist", "momentum", "kinetic_energy", "closure_error")}
    position, quaternion = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    P0 = np.zeros(6)
    for k in range(len(t)):
        state = cd.State(base_position=position, base_quaternion=quaternion,
                         base_twist=np.zeros(6), q=q[k], qd=qd[k])
        if not system.fixed_base:
            if k == 0 and drift:
                P0 = np.array([0.0, 0.0, drift, drift, 0.0, 0.0])  # a slow drift of the base
            state = state.replace(base_twist=cd.base_twist_from_momentum(system, state, P0))
        kin = cd.forward_kinematics(system, state)
        rows["base_position"].append(state.base_position)
        rows["base_quaternion"].append(state.base_quaternion)
        rows["base_twist"].append(state.base_twist)
        rows["payload_pose"].append(kin.payload_pose if kin.payload_pose is not None else np.eye(4))
        rows["payload_twist"].append(cd.payload_twist(system, state) if system.has_payload
                                     else np.zeros(6))
        rows["momentum"].append(cd.momentum(system, state))
        rows["kinetic_energy"].append(cd.kinetic_energy(system, state))
        rows["closure_error"].append(kin.closure_error)
        position, quaternion = _integrate_base(state.base_position, state.base_quaternion,
                                               state.base_twist, dt)
    out = {key: np.array(v) for key, v in rows.items()}
    out.update(q=q, qd=qd)
    return out


def _dynamic_fields(system, t: np.ndarray, rows: dict) -> dict:
    """Smooth synthetic torques and wrenches of plausible size (not a dynamics solution)."""
    n, m, T = system.n_joints, system.n_arms, len(t)
    limit = np.asarray(system.model.bodies["effort_limit"], float)
    share = 0.15 + 0.6 * ((np.arange(n) * 0.37) % 1.0)                 # of the limit
    scale = np.where(np.isfinite(limit), share * limit, 10.0)
    phase = np.arange(n) * 0.7
    tau = scale * np.sin(2 * np.pi * 0.4 * t[:, None] + phase) * _smooth_step(t, 0.3)[:, None]
    ee = np.zeros((T, m, 6))
    internal = np.zeros((T, m, 6))
    if system.has_payload:
        mass = system.description.payload.mass
        a_com = np.gradient(rows["payload_twist"][:, 3:], t, axis=0) if T > 1 else np.zeros((T, 3))
        share = mass * a_com / m                                        # N, each arm's share
        for j in range(m):
            ee[:, j, 3:] = share + 2.0 * np.sin(2 * np.pi * 1.1 * t + j)[:, None]
            ee[:, j, :3] = 0.4 * np.cos(2 * np.pi * 0.7 * t + j)[:, None] * np.array([1, -0.5, 0.3])
        if m >= 2:                                            # squeeze along arm 0 → arm 1
            squeeze = (15.0 + 5.0 * np.sin(2 * np.pi * 0.5 * t))[:, None] * np.array([0, 1.0, 0])
            internal[:, 0, 3:] = -squeeze
            internal[:, 1, 3:] = squeeze
            ee += internal
    qdd = np.gradient(rows["qd"], t, axis=0) if T > 1 else np.zeros((T, n))
    base_acc = np.gradient(rows["base_twist"], t, axis=0) if T > 1 else np.zeros((T, 6))
    return dict(tau=tau, ee_wrenches=ee, internal_wrenches=internal, qdd=qdd, base_acc=base_acc,
                base_wrench=np.zeros((T, 6)))


def _reference(rows: dict, t: np.ndarray, with_reference: bool) -> np.ndarray:
    """A desired payload pose a few mm and a fraction of a degree off the actual one, or NaN."""
    T = len(t)
    if not with_reference:
        return np.full((T, 4, 4), np.nan)
    ref = rows["payload_pose"].copy()
    ref[:, :3, 3] += 0.004 * np.stack([np.sin(3 * t), np.cos(2 * t), np.sin(t)], axis=1)
    for k in range(T):
        tilt = np.array([0.003, -0.002, 0.004]) * np.sin(2 * t[k])        # rad
        ref[k, :3, :3] = ref[k, :3, :3] @ so3_exp(tilt)
    return ref


def synthetic_trajectory(system: cd.System | None = None, *, duration: float = 2.0,
                         dt: float = 0.01, with_reference: bool = True, drift: float = 0.5,
                         status: str = "ok", message: str = "",
                         fault_rows: int = 0) -> tuple[cd.System, Trajectory]:
    """A trajectory of ``system`` (default the servicer) over ``[0, duration]`` s at ``dt``.

    drift : total-momentum offset (N·m·s and N·s) that makes a floating base drift slowly.
    fault_rows : with a fault ``status``, the last ``fault_rows`` rows of ``q``, ``qdd``,
        ``tau`` and the wrenches are NaN, as a simulator that stops at a fault might leave them.
    Returns ``(system, trajectory)``.
    """
    system = servicer() if system is None else system
    t = np.round(np.arange(0.0, duration + 0.5 * dt, dt), 12)
    rows = _kinematic_rows(system, t, drift)
    fields = {**rows, **_dynamic_fields(system, t, rows),
              "payload_reference": _reference(rows, t, with_reference and system.has_payload)}
    if fault_rows:
        for name in ("q", "qdd", "tau", "ee_wrenches", "internal_wrenches"):
            fields[name] = fields[name].copy()
            fields[name][-fault_rows:] = np.nan
    traj = Trajectory(t=t, status=status, message=message,
                      meta={"system": system.name, "dt": dt, "integrator": "synthetic"}, **fields)
    return system, traj
