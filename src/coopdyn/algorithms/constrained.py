"""The closed-chain forward-dynamics step per grasp, in the paper's superposition (Eq. 19–22), O(n).

The general path (:mod:`coopdyn.algorithms.forward` chooses): every grasp's wrench is an
unknown, the payload a free body. :mod:`coopdyn.algorithms.fused` is the fast path for the
regular case; its propagators and correction are this module's.

1. open chain (Eq. 22 with ``f_e = 0``): the ABA gives ``ν̇_open`` and the open-chain EE
   accelerations ``a_open = J ν̇_open + J̇ν``;
2. end-effector wrenches from the payload's dynamics (Eq. 18, 20–21, slip 6):
   ``(Λ⁻¹ + W M_o⁻¹ Wᵀ) f_e = a_open + W M_o⁻¹ b_o − Ẇ v_o``, with the mobility
   ``Λ⁻¹ = J H⁻¹ Jᵀ`` computed in O(n) from the articulated inertias by force propagators
   (below) — no ``H`` and no inverse is formed;
3. constrained correction (Eq. 22, slip 5): ``ν̇ = ν̇_open − H⁻¹ Jᵀ f_e``: the wrenches
   ``−f_e`` on the end-effectors reach the joints and the base through the propagators of
   step 2, so one outward sweep gives it; and ``M_o a_o + b_o = Wᵀ f_e``.

Mobility. A unit wrench on EE ``j`` reaches body ``i`` of its arm as ``F_i`` (6×6), with
``F_p = (1 − U_i D_i⁻¹ S_iᵀ) F_i`` toward the base (all in the base-centred coordinates of
:mod:`coopdyn.algorithms.cframe`, where ``X = 1``). Each joint contributes ``w_i w_iᵀ / D_i``
with ``w_i = S_iᵀ F_i``, and the base couples the arms:
``Λ⁻¹_jk = Σ_{i∈j} δ_jk w_i w_iᵀ / D_i + F_0ʲᵀ IA_0⁻¹ F_0ᵏ`` (the inverse operational-space
inertia in the articulated-body factorization of ``H``, Featherstone RBDA §7).

When the grasps over-constrain the arms, the left-hand matrix is singular: ``f_e`` is then
the least ``Q``-norm solution (:mod:`coopdyn.algorithms.distribution`'s metric) and the
motion is still unique. An optional ``rhs_extra`` (6m,) is added to the right-hand side: the
Baumgarte terms of :mod:`coopdyn.algorithms.baumgarte`, computed only when asked for.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.aba import open_chain, true_base_acceleration_into
from coopdyn.algorithms.cframe import dot6, ee_accelerations_c_into, ee_twists_c_into
from coopdyn.algorithms.dense import back_substitute, forward_substitute, inverse3, spd_solve
from coopdyn.algorithms.distribution import resultant
from coopdyn.algorithms.payload import payload_terms
from coopdyn.spatial.linalg3 import zero_fill

STATUS_OK = 0
STATUS_SINGULAR_MASS = 1
STATUS_REDUNDANT = 2  # over-constrained grasps: least-norm constraint wrenches
STATUS_NONFINITE = 3  # NaN or infinite inputs



@jit
def arm_mobility_into(bodies, arms, pb, ee_p, S, U, D, A, F0, w):
    """Every arm's own block of ``Λ⁻¹`` into ``A[j]`` (m, 6, 6), its base propagators into ``F0``.

    Row ``c`` of ``F0[j]`` (6, 6) is the ``c``-th unit world wrench at EE ``j`` (moments, then
    forces, about the EE origin) about ``O``, as it reaches the current body of arm ``j``; on
    return, as it reaches the base. Row ``i`` of ``w`` (n, 6) is ``w_i = S_iᵀ F_i``: what each
    unit EE wrench does to joint ``i`` (rows of bodies on no arm's path are left untouched).
    Indexed, not sliced: views in these loops cost reference counting.
    """
    for j in range(arms.shape[0]):
        for a in range(6):
            for c in range(6):
                F0[j, a, c] = 1.0 if a == c else 0.0     # [e_c; 0] and [d × e_c; e_c]
                A[j, a, c] = 0.0
        d0, d1, d2 = ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1], ee_p[j, 2] - pb[2]
        F0[j, 3, 1], F0[j, 3, 2] = d2, -d1
        F0[j, 4, 0], F0[j, 4, 2] = -d2, d0
        F0[j, 5, 0], F0[j, 5, 1] = d1, -d0
        i = arms[j].last
        while i >= 0:
            inv = 1.0 / D[i]
            for c in range(6):
                t = 0.0
                for k in range(6):
                    t += F0[j, c, k] * S[i, k]
                w[i, c] = t
            for a in range(6):
                wa = w[i, a] * inv
                for c in range(a, 6):
                    A[j, a, c] += wa * w[i, c]
                for k in range(6):
                    F0[j, a, k] -= wa * U[i, k]
            i = bodies[i].parent
        for a in range(6):               # mirror the upper triangle
            for c in range(a + 1, 6):
                A[j, c, a] = A[j, a, c]


@jit
def base_coupling_into(L0, F0, K):
    """``K_jk += F_0ʲᵀ IA_0⁻¹ F_0ᵏ`` (F0 rows are the propagated unit wrenches; ``L0`` the base factor)."""
    m = F0.shape[0]
    G = np.empty((m, 6, 6))
    for j in range(m):                   # G_j = L0⁻¹ F_0ʲ, column by column (rows of F0[j])
        for c in range(6):
            for i in range(6):
                t = F0[j, c, i]
                for p in range(i):
                    t -= L0[i, p] * G[j, c, p]
                G[j, c, i] = t / L0[i, i]
    for j in range(m):
        for k in range(j, m):
            for a in range(6):
                for c in range(6):
                    t = 0.0
                    for i in range(6):
                        t += G[j, a, i] * G[k, c, i]
                    K[6 * j + a, 6 * k + c] += t
                    if k != j:
                        K[6 * k + c, 6 * j + a] += t


@jit
def payload_mobility_into(offsets, Iinv, mass, K):
    """Add ``W M_o⁻¹ Wᵀ`` to ``K``: block (j, k) ``[[I⁻¹, I⁻¹ r̃_k], [−r̃_j I⁻¹, 1/m − r̃_j I⁻¹ r̃_k]]``."""
    m = offsets.shape[0]
    A = np.empty((m, 3, 3))              # A_k = I⁻¹ r̃_k
    for k in range(m):
        r = offsets[k]
        for a in range(3):
            A[k, a, 0] = Iinv[a, 1] * r[2] - Iinv[a, 2] * r[1]
            A[k, a, 1] = Iinv[a, 2] * r[0] - Iinv[a, 0] * r[2]
            A[k, a, 2] = Iinv[a, 0] * r[1] - Iinv[a, 1] * r[0]
    for j in range(m):
        rj = offsets[j]
        for k in range(m):
            oj, ok = 6 * j, 6 * k
            for a in range(3):
                for b in range(3):
                    K[oj + a, ok + b] += Iinv[a, b]
                    K[oj + a, ok + 3 + b] += A[k, a, b]
                    K[ok + 3 + b, oj + a] += A[k, a, b]
            for b in range(3):           # −r̃_j A_k: column b is −r_j × A_k[:, b]
                x, y, z = A[k, 0, b], A[k, 1, b], A[k, 2, b]
                K[oj + 3, ok + 3 + b] -= rj[1] * z - rj[2] * y
                K[oj + 4, ok + 3 + b] -= rj[2] * x - rj[0] * z
                K[oj + 5, ok + 3 + b] -= rj[0] * y - rj[1] * x
                K[oj + 3 + b, ok + 3 + b] += 1.0 / mass


@jit
def payload_rhs_into(offsets, Iinv, mass, b_o, v_o, out):
    """``out += W M_o⁻¹ b_o − Ẇ v_o`` (6m,): per grasp ``[I⁻¹ b_n; b_f/m − r_j × I⁻¹ b_n − ω × (ω × r_j)]``."""
    n0 = Iinv[0, 0] * b_o[0] + Iinv[0, 1] * b_o[1] + Iinv[0, 2] * b_o[2]      # I⁻¹ b_n
    n1 = Iinv[1, 0] * b_o[0] + Iinv[1, 1] * b_o[1] + Iinv[1, 2] * b_o[2]
    n2 = Iinv[2, 0] * b_o[0] + Iinv[2, 1] * b_o[1] + Iinv[2, 2] * b_o[2]
    w = v_o[:3]
    for j in range(offsets.shape[0]):
        r = offsets[j]
        o = 6 * j
        wr0, wr1, wr2 = w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]
        out[o] += n0
        out[o + 1] += n1
        out[o + 2] += n2
        out[o + 3] += b_o[3] / mass - (r[1] * n2 - r[2] * n1) - (w[1] * wr2 - w[2] * wr1)
        out[o + 4] += b_o[4] / mass - (r[2] * n0 - r[0] * n2) - (w[2] * wr0 - w[0] * wr2)
        out[o + 5] += b_o[5] / mass - (r[0] * n1 - r[1] * n0) - (w[0] * wr1 - w[1] * wr0)


@jit
def grasp_velocity_terms_into(offsets, v_o, out):
    """``Ẇ v_o`` (6m,): ``[0; ω × (ω × r_j)]`` per grasp, world."""
    w = v_o[:3]
    for j in range(offsets.shape[0]):
        r = offsets[j]
        wr0, wr1, wr2 = w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]
        o = 6 * j
        out[o], out[o + 1], out[o + 2] = 0.0, 0.0, 0.0
        out[o + 3] = w[1] * wr2 - w[2] * wr1
        out[o + 4] = w[2] * wr0 - w[0] * wr2
        out[o + 5] = w[0] * wr1 - w[1] * wr0


@jit
def constraint_correction(bodies, arms, system, S, U, D, L0, F0, w, f_e, dqdd, da):
    """``Δν̇ = −H⁻¹ Jᵀ f_e`` (Eq. 22, slip 5): the payload's reaction ``−f_e`` on the EEs.

    It reaches joint ``i`` of arm ``j`` as the bias ``−w_i · f_e,j`` and the base as
    ``F_0ʲᵀ f_e,j``, by the propagators :func:`arm_mobility_into` left in ``w`` (n, 6) and
    ``F0`` (m, 6, 6), so one outward sweep remains. Returns the base part (6,) in ``C`` and
    fills ``dqdd`` (n,); ``da`` (n, 6) is scratch.
    """
    n = bodies.shape[0]
    for i in range(n):
        dqdd[i] = 0.0                    # Δu, until the outward sweep turns it into Δq̈
    floating = not system[0].fixed_base
    da0 = np.zeros(6)
    for j in range(arms.shape[0]):
        i = arms[j].last
        while i >= 0:
            t = 0.0
            for c in range(6):
                t += w[i, c] * f_e[j, c]
            dqdd[i] -= t
            i = bodies[i].parent
        if floating:                     # −Σ_j F_0ʲᵀ f_e,j, the base's bias
            for c in range(6):
                fc = f_e[j, c]
                for k in range(6):
                    da0[k] -= F0[j, c, k] * fc
    if floating:
        forward_substitute(L0, da0)
        back_substitute(L0, da0)
    for i in range(n):
        p = bodies[i].parent
        for k in range(6):
            da[i, k] = da0[k] if p < 0 else da[p, k]
        dqdd[i] = (dqdd[i] - dot6(U[i], da[i])) / D[i]
        for k in range(6):
            da[i, k] += S[i, k] * dqdd[i]
    return da0


@jit
def forward_layout(n, m):
    """Size of the packed forward-dynamics output ``[base_acc 6, qdd n, payload_acc 6, ee_f 6m, status]``.

    base_acc: the time derivative of the body-frame base twist (zeros for a fixed base);
    payload_acc ``[ω̇; a_com]`` world; ee_f the wrenches ``[n; f]`` exerted by each EE on the
    payload (world, about the EE origin); status one of the ``STATUS_*`` codes. Without a
    payload the arms move independently.
    """
    return 6 + n + 6 + 6 * m + 1


@jit
def forward_into(bodies, arms, system, ee_R, ee_p, S, mass, h, Ib, v0, v, Rb, pb, qd, tau,
                 base_wrench, rhs_extra, out):
    """Forward dynamics of the closed chain (Eq. 19–22) from the tree's state
    (:func:`~coopdyn.algorithms.cframe.tree_state`), packed into ``out`` (:func:`forward_layout`)."""
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    K = np.zeros((6 * m, 6 * m))
    rhs = np.empty(6 * m)
    acc = np.empty((m, 6))
    ee_V = np.empty((m, 6))
    F0 = np.empty((m, 6, 6))
    zero_fill(out)
    # 1. open chain (acc[:0]: no EE wrenches)
    ok, a0, a, c, U, D, u, L0 = open_chain(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau,
                                           base_wrench, Rb, pb, ee_p, acc[:0], out[6:6 + n])
    if not ok:
        out[-1] = STATUS_SINGULAR_MASS
        return
    if not s.has_payload:
        true_base_acceleration_into(system, Rb, a0, out[:6])
        out[-1] = STATUS_OK
        return
    # 2. end-effector wrenches from the payload's dynamics
    ee_accelerations_c_into(arms, ee_p, pb, v, a, s.gravity, acc)   # undo the gravity shift
    for j in range(m):
        for k in range(6):
            rhs[6 * j + k] = acc[j, k]
    w = c                                        # c is free after the open chain: w_i rows
    A = np.empty((m, 6, 6))
    arm_mobility_into(bodies, arms, pb, ee_p, S, U, D, A, F0, w)
    for j in range(m):
        for a_ in range(6):
            for c_ in range(6):
                K[6 * j + a_, 6 * j + c_] = A[j, a_, c_]
    if not s.fixed_base:
        base_coupling_into(L0, F0, K)
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    Iinv = inverse3(I_o)
    payload_mobility_into(offsets, Iinv, s.payload_mass, K)
    payload_rhs_into(offsets, Iinv, s.payload_mass, b_o, v_o, rhs)
    for i in range(rhs_extra.shape[0]):                      # e.g. Baumgarte terms
        rhs[i] += rhs_extra[i]
    ell = np.sqrt(s.grasp_length_sq)
    for i in range(6 * m):                                    # f_e = diag(ℓ 1, 1, …) g: g in N
        si = ell if i % 6 < 3 else 1.0
        rhs[i] *= si
        for kb in range(m):
            for c in range(6):
                K[i, 6 * kb + c] *= si * (ell if c < 3 else 1.0)
    g, regular = spd_solve(K, rhs)
    f_e = out[12 + n:12 + n + 6 * m].reshape(m, 6)
    for j in range(m):
        for k in range(6):
            f_e[j, k] = (ell if k < 3 else 1.0) * g[6 * j + k]
    # 3. constrained correction (u and a are free now: its Δq̈ and scratch)
    dqdd = u
    da0 = constraint_correction(bodies, arms, system, S, U, D, L0, F0, w, f_e, dqdd, a)
    for i in range(n):
        out[6 + i] += dqdd[i]
    fo = resultant(offsets, f_e)                              # a_o = M_o⁻¹ (Wᵀ f_e − b_o)
    for k in range(6):
        fo[k] -= b_o[k]
    for k in range(3):
        out[6 + n + k] = Iinv[k, 0] * fo[0] + Iinv[k, 1] * fo[1] + Iinv[k, 2] * fo[2]
        out[9 + n + k] = fo[3 + k] / s.payload_mass
    for k in range(6):
        a0[k] += da0[k]
    true_base_acceleration_into(system, Rb, a0, out[:6])
    out[-1] = STATUS_OK if regular else STATUS_REDUNDANT
