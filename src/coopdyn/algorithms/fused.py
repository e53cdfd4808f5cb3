"""The closed-chain forward-dynamics step with the payload fused to arm 0 (Eq. 19–22): the fast path.

The payload's pose follows arm 0 (:func:`~coopdyn.algorithms.payload.payload_pose`), so grasp 0
holds by construction: the payload is a rigid part of arm 0's last body, and only the grasps
of arms ``1 … m−1`` remain, each a constraint between EE ``j`` and the payload point ``g_j``
it holds. This is the superposition of :mod:`coopdyn.algorithms.constrained` with ``6(m−1)``
multipliers ``λ_j`` instead of ``6m``, and no payload block in the left-hand matrix:

1. open chain: the ABA of the tree whose arm 0 carries the payload (its inertia about ``O``
   added to the last body's);
2. ``K λ = a_j − a_0(g_j)``: the open-chain classical accelerations of EE ``j`` and of arm 0's
   tip at ``g_j`` (world), with
   ``K_jk = δ_jk Λ_j⁻¹ + T_jᵀ Λ_0⁻¹ T_k + B_jᵀ IA_0⁻¹ B_k``, ``Λ_j⁻¹`` the EE mobilities and ``F_0ʲ``
   the base propagators of :func:`~coopdyn.algorithms.constrained.arm_mobility_into`,
   ``T_j`` the shift of a wrench at ``g_j`` to EE 0 (``n + ρ_j × f``, ``ρ_j = r_j − r_0``) and
   ``B_j = F_0ʲ − T_jᵀ F_0⁰``;
3. correction: EE ``j`` feels ``−λ_j``, arm 0 ``+T_j λ_j`` (the payload's side of the grasp);
   the payload's acceleration follows from arm 0's tip, and ``f_e,0`` from the payload's
   Newton–Euler equation ``M_o a_o + b_o = Wᵀ f_e`` (Eq. 17–18).

It equals the per-grasp step at every state, on the closure or off it (the constraints are
the same rows, on the same points), to rounding times the conditioning of the grasps. The
per-grasp step stays the general path: it takes over-constrained grasps (``K`` singular:
least-norm wrenches over all ``6m``), near-singular ones (:data:`HANDOVER_TOLERANCE`) and
Baumgarte terms, which are defined per grasp.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.aba import open_chain, true_base_acceleration_into
from coopdyn.algorithms.cframe import ee_accelerations_c_into, ee_twists_c_into, rotate_inertia_into
from coopdyn.algorithms.constrained import (
    STATUS_OK, arm_mobility_into, base_coupling_into, constraint_correction,
)
from coopdyn.algorithms.dense import back_substitute, cholesky_factor_into, forward_substitute
from coopdyn.algorithms.payload import payload_acceleration_into, payload_terms, payload_wrench_into


HANDOVER_TOLERANCE = 1e-8
"""A pivot of ``K``'s Cholesky factor below this fraction of its largest diagonal entry hands
the step over to the per-grasp one, which then decides, with its own test, whether the grasps
over-constrain the arms: near a singularity the two matrices' pivots differ by orders of
magnitude, and the fast path must not call regular what the general one calls redundant."""


@jit_inline
def fuse_payload_into(arms, system, I_o, p_o, pb, mass, h, Ib):
    """Add the payload (mass, COM ``p_o``, world inertia ``I_o`` about the COM) to arm 0's last
    body, about ``O`` in world axes: ``h += m c``, ``Ī += I_o + m (|c|² 1 − c cᵀ)``, ``c = p_o − p_b``."""
    t = arms[0].last
    mo = system[0].payload_mass
    c0, c1, c2 = p_o[0] - pb[0], p_o[1] - pb[1], p_o[2] - pb[2]
    mass[t] += mo
    h[t, 0] += mo * c0
    h[t, 1] += mo * c1
    h[t, 2] += mo * c2
    cc = c0 * c0 + c1 * c1 + c2 * c2
    Ib[t, 0, 0] += I_o[0, 0] + mo * (cc - c0 * c0)
    Ib[t, 1, 1] += I_o[1, 1] + mo * (cc - c1 * c1)
    Ib[t, 2, 2] += I_o[2, 2] + mo * (cc - c2 * c2)
    Ib[t, 0, 1] += I_o[0, 1] - mo * c0 * c1
    Ib[t, 0, 2] += I_o[0, 2] - mo * c0 * c2
    Ib[t, 1, 2] += I_o[1, 2] - mo * c1 * c2
    Ib[t, 1, 0] = Ib[t, 0, 1]
    Ib[t, 2, 0] = Ib[t, 0, 2]
    Ib[t, 2, 1] = Ib[t, 1, 2]


@jit_inline
def unfuse_payload_into(bodies, arms, pb, Rw, pw, mass, h, Ib):
    """Undo :func:`fuse_payload_into`: arm 0's last body's own inertia, exactly as
    :func:`~coopdyn.algorithms.cframe.c_frame_into` computed it."""
    t = arms[0].last
    b = bodies[t]
    mass[t] = b.mass
    rotate_inertia_into(b.mass, b.h, b.Ibar, Rw[t], pw[t, 0] - pb[0], pw[t, 1] - pb[1],
                        pw[t, 2] - pb[2], h[t], Ib[t])


@jit_inline
def shift_rows_into(M, rho, out):
    """``out = Tᵀ M`` (6, 6) for the shift ``T`` of a wrench at a point to one ``ρ`` (3,) from
    it, ``[n; f] → [n + ρ × f; f]``: force row ``c`` gains ``Σ_a (ρ × e_c)_a M_a``."""
    r0, r1, r2 = rho[0], rho[1], rho[2]
    for k in range(6):
        m0, m1, m2 = M[0, k], M[1, k], M[2, k]
        out[0, k], out[1, k], out[2, k] = m0, m1, m2
        out[3, k] = M[3, k] + r2 * m1 - r1 * m2
        out[4, k] = M[4, k] + r0 * m2 - r2 * m0
        out[5, k] = M[5, k] + r1 * m0 - r0 * m1


@jit_inline
def shift_columns_into(M, rho, out):
    """``out = M T`` (6, 6): :func:`shift_rows_into` on the columns."""
    r0, r1, r2 = rho[0], rho[1], rho[2]
    for k in range(6):
        m0, m1, m2 = M[k, 0], M[k, 1], M[k, 2]
        out[k, 0], out[k, 1], out[k, 2] = m0, m1, m2
        out[k, 3] = M[k, 3] + r2 * m1 - r1 * m2
        out[k, 4] = M[k, 4] + r0 * m2 - r2 * m0
        out[k, 5] = M[k, 5] + r1 * m0 - r0 * m1


@jit
def relative_mobility_into(A, F0, rho, L0, floating, K):
    """``K`` (6(m−1), 6(m−1)) of step 2 from the EE mobilities ``A`` (m, 6, 6), the base
    propagators ``F0`` (m, 6, 6) and the grasp shifts ``rho`` (m, 3) (row 0 unused)."""
    m = A.shape[0]
    P = np.empty((m - 1, 6, 6))          # T_jᵀ Λ_0⁻¹, then B_j
    Q = np.empty((6, 6))
    for j in range(1, m):
        shift_rows_into(A[0], rho[j], P[j - 1])
    for j in range(1, m):
        for k in range(j, m):            # T_jᵀ Λ_0⁻¹ T_k (+ Λ_j⁻¹ on the diagonal)
            shift_columns_into(P[j - 1], rho[k], Q)
            oj, ok = 6 * (j - 1), 6 * (k - 1)
            for a in range(6):
                for c in range(6):
                    t = Q[a, c] + A[j, a, c] if j == k else Q[a, c]
                    K[oj + a, ok + c] = t
                    K[ok + c, oj + a] = t
    if floating:
        for j in range(1, m):
            shift_rows_into(F0[0], rho[j], Q)
            for a in range(6):
                for c in range(6):
                    P[j - 1, a, c] = F0[j, a, c] - Q[a, c]
        base_coupling_into(L0, P, K)


@jit
def relative_rhs_into(acc, omega, rho, out):
    """Open-chain ``a_j − a_0(g_j)`` (6(m−1),): EE ``j``'s classical acceleration ``acc[j]`` less
    arm 0's tip at ``g_j``: ``[α_0; a_e0 + α_0 × ρ_j + ω × (ω × ρ_j)]`` (world, ``omega`` its ω)."""
    w0, w1, w2 = omega[0], omega[1], omega[2]
    e0, e1, e2 = acc[0, 0], acc[0, 1], acc[0, 2]
    for j in range(1, acc.shape[0]):
        r0, r1, r2 = rho[j, 0], rho[j, 1], rho[j, 2]
        u0, u1, u2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0     # ω × ρ
        o = 6 * (j - 1)
        out[o], out[o + 1], out[o + 2] = acc[j, 0] - e0, acc[j, 1] - e1, acc[j, 2] - e2
        out[o + 3] = acc[j, 3] - (acc[0, 3] + e1 * r2 - e2 * r1 + w1 * u2 - w2 * u1)
        out[o + 4] = acc[j, 4] - (acc[0, 4] + e2 * r0 - e0 * r2 + w2 * u0 - w0 * u2)
        out[o + 5] = acc[j, 5] - (acc[0, 5] + e0 * r1 - e1 * r0 + w0 * u1 - w1 * u0)


