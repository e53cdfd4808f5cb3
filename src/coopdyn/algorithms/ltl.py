"""Sparse ``LᵀL`` factorization of the joint-space inertia of a branched tree (RBDA §6.5, Table 6.3).

With the degrees of freedom numbered so that every parent precedes its children, row ``i``
of ``L`` is non-zero only at ``i`` and its ancestors: the factorization and both triangular
solves cost ``O(Σ depth²)`` and ``O(Σ depth)``, and cause no fill-in. A floating base
counts as six DoFs in a chain at the root.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit


@jit
def dof_parents(bodies, floating):
    """Parent of every DoF (nv,): the expanded parent array ``λ`` (−1 at the root)."""
    nb = 6 if floating else 0
    n = bodies.shape[0]
    lam = np.empty(nb + n, dtype=np.int64)
    for k in range(nb):
        lam[k] = k - 1
    for i in range(n):
        p = bodies[i].parent
        lam[nb + i] = nb + p if p >= 0 else nb - 1
    return lam


@jit
def ltl_factor(H, lam):
    """In place: the lower triangle of ``H`` becomes ``L`` with ``H = Lᵀ L`` (RBDA Table 6.3).

    Returns False if a pivot is not positive (``H`` not positive definite).
    """
    for k in range(H.shape[0] - 1, -1, -1):
        if not H[k, k] > 0.0:
            return False
        H[k, k] = np.sqrt(H[k, k])
        i = lam[k]
        while i >= 0:
            H[k, i] /= H[k, k]
            i = lam[i]
        i = lam[k]
        while i >= 0:
            j = i
            while j >= 0:
                H[i, j] -= H[k, i] * H[k, j]
                j = lam[j]
            i = lam[i]
    return True


@jit
def ltl_solve_transposed(L, lam, b):
    """In place: ``b ← L⁻ᵀ b`` (back substitution, leaves to root). b (nv,) or (nv, k)."""
    for i in range(L.shape[0] - 1, -1, -1):
        b[i] /= L[i, i]
        j = lam[i]
        while j >= 0:
            b[j] -= L[i, j] * b[i]
            j = lam[j]


@jit
def ltl_solve(L, lam, b):
    """In place: ``b ← L⁻¹ b`` (forward substitution, root to leaves). b (nv,) or (nv, k)."""
    for i in range(L.shape[0]):
        j = lam[i]
        while j >= 0:
            b[i] -= L[i, j] * b[j]
            j = lam[j]
        b[i] /= L[i, i]
