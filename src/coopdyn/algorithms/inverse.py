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
    base_input_finite, base_motion_to_c, c_to_base_into, dot6, ee_accelerations_c_into,
    ee_twists_c_into, ee_wrench_to_c_into, tree_state,
)
from coopdyn.algorithms.constrained import STATUS_NONFINITE
from coopdyn.algorithms.dense import back_substitute, cholesky_factor_into, forward_substitute
from coopdyn.algorithms.distribution import distribute_into
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.algorithms.payload import payload_acceleration_into, payload_terms, payload_wrench_into
from coopdyn.algorithms.rnea import accelerations_into, rnea_sweep, shifted_base_acceleration
from coopdyn.spatial.inertia import rigid_inertia_apply_into, rigid_inertia_matrix_into
from coopdyn.spatial.linalg3 import all_finite, zero_fill


@jit
def payload_wrench(system, I_o, a_o, b_o):
    """:func:`payload_wrench_into` into a new (6,) array."""
    f = np.empty(6)
    payload_wrench_into(system, I_o, a_o, b_o, f)
    return f


@jit
def payload_inertia_about_add(system, I_o, d0, d1, d2, A):
    """Add the payload's spatial inertia about ``O`` (COM at ``d``, world axes) to ``A`` (6, 6).

    ``(m, m d, I_o + m (|d|² 1 − d dᵀ))`` in the layout of ``rigid_inertia_matrix_into``:
    the ``T_oᵀ M_o T_o`` of the base equation.
    """
    m = system[0].payload_mass
    dd = d0 * d0 + d1 * d1 + d2 * d2
    d = (d0, d1, d2)
    for k in range(3):
        A[3 + k, 3 + k] += m
        for l in range(3):
            A[k, l] += I_o[k, l] + m * ((dd if k == l else 0.0) - d[k] * d[l])
        a, b = (k + 1) % 3, (k + 2) % 3      # h̃ (upper right) and h̃ᵀ (lower left), h = m d
        A[k, 3 + a] -= m * d[b]
        A[3 + a, k] -= m * d[b]
        A[k, 3 + b] += m * d[a]
        A[3 + b, k] += m * d[a]


