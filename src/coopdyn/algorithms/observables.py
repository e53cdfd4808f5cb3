"""State-vector entry points for the kinematic quantities of the public API (Eq. 1–5).

Each takes the model arrays and a state vector ``x = [p_b, quat_b, V_b, q, q̇]`` (13 + 2n,)
and returns its quantity in one compiled call. Momentum and kinetic energy are summed in
the base-centred coordinates ``C`` (:mod:`coopdyn.algorithms.cframe`), ``P_O = Σ I_i v_i``,
then moved to the world origin, ``L_W = L_O + p_b × p``.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.cframe import dot6, ee_twists_c_into, tree_state
from coopdyn.algorithms.kinematics import (
    base_rotation, body_velocities_into, ee_jacobians_into, forward_kinematics, world_frames,
)
from coopdyn.algorithms.dense import cholesky_solve_columns
from coopdyn.algorithms.momentum import momentum_matrix_about_base
from coopdyn.algorithms.payload import (
    carried_pose, closure_errors_into, grasp_offsets_into, payload_pose, payload_twist,
    payload_world_inertia,
)
from coopdyn.spatial.inertia import rigid_inertia_apply_into, rigid_inertia_matrix_into
from coopdyn.spatial.linalg3 import matmul3_abt_into


@jit
def frames_state(bodies, arms, x):
    """``(Rb, pb, E, r, Rw, pw, ee_R, ee_p)``: every frame of the state vector ``x``."""
    Rb = base_rotation(x[3:7])
    pb = x[0:3].copy()
    E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, x[13:13 + bodies.shape[0]], Rb, pb)
    return Rb, pb, E, r, Rw, pw, ee_R, ee_p


@jit
def world_frames_state(bodies, arms, x):
    """``(Rb, pb, Rw, pw, ee_R, ee_p)``: the world frames of ``x``, without the parent transforms."""
    Rb = base_rotation(x[3:7])
    pb = x[0:3].copy()
    Rw, pw, ee_R, ee_p = world_frames(bodies, arms, x[13:13 + bodies.shape[0]], Rb, pb)
    return Rb, pb, Rw, pw, ee_R, ee_p


@jit
def grasp_offsets_state(bodies, arms, x):
    """Offsets (m, 3) from the payload COM to each grasp point, world frame (m), at ``x``."""
    Rb, pb, Rw, pw, ee_R, ee_p = world_frames_state(bodies, arms, x)
    R_o, p_o = payload_pose(arms, ee_R, ee_p)
    offsets = np.empty((arms.shape[0], 3))
    grasp_offsets_into(arms, R_o, offsets)
    return offsets


@jit_inline
def _pose_into(R, p, T):
    """``T`` (4, 4) ← the homogeneous pose of ``(R, p)``."""
    for a in range(3):
        for b in range(3):
            T[a, b] = R[a, b]
        T[a, 3] = p[a]
        T[3, a] = 0.0
    T[3, 3] = 1.0


@jit
def poses_state_into(bodies, arms, system, x, poses, closure):
    """Every pose at ``x``, world frame, into ``poses`` (n + m + 2, 4, 4): the base, the links,
    the end-effectors, then the payload; and the closure errors into ``closure`` (m, 6).

    Link poses are in the front end's link frames (``T_link = T_body · link_Rᵀ``); without a
    payload the payload pose is the identity and the closure errors are zero. Filled in place:
    returning five arrays to Python costs more than computing them.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    Rb, pb, Rw, pw, ee_R, ee_p = world_frames_state(bodies, arms, x)
    _pose_into(Rb, pb, poses[0])
    R = np.empty((3, 3))
    for i in range(n):
        matmul3_abt_into(Rw[i], bodies[i].link_R, R)
        _pose_into(R, pw[i], poses[1 + i])
    for j in range(m):
        _pose_into(ee_R[j], ee_p[j], poses[1 + n + j])
    for j in range(m):
        for k in range(6):
            closure[j, k] = 0.0
    R_o, p_o = carried_pose(system, arms, ee_R, ee_p)
    _pose_into(R_o, p_o, poses[1 + n + m])
    if system[0].has_payload:
        closure_errors_into(arms, ee_R, ee_p, R_o, p_o, closure)


