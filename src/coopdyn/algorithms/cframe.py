"""Base-centred, world-aligned coordinates ``C`` for the dynamics kernels.

``C`` has the world's axes and its origin at the base origin's current position: an
inertial frame at the instant, chosen so lever arms stay short. Every body's spatial
quantities are expressed in ``C``, so the transform between a body and its parent is the
identity (the price: axes and inertias are rotated into ``C`` once per evaluation). This
is the global-coordinate formulation of the recursive algorithms (RBDA §5.3, 7.3).

Per body ``i``: the joint's motion ``S_i = [z_i; d_i × z_i]`` (revolute) or ``[0; z_i]``
(prismatic), ``z_i`` the body z axis in the world and ``d_i = p_i − p_b``; its inertia
about ``O`` in world axes as ``(m, h, Ī)``; velocities ``[ω; v_O]``, ``v_O`` the velocity of
the body point at ``O``. The base twist maps as ``[R_b ω_b; R_b v_b]`` (the base origin is
``O``), and a wrench on the base at its origin as ``[R_b n; R_b f]``.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.kinematics import world_frames
from coopdyn.model.compiled import REVOLUTE
from coopdyn.spatial.linalg3 import all_finite, congruence3_into, zero_fill


@jit_inline
def rotate_inertia_into(m, h_b, Ib_b, R, p0, p1, p2, h, Ib):
    """Rigid inertia ``(m, h_b, Ī_b)`` about a frame at ``p = (p0, p1, p2)`` with axes ``R`` → about
    ``O``, world axes.

    ``y = R h_b``, ``h = y + m p``, ``Ī = R Ī_b Rᵀ − m p̃ p̃ − p̃ ỹ − ỹ p̃`` (RBDA eq. 2.66), i.e.
    ``Ī = R Ī_b Rᵀ + (m |p|² + 2 p·y) 1 − m p pᵀ − p yᵀ − y pᵀ``.
    """
    y0 = R[0, 0] * h_b[0] + R[0, 1] * h_b[1] + R[0, 2] * h_b[2]
    y1 = R[1, 0] * h_b[0] + R[1, 1] * h_b[1] + R[1, 2] * h_b[2]
    y2 = R[2, 0] * h_b[0] + R[2, 1] * h_b[1] + R[2, 2] * h_b[2]
    h[0] = y0 + m * p0
    h[1] = y1 + m * p1
    h[2] = y2 + m * p2
    congruence3_into(R, Ib_b, Ib)
    diag = m * (p0 * p0 + p1 * p1 + p2 * p2) + 2.0 * (p0 * y0 + p1 * y1 + p2 * y2)
    mp0, mp1, mp2 = m * p0 + y0, m * p1 + y1, m * p2 + y2   # m p + y, so m p pᵀ + y pᵀ = (m p + y) pᵀ
    # the outer terms: m p pᵀ + p yᵀ + y pᵀ = (m p + y) pᵀ + p yᵀ
    Ib[0, 0] += diag - mp0 * p0 - p0 * y0
    Ib[1, 1] += diag - mp1 * p1 - p1 * y1
    Ib[2, 2] += diag - mp2 * p2 - p2 * y2
    Ib[0, 1] += -mp0 * p1 - p0 * y1
    Ib[0, 2] += -mp0 * p2 - p0 * y2
    Ib[1, 2] += -mp1 * p2 - p1 * y2
    Ib[1, 0] = Ib[0, 1]
    Ib[2, 0] = Ib[0, 2]
    Ib[2, 1] = Ib[1, 2]


@jit
def joint_motions_into(bodies, Rw, pw, pb, S):
    """Joint motions ``S`` (n, 6) in ``C``: ``[z; d × z]`` (revolute) or ``[0; z]``, ``d = p_i − p_b``."""
    for i in range(bodies.shape[0]):
        d0, d1, d2 = pw[i, 0] - pb[0], pw[i, 1] - pb[1], pw[i, 2] - pb[2]
        z0, z1, z2 = Rw[i, 0, 2], Rw[i, 1, 2], Rw[i, 2, 2]
        if bodies[i].joint_type == REVOLUTE:
            S[i, 0], S[i, 1], S[i, 2] = z0, z1, z2
            S[i, 3] = d1 * z2 - d2 * z1
            S[i, 4] = d2 * z0 - d0 * z2
            S[i, 5] = d0 * z1 - d1 * z0
        else:
            S[i, 0], S[i, 1], S[i, 2] = 0.0, 0.0, 0.0
            S[i, 3], S[i, 4], S[i, 5] = z0, z1, z2


@jit_inline
def c_frame_into(bodies, system, Rb, pb, Rw, pw, S, mass, h, Ib):
    """Joint motions ``S`` (n, 6) and inertias ``(mass (n+1,), h (n+1, 3), Ib (n+1, 3, 3))`` in ``C``.

    Entry ``n`` of the inertias is the base (zero mass for a fixed base).
    """
    n = bodies.shape[0]
    joint_motions_into(bodies, Rw, pw, pb, S)
    for i in range(n):
        b = bodies[i]
        mass[i] = b.mass
        rotate_inertia_into(b.mass, b.h, b.Ibar, Rw[i], pw[i, 0] - pb[0], pw[i, 1] - pb[1],
                            pw[i, 2] - pb[2], h[i], Ib[i])
    s = system[0]
    mass[n] = s.base_mass
    if s.fixed_base:
        zero_fill(h[n])
        zero_fill(Ib[n])
    else:
        rotate_inertia_into(s.base_mass, s.base_h, s.base_Ibar, Rb, 0.0, 0.0, 0.0, h[n], Ib[n])


@jit_inline
def base_input_finite(system, v):
    """True when the base input ``v`` (6,) (a base wrench or base acceleration) is finite, or
    when a fixed base ignores it (its NaNs included)."""
    return system[0].fixed_base or all_finite(v)


@jit_inline
def base_motion_to_c(Rb, V):
    """A base-frame motion ``[ω; v]`` (6,) at the base origin → ``C``: ``[R_b ω; R_b v]``."""
    out = np.empty(6)
    for k in range(3):
        out[k] = Rb[k, 0] * V[0] + Rb[k, 1] * V[1] + Rb[k, 2] * V[2]
        out[3 + k] = Rb[k, 0] * V[3] + Rb[k, 1] * V[4] + Rb[k, 2] * V[5]
    return out


@jit_inline
def c_to_base_into(Rb, X, out):
    """A motion or force (6,) in ``C`` → base frame at the base origin: ``[R_bᵀ a; R_bᵀ b]``."""
    for k in range(3):
        out[k] = Rb[0, k] * X[0] + Rb[1, k] * X[1] + Rb[2, k] * X[2]
        out[3 + k] = Rb[0, k] * X[3] + Rb[1, k] * X[4] + Rb[2, k] * X[5]


@jit_inline
def c_to_base(Rb, X):
    """:func:`c_to_base_into` into a new (6,) array."""
    out = np.empty(6)
    c_to_base_into(Rb, X, out)
    return out


@jit_inline
def c_velocities_into(bodies, S, v0, qd, v):
    """Link velocities in ``C`` (Eq. 1 with identity transforms): ``v_i = v_parent + S_i q̇_i``."""
    for i in range(bodies.shape[0]):
        p = bodies[i].parent
        for k in range(6):
            v[i, k] = (v0[k] if p < 0 else v[p, k]) + S[i, k] * qd[i]


@jit_inline
def ee_wrench_to_c_into(ee_p, pb, f_e, j, scale, out):
    """``out += scale · f_e[j]`` about ``O``: ``[n + d × f; f]``, ``d = p_e − p_b`` (world axes)."""
    d0, d1, d2 = ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1], ee_p[j, 2] - pb[2]
    f = f_e[j]
    out[0] += scale * (f[0] + d1 * f[5] - d2 * f[4])
    out[1] += scale * (f[1] + d2 * f[3] - d0 * f[5])
    out[2] += scale * (f[2] + d0 * f[4] - d1 * f[3])
    out[3] += scale * f[3]
    out[4] += scale * f[4]
    out[5] += scale * f[5]


@jit
def ee_accelerations_c_into(arms, ee_p, pb, v, a, gravity, out):
    """EE classical accelerations (m, 6) ``[ω̇; a_e]``, world, from tip accelerations in ``C``.

    ``a_e = a_O + ω̇ × d + ω × (v_O + ω × d)`` with ``d = p_e − p_b``; ``gravity`` (3,) is
    added back when the recursion ran shifted by the field.
    """
    for j in range(arms.shape[0]):
        k = arms[j].last
        d0, d1, d2 = ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1], ee_p[j, 2] - pb[2]
        w0, w1, w2 = v[k, 0], v[k, 1], v[k, 2]
        u0 = v[k, 3] + w1 * d2 - w2 * d1
        u1 = v[k, 4] + w2 * d0 - w0 * d2
        u2 = v[k, 5] + w0 * d1 - w1 * d0
        e0, e1, e2 = a[k, 0], a[k, 1], a[k, 2]
        out[j, 0], out[j, 1], out[j, 2] = e0, e1, e2
        out[j, 3] = a[k, 3] + e1 * d2 - e2 * d1 + w1 * u2 - w2 * u1 + gravity[0]
        out[j, 4] = a[k, 4] + e2 * d0 - e0 * d2 + w2 * u0 - w0 * u2 + gravity[1]
        out[j, 5] = a[k, 5] + e0 * d1 - e1 * d0 + w0 * u1 - w1 * u0 + gravity[2]


@jit_inline
def joint_velocity_product_into(v, S, rate, out):
    """``out = v × (S rate)`` (6,): the velocity-product acceleration of a joint in ``C`` (RBDA eq. 5.7)."""
    s0, s1, s2 = S[0] * rate, S[1] * rate, S[2] * rate
    s3, s4, s5 = S[3] * rate, S[4] * rate, S[5] * rate
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    out[0] = w1 * s2 - w2 * s1
    out[1] = w2 * s0 - w0 * s2
    out[2] = w0 * s1 - w1 * s0
    out[3] = w1 * s5 - w2 * s4 + u1 * s2 - u2 * s1
    out[4] = w2 * s3 - w0 * s5 + u2 * s0 - u0 * s2
    out[5] = w0 * s4 - w1 * s3 + u0 * s1 - u1 * s0


@jit_inline
def dot6(a, b):
    """``a · b`` for 6-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@jit
