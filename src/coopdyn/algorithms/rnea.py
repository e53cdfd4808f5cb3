"""Recursive Newton–Euler inverse dynamics of the tree, with end-effector wrenches (RBDA Table 5.1).

Gravity enters as a fictitious base acceleration ``a_b − [0; R_bᵀ g]`` (RBDA §5.3), so the
link accelerations inside the recursion are shifted by the uniform gravity field. The
payload is not part of the tree; its reaction ``−f_e`` acts on the end-effectors.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.crba import joint_force
from coopdyn.algorithms.kinematics import add_joint_motion
from coopdyn.spatial.inertia import rigid_inertia_apply_into
from coopdyn.spatial.linalg3 import matTvec3_into
from coopdyn.spatial.motion import (
    cross_force_into, cross_motion_into, force_transform_transpose_into, motion_transform_into,
)


@jit
def gravity_shifted_base_acceleration(system, Rb, base_acc):
    """``a_b − [0; R_bᵀ g]`` (6,): the base acceleration that folds gravity into the recursion."""
    a0 = base_acc.copy()
    g = system[0].gravity
    for k in range(3):
        a0[3 + k] -= Rb[0, k] * g[0] + Rb[1, k] * g[1] + Rb[2, k] * g[2]
    return a0


@jit
def accelerations_into(bodies, E, r, v, a0, qd, qdd, a):
    """Link spatial accelerations (body frame): ``a_i = X_i a_p + S_i q̈_i + v_i × S_i q̇_i``."""
    Sqd = np.empty(6)
    c = np.empty(6)
    for i in range(bodies.shape[0]):
        b = bodies[i]
        ap = a0 if b.parent < 0 else a[b.parent]
        motion_transform_into(E[i], r[i], ap, a[i])
        add_joint_motion(b.joint_type, b.axis, qdd[i], a[i])
        Sqd[:] = 0.0
        add_joint_motion(b.joint_type, b.axis, qd[i], Sqd)
        cross_motion_into(v[i], Sqd, c)
        a[i] += c


@jit
def ee_wrench_to_tip_into(arms, Rw, ee_f, j, scale, out):
    """``out += scale · f_e[j]`` expressed on arm ``j``'s last body: body frame, about its origin.

    ``f_e[j]`` (6,) ``[n; f]`` is world frame about the EE origin.
    """
    R = Rw[arms[j].last]
    p = arms[j].tool_p
    n = np.empty(3)
    f = np.empty(3)
    matTvec3_into(R, ee_f[j, :3], n)
    matTvec3_into(R, ee_f[j, 3:], f)
    out[0] += scale * (n[0] + p[1] * f[2] - p[2] * f[1])
    out[1] += scale * (n[1] + p[2] * f[0] - p[0] * f[2])
    out[2] += scale * (n[2] + p[0] * f[1] - p[1] * f[0])
    out[3] += scale * f[0]
    out[4] += scale * f[1]
    out[5] += scale * f[2]


@jit
def rigid_body_force_into(m, h, Ibar, v, a, out):
    """``out = I a + v ×* I v``: the net force of one rigid body (RBDA eq. 5.9)."""
    Iv = np.empty(6)
    c = np.empty(6)
    rigid_inertia_apply_into(m, h, Ibar, a, out)
    rigid_inertia_apply_into(m, h, Ibar, v, Iv)
    cross_force_into(v, Iv, c)
    out += c


@jit
def rnea_sweep(bodies, arms, system, E, r, Rw, Vb, a0, v, a, ee_f, tau):
    """Body forces and the inward sweep: joint forces ``tau`` (n,) and the base wrench (6,).

    ``a`` are the (gravity-shifted) link accelerations, ``a0`` the shifted base acceleration.
    ``ee_f`` (m, 6) or (0, 6). Returns the wrench the base needs, base frame at its origin
    (for a fixed base: the wrench the mount must supply).
    """
    n = bodies.shape[0]
    s = system[0]
    f = np.empty((n, 6))
    for i in range(n):
        b = bodies[i]
        rigid_body_force_into(b.mass, b.h, b.Ibar, v[i], a[i], f[i])
    for j in range(ee_f.shape[0]):       # f_i − f_ext with f_ext = −f_e on the tip
        ee_wrench_to_tip_into(arms, Rw, ee_f, j, 1.0, f[arms[j].last])
    fb = np.zeros(6)
    if not s.fixed_base:
        rigid_body_force_into(s.base_mass, s.base_h, s.base_Ibar, Vb, a0, fb)
    g = np.empty(6)
    for i in range(n - 1, -1, -1):
        b = bodies[i]
        tau[i] = joint_force(b.joint_type, b.axis, f[i])
        force_transform_transpose_into(E[i], r[i], f[i], g)
        if b.parent < 0:
            fb += g
        else:
            f[b.parent] += g
    return fb


@jit
def rnea(bodies, arms, system, E, r, Rw, Rb, Vb, v, qd, qdd, base_acc, ee_f):
    """Inverse dynamics of the tree: ``[f_b; τ] = H ν̇ + C + Jᵀ f_e``.

    Vb (6,) base twist, base_acc (6,) its time derivative (zeros for a fixed base), v (n,6)
    link velocities, qd, qdd (n,), ee_f (m,6) EE wrenches on the payload or (0,6).
    Returns ``(base wrench (6,) base frame, τ (n,))``.
    """
    n = bodies.shape[0]
    a0 = gravity_shifted_base_acceleration(system, Rb, base_acc)
    a = np.empty((n, 6))
    accelerations_into(bodies, E, r, v, a0, qd, qdd, a)
    tau = np.empty(n)
    fb = rnea_sweep(bodies, arms, system, E, r, Rw, Vb, a0, v, a, ee_f, tau)
    return fb, tau


@jit
def ee_accelerations_into(arms, Rw, v, a, out):
    """EE classical accelerations (m, 6) ``[ω̇; a_e]``, world, from tip spatial accelerations.

    For the EE point ``p`` on the tip body: ``a_e = a_o + ω̇ × p + ω × (v_o + ω × p)``
    (body frame), then rotated to the world.
    """
    u = np.empty(3)
    w = np.empty(3)
    for j in range(arms.shape[0]):
        k = arms[j].last
        p = arms[j].tool_p
        vk = v[k]
        ak = a[k]
        for c in range(3):
            u[c] = vk[3 + c]
        u[0] += vk[1] * p[2] - vk[2] * p[1]          # v_p = v_o + ω × p
        u[1] += vk[2] * p[0] - vk[0] * p[2]
        u[2] += vk[0] * p[1] - vk[1] * p[0]
        w[0] = ak[3] + ak[1] * p[2] - ak[2] * p[1] + vk[1] * u[2] - vk[2] * u[1]
        w[1] = ak[4] + ak[2] * p[0] - ak[0] * p[2] + vk[2] * u[0] - vk[0] * u[2]
        w[2] = ak[5] + ak[0] * p[1] - ak[1] * p[0] + vk[0] * u[1] - vk[1] * u[0]
        R = Rw[k]
        for c in range(3):
            out[j, c] = R[c, 0] * ak[0] + R[c, 1] * ak[1] + R[c, 2] * ak[2]
            out[j, 3 + c] = R[c, 0] * w[0] + R[c, 1] * w[1] + R[c, 2] * w[2]
