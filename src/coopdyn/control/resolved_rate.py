"""Resolved-rate control through the generalized Jacobian (free-floating, Eq. 6–7).

Joint rates from a desired end-effector or payload twist,
``q̇* = J*ᵀ (J* J*ᵀ + λ² 1)⁻¹ (v* − v_P)``, damped least squares with ``λ`` growing near
singularities; ``v_P = J_b A_b⁻¹ P₀`` is the drift a non-zero momentum adds (slip 7).
A velocity loop then realises ``q̇*`` by inverse dynamics: the payload's acceleration
``K_v (v_o(q̇*) − v_o)`` for a closed chain, ``v_o(q̇*)`` the payload twist the damped rates
give (through arm 0's end-effector; consistent by construction), or ``q̈ = K_v (q̇* − q̇)``
for free arms.
"""

from __future__ import annotations

import numpy as np

from coopdyn.control.path import PosePath
from coopdyn.dynamics import consistent_accelerations, inverse_dynamics
from coopdyn.kinematics import ee_twists, forward_kinematics, generalized_jacobian, payload_twist
from coopdyn.spatial import pose_error
from coopdyn.state import check_positive, check_returned


def damped_pseudo_inverse_apply(J: np.ndarray, v: np.ndarray, damping: float,
                                threshold: float) -> np.ndarray:
    """``Jᵀ (J Jᵀ + λ² 1)⁻¹ v`` (c,), ``λ² = damping² (1 − (σ_min/threshold)²)`` below ``threshold``.

    J : (r, c), e.g. J* (6m, n). v : (r,), one entry per row of J, in the frame and units of
    J's rows (any frame, as given). damping, threshold : units of J's singular values.
    """
    sigma_min = np.linalg.svd(J, compute_uv=False).min(initial=np.inf)
    lam2 = 0.0 if sigma_min >= threshold else damping ** 2 * (1.0 - (sigma_min / threshold) ** 2)
    return J.T @ np.linalg.solve(J @ J.T + (lam2 + 1e-12) * np.eye(J.shape[0]), v)


class ResolvedRate:
    """Track a twist (or a pose path) of the payload or of one arm's end-effector.

    target : ``"payload"``, or an arm name for systems without a payload.
    twist : callable ``t (s) → (6,)`` world ``[ω; v]``, rad/s and m/s (for the payload ``v``
    is the COM velocity; for an arm, the EE origin's), or a :class:`PosePath` followed with
    pose feedback ``gain`` (1/s). velocity_gain : 1/s of the inner velocity loop.
    damping, threshold : damped least squares (see above).
    """

    def __init__(self, system, twist, *, target: str = "payload", gain: float = 1.0,
                 velocity_gain: float = 20.0, damping: float = 0.05, threshold: float = 0.05):
        if system.fixed_base:
            raise ValueError("resolved-rate control through J* is for a free-floating base")
        if target == "payload" and not system.has_payload:
            raise ValueError("target 'payload' needs a payload")
        if target != "payload" and system.has_payload:
            raise ValueError("with a payload the arms move together: use target='payload'")
        if not (isinstance(twist, PosePath) or callable(twist)):
            raise TypeError(f"twist must be a PosePath or a callable t -> (6,), got "
                            f"{type(twist).__name__}")
        self.system = system
        self.arm = None if target == "payload" else system.arm_index(target)
        self.twist = twist
        self.gain = check_positive("gain", gain, " (1/s)")
        self.velocity_gain = check_positive("velocity_gain", velocity_gain, " (1/s)")
        self.damping = check_positive("damping", damping, zero=True)
        self.threshold = check_positive("threshold", threshold, zero=True)

    def reference(self, t):
        """The desired payload pose (4, 4), world frame, m, at ``t`` (s): the :class:`PosePath`'s
        pose; None for a twist callable or an arm target."""
        if isinstance(self.twist, PosePath) and self.arm is None:
            return self.twist.sample(t)[0]
        return None

    def _current_pose(self, state):
        kin = forward_kinematics(self.system, state)
        return kin.payload_pose if self.arm is None else kin.ee_poses[self.arm]

    def desired_twist(self, t, state) -> np.ndarray:
        """``v*`` (6,) ``[ω; v]``, world, rad/s and m/s (``v`` at the payload COM or the EE
        origin): the path's twist plus pose feedback, or the given twist."""
        if isinstance(self.twist, PosePath):
            T_ref, V_ref, _ = self.twist.sample(t)
            return V_ref + self.gain * pose_error(self._current_pose(state), T_ref)
        v = check_returned("twist(t)", self.twist(t), 6, t, " world twist [ω; v] (rad/s, m/s)")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"twist(t) returned NaN or infinite values at t = {t:.6g} s")
        return v

    def joint_rates(self, t, state) -> np.ndarray:
        """``q̇*`` (n,) joint rates, rad/s or m/s: generalized Jacobian, damped least squares."""
        return self._rates_for(self.desired_twist(t, state), state)[0]

    def _rates_for(self, v, state) -> tuple[np.ndarray, np.ndarray | None]:
        """``(q̇*, v_o(q̇*))`` for the desired twist ``v`` (6,) of :meth:`desired_twist`:
        :meth:`joint_rates`, and for a payload target the payload twist (6,) ``[ω; v_com]``,
        world, they give (through arm 0's end-effector: J* q̇* plus the drift)."""
        s = self.system
        J = generalized_jacobian(s, state)
        drift = ee_twists(s, state).ravel() - J @ state.qd     # = J_b A_b⁻¹ P₀ (Eq. 6)
        if self.arm is not None:
            rows = slice(6 * self.arm, 6 * self.arm + 6)
            return damped_pseudo_inverse_apply(J[rows], v - drift[rows], self.damping,
                                               self.threshold), None
        kin = forward_kinematics(s, state)
        r = kin.ee_poses[:, :3, 3] - kin.payload_pose[:3, 3]
        v_ee = np.concatenate([np.concatenate([v[:3], v[3:] + np.cross(v[:3], rj)]) for rj in r])
        rates = damped_pseudo_inverse_apply(J, v_ee - drift, self.damping, self.threshold)
        e0 = J[:6] @ rates + drift[:6]                              # arm 0's EE twist
        return rates, np.concatenate([e0[:3], e0[3:] - np.cross(e0[:3], r[0])])

    def __call__(self, t, state):
        s = self.system
        v = self.desired_twist(t, state)         # once: a twist callable is called once per step
        rates, v_o = self._rates_for(v, state)
        qdd_pref = self.velocity_gain * (rates - state.qd)
        if s.has_payload:                        # the damped rates' twist, not v itself
            a_o = self.velocity_gain * (v_o - payload_twist(s, state))
            qdd, _ = consistent_accelerations(s, state, a_o, qdd_preferred=qdd_pref)
        else:
            qdd = qdd_pref
        return inverse_dynamics(s, state, qdd).tau, None
