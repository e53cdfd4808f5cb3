"""Allocation-free 3-vector and 3×3 helpers for the kernels."""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit_inline


@jit_inline
def matmul3_into(A, B, out):
    """``out = A B`` for 3×3 matrices (``out`` must not alias ``A`` or ``B``)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@jit_inline
def congruence3_into(R, A, out):
    """``out = R A Rᵀ`` for a symmetric 3×3 ``A``: the upper triangle row by row, mirrored (exactly
    symmetric, no scratch; ``out`` must not alias ``R`` or ``A``)."""
    for i in range(3):
        t0 = R[i, 0] * A[0, 0] + R[i, 1] * A[1, 0] + R[i, 2] * A[2, 0]     # row i of R A
        t1 = R[i, 0] * A[0, 1] + R[i, 1] * A[1, 1] + R[i, 2] * A[2, 1]
        t2 = R[i, 0] * A[0, 2] + R[i, 1] * A[1, 2] + R[i, 2] * A[2, 2]
        for l in range(i, 3):
            out[i, l] = t0 * R[l, 0] + t1 * R[l, 1] + t2 * R[l, 2]
            out[l, i] = out[i, l]


@jit_inline
def matmul3_abt_into(A, B, out):
    """``out = A Bᵀ`` for 3×3 matrices (``out`` must not alias ``A`` or ``B``)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@jit_inline
def matvec3_add_into(A, x, scale, out):
    """``out += scale · A x`` for a 3×3 ``A`` and 3-vector ``x``."""
    for i in range(3):
        out[i] += scale * (A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2])


@jit_inline
def matTvec3_into(A, x, out):
    """``out = Aᵀ x`` for a 3×3 ``A`` and 3-vector ``x``."""
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@jit_inline
def zero_fill(a):
    """``a[...] = 0`` for a C-contiguous array, element by element (slice assignment compiles to
    a much slower generic broadcast)."""
    flat = a.reshape(-1)
    for k in range(flat.shape[0]):
        flat[k] = 0.0


@jit_inline
def all_finite(x):
    """True when every entry of the 1-D array ``x`` is finite."""
    for k in range(x.shape[0]):
        if not np.isfinite(x[k]):
            return False
    return True
