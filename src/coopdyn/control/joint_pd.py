"""Joint-space PD with bias compensation (open chains, or one arm at a time)."""

from __future__ import annotations

import numpy as np

from coopdyn.control._checks import as_array
from coopdyn.dynamics import nonlinear_effects
from coopdyn.state import check_state


class JointPD:
    """``τ = K_p (q_ref − q) + K_d (q̇_ref − q̇) + C_q(q, q̇)``.

    q_ref, qd_ref : (n,) targets (rad or m; rad/s or m/s), or a scalar for every joint.
    kp, kd : scalars or (n,) gains (N·m/rad, N·m·s/rad; N/m, N·s/m for a prismatic joint).
    bias_compensation adds the tree's velocity-product and gravity
    torques ``C_q`` (:func:`coopdyn.nonlinear_effects`). Returns no base wrench.
    """

    def __init__(self, system, q_ref, kp, kd, *, qd_ref=None, bias_compensation: bool = True):
        n = system.n_joints
        self.system = system
        self.q_ref = _per_joint("q_ref", q_ref, n)
        self.qd_ref = np.zeros(n) if qd_ref is None else _per_joint("qd_ref", qd_ref, n)
        self.kp = _gains("kp", kp, n)
        self.kd = _gains("kd", kd, n)
        self.bias_compensation = bias_compensation

    def __call__(self, t, state):
        check_state(self.system, state)
        tau = self.kp * (self.q_ref - state.q) + self.kd * (self.qd_ref - state.qd)
        if self.bias_compensation:
            tau = tau + nonlinear_effects(self.system, state)[-self.system.n_joints:]
        return tau, None


def _per_joint(name: str, value, n: int) -> np.ndarray:
    """A scalar or (n,) value as an (n,) array, checked."""
    return as_array(name, value, (n,), hint=" (or a scalar, for every joint)", scalar=True)


def _gains(name: str, value, n: int) -> np.ndarray:
    """:func:`_per_joint` of a gain, each ≥ 0 (a negative one pushes away from the target)."""
    gains = _per_joint(name, value, n)
    if np.any(gains < 0.0):
        k = int(np.flatnonzero(gains < 0.0)[0])
        raise ValueError(f"{name} must be ≥ 0 at every joint, got {gains[k]:g} at joint {k}")
    return gains
