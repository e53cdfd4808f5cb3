"""The held payload: its pose and twist from the first arm, the grasp map (Eq. 16),
closure errors, and its Newton–Euler equation (Eq. 17–18).

The payload frame's origin is its centre of mass. Payload twists are world-frame
``[ω; v_com]`` and accelerations their time derivative ``[ω̇; a_com]`` (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.spatial.linalg3 import (
    congruence3_into, matmul3_abt_into, matmul3_into, matvec3_add_into, zero_fill,
)
from coopdyn.spatial.rotation import so3_log


@jit
def payload_pose(arms, ee_R, ee_p):
    """Payload pose ``T_w_o = T_w_e0 · G_0⁻¹`` from arm 0 → (R_o (3,3), p_o (3,) m), world."""
    G = arms[0].grasp_R
    t = arms[0].grasp_p
    Re = ee_R[0]
    R_o = np.empty((3, 3))
    p_o = np.empty(3)
    matmul3_abt_into(Re, G, R_o)
    for i in range(3):
        p_o[i] = ee_p[0, i] - (R_o[i, 0] * t[0] + R_o[i, 1] * t[1] + R_o[i, 2] * t[2])
    return R_o, p_o


@jit
def grasp_offsets_into(arms, R_o, out):
    """``r_j = R_o p_grasp_j`` (m, 3): from the payload COM to each grasp point, world frame."""
    for j in range(arms.shape[0]):
        out[j] = 0.0
        matvec3_add_into(R_o, arms[j].grasp_p, 1.0, out[j])


@jit
def grasp_map_into(offsets, W):
    """Grasp map ``W`` (6m, 6): EE twists ``= W v_o`` and ``f_o = Wᵀ f_e`` (Eq. 16).

    Block ``j`` is ``[[1, 0], [−r̃_j, 1]]`` for the offset ``r_j`` (3,) of grasp ``j``, world.
    """
    zero_fill(W)
    for j in range(offsets.shape[0]):
        r = offsets[j]
        B = W[6 * j:6 * j + 6]
        for k in range(6):
            B[k, k] = 1.0
        B[3, 1] = r[2]
        B[3, 2] = -r[1]
        B[4, 0] = -r[2]
        B[4, 2] = r[0]
        B[5, 0] = r[1]
        B[5, 1] = -r[0]


@jit
def closure_errors_into(arms, ee_R, ee_p, R_o, p_o, out):
    """Closure error (m, 6) of each arm: ``[log(R_g R_eᵀ); p_g − p_e]``, world frame (rad, m).

    ``(R_g, p_g) = (R_o G_R, p_o + R_o G_p)`` is the pose the grasp implies for the EE.
    """
    Rg = np.empty((3, 3))
    M = np.empty((3, 3))
    for j in range(arms.shape[0]):
        G = arms[j].grasp_R
        t = arms[j].grasp_p
        Re = ee_R[j]
        matmul3_into(R_o, G, Rg)
        matmul3_abt_into(Rg, Re, M)
        w = so3_log(M)
        for a in range(3):
            out[j, a] = w[a]
            out[j, 3 + a] = (p_o[a] + R_o[a, 0] * t[0] + R_o[a, 1] * t[1] + R_o[a, 2] * t[2]
                             - ee_p[j, a])


@jit
def payload_twist(ee_V0, ee_p0, p_o):
    """Payload twist ``[ω; v_com]`` (6,), world, from arm 0's EE twist (6,) and position (3,)."""
    V = ee_V0.copy()
    d0, d1, d2 = p_o[0] - ee_p0[0], p_o[1] - ee_p0[1], p_o[2] - ee_p0[2]
    w0, w1, w2 = ee_V0[0], ee_V0[1], ee_V0[2]
    V[3] += w1 * d2 - w2 * d1
    V[4] += w2 * d0 - w0 * d2
    V[5] += w0 * d1 - w1 * d0
    return V


