"""Forward kinematics, link velocities and end-effector Jacobians (paper Eq. 1–4).

Body ``i`` has the transform ``(E[i], r[i])`` from its parent's coordinates (RBDA §2.8):
``E[i]`` rotates parent coordinates into body ``i`` coordinates and ``r[i]`` is body ``i``'s
origin in the parent frame. World poses are ``(Rw[i], pw[i])``: body → world rotation and
origin in the world frame. Link velocities ``v[i] = [ω; v_o]`` are in body coordinates
(the paper's ``ⁱV``); end-effector twists are in world coordinates (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.model.compiled import REVOLUTE
from coopdyn.spatial.linalg3 import (
    cross3_add_into, matmul3_into, matmul3_transpose_into, matvec3_add_into,
)
from coopdyn.spatial.motion import motion_transform_into
from coopdyn.spatial.rotation import axis_angle_into


@jit
def joint_transforms_into(bodies, q, E, r):
    """Parent → body transforms ``(E, r)`` at joint positions ``q`` (n,)."""
    Rj = np.empty((3, 3))
    for i in range(bodies.shape[0]):
        b = bodies[i]
        if b.joint_type == REVOLUTE:
            axis_angle_into(b.axis, q[i], Rj)
            matmul3_transpose_into(b.placement_R, Rj, E[i])   # E = (R_placement R_joint)ᵀ
            r[i] = b.placement_p
        else:
            E[i] = b.placement_R.T
            for k in range(3):
                r[i, k] = b.placement_p[k]
            matvec3_add_into(b.placement_R, b.axis, q[i], r[i])


@jit
def world_poses_into(bodies, E, r, Rb, pb, Rw, pw):
    """World poses ``(Rw, pw)`` of all bodies from the base pose ``(Rb, pb)``."""
    for i in range(bodies.shape[0]):
        p = bodies[i].parent
        Rp = Rb if p < 0 else Rw[p]
        pp = pb if p < 0 else pw[p]
        for a in range(3):
            for c in range(3):
                Rw[i, a, c] = Rp[a, 0] * E[i, c, 0] + Rp[a, 1] * E[i, c, 1] + Rp[a, 2] * E[i, c, 2]
            pw[i, a] = pp[a]
        matvec3_add_into(Rp, r[i], 1.0, pw[i])


@jit
def ee_poses_into(arms, Rw, pw, ee_R, ee_p):
    """End-effector world poses ``T_w_e = T_w_last · T_tool``."""
    for j in range(arms.shape[0]):
        a = arms[j]
        matmul3_into(Rw[a.last], a.tool_R, ee_R[j])
        ee_p[j] = pw[a.last]
        matvec3_add_into(Rw[a.last], a.tool_p, 1.0, ee_p[j])


@jit
def forward_kinematics(bodies, arms, q, Rb, pb):
    """All frames at ``q``: returns ``(E, r, Rw, pw, ee_R, ee_p)``.

    E (n,3,3), r (n,3) parent → body transforms; Rw (n,3,3), pw (n,3) body poses in the
    world (m); ee_R (m,3,3), ee_p (m,3) end-effector poses in the world (m).
    """
    n = bodies.shape[0]
    E = np.empty((n, 3, 3))
    r = np.empty((n, 3))
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    ee_R = np.empty((arms.shape[0], 3, 3))
    ee_p = np.empty((arms.shape[0], 3))
    joint_transforms_into(bodies, q, E, r)
    world_poses_into(bodies, E, r, Rb, pb, Rw, pw)
    ee_poses_into(arms, Rw, pw, ee_R, ee_p)
    return E, r, Rw, pw, ee_R, ee_p


@jit
def add_joint_motion(joint_type, axis, rate, out):
    """``out += S rate``: ``S = [axis; 0]`` (revolute) or ``[0; axis]`` (prismatic), body frame."""
    o = 0 if joint_type == REVOLUTE else 3
    for k in range(3):
        out[o + k] += axis[k] * rate


@jit
def body_velocities_into(bodies, E, r, Vb, qd, xi, v):
    """Link velocities (Eq. 1): ``v[i] = X_i v[parent] + S_i q̇_i + ξ_i``, body coordinates.

    Vb (6,) base twist, body frame; qd (n,); xi (n,6) joint motion outside ``Φ q̇`` in
    body coordinates, or an empty (0,6) array for none; v (n,6) output, rad/s and m/s.
    """
    use_xi = xi.shape[0] > 0
    for i in range(bodies.shape[0]):
        b = bodies[i]
        vp = Vb if b.parent < 0 else v[b.parent]
        motion_transform_into(E[i], r[i], vp, v[i])
        add_joint_motion(b.joint_type, b.axis, qd[i], v[i])
        if use_xi:
            for k in range(6):
                v[i, k] += xi[i, k]


@jit
def ee_twists_into(arms, Rw, v, ee_V):
    """End-effector twists (Eq. 3) ``[ω; v_e]`` in world coordinates from body velocities."""
    for j in range(arms.shape[0]):
        a = arms[j]
        vl = v[a.last]
        u = np.empty(3)
        for k in range(3):
            u[k] = vl[3 + k]
        cross3_add_into(vl[:3], a.tool_p, 1.0, u)          # v_o + ω × p_tool
        R = Rw[a.last]
        for k in range(3):
            ee_V[j, k] = R[k, 0] * vl[0] + R[k, 1] * vl[1] + R[k, 2] * vl[2]
            ee_V[j, 3 + k] = R[k, 0] * u[0] + R[k, 1] * u[1] + R[k, 2] * u[2]


@jit
def base_twist_map_into(Rb, pb, point, out):
    """6×6 map from the base twist (body frame) to the world twist of a point rigidly on the base.

    ``[[Rb, 0], [−(point − pb)~ Rb, Rb]]``: the ``J_b`` block of Eq. 3 at ``point`` (3,), world.
    """
    for c in range(3):
        for k in range(3):
            out[k, c] = Rb[k, c]
            out[3 + k, 3 + c] = Rb[k, c]
            out[k, 3 + c] = 0.0
        d0, d1, d2 = point[0] - pb[0], point[1] - pb[1], point[2] - pb[2]
        z0, z1, z2 = Rb[0, c], Rb[1, c], Rb[2, c]
        out[3, c] = z1 * d2 - z2 * d1
        out[4, c] = z2 * d0 - z0 * d2
        out[5, c] = z0 * d1 - z1 * d0


@jit
def ee_jacobians_into(bodies, arms, Rb, pb, Rw, pw, ee_p, Jb, Jq):
    """End-effector Jacobians (Eq. 3–4), world frame, at each EE origin.

    Jb (6m, 6) maps the base twist (body frame); Jq (6m, n) maps ``q̇``. Rows of arm ``j``
    are ``6j : 6j+6``; only the arm's own joints have non-zero columns.
    """
    Jq[:, :] = 0.0
    for j in range(arms.shape[0]):
        pe = ee_p[j]
        base_twist_map_into(Rb, pb, pe, Jb[6 * j:6 * j + 6])
        i = arms[j].last
        while i >= 0:
            b = bodies[i]
            z = np.empty(3)
            for k in range(3):
                z[k] = Rw[i, k, 0] * b.axis[0] + Rw[i, k, 1] * b.axis[1] + Rw[i, k, 2] * b.axis[2]
            col = Jq[6 * j:6 * j + 6, i]
            if b.joint_type == REVOLUTE:
                d = pe - pw[i]
                for k in range(3):
                    col[k] = z[k]
                col[3] = z[1] * d[2] - z[2] * d[1]
                col[4] = z[2] * d[0] - z[0] * d[2]
                col[5] = z[0] * d[1] - z[1] * d[0]
            else:
                for k in range(3):
                    col[3 + k] = z[k]
            i = b.parent
