"""Closed-chain inverse dynamics with load distribution (paper Eq. 8–18), O(n).

Given closure-consistent ``q̈`` (and, free-flying, the base acceleration), find the joint
torques, the base wrench or base acceleration, and the end-effector wrenches. In the
base-centred coordinates ``C`` of :mod:`coopdyn.algorithms.cframe`.

Free-floating (zero base wrench, or a known thruster wrench ``f_b``): the payload is
rigidly carried by arm 0's end-effector, so its acceleration is affine in the base's,
``a_o = a_o⁰ + T_o a_0`` with ``T_o = [[1, 0], [−d̃_o, 1]]`` (``d_o`` the payload COM from
``O``). The base row of Eq. 12 with Eq. 16–18 (``J_bᵀ f_e = T_oᵀ f_o``) gives six equations
in ``a_0`` alone:

    (I^c_0 + T_oᵀ M_o T_o) a_0 = f_b − r_tree − T_oᵀ (M_o a_o⁰ + b_o),

``I^c_0`` the tree's composite inertia (in ``C`` composites simply add) and ``r_tree`` its
base residual at ``a_0 = 0``. Then the payload wrench ``f_o`` is shared among the grasps
(:mod:`coopdyn.algorithms.distribution`) and the torques follow from Eq. 15 by
superposition over the one inward sweep: ``τ = τ⁰ + Sᵀ I^c a_0 + Jᵀ f_e``.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.cframe import (
    base_motion_to_c, c_to_base, dot6, ee_accelerations_c_into, ee_twists_c_into,
    ee_wrench_to_c_into, tree_state,
)
from coopdyn.algorithms.constrained import STATUS_NONFINITE, payload_terms
from coopdyn.algorithms.dense import cholesky_solve
from coopdyn.algorithms.distribution import distribute
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.algorithms.rnea import accelerations_into, rnea_sweep, shifted_base_acceleration
from coopdyn.spatial.inertia import rigid_inertia_apply_into, rigid_inertia_matrix_into
from coopdyn.spatial.linalg3 import all_finite, zero_fill


@jit
def payload_acceleration(ee_acc0, ee_V0, ee_p0, p_o):
    """Payload ``[ω̇; a_com]`` (6,) carried rigidly by arm 0's EE (classical acceleration of the COM)."""
    w = ee_V0[:3]
    wd = ee_acc0[:3]
    d0, d1, d2 = p_o[0] - ee_p0[0], p_o[1] - ee_p0[1], p_o[2] - ee_p0[2]
    x0, x1, x2 = w[1] * d2 - w[2] * d1, w[2] * d0 - w[0] * d2, w[0] * d1 - w[1] * d0   # ω × d
    a = ee_acc0.copy()
    a[3] += wd[1] * d2 - wd[2] * d1 + w[1] * x2 - w[2] * x1
    a[4] += wd[2] * d0 - wd[0] * d2 + w[2] * x0 - w[0] * x2
    a[5] += wd[0] * d1 - wd[1] * d0 + w[0] * x1 - w[1] * x0
    return a


@jit
def payload_wrench(system, I_o, a_o, b_o):
    """``f_o = M_o a_o + b_o`` (6,), Eq. 17, world frame at the COM."""
    f = np.empty(6)
    for k in range(3):
        f[k] = b_o[k] + I_o[k, 0] * a_o[0] + I_o[k, 1] * a_o[1] + I_o[k, 2] * a_o[2]
        f[3 + k] = b_o[3 + k] + system[0].payload_mass * a_o[3 + k]
    return f


@jit
def payload_inertia_about_add(system, I_o, d, mc, hc, Ic):
    """Add the payload's inertia about ``O`` (COM at ``d``, world axes) to ``(mc, hc, Ic)``.

    ``(m, m d, I_o + m (|d|² 1 − d dᵀ))``: the ``T_oᵀ M_o T_o`` of the base equation.
    """
    m = system[0].payload_mass
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    mc[0] += m
    for k in range(3):
        hc[k] += m * d[k]
        for l in range(3):
            Ic[k, l] += I_o[k, l] + m * ((dd if k == l else 0.0) - d[k] * d[l])