@jit
def payload_motion_into(system, acc0, da_tip, pb, ee_V0, ee_p0, p_o, I_o, b_o, out):
    """Payload acceleration ``[α; a_com]`` (world) into ``out`` (6,), carried by arm 0's EE: its
    open-chain classical acceleration ``acc0`` (6,) plus the correction ``da_tip`` (6,) of its
    tip in ``C`` (origin ``pb``). Returns ``M_o a_o + b_o`` (6,), world, about the COM (Eq. 17)."""
    d0, d1, d2 = ee_p0[0] - pb[0], ee_p0[1] - pb[1], ee_p0[2] - pb[2]
    e = np.empty(6)
    for k in range(6):
        e[k] = acc0[k] + da_tip[k]
    e[3] += da_tip[1] * d2 - da_tip[2] * d1
    e[4] += da_tip[2] * d0 - da_tip[0] * d2
    e[5] += da_tip[0] * d1 - da_tip[1] * d0
    payload_acceleration_into(e, ee_V0, ee_p0, p_o, out)
    total = np.empty(6)
    payload_wrench_into(system, I_o, out, b_o, total)
    return total


@jit_inline
def subtract_shifted_wrench(f_e, j, r, own):
    """``f_e[0] −= [own n_j + r × f_j; own f_j]``: wrench ``j`` (``own`` 1) moved by ``r`` (3,),
    or (``own`` 0) only the moment of ``f_e[j]``'s force about a point ``r`` away."""
    x0, x1, x2 = f_e[j, 3], f_e[j, 4], f_e[j, 5]
    f_e[0, 0] -= own * f_e[j, 0] + r[1] * x2 - r[2] * x1
    f_e[0, 1] -= own * f_e[j, 1] + r[2] * x0 - r[0] * x2
    f_e[0, 2] -= own * f_e[j, 2] + r[0] * x1 - r[1] * x0
    f_e[0, 3] -= own * x0
    f_e[0, 4] -= own * x1
    f_e[0, 5] -= own * x2