@jit
def _xi_to_c(Rw, pw, pb, xi, i, out):
    """``out += ξ_i`` (kernel body frame) expressed in ``C`` at the body's origin."""
    w = np.empty(3)
    for k in range(3):
        w[k] = Rw[i, k, 0] * xi[i, 0] + Rw[i, k, 1] * xi[i, 1] + Rw[i, k, 2] * xi[i, 2]
        out[k] += w[k]
    d0, d1, d2 = pw[i, 0] - pb[0], pw[i, 1] - pb[1], pw[i, 2] - pb[2]
    for k in range(3):
        out[3 + k] += Rw[i, k, 0] * xi[i, 3] + Rw[i, k, 1] * xi[i, 4] + Rw[i, k, 2] * xi[i, 5]
    out[3] += d1 * w[2] - d2 * w[1]
    out[4] += d2 * w[0] - d0 * w[2]
    out[5] += d0 * w[1] - d1 * w[0]


@jit
def c_state(bodies, arms, system, x, xi):
    """Velocities and inertias in ``C``: ``(Rb, pb, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v)``.

    ``xi`` (n, 6) kernel-body-frame joint motion outside ``Φ q̇`` (Eq. 1), or (0, 6).
    """
    n = bodies.shape[0]
    Rb = base_rotation(x[3:7])
    pb = x[0:3].copy()
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(
        bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n], Rb, pb, x[7:13])
    if xi.shape[0] > 0:                  # ξ reaches every descendant, as Φ q̇ does
        dv = np.zeros((n, 6))
        for i in range(n):
            p = bodies[i].parent
            for k in range(6):
                dv[i, k] = 0.0 if p < 0 else dv[p, k]
            _xi_to_c(Rw, pw, pb, xi, i, dv[i])
            for k in range(6):
                v[i, k] += dv[i, k]
    return Rb, pb, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v


@jit
def ee_twists_state(bodies, arms, system, x, xi):
    """End-effector twists (Eq. 3) ``[ω; v_e]`` (m, 6), world frame."""
    Rb, pb, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = c_state(bodies, arms, system, x, xi)
    ee_V = np.empty((arms.shape[0], 6))
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    return ee_V


@jit
def link_velocities_state(bodies, x, xi, E, r):
    """Link velocities (Eq. 1) (n, 6) ``[ω; v_o]`` in the front end's link frames."""
    n = bodies.shape[0]
    v = np.empty((n, 6))
    body_velocities_into(bodies, E, r, x[7:13].copy(), x[13 + n:13 + 2 * n], xi, v)
    out = np.empty((n, 6))
    for i in range(n):
        L = bodies[i].link_R
        for k in range(3):
            out[i, k] = L[k, 0] * v[i, 0] + L[k, 1] * v[i, 1] + L[k, 2] * v[i, 2]
            out[i, 3 + k] = L[k, 0] * v[i, 3] + L[k, 1] * v[i, 4] + L[k, 2] * v[i, 5]
    return out


@jit
def _frames_and_jacobians(bodies, arms, x):
    """:func:`world_frames_state` and the EE Jacobians ``(Jb (6m, 6), Jq (6m, n))`` built from them."""
    n = bodies.shape[0]
    m = arms.shape[0]
    Rb, pb, Rw, pw, ee_R, ee_p = world_frames_state(bodies, arms, x)
    Jb = np.empty((6 * m, 6))
    Jq = np.empty((6 * m, n))
    ee_jacobians_into(bodies, arms, Rb, pb, Rw, pw, ee_p, Jb, Jq)
    return Rb, pb, Rw, pw, ee_R, ee_p, Jb, Jq


@jit
def ee_jacobians_state(bodies, arms, x):
    """``(Jb (6m, 6), Jq (6m, n))`` of Eq. 3–4 at the state vector ``x``, world frame."""
    Rb, pb, Rw, pw, ee_R, ee_p, Jb, Jq = _frames_and_jacobians(bodies, arms, x)
    return Jb, Jq