@jit
def composite_inertias(bodies, mass, h, Ib):
    """Composite inertias in ``C`` (n+1 entries, the last the whole tree with the base): sums."""
    n = bodies.shape[0]
    mc = mass.copy()
    hc = h.copy()
    Ic = Ib.copy()
    for i in range(n - 1, -1, -1):
        p = bodies[i].parent
        t = n if p < 0 else p
        mc[t] += mc[i]
        for k in range(3):
            hc[t, k] += hc[i, k]
            for l in range(3):
                Ic[t, k, l] += Ic[i, k, l]
    return mc, hc, Ic


@jit
def ee_wrench_terms(bodies, arms, S, ee_p, pb, f_e, tau, f0):
    """``[f_0; τ] += Jᵀ f_e``: each EE wrench (about ``O``) summed down its arm to the base."""
    g = np.empty(6)
    for j in range(arms.shape[0]):
        for k in range(6):
            g[k] = 0.0
        ee_wrench_to_c_into(ee_p, pb, f_e, j, 1.0, g)
        i = arms[j].last
        while i >= 0:
            tau[i] += dot6(S[i], g)
            i = bodies[i].parent
        for k in range(6):
            f0[k] += g[k]


@jit_inline
def rigid_acceleration_add(a0, d0, d1, d2, out):
    """``out += T(d) a0``: the classical acceleration ``[ω̇; a]`` (6,) at the point ``O + d`` of a
    rigid motion whose spatial acceleration at ``O`` is ``a0`` (velocity terms unchanged)."""
    for k in range(3):
        out[k] += a0[k]
    out[3] += a0[3] + a0[1] * d2 - a0[2] * d1
    out[4] += a0[4] + a0[2] * d0 - a0[0] * d2
    out[5] += a0[5] + a0[0] * d1 - a0[1] * d0