@jit
def first_grasp_wrench_into(offsets, total, f_e):
    """``f_e[0]`` from the payload's balance about its COM, ``Σ_j [n_j + r_j × f_j; f_j] =``
    ``total`` (6,), given ``f_e[1:]`` (about each EE origin) and the offsets ``r_j`` (m, 3)."""
    for k in range(6):
        f_e[0, k] = total[k]
    for j in range(1, f_e.shape[0]):
        subtract_shifted_wrench(f_e, j, offsets[j], 1.0)
    subtract_shifted_wrench(f_e, 0, offsets[0], 0.0)         # only the moment r_0 × f_0


@jit_inline
def fused_into(bodies, arms, system, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v, Rb, pb, qd, tau,
               base_wrench, out):
    """Forward dynamics of the closed chain with the payload fused to arm 0, packed into ``out``
    (:func:`~coopdyn.algorithms.constrained.forward_layout`), from the tree's state
    (:func:`~coopdyn.algorithms.cframe.tree_state`). Returns True with arm 0's last body
    carrying the payload in ``mass``, ``h`` and ``Ib``; or False, with them as they were and
    ``out`` undefined, when ``K`` is singular (over-constrained grasps) or the tree's inertia
    is: the caller then takes the per-grasp step."""
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    ee_V = np.empty((m, 6))
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    fuse_payload_into(arms, system, I_o, p_o, pb, mass, h, Ib)
    acc = np.empty((m, 6))
    # 1. open chain, arm 0 carrying the payload (acc[:0]: no EE wrenches)
    ok, a0, a, c, U, D, u, L0 = open_chain(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau,
                                           base_wrench, Rb, pb, ee_p, acc[:0], out[6:6 + n])
    if not ok:
        unfuse_payload_into(bodies, arms, pb, Rw, pw, mass, h, Ib)
        return False
    ee_accelerations_c_into(arms, ee_p, pb, v, a, s.gravity, acc)
    f_e = out[12 + n:12 + n + 6 * m].reshape(m, 6)
    for k in range(6):
        f_e[0, k] = 0.0
    rho = np.empty((m, 3))
    for j in range(m):
        for k in range(3):
            rho[j, k] = offsets[j, k] - offsets[0, k]
    # 2. the multipliers of the grasps 1 … m−1
    w = c                                        # c is free after the open chain: w_i rows
    if m > 1:
        A = np.empty((m, 6, 6))
        F0 = np.empty((m, 6, 6))
        arm_mobility_into(bodies, arms, pb, ee_p, S, U, D, A, F0, w)
        k6 = 6 * (m - 1)
        K = np.empty((k6, k6))
        rhs = np.empty(k6)
        relative_mobility_into(A, F0, rho, L0, not s.fixed_base, K)
        relative_rhs_into(acc, v_o, rho, rhs)
        ell = np.sqrt(s.grasp_length_sq)
        for i in range(k6):                      # λ = diag(ℓ 1, 1, …) g: g in N
            si = ell if i % 6 < 3 else 1.0
            rhs[i] *= si
            for kb in range(m - 1):
                for q in range(6):
                    K[i, 6 * kb + q] *= si * (ell if q < 3 else 1.0)
        g = rhs                                  # solved in place, K's lower triangle its factor
        if not cholesky_factor_into(K, K, HANDOVER_TOLERANCE):
            unfuse_payload_into(bodies, arms, pb, Rw, pw, mass, h, Ib)
            return False
        forward_substitute(K, g)
        back_substitute(K, g)
        for j in range(1, m):                    # f_e,j = λ_j; arm 0 feels Σ T_j λ_j
            for k in range(6):
                f_e[j, k] = (ell if k < 3 else 1.0) * g[6 * (j - 1) + k]
            subtract_shifted_wrench(f_e, j, rho[j], 1.0)
        # 3. the correction (u and a are free now: its Δq̈ and scratch)
        dqdd = u
        da0 = constraint_correction(bodies, arms, system, S, U, D, L0, F0, w, f_e, dqdd, a)
        for i in range(n):
            out[6 + i] += dqdd[i]
        for k in range(6):
            a0[k] += da0[k]
    else:
        for k in range(6):
            a[arms[0].last, k] = 0.0
    total = payload_motion_into(system, acc[0], a[arms[0].last], pb, ee_V[0], ee_p[0], p_o, I_o,
                                b_o, out[6 + n:12 + n])
    first_grasp_wrench_into(offsets, total, f_e)
    true_base_acceleration_into(system, Rb, a0, out[:6])
    out[-1] = STATUS_OK
    return True