@jit
def generalized_jacobian_state(bodies, arms, system, x):
    """``(J*, ok)``: ``J*`` (6m, n) of Eq. 6–7 at ``x``, world frame, ``J_q + J_b J_r`` with
    ``J_r = −A_b⁻¹ A_q``; ``ok`` False (``J*`` undefined) if the system inertia is singular.

    Solved about the base origin, not the world origin: there ``A_b = I_b X_b`` (the whole
    system's inertia about ``p_b``, world axes, times the rotation of the base twist), so
    ``A_b⁻¹ A_q = X_b⁻¹ I_b⁻¹ A_q``, one 6×6 Cholesky solve whose conditioning does not grow
    with ``|p_b|²``. A fixed base gives ``J_q``.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    Rb, pb, Rw, pw, ee_R, ee_p, Jb, Jq = _frames_and_jacobians(bodies, arms, x)
    if system[0].fixed_base:
        return Jq, True
    A, mc, hc, Ic = momentum_matrix_about_base(bodies, arms, system, Rb, pb, Rw, pw, ee_R, ee_p)
    I_sys = np.empty((6, 6))
    rigid_inertia_matrix_into(mc[n], hc[n], Ic[n], I_sys)
    Y, ok = cholesky_solve_columns(I_sys, A[:, 6:])
    Vb = np.empty(6)
    for k in range(n):
        for a in range(3):               # X_b⁻¹ Y[:, k] = −J_r[:, k]: Y's twist in base axes
            Vb[a] = Rb[0, a] * Y[0, k] + Rb[1, a] * Y[1, k] + Rb[2, a] * Y[2, k]
            Vb[3 + a] = Rb[0, a] * Y[3, k] + Rb[1, a] * Y[4, k] + Rb[2, a] * Y[5, k]
        for row in range(6 * m):
            Jq[row, k] -= (Jb[row, 0] * Vb[0] + Jb[row, 1] * Vb[1] + Jb[row, 2] * Vb[2]
                           + Jb[row, 3] * Vb[3] + Jb[row, 4] * Vb[4] + Jb[row, 5] * Vb[5])
    return Jq, ok


@jit
def momentum_state_into(bodies, arms, system, x, xi, out):
    """``out`` (13,) ← ``[P (6), T, V_o (6)]``: the total momentum ``[L; p]``, world frame about
    the world origin (Eq. 5, payload on arm 0), the kinetic energy (J) and the payload twist
    ``[ω; v_com]``. Filled in place: returning arrays to Python costs more than computing them.
    """
    Rb, pb, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = c_state(bodies, arms, system, x, xi)
    P, T, Vo = momentum_c(arms, system, pb, ee_R, ee_p, mass, h, Ib, v0, v)
    out[6] = T
    for k in range(6):
        out[k] = P[k]
        out[7 + k] = Vo[k]


@jit_inline
def body_momentum_add(m, h, Ibar, v, f, P):
    """``P += I v`` (6,) for the inertia ``(m, h, Ī)`` moving with ``v``; returns ``½ vᵀ I v``.
    ``f`` (6,) is scratch."""
    rigid_inertia_apply_into(m, h, Ibar, v, f)
    for k in range(6):
        P[k] += f[k]
    return 0.5 * dot6(v, f)


@jit
def momentum_c(arms, system, pb, ee_R, ee_p, mass, h, Ib, v0, v):
    """:func:`momentum_state_into` from the ``C`` quantities of :func:`c_state`: ``(P, T, V_o)``."""
    n = v.shape[0]
    s = system[0]
    P = np.zeros(6)
    f = np.empty(6)
    T = 0.0
    for i in range(n):
        T += body_momentum_add(mass[i], h[i], Ib[i], v[i], f, P)
    if not s.fixed_base:
        T += body_momentum_add(mass[n], h[n], Ib[n], v0, f, P)
    Vo = np.zeros(6)
    if s.has_payload:
        ee_V = np.empty((arms.shape[0], 6))
        ee_twists_c_into(arms, ee_p, pb, v, ee_V)
        R_o, p_o = payload_pose(arms, ee_R, ee_p)
        Vo = payload_twist(ee_V[0], ee_p[0], p_o)
        I_o = payload_world_inertia(system, R_o)
        mo = s.payload_mass
        d0, d1, d2 = p_o[0] - pb[0], p_o[1] - pb[1], p_o[2] - pb[2]
        lin = (mo * Vo[3], mo * Vo[4], mo * Vo[5])
        for k in range(3):
            Iw = I_o[k, 0] * Vo[0] + I_o[k, 1] * Vo[1] + I_o[k, 2] * Vo[2]
            P[k] += Iw
            P[3 + k] += lin[k]
            T += 0.5 * (Vo[k] * Iw + Vo[3 + k] * lin[k])
        P[0] += d1 * lin[2] - d2 * lin[1]
        P[1] += d2 * lin[0] - d0 * lin[2]
        P[2] += d0 * lin[1] - d1 * lin[0]
    P[0] += pb[1] * P[5] - pb[2] * P[4]                       # about the world origin
    P[1] += pb[2] * P[3] - pb[0] * P[5]
    P[2] += pb[0] * P[4] - pb[1] * P[3]
    return P, T, Vo
