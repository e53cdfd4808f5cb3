"""Small dense solvers for the constraint-space and base systems (symmetric positive semi-definite).

Written out in loops: they compile in a fraction of the time LAPACK bindings take and are
faster at these sizes (6 to 6m).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit

PIVOT_TOLERANCE = 1e-12
"""A Cholesky pivot below this fraction of the largest diagonal entry counts as singular."""

PINV_RCOND = 1e-10
"""Eigenvalues below this fraction of the largest are dropped by the pseudo-inverse."""


@jit
def cholesky_factor_into(A, L, tolerance=PIVOT_TOLERANCE):
    """``A = L Lᵀ`` into the lower triangle of ``L`` (k, k); False if ``A`` is not positive
    definite: a pivot below ``tolerance`` times the largest diagonal entry."""
    k = A.shape[0]
    scale = 0.0
    for i in range(k):
        scale = max(scale, A[i, i])
    for j in range(k):
        d = A[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not d > tolerance * scale:
            return False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, k):
            s = A[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s / L[j, j]
    return True


@jit
def forward_substitute(L, b):
    """In place: ``b ← L⁻¹ b`` for lower-triangular ``L`` (k, k) and ``b`` (k,)."""
    for i in range(L.shape[0]):
        for p in range(i):
            b[i] -= L[i, p] * b[p]
        b[i] /= L[i, i]


@jit
def back_substitute(L, b):
    """In place: ``b ← L⁻ᵀ b`` for lower-triangular ``L`` (k, k) and ``b`` (k,)."""
    for i in range(L.shape[0] - 1, -1, -1):
        for p in range(i + 1, L.shape[0]):
            b[i] -= L[p, i] * b[p]
        b[i] /= L[i, i]


@jit
def cholesky_solve(A, b):
    """Solve ``A x = b`` for symmetric positive definite ``A`` (k, k) and ``b`` (k,).

    Returns ``(x, ok)``; ``ok`` is False (and ``x`` undefined) when a pivot falls below
    :data:`PIVOT_TOLERANCE` times the largest diagonal entry.
    """
    L = np.zeros_like(A)
    x = b.copy()
    if not cholesky_factor_into(A, L):
        return x, False
    forward_substitute(L, x)
    back_substitute(L, x)
    return x, True


@jit
def cholesky_solve_columns(A, B):
    """:func:`cholesky_solve` for a matrix of right-hand sides ``B`` (k, c): ``(X (k, c), ok)``."""
    k = A.shape[0]
    L = np.zeros_like(A)
    X = B.copy()
    if not cholesky_factor_into(A, L):
        return X, False
    col = np.empty(k)
    for c in range(X.shape[1]):          # one factorisation, one column at a time
        for i in range(k):
            col[i] = X[i, c]
        forward_substitute(L, col)
        back_substitute(L, col)
        for i in range(k):
            X[i, c] = col[i]
    return X, True


@jit
def symmetric_eigen(A, sweeps=60, tol=1e-15):
    """Eigen-decomposition of a symmetric ``A`` (k, k) by cyclic Jacobi rotations.

    Returns ``(w (k,), V (k, k))`` with ``A = V diag(w) Vᵀ``. Jacobi is accurate for the
    small constraint-space matrices here and, unlike LAPACK bindings, quick to compile.
    """
    k = A.shape[0]
    B = A.copy()
    V = np.zeros((k, k))
    for i in range(k):
        V[i, i] = 1.0
    for sweep in range(sweeps):
        off = 0.0
        scale = 0.0
        for i in range(k):
            scale += B[i, i] * B[i, i]
            for j in range(i + 1, k):
                off += B[i, j] * B[i, j]
        if off <= tol * tol * scale:
            break
        for p in range(k - 1):
            for q in range(p + 1, k):
                if B[p, q] == 0.0:
                    continue
                theta = 0.5 * (B[q, q] - B[p, p]) / B[p, q]
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for r in range(k):               # B ← Jᵀ B J, V ← V J
                    bp, bq = B[r, p], B[r, q]
                    B[r, p], B[r, q] = c * bp - s * bq, s * bp + c * bq
                for r in range(k):
                    bp, bq = B[p, r], B[q, r]
                    B[p, r], B[q, r] = c * bp - s * bq, s * bp + c * bq
                for r in range(k):
                    vp, vq = V[r, p], V[r, q]
                    V[r, p], V[r, q] = c * vp - s * vq, s * vp + c * vq
    w = np.empty(k)
    for i in range(k):
        w[i] = B[i, i]
    return w, V


@jit
def certified_cholesky_solve(A, b):
    """``A x = b`` by Cholesky when the factor proves ``λ_min(A) ≥ PINV_RCOND λ_max(A)``.

    ``λ_min = 1 / ‖L⁻¹‖₂² ≥ 1 / ‖L⁻¹‖_F²`` and ``λ_max ≤ tr A``, so the test is conservative
    (by at most ``k²``). Returns ``(x, ok)``; ``ok`` is False (``x`` undefined) when the
    factor fails or cannot prove it: then the pseudo-inverse would drop an eigenvalue.
    """
    k = A.shape[0]
    L = np.zeros_like(A)
    x = b.copy()
    if not cholesky_factor_into(A, L):
        return x, False
    trace = 0.0
    for i in range(k):
        trace += A[i, i]
    col = np.empty(k)
    inv_frobenius_sq = 0.0                # ‖L⁻¹‖_F², column by column
    for c in range(k):
        for i in range(k):
            col[i] = 1.0 if i == c else 0.0
        forward_substitute(L, col)
        for i in range(c, k):
            inv_frobenius_sq += col[i] * col[i]
    if not inv_frobenius_sq * trace * PINV_RCOND <= 1.0:
        return x, False
    forward_substitute(L, x)
    back_substitute(L, x)
    return x, True


@jit
def psd_pinv_solve(A, b):
    """Least-norm least-squares solution of ``A x = b`` for symmetric PSD ``A``; ``b`` (k,).

    Eigenvalues below :data:`PINV_RCOND` times the largest are dropped. When a Cholesky
    factor proves that none would be (:func:`certified_cholesky_solve`), the solution is the
    factor's: the same up to rounding, in a fortieth of the time of the eigen-decomposition.
    """
    x, ok = certified_cholesky_solve(A, b)
    if ok:
        return x
    w, V = symmetric_eigen(A)
    k = A.shape[0]
    top = 0.0
    for i in range(k):
        top = max(top, w[i])
    cutoff = PINV_RCOND * top
    x = np.zeros(k)
    for i in range(k):
        if w[i] > cutoff:
            c = 0.0
            for r in range(k):
                c += V[r, i] * b[r]
            c /= w[i]
            for r in range(k):
                x[r] += c * V[r, i]
    return x



@jit
def least_norm_solve(A, b):
    """Least-norm least-squares solution ``x = A⁺ b`` (c,) of ``A x = b``, A (r, c), b (r,).

    With full row rank (to √:data:`PINV_RCOND`), by Householder QR of ``Aᵀ = Q R``: ``Rᵀ y = b``,
    ``x = Q y``, whose error grows with cond(A) (through ``A Aᵀ`` it grows with cond(A)²).
    Otherwise ``Aᵀ (A Aᵀ)⁺ b`` (:func:`psd_pinv_solve`), which drops the directions below
    that bound.
    """
    r, c = A.shape
    if r <= c:
        M = np.empty((c, r))                 # Aᵀ, reduced in place to R (upper) and the reflectors
        for i in range(r):
            for k in range(c):
                M[k, i] = A[i, k]
        V = np.zeros((c, r))
        top = 0.0
        for k in range(r):
            norm = 0.0
            for i in range(k, c):
                norm += M[i, k] * M[i, k]
            norm = np.sqrt(norm)
            alpha = -norm if M[k, k] >= 0.0 else norm
            vv = 0.0
            for i in range(k, c):
                V[i, k] = M[i, k]
            V[k, k] -= alpha
            for i in range(k, c):
                vv += V[i, k] * V[i, k]
            if vv > 0.0:
                for j in range(k, r):        # M[k:, j] -= 2 v (vᵀ M[k:, j]) / vᵀv
                    t = 0.0
                    for i in range(k, c):
                        t += V[i, k] * M[i, j]
                    t *= 2.0 / vv
                    for i in range(k, c):
                        M[i, j] -= t * V[i, k]
                for i in range(k, c):
                    V[i, k] /= np.sqrt(vv)
            top = max(top, abs(M[k, k]))
        bound = np.sqrt(PINV_RCOND) * top
        full = top > 0.0
        for k in range(r):
            full = full and abs(M[k, k]) > bound
        if full:
            x = np.zeros(c)
            for i in range(r):               # Rᵀ y = b
                t = b[i]
                for j in range(i):
                    t -= M[j, i] * x[j]
                x[i] = t / M[i, i]
            for k in range(r - 1, -1, -1):   # x = H_0 … H_{r−1} [y; 0]
                t = 0.0
                for i in range(k, c):
                    t += V[i, k] * x[i]
                for i in range(k, c):
                    x[i] -= 2.0 * t * V[i, k]
            return x
    return matvec_t(A, psd_pinv_solve(matmul(A, np.ascontiguousarray(A.T)), b))

@jit
def spd_solve(A, b):
    """``A x = b`` by Cholesky, falling back to the pseudo-inverse if ``A`` is singular.

    Returns ``(x, regular)``; ``regular`` is False when the fallback was used.
    """
    x, ok = cholesky_solve(A, b)
    if ok:
        return x, True
    return psd_pinv_solve(A, b), False


@jit
def inverse3(A):
    """Inverse (3, 3) of a non-singular 3×3 matrix, by cofactors."""
    inv = np.empty((3, 3))
    inv[0, 0] = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    inv[0, 1] = A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]
    inv[0, 2] = A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]
    inv[1, 0] = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    inv[1, 1] = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
    inv[1, 2] = A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]
    inv[2, 0] = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    inv[2, 1] = A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
    inv[2, 2] = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    rdet = 1.0 / (A[0, 0] * inv[0, 0] + A[0, 1] * inv[1, 0] + A[0, 2] * inv[2, 0])
    for i in range(3):
        for j in range(3):
            inv[i, j] *= rdet
    return inv


@jit
def matmul(A, B):
    """``A B`` (k, l) for A (k, p), B (p, l): plain loops (LAPACK/BLAS bindings compile slowly)."""
    k, p = A.shape
    l = B.shape[1]
    C = np.zeros((k, l))
    for i in range(k):
        for r in range(p):
            a = A[i, r]
            if a != 0.0:
                for j in range(l):
                    C[i, j] += a * B[r, j]
    return C


@jit
def matmul_tn(A, B):
    """``Aᵀ B`` (p, l) for A (k, p), B (k, l)."""
    k, p = A.shape
    l = B.shape[1]
    C = np.zeros((p, l))
    for r in range(k):
        for i in range(p):
            a = A[r, i]
            if a != 0.0:
                for j in range(l):
                    C[i, j] += a * B[r, j]
    return C


@jit
def matvec(A, x):
    """``A x`` (k,) for A (k, p), x (p,)."""
    k, p = A.shape
    y = np.zeros(k)
    for i in range(k):
        t = 0.0
        for r in range(p):
            t += A[i, r] * x[r]
        y[i] = t
    return y


@jit
def matvec_t(A, x):
    """``Aᵀ x`` (p,) for A (k, p), x (k,)."""
    k, p = A.shape
    y = np.zeros(p)
    for r in range(k):
        a = x[r]
        for i in range(p):
            y[i] += A[r, i] * a
    return y
