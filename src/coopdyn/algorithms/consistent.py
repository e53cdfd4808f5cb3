"""Closure-consistent joint (and base) accelerations for a desired payload acceleration.

Every arm must give its end-effector the acceleration the payload's motion implies
(the closure of Eq. 20): ``J_j ν̇ + J̇_j ν = W_j a_o + Ẇ_j v_o``. Fixed base: ``a_b = 0``;
free-flying: ``a_b`` given; free-floating: ``a_b`` follows from the base row of the
equations of motion under a known base wrench (Eq. 12 with Eq. 17–18),
``a_b = H_bb⁻¹ (f_b − C_b − H_bq q̈ − Bᵀ f_o)``, which leaves a linear system in ``q̈`` alone.
Redundant arms take the least change from a preferred ``q̈``; arms that cannot follow
take the least-squares fit (the residual is returned).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.cframe import (
    c_to_base, c_to_base_into, ee_accelerations_c_into, ee_twists_c_into, tree_state,
)
from coopdyn.algorithms.closure import stacked_jacobian
from coopdyn.algorithms.constrained import grasp_velocity_terms_into
from coopdyn.algorithms.dense import (
    cholesky_solve, cholesky_solve_columns, least_norm_solve, matmul, matvec, matvec_t,
)
from coopdyn.algorithms.inverse import accumulate_composites, payload_wrench
from coopdyn.algorithms.kinematics import base_rotation, base_twist_map_into
from coopdyn.algorithms.payload import grasp_map_into, payload_terms
from coopdyn.algorithms.rnea import accelerations_into, rnea_sweep, shifted_base_acceleration
from coopdyn.spatial.inertia import rigid_inertia_apply_into, rigid_inertia_matrix_into
from coopdyn.spatial.linalg3 import matTvec3_into

FIXED = 0
FREE_FLYING = 1
FREE_FLOATING = 2


@jit
def base_bias(bodies, arms, system, Rb, pb, S, mass, h, Ib, v0, v, a_bias, ee_p):
    """The base row ``C_b`` (6,) of the tree's bias forces (RNEA at ``ν̇ = 0``), base frame, from
    the ``C`` quantities at hand: ``a_bias`` (n, 6) the link accelerations at ``ν̇ = 0`` without
    gravity, to which the gravity shift ``[0; −g]`` adds uniformly (in ``C`` a base acceleration
    reaches every link as it is)."""
    n = bodies.shape[0]
    a0 = shifted_base_acceleration(system, Rb, np.zeros(6))
    a = np.empty((n, 6))
    for i in range(n):
        for k in range(6):
            a[i, k] = a_bias[i, k] + a0[k]
    f = np.empty((n, 6))
    f0 = rnea_sweep(bodies, arms, system, S, mass, h, Ib, v, v0, a, a0, ee_p, pb, f[:0],
                    np.empty(n), f)
    return c_to_base(Rb, f0)


@jit
def base_inertia_rows_into(bodies, Rb, S, mass, h, Ib, Hbb, Hbq):
    """The base rows of the tree's joint-space inertia, base frame: ``H_bb`` (6, 6), ``H_bq`` (6, n).

    From the composite inertias in ``C`` (RBDA §6.2): ``H_bb = Xᵀ I^c_0 X`` and
    ``H_bq[:, i] = Xᵀ I^c_i S_i`` with ``X = diag(R_b, R_b)``. The inertias ``(mass, h, Ib)``
    are turned into the composites in place.
    """
    n = bodies.shape[0]
    accumulate_composites(bodies, mass, h, Ib)
    hb = np.empty(3)
    Ibb = np.empty((3, 3))
    matTvec3_into(Rb, h[n], hb)    # the whole tree's inertia in base axes: (m, Rᵀ h, Rᵀ Ī R)
    for a in range(3):
        for b in range(3):
            t = 0.0
            for k in range(3):
                t += Rb[k, a] * (Ib[n, k, 0] * Rb[0, b] + Ib[n, k, 1] * Rb[1, b]
                                 + Ib[n, k, 2] * Rb[2, b])
            Ibb[a, b] = t
    rigid_inertia_matrix_into(mass[n], hb, Ibb, Hbb)
    F = np.empty(6)
    G = np.empty(6)
    for i in range(n):
        rigid_inertia_apply_into(mass[i], h[i], Ib[i], S[i], F)     # I^c_i S_i, in C
        c_to_base_into(Rb, F, G)
        for k in range(6):
            Hbq[k, i] = G[k]


@jit
def accelerations_for_payload(bodies, arms, system, q, qd, Rb, pb, Vb, payload_acc, base_acc,
                              base_wrench, mode, qdd_preferred):
    """``(qdd (n,), base_acc (6,), residual (6m,), demand)`` realising ``payload_acc``
    ``[ω̇; a_com]`` (world); ``demand`` is the largest entry of the terms the arms must
    produce (payload, velocity and base terms), the scale of the residual.

    mode: FIXED, FREE_FLYING (``base_acc`` given, body-frame twist derivative) or FREE_FLOATING
    (the base reacts to the arms under the known ``base_wrench`` (6,), zero when none).
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    ee_V = np.empty((m, 6))
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    W = np.empty((6 * m, 6))
    grasp_map_into(offsets, W)
    a_bias = np.empty((n, 6))
    accelerations_into(bodies, S, v, np.zeros(6), qd, np.zeros(n), a_bias)
    Jdnu = np.empty((m, 6))
    ee_accelerations_c_into(arms, ee_p, pb, v, a_bias, np.zeros(3), Jdnu)    # J̇ν
    Wdv = np.empty(6 * m)
    grasp_velocity_terms_into(offsets, v_o, Wdv)
    Wa = matvec(W, payload_acc)
    rhs = Wa + Wdv - Jdnu.reshape(-1)
    demand = max(np.max(np.abs(Wa)), np.max(np.abs(Wdv)), np.max(np.abs(Jdnu)))
    nb = 0 if mode == FIXED else 6
    J = stacked_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p)
    Jq = np.ascontiguousarray(J[:, nb:])
    Jb = np.ascontiguousarray(J[:, :nb])
    ab = np.zeros(6)
    Hbq = np.zeros((6, n))
    c0 = np.zeros(6)
    Hbb_Hbq = np.zeros((6, n))
    Hbb_c0 = np.zeros(6)
    if mode == FREE_FLYING:
        for k in range(6):
            ab[k] = base_acc[k]
        base_term = matvec(Jb, ab)
        rhs -= base_term
        demand = max(demand, np.max(np.abs(base_term)))
    elif mode == FREE_FLOATING:
        Cb = base_bias(bodies, arms, system, Rb, pb, S, mass, h, Ib, v0, v, a_bias, ee_p)
        B = np.empty((6, 6))
        base_twist_map_into(Rb, pb, p_o, B)
        c0 = Cb + matvec_t(B, payload_wrench(system, I_o, payload_acc, b_o)) - base_wrench
        Hbb = np.empty((6, 6))
        base_inertia_rows_into(bodies, Rb, S, mass, h, Ib, Hbb, Hbq)   # after base_bias
        Hbb_Hbq, ok = cholesky_solve_columns(Hbb, Hbq)
        Hbb_c0, ok = cholesky_solve(Hbb, c0)
        Jq = Jq - matmul(Jb, Hbb_Hbq)            # a_b = −H_bb⁻¹ (c0 + H_bq q̈)
        base_term = matvec(Jb, Hbb_c0)
        rhs += base_term
        demand = max(demand, np.max(np.abs(base_term)))
    # the least-squares q̈ nearest the preferred q̈*: x = q̈* + Jq⁺ (rhs − Jq q̈*), as
    # x₀ + (1 − Jq⁺ Jq) q̈* with x₀ = Jq⁺ rhs, whose residual (the test) q̈* cannot change
    x0 = least_norm_solve(Jq, rhs)
    residual = matvec(Jq, x0) - rhs
    x = x0 + qdd_preferred - least_norm_solve(Jq, matvec(Jq, qdd_preferred))
    if mode == FREE_FLOATING:
        ab = -(Hbb_c0 + matvec(Hbb_Hbq, x))
    return x, ab, residual, demand


@jit
def accelerations_for_payload_state_into(bodies, arms, system, x, payload_acc, base_acc,
                                         base_wrench, mode, qdd_preferred, out):
    """:func:`accelerations_for_payload` at the state vector ``x`` (13 + 2n,), packed into ``out``
    (n + 8,): ``[q̈ n, base_acc 6, largest |residual|, demand]``."""
    n = bodies.shape[0]
    qdd, ab, res, demand = accelerations_for_payload(
        bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n], base_rotation(x[3:7]), x[0:3],
        x[7:13], payload_acc, base_acc, base_wrench, mode, qdd_preferred)
    for i in range(n):
        out[i] = qdd[i]
    for k in range(6):
        out[n + k] = ab[k]
    out[n + 6] = np.max(np.abs(res))
    out[n + 7] = demand
