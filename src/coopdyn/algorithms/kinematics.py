"""Forward kinematics, link velocities and end-effector Jacobians (paper Eq. 1–4).

Body ``i`` has the transform ``(E[i], r[i])`` from its parent's coordinates (RBDA §2.8):
``E[i]`` rotates parent coordinates into body ``i`` coordinates and ``r[i]`` is body ``i``'s
origin in the parent frame. World poses are ``(Rw[i], pw[i])``: body → world rotation and
origin in the world frame. Joint axes are the body z axes (the compiled model aligns them),
so the motion subspace is ``S = e_z`` (index 2, revolute) or ``e_{v,z}`` (index 5,
prismatic). Link velocities ``v[i] = [ω; v_o]`` are in body coordinates (the paper's
``ⁱV``); end-effector twists are in world coordinates (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.spatial.linalg3 import matmul3_into, zero_fill
from coopdyn.spatial.motion import motion_transform_into
from coopdyn.spatial.rotation import normalized_quat_to_rotation
from coopdyn.model.compiled import REVOLUTE


@jit_inline
def axis_index(joint_type):
    """Index of the joint's motion in a 6-vector: 2 (``ω_z``, revolute) or 5 (``v_z``, prismatic)."""
    return 2 if joint_type == REVOLUTE else 5


@jit
def base_rotation(quat):
    """Base → world rotation (3, 3) from the base quaternion ``[x, y, z, w]`` (normalised here)."""
    return normalized_quat_to_rotation(quat)


@jit
def joint_transforms_into(bodies, q, E, r):
    """Parent → body transforms ``(E, r)`` at joint positions ``q`` (n,).

    ``R_{p,i} = P_i Rot_z(q_i)`` (revolute) or ``P_i`` with ``r = p_i + P_i e_z q_i``
    (prismatic), and ``E = R_{p,i}ᵀ``.
    """
    for i in range(bodies.shape[0]):
        b = bodies[i]
        P = b.placement_R
        p = b.placement_p
        if b.joint_type == REVOLUTE:
            c = np.cos(q[i])
            s = np.sin(q[i])
            for k in range(3):
                E[i, 0, k] = c * P[k, 0] + s * P[k, 1]
                E[i, 1, k] = c * P[k, 1] - s * P[k, 0]
                E[i, 2, k] = P[k, 2]
                r[i, k] = p[k]
        else:
            for k in range(3):
                E[i, 0, k] = P[k, 0]
                E[i, 1, k] = P[k, 1]
                E[i, 2, k] = P[k, 2]
                r[i, k] = p[k] + P[k, 2] * q[i]


@jit
def world_poses_into(bodies, E, r, Rb, pb, Rw, pw):
    """World poses ``(Rw, pw)`` of all bodies from the base pose ``(Rb, pb)``."""
    for i in range(bodies.shape[0]):
        p = bodies[i].parent
        Ei = E[i]
        ri = r[i]
        for a in range(3):       # the parent's rows as scalars (see world_frames_into)
            if p < 0:
                r0, r1, r2, o = Rb[a, 0], Rb[a, 1], Rb[a, 2], pb[a]
            else:
                r0, r1, r2, o = Rw[p, a, 0], Rw[p, a, 1], Rw[p, a, 2], pw[p, a]
            for c in range(3):
                Rw[i, a, c] = r0 * Ei[c, 0] + r1 * Ei[c, 1] + r2 * Ei[c, 2]
            pw[i, a] = o + r0 * ri[0] + r1 * ri[1] + r2 * ri[2]


@jit
def ee_poses_into(arms, Rw, pw, ee_R, ee_p):
    """End-effector world poses ``T_w_e = T_w_last · T_tool``."""
    for j in range(arms.shape[0]):
        a = arms[j]
        R = Rw[a.last]
        T = a.tool_R
        t = a.tool_p
        matmul3_into(R, T, ee_R[j])
        for i in range(3):
            ee_p[j, i] = pw[a.last, i] + R[i, 0] * t[0] + R[i, 1] * t[1] + R[i, 2] * t[2]