def ee_twists_c_into(arms, ee_p, pb, v, ee_V):
    """End-effector twists (Eq. 3) ``[ω; v_e]``, world, from tip velocities in ``C``:
    ``v_e = v_O + ω × (p_e − p_b)``."""
    for j in range(arms.shape[0]):
        k = arms[j].last
        d0, d1, d2 = ee_p[j, 0] - pb[0], ee_p[j, 1] - pb[1], ee_p[j, 2] - pb[2]
        w0, w1, w2 = v[k, 0], v[k, 1], v[k, 2]
        ee_V[j, 0], ee_V[j, 1], ee_V[j, 2] = w0, w1, w2
        ee_V[j, 3] = v[k, 3] + w1 * d2 - w2 * d1
        ee_V[j, 4] = v[k, 4] + w2 * d0 - w0 * d2
        ee_V[j, 5] = v[k, 5] + w0 * d1 - w1 * d0


@jit
def tree_state(bodies, arms, system, q, qd, Rb, pb, Vb):
    """Frames and ``C`` quantities of the tree: ``(Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v)``."""
    n = bodies.shape[0]
    Rw, pw, ee_R, ee_p = world_frames(bodies, arms, q, Rb, pb)
    S = np.empty((n, 6))
    mass = np.empty(n + 1)
    h = np.empty((n + 1, 3))
    Ib = np.empty((n + 1, 3, 3))
    c_frame_into(bodies, system, Rb, pb, Rw, pw, S, mass, h, Ib)
    v0 = base_motion_to_c(Rb, Vb)
    v = np.empty((n, 6))
    c_velocities_into(bodies, S, v0, qd, v)
    return Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v
