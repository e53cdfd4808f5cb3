"""Base station-keeping for a free-flying base: a saturated PD on the base pose."""

from __future__ import annotations

import numpy as np

from coopdyn.control._checks import as_array, unit_quaternion
from coopdyn.control.gains import second_order
from coopdyn.kinematics import momentum_matrix
from coopdyn.spatial import quat_to_rotation, so3_log
from coopdyn.state import State, check_positive, check_state


class BaseStationKeeping:
    """Thruster wrench that holds the base at a target pose.

    In the base frame: ``f = K_p,lin M e_p − K_d,lin M v_b`` and
    ``n = K_p,ang J e_R − K_d,ang J ω_b``, with ``e_p = R_bᵀ (p* − p_b)``,
    ``e_R = log(R_bᵀ R*)``, ``M`` the total mass and ``J`` the locked system's inertia about
    the base origin, payload included, in base axes (the diagonal, at ``initial_state`` or
    else the model's home configuration; fixed at construction) so the gains are
    bandwidths (rad/s). Each axis saturates at ``max_force`` (N) and ``max_torque`` (N·m),
    as on/off thruster pairs do. Returns no joint torques.

    target_position : (3,) base-frame origin to hold, world frame, m.
    target_quaternion : (4,) base → world rotation to hold, ``[x, y, z, w]``, unit norm
        (to :class:`~coopdyn.State`'s tolerance; then normalised).
    initial_state : a :class:`~coopdyn.State` whose base pose is the default for either target.
    Either both targets or ``initial_state`` must be given.
    bandwidth : closed-loop bandwidth (rad/s) of the position; attitude_bandwidth : of the
        attitude (default: the same).
    """

    def __init__(self, system, target_position=None, target_quaternion=None, *,
                 bandwidth: float = 0.5, attitude_bandwidth: float | None = None,
                 max_force: float = 50.0, max_torque: float = 20.0, initial_state=None):
        if system.fixed_base:
            raise ValueError("station keeping needs a floating base")
        if initial_state is not None:
            check_state(system, initial_state)
            target_position = initial_state.base_position if target_position is None else target_position
            target_quaternion = initial_state.base_quaternion if target_quaternion is None else target_quaternion
        for name, value in (("target_position", target_position),
                            ("target_quaternion", target_quaternion)):
            if value is None:
                raise ValueError(f"BaseStationKeeping needs {name}: give target_position (3,) m "
                                 "and target_quaternion (4,) [x, y, z, w], world, or initial_state")
        self.system = system
        self.p_ref = as_array("target_position", target_position, (3,), hint=", m, world")
        self.R_ref = quat_to_rotation(unit_quaternion("target_quaternion", target_quaternion))
        self.kp_lin, self.kd_lin = second_order(bandwidth)
        self.kp_ang, self.kd_ang = second_order(
            bandwidth if attitude_bandwidth is None else attitude_bandwidth)
        self.mass = system.total_mass
        self.max_force = check_positive("max_force", max_force, " (N)")
        self.max_torque = check_positive("max_torque", max_torque, " (N·m)")
        at = State.at_rest(system) if initial_state is None else initial_state
        self.inertia = locked_inertia(system, at)
        self.inertia.setflags(write=False)

    def __call__(self, t, state):
        """``(tau, base_wrench)``: tau (n,) zeros, N·m or N; base_wrench (6,) ``[n; f]``, base
        frame at the base origin, N·m and N. ``t`` (s) is unused."""
        check_state(self.system, state)
        R = state.base_rotation
        e_p = R.T @ (self.p_ref - state.base_position)
        e_R = so3_log(np.ascontiguousarray(R.T @ self.R_ref))
        w, v = state.base_twist[:3], state.base_twist[3:]
        f = self.mass * (self.kp_lin * e_p - self.kd_lin * v)
        n = self.inertia * (self.kp_ang * e_R - self.kd_ang * w)
        wrench = np.concatenate([np.clip(n, -self.max_torque, self.max_torque),
                                 np.clip(f, -self.max_force, self.max_force)])
        return np.zeros(self.system.n_joints), wrench


def locked_inertia(system, state) -> np.ndarray:
    """(3,) kg·m²: the diagonal of the rotational inertia of the whole system, joints locked and
    payload included, about the base origin in base axes, at ``state``: the angular momentum
    about the base origin per unit base angular rate (from :func:`coopdyn.momentum_matrix`)."""
    A_b = momentum_matrix(system, state)[0]            # world, about the world origin
    L = A_b[:3, :3] - np.cross(state.base_position, A_b[3:, :3], axis=0)
    return np.diag(state.base_rotation.T @ L).copy()
