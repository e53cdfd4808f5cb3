"""Articulated-body algorithm: O(n) forward dynamics of the tree (RBDA Tables 7.1 and 9.6).

Floating base: the base's articulated inertia absorbs the whole tree and its acceleration
is solved at the root. Gravity: a uniform field changes no relative motion, so the
recursion runs gravity-free and the base acceleration is shifted by ``[0; R_bᵀ g]`` at the
end; a fixed base uses the fictitious acceleration ``−[0; R_bᵀ g]`` (RBDA §5.3).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.kinematics import add_joint_motion
from coopdyn.algorithms.rnea import ee_wrench_to_tip_into, gravity_shifted_base_acceleration
from coopdyn.spatial.inertia import (
    articulated_inertia_to_parent_add, rigid_inertia_apply_into, rigid_inertia_matrix_into,
)
from coopdyn.spatial.motion import (
    cross_force_into, cross_motion_into, force_transform_transpose_into, motion_transform_into,
)


@jit
def _joint_axis(b, S):
    S[:] = 0.0
    add_joint_motion(b.joint_type, b.axis, 1.0, S)


@jit
def aba(bodies, arms, system, E, r, Rw, Rb, Vb, v, qd, tau, base_wrench, ee_f):
    """Forward dynamics of the tree: ``ν̇ = H⁻¹ ([f_b; τ] − C − Jᵀ f_e)``.

    Vb (6,) base twist; v (n,6) link velocities; qd, tau (n,); base_wrench (6,) base frame
    (ignored for a fixed base); ee_f (m,6) EE wrenches on the payload, world, or (0,6).
    Returns ``(base_acc (6,) — zeros for a fixed base, qdd (n,))``.
    """
    n = bodies.shape[0]
    s = system[0]
    IA = np.empty((n, 6, 6))
    pA = np.empty((n, 6))
    c = np.empty((n, 6))
    U = np.empty((n, 6))
    D = np.empty(n)
    u = np.empty(n)
    S = np.empty(6)
    tmp = np.empty(6)
    for i in range(n):                                     # pass 1: velocity terms
        b = bodies[i]
        _joint_axis(b, S)
        cross_motion_into(v[i], S * qd[i], c[i])
        rigid_inertia_matrix_into(b.mass, b.h, b.Ibar, IA[i])
        rigid_inertia_apply_into(b.mass, b.h, b.Ibar, v[i], tmp)
        cross_force_into(v[i], tmp, pA[i])
    for j in range(ee_f.shape[0]):                         # f_ext = −f_e on each tip
        ee_wrench_to_tip_into(arms, Rw, ee_f, j, 1.0, pA[arms[j].last])
    IA0 = np.zeros((6, 6))
    pA0 = np.zeros(6)
    if not s.fixed_base:
        rigid_inertia_matrix_into(s.base_mass, s.base_h, s.base_Ibar, IA0)
        rigid_inertia_apply_into(s.base_mass, s.base_h, s.base_Ibar, Vb, tmp)
        cross_force_into(Vb, tmp, pA0)
        pA0 -= base_wrench
    Ia = np.empty((6, 6))
    pa = np.empty(6)
    for i in range(n - 1, -1, -1):                         # pass 2: articulated inertias
        b = bodies[i]
        _joint_axis(b, S)
        U[i] = IA[i] @ S
        D[i] = S @ U[i]
        u[i] = tau[i] - S @ pA[i]
        Ia[:, :] = IA[i] - np.outer(U[i], U[i]) / D[i]
        pa[:] = pA[i] + Ia @ c[i] + U[i] * (u[i] / D[i])
        force_transform_transpose_into(E[i], r[i], pa, tmp)
        if b.parent < 0:
            articulated_inertia_to_parent_add(E[i], r[i], Ia, IA0)
            pA0 += tmp
        else:
            articulated_inertia_to_parent_add(E[i], r[i], Ia, IA[b.parent])
            pA[b.parent] += tmp
    if s.fixed_base:                                       # pass 3: accelerations
        a0 = gravity_shifted_base_acceleration(system, Rb, np.zeros(6))
    else:
        a0 = -np.linalg.solve(IA0, pA0)
    a = np.empty((n, 6))
    qdd = np.empty(n)
    for i in range(n):
        b = bodies[i]
        _joint_axis(b, S)
        ap = a0 if b.parent < 0 else a[b.parent]
        motion_transform_into(E[i], r[i], ap, a[i])
        a[i] += c[i]
        qdd[i] = (u[i] - U[i] @ a[i]) / D[i]
        a[i] += S * qdd[i]
    if s.fixed_base:
        return np.zeros(6), qdd
    return a0 - gravity_shifted_base_acceleration(system, Rb, np.zeros(6)), qdd
