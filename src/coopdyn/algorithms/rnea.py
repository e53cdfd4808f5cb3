"""Recursive Newton–Euler inverse dynamics of the tree, with end-effector wrenches (RBDA Table 5.1).

In the base-centred world-aligned coordinates ``C`` (:mod:`coopdyn.algorithms.cframe`).
Gravity enters as a fictitious base acceleration ``a_b − [0; g]`` (RBDA §5.3), so the link
accelerations inside the recursion are shifted by the uniform gravity field. The payload
is not part of the tree; its reaction ``−f_e`` acts on the end-effectors.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.cframe import (
    base_motion_to_c, c_to_base, dot6, ee_wrench_to_c_into,
    joint_velocity_product_into, tree_state,
)
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.spatial.linalg3 import all_finite
from coopdyn.spatial.inertia import rigid_bias_add_into, rigid_inertia_apply_into


@jit
def shifted_base_acceleration(system, Rb, base_acc):
    """``a_b`` (body frame) → ``C`` with gravity folded in: ``[R_b ω̇; R_b v̇ − g]`` (zero ``a_b`` if fixed)."""
    a0 = base_motion_to_c(Rb, base_acc) if not system[0].fixed_base else np.zeros(6)
    for k in range(3):
        a0[3 + k] -= system[0].gravity[k]
    return a0


@jit
def accelerations_into(bodies, S, v, a0, qd, qdd, a):
    """Link accelerations in ``C``: ``a_i = a_p + S_i q̈_i + v_i × S_i q̇_i``."""
    c = np.empty(6)
    for i in range(bodies.shape[0]):
        p = bodies[i].parent
        joint_velocity_product_into(v[i], S[i], qd[i], c)
        for k in range(6):
            a[i, k] = (a0[k] if p < 0 else a[p, k]) + S[i, k] * qdd[i] + c[k]


@jit_inline
def rigid_body_force_into(m, h, Ibar, v, a, out):
    """``out = I a + v ×* I v`` (RBDA eq. 5.9) for the inertia ``(m, h, Ī)`` at ``v``, ``a``."""
    rigid_inertia_apply_into(m, h, Ibar, a, out)
    rigid_bias_add_into(m, h, Ibar, v, out)


@jit
def rnea_sweep(bodies, arms, system, S, mass, h, Ib, v, v0, a, a0, ee_p, pb, ee_f, tau, f):
    """Body forces ``f`` (n, 6) summed toward the base, joint forces ``tau`` (n,); returns the
    base force (6,) in ``C`` (the wrench the base needs; for a fixed base, the mount's)."""
    n = bodies.shape[0]
    for i in range(n):
        rigid_body_force_into(mass[i], h[i], Ib[i], v[i], a[i], f[i])
    for j in range(ee_f.shape[0]):       # f_i − f_ext with f_ext = −f_e on the tip
        ee_wrench_to_c_into(ee_p, pb, ee_f, j, 1.0, f[arms[j].last])
    f0 = np.zeros(6)
    if not system[0].fixed_base:
        rigid_body_force_into(mass[n], h[n], Ib[n], v0, a0, f0)
    for i in range(n - 1, -1, -1):
        tau[i] = dot6(S[i], f[i])
        p = bodies[i].parent
        for k in range(6):
            if p < 0:
                f0[k] += f[i, k]
            else:
                f[p, k] += f[i, k]
    return f0


@jit
def rnea(bodies, arms, system, q, qd, Rb, pb, Vb, qdd, base_acc, ee_f):
    """Inverse dynamics of the tree: ``[f_b; τ] = H ν̇ + C + Jᵀ f_e``.

    q, qd, qdd (n,); base pose ``(Rb, pb)``; Vb (6,) base twist and base_acc (6,) its
    derivative, base frame (ignored for a fixed base); ee_f (m,6) EE wrenches on the
    environment, world frame about each EE origin, or (0,6).
    Returns ``(base wrench (6,) base frame at its origin, τ (n,))``.
    """
    n = bodies.shape[0]
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    a0 = shifted_base_acceleration(system, Rb, base_acc)
    a = np.empty((n, 6))
    accelerations_into(bodies, S, v, a0, qd, qdd, a)
    tau = np.empty(n)
    f = np.empty((n, 6))
    f0 = rnea_sweep(bodies, arms, system, S, mass, h, Ib, v, v0, a, a0, ee_p, pb, ee_f, tau, f)
    return c_to_base(Rb, f0), tau


@jit
def rnea_state(bodies, arms, system, x, qdd, base_acc, ee_f):
    """:func:`rnea` at the state vector ``x`` (13 + 2n,): ``(base wrench (6,), τ (n,), finite)``.

    ``finite`` is False (and the results zero) when an input holds NaN or inf.
    """
    n = bodies.shape[0]
    if not (all_finite(x) and all_finite(qdd) and all_finite(base_acc)
            and all_finite(ee_f.reshape(-1))):
        return np.zeros(6), np.zeros(n), False
    fb, tau = rnea(bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n], base_rotation(x[3:7]),
                   x[0:3], x[7:13], qdd, base_acc, ee_f)
    return fb, tau, True
