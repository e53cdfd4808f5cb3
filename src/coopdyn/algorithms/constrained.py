"""The closed-chain forward-dynamics step, in the paper's superposition (Eq. 19–22).

1. open chain: ``ν̇_open = H⁻¹ (Q − C)`` with ``H = LᵀL`` (CRBA and the sparse LᵀL);
2. end-effector wrenches from the payload's dynamics (Eq. 18, 20–21, slip 6):
   ``(Λ⁻¹ + W M_o⁻¹ Wᵀ) f_e = J ν̇_open + J̇ν − Ẇ v_o + W M_o⁻¹ b_o``, ``Λ⁻¹ = J H⁻¹ Jᵀ``;
3. constrained correction (Eq. 22, slip 5): ``ν̇ = ν̇_open − H⁻¹ Jᵀ f_e`` and
   ``M_o a_o + b_o = Wᵀ f_e`` (Eq. 17–18).

``J`` stacks the world-frame EE Jacobians (Eq. 4), ``W`` is the grasp map (Eq. 16).
``Λ⁻¹ = YᵀY`` with ``Y = L⁻ᵀ Jᵀ``, so no inverse is ever formed. When the grasps
over-constrain the arms, the left-hand matrix is singular: ``f_e`` is then the least
``Q``-norm solution (:mod:`coopdyn.algorithms.distribution`'s metric) and the motion is
still unique. Optional Baumgarte terms ``k_d e_v + k_p e_p`` stabilise the closure.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.crba import crba
from coopdyn.algorithms.dense import spd_solve
from coopdyn.algorithms.distribution import length_scale_sq
from coopdyn.algorithms.kinematics import (
    body_velocities_into, ee_jacobians_into, ee_twists_into, forward_kinematics,
)
from coopdyn.algorithms.ltl import dof_parents, ltl_factor, ltl_solve, ltl_solve_transposed
from coopdyn.algorithms.payload import (
    closure_errors_into, grasp_map_into, grasp_offsets_into, payload_bias, payload_pose,
    payload_twist, payload_world_inertia,
)
from coopdyn.algorithms.rnea import accelerations_into, ee_accelerations_into, rnea

STATUS_OK = 0
STATUS_SINGULAR_MASS = 1
STATUS_REDUNDANT = 2  # over-constrained grasps: least-norm constraint wrenches


@jit
def stacked_jacobian(bodies, arms, nb, Rb, pb, Rw, pw, ee_p):
    """``J = [J_b, J_q]`` (6m, nv) of Eq. 4, world frame; base columns only if floating."""
    n = bodies.shape[0]
    m = arms.shape[0]
    Jb = np.empty((6 * m, 6))
    Jq = np.empty((6 * m, n))
    ee_jacobians_into(bodies, arms, Rb, pb, Rw, pw, ee_p, Jb, Jq)
    J = np.empty((6 * m, nb + n))
    if nb:
        J[:, :6] = Jb
    J[:, nb:] = Jq
    return J


@jit
def payload_terms(arms, system, ee_R, ee_p, ee_V):
    """Payload quantities at one state: ``(R_o, p_o, offsets (m,3), W (6m,6), I_o (3,3), v_o, b_o)``."""
    R_o, p_o = payload_pose(arms, ee_R, ee_p)
    offsets = np.empty((arms.shape[0], 3))
    grasp_offsets_into(arms, R_o, offsets)
    W = np.empty((6 * arms.shape[0], 6))
    grasp_map_into(offsets, W)
    I_o = payload_world_inertia(system, R_o)
    v_o = payload_twist(ee_V[0], ee_p[0], p_o)
    b_o = payload_bias(system, I_o, v_o[:3])
    return R_o, p_o, offsets, W, I_o, v_o, b_o


@jit
def grasp_velocity_terms_into(offsets, v_o, out):
    """``Ẇ v_o`` (6m,): ``[0; ω × (ω × r_j)]`` per grasp, world."""
    w = v_o[:3]
    for j in range(offsets.shape[0]):
        r = offsets[j]
        wr = np.array([w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]])
        out[6 * j:6 * j + 3] = 0.0
        out[6 * j + 3] = w[1] * wr[2] - w[2] * wr[1]
        out[6 * j + 4] = w[2] * wr[0] - w[0] * wr[2]
        out[6 * j + 5] = w[0] * wr[1] - w[1] * wr[0]


@jit
def payload_inverse_mass_apply(system, I_o, x):
    """``M_o⁻¹ x`` (6,) with ``M_o = diag(I_o, m 1)``, world frame at the COM."""
    y = np.empty(6)
    y[:3] = np.linalg.solve(I_o, x[:3])
    y[3:] = x[3:] / system[0].payload_mass
    return y


@jit
def closed_chain_forward(bodies, arms, system, q, qd, Rb, pb, Vb, tau, base_wrench, kp, kd):
    """Forward dynamics of the closed chain (Eq. 19–22).

    Returns ``(base_acc (6,), qdd (n,), payload_acc (6,), ee_f (m, 6), status)``:
    base_acc the time derivative of the body-frame base twist (zeros for a fixed base),
    payload_acc ``[ω̇; a_com]`` world, ee_f the wrenches ``[n; f]`` exerted by each EE on the
    payload (world, about the EE origin). Without a payload the arms move independently.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    s = system[0]
    nb = 0 if s.fixed_base else 6
    E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, q, Rb, pb)
    v = np.empty((n, 6))
    body_velocities_into(bodies, E, r, Vb, qd, np.zeros((0, 6)), v)
    # 1. open chain
    L = crba(bodies, system, E, r)
    lam = dof_parents(bodies, nb == 6)
    if not ltl_factor(L, lam):
        return np.zeros(6), np.zeros(n), np.zeros(6), np.zeros((m, 6)), STATUS_SINGULAR_MASS
    Cb, Cq = rnea(bodies, arms, system, E, r, Rw, Rb, Vb, v, qd, np.zeros(n), np.zeros(6),
                  np.zeros((0, 6)))
    y = np.empty(nb + n)
    if nb:
        y[:6] = base_wrench - Cb
    y[nb:] = tau - Cq
    ltl_solve_transposed(L, lam, y)              # y = L⁻ᵀ (Q − C)
    nud = y.copy()
    ltl_solve(L, lam, nud)                       # ν̇_open
    if not s.has_payload:
        base_acc = nud[:6].copy() if nb else np.zeros(6)
        return base_acc, nud[nb:].copy(), np.zeros(6), np.zeros((m, 6)), STATUS_OK
    # 2. end-effector wrenches from the payload's dynamics
    J = stacked_jacobian(bodies, arms, nb, Rb, pb, Rw, pw, ee_p)
    Y = np.ascontiguousarray(J.T)
    ltl_solve_transposed(L, lam, Y)              # Y = L⁻ᵀ Jᵀ
    ee_V = np.empty((m, 6))
    ee_twists_into(arms, Rw, v, ee_V)
    R_o, p_o, offsets, W, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    a_bias = np.empty((n, 6))
    accelerations_into(bodies, E, r, v, np.zeros(6), qd, np.zeros(n), a_bias)
    Jdnu = np.empty((m, 6))
    ee_accelerations_into(arms, Rw, v, a_bias, Jdnu)          # J̇ν, world
    Wdv = np.empty(6 * m)
    grasp_velocity_terms_into(offsets, v_o, Wdv)
    MiW = np.empty((6, 6 * m))                                # M_o⁻¹ Wᵀ
    for c in range(6 * m):
        MiW[:, c] = payload_inverse_mass_apply(system, I_o, W[c])
    K = Y.T @ Y + W @ MiW                                     # Λ⁻¹ + W M_o⁻¹ Wᵀ
    rhs = Y.T @ y + Jdnu.reshape(-1) - Wdv + W @ payload_inverse_mass_apply(system, I_o, b_o)
    if kp != 0.0 or kd != 0.0:
        rhs += baumgarte_terms(arms, ee_R, ee_p, ee_V, R_o, p_o, W, v_o, kp, kd)
    ell = np.sqrt(length_scale_sq(offsets))
    S = np.ones(6 * m)                                        # f_e = S g: g in N throughout
    for j in range(m):
        S[6 * j:6 * j + 3] = ell
    g, regular = spd_solve(K * np.outer(S, S), S * rhs)
    f = S * g
    # 3. constrained correction
    corr = Y @ f
    ltl_solve(L, lam, corr)
    nud -= corr
    a_o = payload_inverse_mass_apply(system, I_o, W.T @ f - b_o)
    base_acc = nud[:6].copy() if nb else np.zeros(6)
    return base_acc, nud[nb:].copy(), a_o, f.reshape(m, 6), STATUS_OK if regular else STATUS_REDUNDANT


@jit
def baumgarte_terms(arms, ee_R, ee_p, ee_V, R_o, p_o, W, v_o, kp, kd):
    """``k_d e_v + k_p e_p`` (6m,): relative EE twist and pose error w.r.t. the grasps (Baumgarte)."""
    m = arms.shape[0]
    err = np.empty((m, 6))
    closure_errors_into(arms, ee_R, ee_p, R_o, p_o, err)       # target − actual
    e_v = ee_V.reshape(-1) - W @ v_o
    return kd * e_v - kp * err.reshape(-1)