@jit
def frames_into(bodies, arms, q, Rb, pb, E, r, Rw, pw, ee_R, ee_p):
    """All frames at ``q``: transforms, body and end-effector poses, into the given arrays."""
    joint_transforms_into(bodies, q, E, r)
    world_poses_into(bodies, E, r, Rb, pb, Rw, pw)
    ee_poses_into(arms, Rw, pw, ee_R, ee_p)


@jit_inline
def world_frames_into(bodies, arms, q, Rb, pb, Rw, pw, ee_R, ee_p):
    """World poses of all bodies and end-effectors directly: ``R_i = R_p P_i Rot_z(q_i)``.

    The same poses as :func:`frames_into` without keeping the parent transforms. The parent's
    rows are read as scalars: choosing between two arrays would cost reference counting.
    """
    for i in range(bodies.shape[0]):
        b = bodies[i]
        p = b.parent
        P = b.placement_R
        t = b.placement_p
        revolute = b.joint_type == REVOLUTE
        c = np.cos(q[i]) if revolute else 1.0
        s = np.sin(q[i]) if revolute else 0.0
        slide = 0.0 if revolute else q[i]
        for a in range(3):       # T = R_p P (world axes of the joint frame at q = 0), then Rot_z(q)
            if p < 0:
                r0, r1, r2, o = Rb[a, 0], Rb[a, 1], Rb[a, 2], pb[a]
            else:
                r0, r1, r2, o = Rw[p, a, 0], Rw[p, a, 1], Rw[p, a, 2], pw[p, a]
            T0 = r0 * P[0, 0] + r1 * P[1, 0] + r2 * P[2, 0]
            T1 = r0 * P[0, 1] + r1 * P[1, 1] + r2 * P[2, 1]
            T2 = r0 * P[0, 2] + r1 * P[1, 2] + r2 * P[2, 2]
            pw[i, a] = o + r0 * t[0] + r1 * t[1] + r2 * t[2] + T2 * slide
            Rw[i, a, 0] = c * T0 + s * T1
            Rw[i, a, 1] = c * T1 - s * T0
            Rw[i, a, 2] = T2
    ee_poses_into(arms, Rw, pw, ee_R, ee_p)


@jit_inline
def world_frames(bodies, arms, q, Rb, pb):
    """:func:`world_frames_into` into new arrays: ``(Rw (n,3,3), pw (n,3), ee_R (m,3,3), ee_p (m,3))``."""
    n = bodies.shape[0]
    m = arms.shape[0]
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    ee_R = np.empty((m, 3, 3))
    ee_p = np.empty((m, 3))
    world_frames_into(bodies, arms, q, Rb, pb, Rw, pw, ee_R, ee_p)
    return Rw, pw, ee_R, ee_p