@jit_inline
def closed_chain_inverse(bodies, arms, system, q, qd, Rb, pb, Vb, qdd, base_acc, solve_base,
                         base_wrench, f_int):
    """Inverse dynamics of the closed chain.

    base_acc (6,) the base-twist derivative, used when ``solve_base`` is False (free-flying;
    zeros for a fixed base). solve_base True: the base acceleration is solved for the given
    ``base_wrench`` (6,) (zero: free-floating). f_int (m, 6) requested internal wrenches or
    (0, 6). Returns ``(tau (n,), base_wrench (6,), base_acc (6,), payload_acc (6,),
    ee_f (m, 6), residual (m, 6))``; residual is the acceleration-level closure error of
    each arm (zero for closure-consistent ``q̈``), world ``[ω̇; a]``.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    solve = solve_base and not s.fixed_base
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    ab = np.zeros(6) if (s.fixed_base or solve) else base_acc.copy()
    a0 = shifted_base_acceleration(system, Rb, ab)
    a = np.empty((n, 6))
    accelerations_into(bodies, S, v, a0, qd, qdd, a)
    tau = np.empty(n)
    f = np.empty((n, 6))
    f0 = rnea_sweep(bodies, arms, system, S, mass, h, Ib, v, v0, a, a0, ee_p, pb,
                    np.zeros((0, 6)), tau, f)
    a_o = np.zeros(6)
    f_e = np.zeros((m, 6))
    residual = np.zeros((m, 6))
    d = np.zeros(3)
    if s.has_payload:
        ee_V = np.empty((m, 6))
        ee_twists_c_into(arms, ee_p, pb, v, ee_V)
        R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
        ee_acc = np.empty((m, 6))
        ee_accelerations_c_into(arms, ee_p, pb, v, a, s.gravity, ee_acc)
        a_o = payload_acceleration(ee_acc[0], ee_V[0], ee_p[0], p_o)
        for k in range(3):
            d[k] = p_o[k] - pb[k]
    if solve:
        mc, hc, Ic = composite_inertias(bodies, mass, h, Ib)
        rhs = base_motion_to_c(Rb, base_wrench)
        for k in range(6):
            rhs[k] -= f0[k]
        m_all = mc[n:n + 1].copy()                          # tree (+ payload) about O
        h_all = hc[n].copy()
        I_all = Ic[n].copy()
        if s.has_payload:          # the payload rides on the base: its inertia and wrench at O
            payload_inertia_about_add(system, I_o, d, m_all, h_all, I_all)
            fo = payload_wrench(system, I_o, a_o, b_o)
            rhs[0] -= fo[0] + d[1] * fo[5] - d[2] * fo[4]
            rhs[1] -= fo[1] + d[2] * fo[3] - d[0] * fo[5]
            rhs[2] -= fo[2] + d[0] * fo[4] - d[1] * fo[3]
            for k in range(3):
                rhs[3 + k] -= fo[3 + k]
        A = np.empty((6, 6))
        rigid_inertia_matrix_into(m_all[0], h_all, I_all, A)
        da0, ok = cholesky_solve(A, rhs)
        if s.has_payload:
            rigid_acceleration_add(da0, d[0], d[1], d[2], a_o)           # a_o += T_o a_0
            for j in range(m):     # and every EE: in C the base acceleration reaches all links as is
                rigid_acceleration_add(da0, ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1],
                                       ee_p[j, 2] - pb[2], ee_acc[j])
        F = np.empty(6)
        for i in range(n):                                   # τ += Sᵀ I^c_i a_0
            rigid_inertia_apply_into(mc[i], hc[i], Ic[i], da0, F)
            tau[i] += dot6(S[i], F)
        rigid_inertia_apply_into(mc[n], hc[n], Ic[n], da0, F)
        for k in range(6):
            f0[k] += F[k]
        ab = c_to_base(Rb, da0)
    if s.has_payload:
        f_e = distribute(offsets, s.grasp_length_sq, payload_wrench(system, I_o, a_o, b_o), f_int)
        ee_wrench_terms(bodies, arms, S, ee_p, pb, f_e, tau, f0)
        grasp_residual_into(offsets, a_o, v_o, ee_acc, residual)
    return tau, c_to_base(Rb, f0), ab, a_o, f_e, residual


@jit
def grasp_residual_into(offsets, a_o, v_o, ee_acc, out):
    """``a_e − W a_o − Ẇ v_o`` (m, 6): per grasp ``a_e − [ω̇; a_com + ω̇ × r + ω × (ω × r)]``."""
    w = v_o[:3]
    wd = a_o[:3]
    for j in range(offsets.shape[0]):
        r = offsets[j]
        wr0, wr1, wr2 = w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]
        for k in range(3):
            out[j, k] = ee_acc[j, k] - wd[k]
        out[j, 3] = ee_acc[j, 3] - (a_o[3] + wd[1] * r[2] - wd[2] * r[1] + w[1] * wr2 - w[2] * wr1)
        out[j, 4] = ee_acc[j, 4] - (a_o[4] + wd[2] * r[0] - wd[0] * r[2] + w[2] * wr0 - w[0] * wr2)
        out[j, 5] = ee_acc[j, 5] - (a_o[5] + wd[0] * r[1] - wd[1] * r[0] + w[0] * wr1 - w[1] * wr0)


@jit
def inverse_layout(n, m):
    """Size of the packed output: ``[tau n, ee_f 6m, base_acc 6, base_wrench 6, payload_acc 6,
    residual 6m, status]``."""
    return n + 12 * m + 19


@jit
def inverse_state_into(bodies, arms, system, x, qdd, base_acc, solve_base, base_wrench, f_int,
                       out):
    """:func:`closed_chain_inverse` of the state vector ``x`` (13 + 2n,), packed into ``out``.

    The last entry is the status: 0, or ``STATUS_NONFINITE`` (3) for NaN or infinite inputs.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    if not (all_finite(x) and all_finite(qdd) and all_finite(base_acc) and all_finite(base_wrench)
            and all_finite(f_int.reshape(-1))):
        zero_fill(out)
        out[-1] = STATUS_NONFINITE
        return
    tau, fb, ab, a_o, f_e, res = closed_chain_inverse(
        bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n], base_rotation(x[3:7]), x[0:3],
        x[7:13], qdd, base_acc, solve_base, base_wrench, f_int)
    o = 0
    for i in range(n):
        out[o + i] = tau[i]
    o += n
    for j in range(m):
        for k in range(6):
            out[o + 6 * j + k] = f_e[j, k]
            out[o + 6 * m + 18 + 6 * j + k] = res[j, k]
    o += 6 * m
    for k in range(6):
        out[o + k] = ab[k]
        out[o + 6 + k] = fb[k]
        out[o + 12 + k] = a_o[k]
    out[-1] = 0.0
