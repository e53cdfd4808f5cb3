"""System momentum (paper Eq. 5) and kinetic energy, payload included.

Momentum is the world-frame spatial momentum about the world origin, ``[L; p]``. The
payload moves with arm 0's end-effector (DESIGN.md), so it joins the composite inertia
of every body on arm 0. ``P = A_b V_b + A_q q̇ (+ ξ terms)``, and ``A = [A_b, A_q]`` is
the momentum matrix (the centroidal momentum matrix, taken about the world origin).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.payload import carried_pose
from coopdyn.model.compiled import REVOLUTE
from coopdyn.spatial.inertia import (
    rigid_inertia_add, rigid_inertia_apply_into, rigid_inertia_to_parent_add,
)
from coopdyn.spatial.motion import motion_transform_inverse_into


@jit
def composite_world_inertias(bodies, arms, system, Rb, pb, Rw, pw, R_o, p_o):
    """Composite inertias about the world origin, world axes, as ``(m, h, Ī)`` triples.

    Returns ``(m (n+1,), h (n+1,3), Ibar (n+1,3,3))``: entry ``i < n`` is the subtree of body
    ``i`` (with the payload on arm 0's chain), entry ``n`` the whole system with the base.
    """
    n = bodies.shape[0]
    s = system[0]
    m = np.zeros(n + 1)
    h = np.zeros((n + 1, 3))
    Ib = np.zeros((n + 1, 3, 3))
    for i in range(n):
        b = bodies[i]
        m[i] = b.mass
        rigid_inertia_to_parent_add(b.mass, b.h, b.Ibar, Rw[i].T, pw[i], h[i], Ib[i])
    if s.has_payload:
        k = arms[0].last
        m[k] += s.payload_mass
        rigid_inertia_to_parent_add(s.payload_mass, np.zeros(3), s.payload_inertia, R_o.T, p_o,
                                    h[k], Ib[k])
    if not s.fixed_base:
        m[n] = s.base_mass
        rigid_inertia_to_parent_add(s.base_mass, s.base_h, s.base_Ibar, Rb.T, pb, h[n], Ib[n])
    for i in range(n - 1, -1, -1):
        p = bodies[i].parent
        t = n if p < 0 else p
        m[t] += m[i]
        rigid_inertia_add(h[i], Ib[i], h[t], Ib[t])
    return m, h, Ib


@jit
def momentum_matrix(bodies, arms, system, Rb, pb, Rw, pw, R_o, p_o):
    """Momentum matrix ``A`` (6, 6+n): ``P = A [V_b; q̇]``, world frame about the origin (Eq. 5).

    Columns 0–5 map the base twist (body frame); column ``6+k`` maps ``q̇_k``.
    Also returns the composite inertias of :func:`composite_world_inertias`.
    """
    n = bodies.shape[0]
    m, h, Ib = composite_world_inertias(bodies, arms, system, Rb, pb, Rw, pw, R_o, p_o)
    A = np.zeros((6, 6 + n))
    s = np.empty(6)
    for c in range(6):                      # base: X_{w←b} e_c, then the whole system
        s[:] = 0.0
        s[c] = 1.0
        motion_transform_inverse_into(Rb.T, pb, s.copy(), s)
        rigid_inertia_apply_into(m[n], h[n], Ib[n], s, A[:, c])
    for i in range(n):
        b = bodies[i]
        z = np.ascontiguousarray(Rw[i, :, 2])   # the joint axis in the world
        s[:] = 0.0
        if b.joint_type == REVOLUTE:        # world-coordinate axis [z; p × z]
            s[0], s[1], s[2] = z[0], z[1], z[2]
            s[3] = pw[i, 1] * z[2] - pw[i, 2] * z[1]
            s[4] = pw[i, 2] * z[0] - pw[i, 0] * z[2]
            s[5] = pw[i, 0] * z[1] - pw[i, 1] * z[0]
        else:
            s[3], s[4], s[5] = z[0], z[1], z[2]
        rigid_inertia_apply_into(m[i], h[i], Ib[i], s, A[:, 6 + i])
    return A, m, h, Ib


@jit
def momentum_matrix_about_base(bodies, arms, system, Rb, pb, Rw, pw, ee_R, ee_p):
    """:func:`momentum_matrix` with the momentum about the base origin ``p_b`` (world axes),
    and its composite inertias about ``p_b``: taken about a point on the system, ``A_b`` stays
    well conditioned however far the system is from the world origin (Eq. 6 solves with it).
    """
    n = bodies.shape[0]
    R_o, p_o = carried_pose(system, arms, ee_R, ee_p)
    pw_b = np.empty((n, 3))
    for i in range(n):
        for k in range(3):
            pw_b[i, k] = pw[i, k] - pb[k]
    return momentum_matrix(bodies, arms, system, Rb, np.zeros(3), Rw, pw_b, R_o, p_o - pb)


@jit
def prescribed_momentum(bodies, Rw, pw, m, h, Ib, xi):
    """Momentum (6,) of the joint motion ``ξ`` (n, 6), body coordinates: ``Σ I_k^c X_{w←k} ξ_k``."""
    P = np.zeros(6)
    s = np.empty(6)
    f = np.empty(6)
    for k in range(bodies.shape[0]):
        motion_transform_inverse_into(Rw[k].T, pw[k], xi[k], s)
        rigid_inertia_apply_into(m[k], h[k], Ib[k], s, f)
        P += f
    return P
