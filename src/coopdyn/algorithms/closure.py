"""Closure of the grasp loops: the relative-twist constraint, position closure by damped
Newton (Levenberg–Marquardt) and velocity projection.

Arm 0's end-effector carries the payload (DESIGN.md), so arm ``j ≥ 1`` is closed when its
end-effector pose equals ``T_w_o G_j``. The velocity constraint is ``G ν = 0`` with
``G_j ν = V_ej − T(p_ej − p_e0) V_e0``, the twist of EE ``j`` relative to the payload,
``T(d) = [[1, 0], [−d̃, 1]]``. The base columns of ``G`` vanish: moving the base moves
every loop rigidly.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.kinematics import ee_jacobians_into, world_frames
from coopdyn.algorithms.crba import crba
from coopdyn.algorithms.dense import cholesky_solve, matmul, matmul_tn, matvec, psd_pinv_solve
from coopdyn.algorithms.payload import (
    closure_errors_into, payload_mass_matrix, payload_pose, payload_world_inertia,
)
from coopdyn.spatial.rotation import so3_exp


@jit
def stacked_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p):
    """``J = [J_b  J_q]`` (6m, nv) of every end-effector twist (Eq. 3–4; no ``J_b`` if fixed)."""
    n = bodies.shape[0]
    m = arms.shape[0]
    nb = 0 if system[0].fixed_base else 6
    Jb = np.empty((6 * m, 6))
    Jq = np.empty((6 * m, n))
    ee_jacobians_into(bodies, arms, Rb, pb, Rw, pw, ee_p, Jb, Jq)
    J = np.empty((6 * m, nb + n))
    for i in range(6 * m):
        for k in range(nb):
            J[i, k] = Jb[i, k]
        for k in range(n):
            J[i, nb + k] = Jq[i, k]
    return J


@jit
def constraint_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p):
    """``G`` (6(m−1), nv) of the loop-closure velocity constraint ``G ν = 0``."""
    m = arms.shape[0]
    J = stacked_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p)
    nv = J.shape[1]
    G = np.empty((6 * (m - 1), nv))
    for j in range(1, m):
        d = ee_p[j] - ee_p[0]
        Gj = G[6 * (j - 1):6 * j]
        for c in range(nv):              # V_ej − T(d) V_e0: the linear rows gain d × ω_0
            for k in range(6):
                Gj[k, c] = J[6 * j + k, c] - J[k, c]
            w0, w1, w2 = J[0, c], J[1, c], J[2, c]
            Gj[3, c] -= w1 * d[2] - w2 * d[1]
            Gj[4, c] -= w2 * d[0] - w0 * d[2]
            Gj[5, c] -= w0 * d[1] - w1 * d[0]
    return G


@jit
def closure_residual(bodies, arms, q, Rb, pb):
    """Closure errors of arms 1… stacked (6(m−1),) and the frames they came from."""
    m = arms.shape[0]
    Rw, pw, ee_R, ee_p = world_frames(bodies, arms, q, Rb, pb)
    R_o, p_o = payload_pose(arms, ee_R, ee_p)
    err = np.empty((m, 6))
    closure_errors_into(arms, ee_R, ee_p, R_o, p_o, err)
    return err[1:].copy().reshape(-1), Rw, pw, ee_p


@jit
def weighted_step(G, Winv, e, damping):
    """``δ = W⁻¹ Gᵀ (G W⁻¹ Gᵀ + μ 1)⁻¹ e``: the W-norm-least change that gives ``G δ = e``."""
    WG = matmul(Winv, np.ascontiguousarray(G.T))
    S = matmul(G, WG)
    top = 1.0
    for k in range(S.shape[0]):
        top = max(top, S[k, k])
    for k in range(S.shape[0]):
        S[k, k] += damping * top
    x, ok = cholesky_solve(S, e)
    if not ok:
        x = psd_pinv_solve(S, e)
    return matvec(WG, x)


@jit
def apply_step(q, Rb, pb, delta, nb):
    """New ``(q, Rb, pb)`` after the step ``δ = [δV_b (body frame); δq]``."""
    q_new = q + delta[nb:]
    if nb == 0:
        return q_new, Rb, pb
    return q_new, matmul(Rb, so3_exp(delta[:3])), pb + matvec(Rb, delta[3:6])


MAX_STEP = 0.2
"""Largest change of any coordinate in one Newton step of :func:`coopdyn.close_chain` (rad or
m): a trust region, so that an iteration from a poor start cannot jump to another branch of
the arm's inverse kinematics."""