@jit
def forward_kinematics(bodies, arms, q, Rb, pb):
    """All frames at ``q``: returns ``(E, r, Rw, pw, ee_R, ee_p)``.

    E (n,3,3), r (n,3) parent → body transforms; Rw (n,3,3), pw (n,3) body poses in the
    world (m); ee_R (m,3,3), ee_p (m,3) end-effector poses in the world (m).
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    E = np.empty((n, 3, 3))
    r = np.empty((n, 3))
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    ee_R = np.empty((m, 3, 3))
    ee_p = np.empty((m, 3))
    frames_into(bodies, arms, q, Rb, pb, E, r, Rw, pw, ee_R, ee_p)
    return E, r, Rw, pw, ee_R, ee_p


@jit_inline
def transform_force_to_parent(E, r, f, out, scale):
    """``out += scale · Xᵀ f`` (RBDA eq. 2.25): ``[Eᵀ n + r × Eᵀ f; Eᵀ f]``."""
    fx = E[0, 0] * f[3] + E[1, 0] * f[4] + E[2, 0] * f[5]
    fy = E[0, 1] * f[3] + E[1, 1] * f[4] + E[2, 1] * f[5]
    fz = E[0, 2] * f[3] + E[1, 2] * f[4] + E[2, 2] * f[5]
    nx = E[0, 0] * f[0] + E[1, 0] * f[1] + E[2, 0] * f[2] + r[1] * fz - r[2] * fy
    ny = E[0, 1] * f[0] + E[1, 1] * f[1] + E[2, 1] * f[2] + r[2] * fx - r[0] * fz
    nz = E[0, 2] * f[0] + E[1, 2] * f[1] + E[2, 2] * f[2] + r[0] * fy - r[1] * fx
    out[0] += scale * nx
    out[1] += scale * ny
    out[2] += scale * nz
    out[3] += scale * fx
    out[4] += scale * fy
    out[5] += scale * fz


@jit
def body_velocities_into(bodies, E, r, Vb, qd, xi, v):
    """Link velocities (Eq. 1): ``v[i] = X_i v[parent] + S_i q̇_i + ξ_i``, body coordinates.

    Vb (6,) base twist, body frame; qd (n,); xi (n,6) joint motion outside ``Φ q̇`` in
    body coordinates, or an empty (0,6) array for none; v (n,6) output, rad/s and m/s.
    """
    use_xi = xi.shape[0] > 0
    vp = np.empty(6)                     # the parent's velocity, copied: no chosen view
    for i in range(bodies.shape[0]):
        b = bodies[i]
        for k in range(6):
            vp[k] = Vb[k] if b.parent < 0 else v[b.parent, k]
        motion_transform_into(E[i], r[i], vp, v[i])
        v[i, axis_index(b.joint_type)] += qd[i]
        if use_xi:
            for k in range(6):
                v[i, k] += xi[i, k]


@jit_inline
def base_twist_map_into(Rb, pb, point, out):
    """6×6 map from the base twist (body frame) to the world twist of a point rigidly on the base.

    ``[[Rb, 0], [−(point − pb)~ Rb, Rb]]``: the ``J_b`` block of Eq. 3 at ``point`` (3,), world.
    """
    d0, d1, d2 = point[0] - pb[0], point[1] - pb[1], point[2] - pb[2]
    for c in range(3):
        z0, z1, z2 = Rb[0, c], Rb[1, c], Rb[2, c]
        for k in range(3):
            out[k, c] = Rb[k, c]
            out[3 + k, 3 + c] = Rb[k, c]
            out[k, 3 + c] = 0.0
        out[3, c] = z1 * d2 - z2 * d1
        out[4, c] = z2 * d0 - z0 * d2
        out[5, c] = z0 * d1 - z1 * d0


@jit
def ee_jacobians_into(bodies, arms, Rb, pb, Rw, pw, ee_p, Jb, Jq):
    """End-effector Jacobians (Eq. 3–4), world frame, at each EE origin.

    Jb (6m, 6) maps the base twist (body frame); Jq (6m, n) maps ``q̇``. Rows of arm ``j``
    are ``6j : 6j+6``; only the arm's own joints have non-zero columns. The joint axis in
    the world is the body's z column ``Rw[i][:, 2]``.
    """
    zero_fill(Jq)
    for j in range(arms.shape[0]):
        pe = ee_p[j]
        o = 6 * j
        base_twist_map_into(Rb, pb, pe, Jb[o:o + 6])
        i = arms[j].last
        while i >= 0:
            z0, z1, z2 = Rw[i, 0, 2], Rw[i, 1, 2], Rw[i, 2, 2]
            if bodies[i].joint_type == REVOLUTE:
                d0, d1, d2 = pe[0] - pw[i, 0], pe[1] - pw[i, 1], pe[2] - pw[i, 2]
                Jq[o, i], Jq[o + 1, i], Jq[o + 2, i] = z0, z1, z2
                Jq[o + 3, i] = z1 * d2 - z2 * d1
                Jq[o + 4, i] = z2 * d0 - z0 * d2
                Jq[o + 5, i] = z0 * d1 - z1 * d0
            else:
                Jq[o + 3, i], Jq[o + 4, i], Jq[o + 5, i] = z0, z1, z2
            i = bodies[i].parent
