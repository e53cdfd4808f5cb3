"""Small dense solvers for the constraint-space systems (6m × 6m, symmetric positive semi-definite)."""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit

PIVOT_TOLERANCE = 1e-12
"""A Cholesky pivot below this fraction of the largest diagonal entry counts as singular."""

PINV_RCOND = 1e-10
"""Eigenvalues below this fraction of the largest are dropped by the pseudo-inverse."""


@jit
def cholesky_solve(A, b):
    """Solve ``A x = b`` for symmetric positive definite ``A`` (k, k); ``b`` (k,).

    Returns ``(x, ok)``; ``ok`` is False (and ``x`` undefined) when a pivot falls below
    :data:`PIVOT_TOLERANCE` times the largest diagonal entry.
    """
    k = A.shape[0]
    L = np.zeros((k, k))
    scale = 0.0
    for i in range(k):
        scale = max(scale, A[i, i])
    x = np.empty(k)
    for j in range(k):
        d = A[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not d > PIVOT_TOLERANCE * scale:
            return x, False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, k):
            s = A[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s / L[j, j]
    for i in range(k):                       # L y = b
        s = b[i]
        for p in range(i):
            s -= L[i, p] * x[p]
        x[i] = s / L[i, i]
    for i in range(k - 1, -1, -1):           # Lᵀ x = y
        s = x[i]
        for p in range(i + 1, k):
            s -= L[p, i] * x[p]
        x[i] = s / L[i, i]
    return x, True


@jit
def psd_pinv_solve(A, b):
    """Least-norm least-squares solution of ``A x = b`` for symmetric PSD ``A`` (eigen-decomposition)."""
    w, V = np.linalg.eigh(A)
    cutoff = PINV_RCOND * max(w[-1], 0.0)
    c = V.T @ b
    for i in range(w.shape[0]):
        c[i] = c[i] / w[i] if w[i] > cutoff else 0.0
    return V @ c


@jit
def spd_solve(A, b):
    """``A x = b`` by Cholesky, falling back to the pseudo-inverse if ``A`` is singular.

    Returns ``(x, regular)``; ``regular`` is False when the fallback was used.
    """
    x, ok = cholesky_solve(A, b)
    if ok:
        return x, True
    return psd_pinv_solve(A, b), False
