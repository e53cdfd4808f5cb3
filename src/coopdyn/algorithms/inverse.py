"""Closed-chain inverse dynamics with load distribution (paper Eq. 8–18).

Given closure-consistent ``q̈`` (and, free-flying, the base acceleration), find the joint
torques, the base wrench or base acceleration, and the end-effector wrenches.

Free-floating (zero base wrench, or a known thruster wrench ``f_b``): the payload is rigidly carried by arm 0's end-effector,
so its acceleration is affine in the base acceleration, ``a_o = a_o⁰ + B a_b`` with ``B``
the base → payload-COM map. The base row of Eq. 12 with Eq. 16–18 (``J_bᵀ f_e = Bᵀ f_o``)
then gives six equations in ``a_b`` alone:

    (H_bb + Bᵀ M_o B) a_b = f_b − r_tree − Bᵀ (M_o a_o⁰ + b_o),

with ``r_tree`` the tree's base residual at ``a_b = 0``. The payload wrench ``f_o`` is then
shared among the grasps (:mod:`coopdyn.algorithms.distribution`) and one RNEA sweep with
those wrenches gives the torques (Eq. 15).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.constrained import grasp_velocity_terms_into, payload_terms
from coopdyn.algorithms.crba import composite_inertias
from coopdyn.algorithms.distribution import distribute
from coopdyn.algorithms.kinematics import (
    base_twist_map_into, body_velocities_into, ee_twists_into, forward_kinematics,
)
from coopdyn.algorithms.rnea import (
    accelerations_into, ee_accelerations_into, gravity_shifted_base_acceleration, rnea_sweep,
)
from coopdyn.spatial.inertia import rigid_inertia_matrix_into


@jit
def true_ee_accelerations(arms, system, Rw, v, a_shifted):
    """EE classical accelerations (m, 6), world, undoing the gravity shift of the recursion."""
    out = np.empty((arms.shape[0], 6))
    ee_accelerations_into(arms, Rw, v, a_shifted, out)
    g = system[0].gravity
    for j in range(arms.shape[0]):
        out[j, 3:] += g
    return out


@jit
def payload_acceleration(ee_acc0, ee_V0, ee_p0, p_o):
    """Payload ``[ω̇; a_com]`` (6,) carried rigidly by arm 0's EE (classical acceleration of the COM)."""
    w = ee_V0[:3]
    wd = ee_acc0[:3]
    d = p_o - ee_p0
    wxd = np.array([w[1] * d[2] - w[2] * d[1], w[2] * d[0] - w[0] * d[2], w[0] * d[1] - w[1] * d[0]])
    a = ee_acc0.copy()
    a[3] += wd[1] * d[2] - wd[2] * d[1] + w[1] * wxd[2] - w[2] * wxd[1]
    a[4] += wd[2] * d[0] - wd[0] * d[2] + w[2] * wxd[0] - w[0] * wxd[2]
    a[5] += wd[0] * d[1] - wd[1] * d[0] + w[0] * wxd[1] - w[1] * wxd[0]
    return a


@jit
def payload_wrench(system, I_o, a_o, b_o):
    """``f_o = M_o a_o + b_o`` (6,), Eq. 17, world frame at the COM."""
    f = b_o.copy()
    f[:3] += I_o @ a_o[:3]
    f[3:] += system[0].payload_mass * a_o[3:]
    return f


@jit
def closed_chain_inverse(bodies, arms, system, q, qd, Rb, pb, Vb, qdd, base_acc, solve_base,
                         base_wrench, f_int):
    """Inverse dynamics of the closed chain.

    base_acc (6,) the base-twist derivative, used when ``solve_base`` is False (free-flying;
    zeros for a fixed base). solve_base True: the base acceleration is solved for the given
    ``base_wrench`` (6,) (zero: free-floating).
    f_int (m, 6) requested internal wrenches or (0, 6).
    Returns ``(tau (n,), base_wrench (6,), base_acc (6,), payload_acc (6,), ee_f (m, 6),
    residual (m, 6))``; residual is the acceleration-level closure error of each arm (zero
    for closure-consistent ``q̈``), world ``[ω̇; a]``.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, q, Rb, pb)
    v = np.empty((n, 6))
    body_velocities_into(bodies, E, r, Vb, qd, np.zeros((0, 6)), v)
    ab = np.zeros(6) if (s.fixed_base or solve_base) else base_acc.copy()
    a0 = gravity_shifted_base_acceleration(system, Rb, ab)
    a = np.empty((n, 6))
    accelerations_into(bodies, E, r, v, a0, qd, qdd, a)
    tau = np.empty(n)
    if not s.has_payload:
        if solve_base and not s.fixed_base:
            ab = _free_floating_base_acc(bodies, arms, system, E, r, Rw, Vb, a0, v, a, tau,
                                         np.zeros((6, 6)), -base_wrench)
            a0 = gravity_shifted_base_acceleration(system, Rb, ab)
            accelerations_into(bodies, E, r, v, a0, qd, qdd, a)
        fb = rnea_sweep(bodies, arms, system, E, r, Rw, Vb, a0, v, a, np.zeros((0, 6)), tau)
        return tau, fb, ab, np.zeros(6), np.zeros((m, 6)), np.zeros((m, 6))
    ee_V = np.empty((m, 6))
    ee_twists_into(arms, Rw, v, ee_V)
    R_o, p_o, offsets, W, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    ee_acc = true_ee_accelerations(arms, system, Rw, v, a)
    a_o = payload_acceleration(ee_acc[0], ee_V[0], ee_p[0], p_o)
    if solve_base and not s.fixed_base:
        B = np.empty((6, 6))
        base_twist_map_into(Rb, pb, p_o, B)
        M_o = np.zeros((6, 6))
        M_o[:3, :3] = I_o
        for k in range(3):
            M_o[3 + k, 3 + k] = s.payload_mass
        ab = _free_floating_base_acc(bodies, arms, system, E, r, Rw, Vb, a0, v, a, tau,
                                     B.T @ M_o @ B,
                                     B.T @ payload_wrench(system, I_o, a_o, b_o) - base_wrench)
        a_o = a_o + B @ ab
        a0 = gravity_shifted_base_acceleration(system, Rb, ab)
        accelerations_into(bodies, E, r, v, a0, qd, qdd, a)
        ee_acc = true_ee_accelerations(arms, system, Rw, v, a)
    f_e = distribute(offsets, payload_wrench(system, I_o, a_o, b_o), f_int)
    fb = rnea_sweep(bodies, arms, system, E, r, Rw, Vb, a0, v, a, f_e, tau)
    Wdv = np.empty(6 * m)
    grasp_velocity_terms_into(offsets, v_o, Wdv)
    residual = ee_acc.reshape(-1) - W @ a_o - Wdv
    return tau, fb, ab, a_o, f_e, residual.reshape(m, 6)


@jit
def _free_floating_base_acc(bodies, arms, system, E, r, Rw, Vb, a0, v, a, tau, extra_inertia,
                            extra_force):
    """Base acceleration (6,): ``(H_bb + extra) a_b = −r_tree − extra_force`` (Eq. 12)."""
    n = bodies.shape[0]
    r_tree = rnea_sweep(bodies, arms, system, E, r, Rw, Vb, a0, v, a, np.zeros((0, 6)), tau)
    mc, hc, Ic = composite_inertias(bodies, system, E, r)
    Hbb = np.empty((6, 6))
    rigid_inertia_matrix_into(mc[n], hc[n], Ic[n], Hbb)
    return np.linalg.solve(Hbb + extra_inertia, -r_tree - extra_force)