@jit
def accumulate_composites(bodies, mass, h, Ib):
    """Turn the inertias in ``C`` (n+1 entries, the last the base) into composites, in place:
    each body's subtree summed into it (in ``C`` composites simply add); entry ``n`` becomes the
    whole tree with the base."""
    n = bodies.shape[0]
    for i in range(n - 1, -1, -1):
        p = bodies[i].parent
        t = n if p < 0 else p
        mass[t] += mass[i]
        for k in range(3):
            h[t, k] += h[i, k]
            for l in range(3):
                Ib[t, k, l] += Ib[i, k, l]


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
def closed_chain_inverse_into(bodies, arms, system, q, qd, Rb, pb, Vb, qdd, base_acc, solve_base,
                              base_wrench, f_int, out):
    """Inverse dynamics of the closed chain, packed into ``out`` (:func:`inverse_layout`; status 0).

    base_acc (6,) the base-twist derivative, used when ``solve_base`` is False (free-flying;
    zeros for a fixed base). solve_base True: the base acceleration is solved for the given
    ``base_wrench`` (6,) (zero: free-floating). f_int (m, 6) requested internal wrenches or
    (0, 6). The residual is the acceleration-level closure error of each arm (zero for
    closure-consistent ``q̈``), world ``[ω̇; a]``.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    solve = solve_base and not s.fixed_base
    zero_fill(out)
    o = n + 6 * m
    tau, f_e = out[:n], out[n:o].reshape(m, 6)
    ab, fb, a_o = out[o:o + 6], out[o + 6:o + 12], out[o + 12:o + 18]
    residual = out[o + 18:o + 18 + 6 * m].reshape(m, 6)
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    if not (s.fixed_base or solve):
        for k in range(6):
            ab[k] = base_acc[k]
    a0 = shifted_base_acceleration(system, Rb, ab)
    a = np.empty((n, 6))
    accelerations_into(bodies, S, v, a0, qd, qdd, a)
    f = np.empty((n, 6))
    f0 = rnea_sweep(bodies, arms, system, S, mass, h, Ib, v, v0, a, a0, ee_p, pb, f[:0], tau, f)
    d0 = d1 = d2 = 0.0                                  # the payload COM from O
    if s.has_payload:
        ee_V = np.empty((m, 6))
        ee_twists_c_into(arms, ee_p, pb, v, ee_V)
        R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
        ee_acc = np.empty((m, 6))
        ee_accelerations_c_into(arms, ee_p, pb, v, a, s.gravity, ee_acc)
        payload_acceleration_into(ee_acc[0], ee_V[0], ee_p[0], p_o, a_o)
        d0, d1, d2 = p_o[0] - pb[0], p_o[1] - pb[1], p_o[2] - pb[2]
        fo = np.empty(6)
    if solve:
        accumulate_composites(bodies, mass, h, Ib)         # the body inertias are not needed again
        rhs = base_motion_to_c(Rb, base_wrench)
        for k in range(6):
            rhs[k] -= f0[k]
        A = np.empty((6, 6))
        rigid_inertia_matrix_into(mass[n], h[n], Ib[n], A)  # the tree (+ payload) about O
        if s.has_payload:          # the payload rides on the base: its inertia and wrench at O
            payload_inertia_about_add(system, I_o, d0, d1, d2, A)
            payload_wrench_into(system, I_o, a_o, b_o, fo)
            rhs[0] -= fo[0] + d1 * fo[5] - d2 * fo[4]
            rhs[1] -= fo[1] + d2 * fo[3] - d0 * fo[5]
            rhs[2] -= fo[2] + d0 * fo[4] - d1 * fo[3]
            for k in range(3):
                rhs[3 + k] -= fo[3 + k]
        cholesky_factor_into(A, A)                         # SPD: the base's own mass is in it
        forward_substitute(A, rhs)
        back_substitute(A, rhs)
        da0 = rhs
        if s.has_payload:
            rigid_acceleration_add(da0, d0, d1, d2, a_o)                  # a_o += T_o a_0
            for j in range(m):     # and every EE: in C the base acceleration reaches all links as is
                rigid_acceleration_add(da0, ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1],
                                       ee_p[j, 2] - pb[2], ee_acc[j])
        F = np.empty(6)
        for i in range(n):                                   # τ += Sᵀ I^c_i a_0
            rigid_inertia_apply_into(mass[i], h[i], Ib[i], da0, F)
            tau[i] += dot6(S[i], F)
        rigid_inertia_apply_into(mass[n], h[n], Ib[n], da0, F)
        for k in range(6):
            f0[k] += F[k]
        c_to_base_into(Rb, da0, ab)
    if s.has_payload:
        payload_wrench_into(system, I_o, a_o, b_o, fo)
        distribute_into(offsets, s.grasp_length_sq, fo, f_int, f_e)
        ee_wrench_terms(bodies, arms, S, ee_p, pb, f_e, tau, f0)
        grasp_residual_into(offsets, a_o, v_o, ee_acc, residual)
    c_to_base_into(Rb, f0, fb)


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
    """:func:`closed_chain_inverse_into` of the state vector ``x`` (13 + 2n,), packed into ``out``.

    The last entry is the status: 0, or ``STATUS_NONFINITE`` (3) for NaN or infinite inputs.
    """
    n = bodies.shape[0]
    if not (all_finite(x) and all_finite(qdd) and base_input_finite(system, base_acc)
            and base_input_finite(system, base_wrench)
            and all_finite(f_int.reshape(-1))):
        zero_fill(out)
        out[-1] = STATUS_NONFINITE
        return
    closed_chain_inverse_into(bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n],
                              base_rotation(x[3:7]), x[0:3], x[7:13], qdd, base_acc, solve_base,
                              base_wrench, f_int, out)
