"""Articulated-body algorithm: O(n) forward dynamics of the tree (RBDA Tables 7.1 and 9.6).

Runs in the base-centred world-aligned coordinates ``C`` (:mod:`coopdyn.algorithms.cframe`),
where a body and its parent share coordinates: articulated inertias add without a
transform. A floating base's articulated inertia absorbs the whole tree and its
acceleration is solved at the root. Gravity: a uniform field changes no relative motion,
so a floating-base recursion runs gravity-free and the base acceleration is shifted by
``[0; g]`` at the end; a fixed base uses the fictitious acceleration ``−[0; g]`` (RBDA §5.3).
Either way the accelerations inside the recursion are shifted by the field.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.cframe import (
    base_input_finite, base_motion_to_c, c_to_base_into, dot6, ee_wrench_to_c_into,
    joint_velocity_product_into, tree_state,
)
from coopdyn.algorithms.dense import back_substitute, cholesky_factor_into, forward_substitute
from coopdyn.spatial.inertia import rigid_bias_add_into, rigid_inertia_matrix_into
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.spatial.linalg3 import all_finite


@jit
def aba_inward(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau, fb_c, ee_p, pb, ee_f,
               IA, pA, c, U, D, u):
    """Passes 1 and 2 of the ABA in ``C`` (gravity-free).

    Fills articulated inertias ``IA`` (n+1,6,6), bias forces ``pA`` (n+1,6) — entry ``n`` is
    the base (zero for a fixed base) — velocity products ``c`` (n,6), ``U = IA S`` (n,6),
    ``D`` (n,) and ``u`` (n,). fb_c (6,) base wrench in ``C``; ee_f (m,6) world EE wrenches
    on the payload, or (0,6). The base has a slot of its own so that the inward sweep indexes
    its target instead of choosing between two arrays (which costs reference counting).
    """
    n = bodies.shape[0]
    s = system[0]
    for i in range(n):
        joint_velocity_product_into(v[i], S[i], qd[i], c[i])
        rigid_inertia_matrix_into(mass[i], h[i], Ib[i], IA[i])
        for k in range(6):
            pA[i, k] = 0.0
        rigid_bias_add_into(mass[i], h[i], Ib[i], v[i], pA[i])
    for j in range(ee_f.shape[0]):                         # f_ext = −f_e on each tip
        ee_wrench_to_c_into(ee_p, pb, ee_f, j, 1.0, pA[arms[j].last])
    for a in range(6):
        pA[n, a] = 0.0
        for k in range(6):
            IA[n, a, k] = 0.0
    if not s.fixed_base:
        rigid_inertia_matrix_into(mass[n], h[n], Ib[n], IA[n])
        rigid_bias_add_into(mass[n], h[n], Ib[n], v0, pA[n])
        for k in range(6):
            pA[n, k] -= fb_c[k]
    for i in range(n - 1, -1, -1):
        for a in range(6):
            U[i, a] = (IA[i, a, 0] * S[i, 0] + IA[i, a, 1] * S[i, 1] + IA[i, a, 2] * S[i, 2]
                       + IA[i, a, 3] * S[i, 3] + IA[i, a, 4] * S[i, 4] + IA[i, a, 5] * S[i, 5])
        D[i] = dot6(S[i], U[i])
        u[i] = tau[i] - dot6(S[i], pA[i])
        inv = 1.0 / D[i]
        g = (u[i] - dot6(U[i], c[i])) * inv
        p = bodies[i].parent
        if p < 0 and s.fixed_base:
            continue
        t = n if p < 0 else p
        for a in range(6):                                 # parent += pa = pA + Ia c + U u / D
            x = pA[i, a] + U[i, a] * g
            for k in range(6):
                x += IA[i, a, k] * c[i, k]
            pA[t, a] += x
        for a in range(6):                                 # parent += Ia = IA − U Uᵀ / D
            Ua = U[i, a] * inv
            for k in range(6):
                IA[t, a, k] += IA[i, a, k] - Ua * U[i, k]


@jit
def base_factor(system, IA0, L0):
    """Cholesky factor ``L0`` of the base's articulated inertia (floating base); False if singular."""
    if system[0].fixed_base:
        return True
    return cholesky_factor_into(IA0, L0)


@jit
def base_response(system, L0, pA0):
    """Shifted base acceleration in ``C``: ``−IA0⁻¹ pA0`` (floating) or ``−[0; g]`` (fixed)."""
    a0 = np.zeros(6)
    if system[0].fixed_base:
        for k in range(3):
            a0[3 + k] = -system[0].gravity[k]
        return a0
    for k in range(6):
        a0[k] = -pA0[k]
    forward_substitute(L0, a0)
    back_substitute(L0, a0)
    return a0