@jit
def payload_world_inertia(system, R_o):
    """Payload rotational inertia about its COM in world axes (3, 3), kg·m²: ``R I Rᵀ``."""
    out = np.empty((3, 3))
    congruence3_into(R_o, system[0].payload_inertia, out)
    return out


@jit
def payload_bias(system, I_world, omega):
    """Bias ``b_o = [ω × I ω; −m g]`` of ``M_o a_o + b_o = Wᵀ f_e`` (Eq. 17–18), world frame."""
    s = system[0]
    b = np.empty(6)
    w0, w1, w2 = omega[0], omega[1], omega[2]
    l0 = I_world[0, 0] * w0 + I_world[0, 1] * w1 + I_world[0, 2] * w2     # I ω
    l1 = I_world[1, 0] * w0 + I_world[1, 1] * w1 + I_world[1, 2] * w2
    l2 = I_world[2, 0] * w0 + I_world[2, 1] * w1 + I_world[2, 2] * w2
    b[0] = w1 * l2 - w2 * l1
    b[1] = w2 * l0 - w0 * l2
    b[2] = w0 * l1 - w1 * l0
    for k in range(3):
        b[3 + k] = -s.payload_mass * s.gravity[k]
    return b


@jit
def payload_terms(arms, system, ee_R, ee_p, ee_V):
    """Payload quantities at one state: ``(R_o, p_o, offsets (m,3), I_o (3,3), v_o, b_o)``."""
    R_o, p_o = payload_pose(arms, ee_R, ee_p)
    offsets = np.empty((arms.shape[0], 3))
    grasp_offsets_into(arms, R_o, offsets)
    I_o = payload_world_inertia(system, R_o)
    v_o = payload_twist(ee_V[0], ee_p[0], p_o)
    return R_o, p_o, offsets, I_o, v_o, payload_bias(system, I_o, v_o[:3])


@jit
def payload_acceleration_into(ee_acc0, ee_V0, ee_p0, p_o, a):
    """Payload ``[ω̇; a_com]`` (6,) carried rigidly by arm 0's EE (classical acceleration of the COM)."""
    w = ee_V0[:3]
    wd = ee_acc0[:3]
    d0, d1, d2 = p_o[0] - ee_p0[0], p_o[1] - ee_p0[1], p_o[2] - ee_p0[2]
    x0, x1, x2 = w[1] * d2 - w[2] * d1, w[2] * d0 - w[0] * d2, w[0] * d1 - w[1] * d0   # ω × d
    for k in range(3):
        a[k] = ee_acc0[k]
    a[3] = ee_acc0[3] + wd[1] * d2 - wd[2] * d1 + w[1] * x2 - w[2] * x1
    a[4] = ee_acc0[4] + wd[2] * d0 - wd[0] * d2 + w[2] * x0 - w[0] * x2
    a[5] = ee_acc0[5] + wd[0] * d1 - wd[1] * d0 + w[0] * x1 - w[1] * x0


@jit
def payload_wrench_into(system, I_o, a_o, b_o, f):
    """``f_o = M_o a_o + b_o`` (6,), Eq. 17, world frame at the COM, into ``f``."""
    for k in range(3):
        f[k] = b_o[k] + I_o[k, 0] * a_o[0] + I_o[k, 1] * a_o[1] + I_o[k, 2] * a_o[2]
        f[3 + k] = b_o[3 + k] + system[0].payload_mass * a_o[3 + k]


@jit
def payload_mass_matrix(system, I_world):
    """``M_o = diag(I_world, m 1)`` (6, 6) of Eq. 17, world frame, about the COM."""
    M = np.zeros((6, 6))
    for k in range(3):
        for l in range(3):
            M[k, l] = I_world[k, l]
        M[3 + k, 3 + k] = system[0].payload_mass
    return M


@jit
def carried_pose(system, arms, ee_R, ee_p):
    """``(R_o, p_o)`` of the payload carried by arm 0 (:func:`payload_pose`), or the identity
    pose when the system has no payload."""
    if system[0].has_payload:
        return payload_pose(arms, ee_R, ee_p)
    return np.eye(3), np.zeros(3)
