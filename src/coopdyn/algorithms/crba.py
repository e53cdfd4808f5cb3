"""Composite-rigid-body algorithm: the joint-space inertia ``H`` of the tree (RBDA Table 6.2).

Generalized velocity order is ``[V_b; q̇]`` for a floating base (``V_b`` in body frame,
as DESIGN.md) and ``q̇`` for a fixed base. The payload is not part of the tree.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.kinematics import axis_index, joint_transforms_into, transform_force_to_parent
from coopdyn.spatial.inertia import (
    rigid_inertia_add, rigid_inertia_apply_into, rigid_inertia_to_parent_add,
)


@jit
def composite_inertias(bodies, system, E, r):
    """Composite inertias ``I^c`` in body coordinates, as ``(m, h, Ī)`` triples.

    Returns ``(m (n+1,), h (n+1,3), Ibar (n+1,3,3))``; entry ``n`` is the whole tree about
    the base origin in base coordinates (zero mass for a fixed base).
    """
    n = bodies.shape[0]
    s = system[0]
    m = np.zeros(n + 1)
    h = np.zeros((n + 1, 3))
    Ib = np.zeros((n + 1, 3, 3))
    for i in range(n):
        m[i] = bodies[i].mass
        rigid_inertia_add(bodies[i].h, bodies[i].Ibar, h[i], Ib[i])
    if not s.fixed_base:
        m[n] = s.base_mass
        rigid_inertia_add(s.base_h, s.base_Ibar, h[n], Ib[n])
    for i in range(n - 1, -1, -1):
        p = bodies[i].parent
        t = n if p < 0 else p
        m[t] += m[i]
        rigid_inertia_to_parent_add(m[i], h[i], Ib[i], E[i], r[i], h[t], Ib[t])
    return m, h, Ib


@jit
def crba(bodies, system, E, r):
    """Joint-space inertia ``H`` (nv, nv), ``nv = 6 + n`` (floating) or ``n`` (fixed)."""
    n = bodies.shape[0]
    nb = 0 if system[0].fixed_base else 6
    m, h, Ib = composite_inertias(bodies, system, E, r)
    H = np.zeros((nb + n, nb + n))
    S = np.zeros(6)
    F = np.empty(6)
    G = np.empty(6)
    for i in range(n):
        idx = axis_index(bodies[i].joint_type)
        S[idx] = 1.0
        rigid_inertia_apply_into(m[i], h[i], Ib[i], S, F)          # F = I^c_i S_i
        S[idx] = 0.0
        H[nb + i, nb + i] = F[idx]
        j = i
        while True:
            for k in range(6):
                G[k] = 0.0
            transform_force_to_parent(E[j], r[j], F, G, 1.0)     # F = X_jᵀ F
            for k in range(6):                                   # (no views in this loop)
                F[k] = G[k]
            j = bodies[j].parent
            if j < 0:
                break
            H[nb + i, nb + j] = F[axis_index(bodies[j].joint_type)]
            H[nb + j, nb + i] = H[nb + i, nb + j]
        for k in range(nb):
            H[nb + i, k] = F[k]
            H[k, nb + i] = F[k]
    if nb:
        for c in range(6):
            S[c] = 1.0
            rigid_inertia_apply_into(m[n], h[n], Ib[n], S, H[:6, c])
            S[c] = 0.0
    return H


@jit
def crba_state(bodies, system, x):
    """:func:`crba` at the state vector ``x`` (13 + 2n,): only the joint positions matter."""
    n = bodies.shape[0]
    E = np.empty((n, 3, 3))
    r = np.empty((n, 3))
    joint_transforms_into(bodies, x[13:13 + n], E, r)
    return crba(bodies, system, E, r)