@jit
def aba_outward(bodies, S, c, U, D, u, a0, a, qdd):
    """Pass 3: ``a_i = a_p + c_i``, ``q̈_i = (u_i − U_i · a_i) / D_i``, ``a_i += S_i q̈_i``."""
    for i in range(bodies.shape[0]):
        p = bodies[i].parent
        for k in range(6):
            a[i, k] = (a0[k] if p < 0 else a[p, k]) + c[i, k]
        qdd[i] = (u[i] - dot6(U[i], a[i])) / D[i]
        for k in range(6):
            a[i, k] += S[i, k] * qdd[i]


@jit_inline
def open_chain(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau, base_wrench, Rb, pb, ee_p,
               ee_f, qdd):
    """Passes 1–3, ``q̈`` into ``qdd`` (n,); base_wrench (6,) in the base frame, ee_f (m, 6) EE
    wrenches on the environment (world, about each EE origin) or (0, 6). Returns
    ``(ok, a0, a, c, U, D, u, L0)``: the shifted base acceleration (6,) and link accelerations
    (n, 6) in ``C`` and the factors the closed-chain steps reuse; ``ok`` is False (the rest
    undefined, ``qdd`` NaN) when the base's articulated inertia is singular."""
    n = bodies.shape[0]
    IA = np.empty((n + 1, 6, 6))                 # entry n: the base
    pA = np.empty((n + 1, 6))
    c = np.empty((n, 6))
    U = np.empty((n, 6))
    a = np.empty((n, 6))
    D = np.empty(n)
    u = np.empty(n)
    L0 = np.zeros((6, 6))
    aba_inward(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau,
               base_motion_to_c(Rb, base_wrench), ee_p, pb, ee_f, IA, pA, c, U, D, u)
    ok = base_factor(system, IA[n], L0)
    a0 = base_response(system, L0, pA[n])        # meaningless unless ok; the tuple's type
    if ok:
        aba_outward(bodies, S, c, U, D, u, a0, a, qdd)
    else:
        for i in range(n):
            qdd[i] = np.nan
    return ok, a0, a, c, U, D, u, L0


@jit
def true_base_acceleration_into(system, Rb, a0, out):
    """Undo the gravity shift of ``a0`` (``C``): the base-twist derivative (6,), base frame, into
    ``out`` (zeros for a fixed base)."""
    s = system[0]
    if s.fixed_base:
        for k in range(6):
            out[k] = 0.0
        return
    c_to_base_into(Rb, a0, out)
    g = s.gravity
    for k in range(3):                   # a0 = a − [0; g] in C, so add R_bᵀ g back
        out[3 + k] += Rb[0, k] * g[0] + Rb[1, k] * g[1] + Rb[2, k] * g[2]


@jit
def aba(bodies, arms, system, q, qd, Rb, pb, Vb, tau, base_wrench, ee_f):
    """Forward dynamics of the tree: ``ν̇ = H⁻¹ ([f_b; τ] − C − Jᵀ f_e)``.

    q, qd, tau (n,); base pose ``(Rb, pb)``; Vb (6,) base twist and base_wrench (6,), base
    frame (the wrench is ignored for a fixed base); ee_f (m,6) EE wrenches on the
    environment, world frame about each EE origin, or (0,6).
    Returns ``(base_acc (6,) — zeros for a fixed base, qdd (n,))``.
    """
    n = bodies.shape[0]
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    qdd = np.empty(n)
    a0 = open_chain(bodies, arms, system, S, mass, h, Ib, v, v0, qd, tau, base_wrench, Rb, pb, ee_p,
                    ee_f, qdd)[1]
    base_acc = np.empty(6)
    true_base_acceleration_into(system, Rb, a0, base_acc)
    return base_acc, qdd


@jit
def aba_state(bodies, arms, system, x, tau, base_wrench, ee_f):
    """:func:`aba` at the state vector ``x`` (13 + 2n,): ``(base_acc (6,), q̈ (n,), finite)``.

    ``finite`` is False (and the results zero) when an input holds NaN or inf.
    """
    n = bodies.shape[0]
    if not (all_finite(x) and all_finite(tau) and base_input_finite(system, base_wrench)
            and all_finite(ee_f.reshape(-1))):
        return np.zeros(6), np.zeros(n), False
    ab, qdd = aba(bodies, arms, system, x[13:13 + n], x[13 + n:13 + 2 * n], base_rotation(x[3:7]),
                  x[0:3], x[7:13], tau, base_wrench, ee_f)
    return ab, qdd, True
