"""Co-operative payload tracking: computed torque at the payload level with load
distribution and internal-wrench (squeeze) regulation, for every base mode.

Each step: the payload's commanded acceleration
``a* = a_ref + K_d (v_ref − v) + K_p e`` (``e`` the pose error, world), the closure-
consistent joint accelerations that realise it (:func:`coopdyn.consistent_accelerations`;
the base reacts as the dynamics dictate, under the thrust of an optional base
controller), then the torques by inverse dynamics (:func:`coopdyn.inverse_dynamics`) with
the least-norm load distribution plus the squeeze set point. Redundant arms resolve their
self-motion toward a posture: ``q̈_preferred = k_p,null (q_posture − q) − k_d,null q̇``
(the least change from it that still realises ``a*``).
"""

from __future__ import annotations

import numpy as np

from coopdyn.control._checks import as_array
from coopdyn.control.gains import second_order
from coopdyn.control.path import PosePath
from coopdyn.dynamics import consistent_accelerations, inverse_dynamics
from coopdyn.kinematics import forward_kinematics, payload_twist
from coopdyn.spatial import pose_error
from coopdyn.state import is_number, require_payload


class PayloadTracking:
    """Make the payload follow ``path`` (a :class:`PosePath`).

    bandwidth, attitude_bandwidth : closed-loop bandwidths (rad/s) of position and attitude.
    squeeze : (m, 6) internal wrench set point ``[n; f]`` per grasp, N·m and N, about each
        EE origin, in the **payload** frame (e.g. ``±f`` along the line between two grasps);
        its null-space part is applied. A number ``f`` (N) is :func:`radial_squeeze`: each
        EE pushes with ``f`` toward the payload COM, as the scenario files' ``squeeze``
        (applied as such when the pushes sum to zero, as for grasps symmetric about the
        COM; otherwise only their internal part, which differs from grasp to grasp).
    base_controller : for a free-flying base, a controller ``(t, state) -> (tau, base_wrench)``
        whose base wrench is applied and accounted for (e.g.
        :class:`~coopdyn.control.BaseStationKeeping`).
    posture : (n,) joint posture, rad or m, that redundant arms keep in their null space
        (default: the model's home). null_bandwidth : rad/s of that null-space regulation.
    """

    def __init__(self, system, path: PosePath, *, bandwidth: float = 2.0,
                 attitude_bandwidth: float | None = None, squeeze=None, base_controller=None,
                 posture=None, null_bandwidth: float = 1.0):
        if not system.has_payload:
            raise ValueError("payload tracking needs a payload")
        if not isinstance(path, PosePath):
            raise TypeError(f"path must be a coopdyn.control.PosePath, got {type(path).__name__}")
        self.system = system
        self.path = path
        self.kp, self.kd = second_order(bandwidth)
        self.kp_ang, self.kd_ang = second_order(
            bandwidth if attitude_bandwidth is None else attitude_bandwidth)
        self._kp6 = np.repeat([self.kp_ang, self.kp], 3)      # per [ω; v] component
        self._kd6 = np.repeat([self.kd_ang, self.kd], 3)
        self.squeeze = None if squeeze is None else _squeeze(system, squeeze)
        if base_controller is not None and not callable(base_controller):
            raise TypeError(f"base_controller must be a controller (t, state) -> (tau, "
                            f"base_wrench), got {type(base_controller).__name__}")
        if base_controller is not None and system.fixed_base:
            raise ValueError("base_controller drives a floating base; this system's is fixed")
        self.base_controller = base_controller
        self.posture = system.model.home.copy() if posture is None else \
            as_array("posture", posture, (system.n_joints,), hint=", rad or m")
        self.kp_null, self.kd_null = second_order(null_bandwidth)

    def reference(self, t):
        """The desired payload pose (4, 4) at ``t`` (s), world frame, translation in m."""
        return self.path.sample(t)[0]

    def command(self, t, state) -> np.ndarray:
        """The commanded payload acceleration ``a*`` (6,) ``[ω̇; a_com]``, world, rad/s², m/s²."""
        return self._command(t, state, self._payload_pose(state))

    def internal_wrenches(self, state) -> np.ndarray | None:
        """The squeeze set point (m, 6) ``[n; f]`` per grasp, rotated into the world frame,
        N·m and N (None without a squeeze)."""
        return self._internal_wrenches(self._payload_pose(state))

    def __call__(self, t, state):
        fb = None
        if self.base_controller is not None:
            out = self.base_controller(t, state)
            if not (isinstance(out, (tuple, list)) and len(out) == 2):
                raise TypeError("base_controller must return (tau, base_wrench), a pair; at "
                                f"t = {t:.6g} s it returned a {type(out).__name__}")
            fb = out[1]
        T = self._payload_pose(state)
        preferred = self.kp_null * (self.posture - state.q) - self.kd_null * state.qd
        qdd, _ = consistent_accelerations(self.system, state, self._command(t, state, T),
                                          qdd_preferred=preferred, base_wrench=fb)
        inv = inverse_dynamics(self.system, state, qdd, internal_wrenches=self._internal_wrenches(T),
                               base_wrench=fb)
        return inv.tau, fb

    def _payload_pose(self, state) -> np.ndarray:
        return forward_kinematics(self.system, state).payload_pose

    def _command(self, t, state, T) -> np.ndarray:
        T_ref, V_ref, A_ref = self.path.sample(t)
        e_v = V_ref - payload_twist(self.system, state)
        return A_ref + self._kd6 * e_v + self._kp6 * pose_error(T, T_ref)

    def _internal_wrenches(self, T) -> np.ndarray | None:
        if self.squeeze is None:
            return None
        return (self.squeeze.reshape(-1, 3) @ T[:3, :3].T).reshape(-1, 6)   # R n_j and R f_j


def radial_squeeze(system, force: float) -> np.ndarray:
    """(m, 6) ``[n; f]`` per grasp, payload frame: each EE pushes with ``force`` (N) toward
    the payload COM (none for a grasp at the COM). ``force``: a finite number (negative
    pulls); the system must have a payload."""
    if isinstance(force, np.ndarray) and force.ndim == 0:
        force = force.item()
    if not is_number(force):
        raise TypeError(f"the squeeze force must be a number (N), got {force!r}")
    if not np.isfinite(force):
        raise ValueError(f"squeeze must be a finite force (N), got {force!r}")
    require_payload(system, "radial_squeeze")
    g = np.asarray(system.model.arms["grasp_p"], float)
    length = np.linalg.norm(g, axis=1, keepdims=True)
    f = -force * np.divide(g, length, out=np.zeros_like(g), where=length > 1e-9)
    return np.concatenate([np.zeros_like(f), f], axis=1)


def _squeeze(system, squeeze) -> np.ndarray:
    """The squeeze set point checked: (m, 6), or a number: :func:`radial_squeeze`."""
    if np.ndim(squeeze) == 0 and not isinstance(squeeze, (str, bytes)):   # a force, N
        squeeze = radial_squeeze(system, squeeze)
    squeeze = as_array("squeeze", squeeze, (system.n_arms, 6), hint=", one [n; f] per grasp "
                       "(payload frame), or a force in N toward the COM")
    if system.n_arms == 1 and np.any(squeeze):
        raise ValueError("squeeze needs two or more arms: one grasp exerts no internal wrench")
    return squeeze