@jit
def close_chain_newton(bodies, arms, system, q, Rb, pb, Winv, tol, max_iterations, max_step):
    """Damped Newton on ``(base pose, q)`` until every closure error is below ``tol``, each step
    at most ``max_step`` in every coordinate (``inf``: no limit).

    ``Winv`` (nv, nv) is the inverse metric of the step; zero rows and columns hold those
    coordinates fixed. Returns ``(q, Rb, pb, max |error|, iterations)``.
    """
    nb = 0 if system[0].fixed_base else 6
    e, Rw, pw, ee_p = closure_residual(bodies, arms, q, Rb, pb)
    norm = np.sqrt(np.sum(e * e))
    damping = 1e-12
    it = 0
    while it < max_iterations and np.max(np.abs(e)) > tol:
        it += 1
        G = constraint_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p)
        improved = False
        for _ in range(30):
            delta = weighted_step(G, Winv, e, damping)
            longest = np.max(np.abs(delta))
            if longest > max_step:
                delta *= max_step / longest
            q_try, Rb_try, pb_try = apply_step(q, Rb, pb, delta, nb)
            e_try, Rw_try, pw_try, ee_try = closure_residual(bodies, arms, q_try, Rb_try, pb_try)
            norm_try = np.sqrt(np.sum(e_try * e_try))
            if norm_try < norm:
                improved = True
                break
            damping *= 100.0
        if not improved:
            break
        # the accepted step (kernel_lint: carried; one Newton iteration is heavy anyway)
        q, Rb, pb, e, Rw, pw, ee_p, norm = q_try, Rb_try, pb_try, e_try, Rw_try, pw_try, ee_try, norm_try
        damping = max(1e-12, damping * 0.01)
    return q, Rb, pb, np.max(np.abs(e)), it


@jit
def project_velocity_kernel(G, Winv, nu):
    """``ν − W⁻¹ Gᵀ (G W⁻¹ Gᵀ)⁺ G ν``: the W-nearest ``ν`` with ``G ν = 0``."""
    WG = matmul(Winv, np.ascontiguousarray(G.T))
    step = matvec(WG, psd_pinv_solve(matmul(G, WG), matvec(G, nu)))
    out = nu.copy()
    for k in range(out.shape[0]):
        out[k] -= step[k]
    return out


@jit
def kinetic_metric(bodies, arms, system, E, r, Rb, pb, Rw, pw, ee_R, ee_p):
    """Inertia (nv, nv) of the tree with the payload moving with arm 0's end-effector.

    ``H + J_0ᵀ Qᵀ M_o Q J_0`` with ``Q = [[1, 0], [−d̃, 1]]``, ``d = p_o − p_e0``: the
    kinetic-energy metric of the closed system, in which velocity projection conserves
    momentum (the impulse ``Gᵀλ`` is internal).
    """
    H = crba(bodies, system, E, r)
    if not system[0].has_payload:
        return H
    J0 = stacked_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p)[:6].copy()
    R_o, p_o = payload_pose(arms, ee_R, ee_p)
    d = p_o - ee_p[0]
    for c in range(J0.shape[1]):             # Q J_0: v_com = v_e0 + ω × d (rows 3–5)
        w0, w1, w2 = J0[0, c], J0[1, c], J0[2, c]
        J0[3, c] += w1 * d[2] - w2 * d[1]
        J0[4, c] += w2 * d[0] - w0 * d[2]
        J0[5, c] += w0 * d[1] - w1 * d[0]
    M_o = payload_mass_matrix(system, payload_world_inertia(system, R_o))
    return H + matmul_tn(J0, matmul(M_o, J0))
