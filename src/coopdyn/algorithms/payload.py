"""The held payload: its pose and twist from the first arm, the grasp map (Eq. 16),
closure errors, and its Newton–Euler equation (Eq. 17–18).

The payload frame's origin is its centre of mass. Payload twists are world-frame
``[ω; v_com]`` and accelerations their time derivative ``[ω̇; a_com]`` (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.spatial.linalg3 import cross3_add_into, matvec3_add_into
from coopdyn.spatial.pose import homogeneous, pose_error


@jit
def payload_pose(arms, ee_R, ee_p):
    """Payload pose ``T_w_o = T_w_e0 · G_0⁻¹`` from arm 0 → (R_o (3,3), p_o (3,) m), world."""
    g = arms[0]
    R_o = ee_R[0] @ g.grasp_R.T
    p_o = ee_p[0] - R_o @ g.grasp_p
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
    W[:, :] = 0.0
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
    """Closure error (m, 6) of each arm: ``pose_error(T_ej, T_w_o G_j)``, world frame (rad, m)."""
    T_o = homogeneous(R_o, p_o)
    for j in range(arms.shape[0]):
        a = arms[j]
        target = T_o @ homogeneous(a.grasp_R, a.grasp_p)
        out[j] = pose_error(homogeneous(ee_R[j], ee_p[j]), target)


@jit
def payload_twist(ee_V0, ee_p0, p_o):
    """Payload twist ``[ω; v_com]`` (6,), world, from arm 0's EE twist (6,) and position (3,)."""
    V = ee_V0.copy()
    d = p_o - ee_p0
    cross3_add_into(ee_V0[:3], d, 1.0, V[3:])
    return V


@jit
def payload_world_inertia(system, R_o):
    """Payload rotational inertia about its COM in world axes (3, 3), kg·m²."""
    return R_o @ system[0].payload_inertia @ R_o.T


@jit
def payload_bias(system, I_world, omega):
    """Bias ``b_o = [ω × I ω; −m g]`` of ``M_o a_o + b_o = Wᵀ f_e`` (Eq. 17–18), world frame."""
    s = system[0]
    b = np.empty(6)
    Iw = I_world @ omega
    b[0] = omega[1] * Iw[2] - omega[2] * Iw[1]
    b[1] = omega[2] * Iw[0] - omega[0] * Iw[2]
    b[2] = omega[0] * Iw[1] - omega[1] * Iw[0]
    for k in range(3):
        b[3 + k] = -s.payload_mass * s.gravity[k]
    return b


@jit
def payload_mass_matrix(system, I_world):
    """``M_o = diag(I_world, m 1)`` (6, 6) of Eq. 17, world frame, about the COM."""
    M = np.zeros((6, 6))
    M[:3, :3] = I_world
    for k in range(3):
        M[3 + k, 3 + k] = system[0].payload_mass
    return M
