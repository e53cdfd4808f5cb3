"""6-D motion and force vectors: coordinate transforms and cross products.

A transform from frame A to frame B is the pair ``(E, r)``: ``E`` (3, 3) rotates A
coordinates into B coordinates, ``r`` (3,) is B's origin in A coordinates (RBDA §2.8):

    X = [[E, 0], [-E r̃, E]],   Xᵀ = [[Eᵀ, r̃ Eᵀ], [0, Eᵀ]].

The ``*_into`` forms write into ``out`` and allocate nothing; the kernels use them.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.spatial.rotation import skew


@jit_inline
def motion_transform_into(E, r, m, out):
    """``out = X m``: motion (6,) in A coordinates → B coordinates."""
    wx, wy, wz = m[0], m[1], m[2]
    # v + ω × r, then rotate (RBDA eq. 2.24)
    ux = m[3] + wy * r[2] - wz * r[1]
    uy = m[4] + wz * r[0] - wx * r[2]
    uz = m[5] + wx * r[1] - wy * r[0]
    for k in range(3):
        out[k] = E[k, 0] * wx + E[k, 1] * wy + E[k, 2] * wz
        out[3 + k] = E[k, 0] * ux + E[k, 1] * uy + E[k, 2] * uz


@jit_inline
def motion_transform_inverse_into(E, r, m, out):
    """``out = X⁻¹ m``: motion (6,) in B coordinates → A coordinates."""
    for k in range(3):
        out[k] = E[0, k] * m[0] + E[1, k] * m[1] + E[2, k] * m[2]
        out[3 + k] = E[0, k] * m[3] + E[1, k] * m[4] + E[2, k] * m[5]
    wx, wy, wz = out[0], out[1], out[2]
    out[3] += r[1] * wz - r[2] * wy
    out[4] += r[2] * wx - r[0] * wz
    out[5] += r[0] * wy - r[1] * wx


@jit_inline
def force_transform_transpose_into(E, r, f, out):
    """``out = Xᵀ f``: force (6,) in B coordinates → A coordinates (RBDA eq. 2.25)."""
    for k in range(3):
        out[k] = E[0, k] * f[0] + E[1, k] * f[1] + E[2, k] * f[2]
        out[3 + k] = E[0, k] * f[3] + E[1, k] * f[4] + E[2, k] * f[5]
    fx, fy, fz = out[3], out[4], out[5]
    out[0] += r[1] * fz - r[2] * fy
    out[1] += r[2] * fx - r[0] * fz
    out[2] += r[0] * fy - r[1] * fx


@jit_inline
def cross_motion_into(v, m, out):
    """``out = v × m`` (RBDA eq. 2.31): v, m motion vectors (6,)."""
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    a0, a1, a2, b0, b1, b2 = m[0], m[1], m[2], m[3], m[4], m[5]
    out[0] = w1 * a2 - w2 * a1
    out[1] = w2 * a0 - w0 * a2
    out[2] = w0 * a1 - w1 * a0
    out[3] = w1 * b2 - w2 * b1 + u1 * a2 - u2 * a1
    out[4] = w2 * b0 - w0 * b2 + u2 * a0 - u0 * a2
    out[5] = w0 * b1 - w1 * b0 + u0 * a1 - u1 * a0


@jit_inline
def cross_force_into(v, f, out):
    """``out = v ×* f`` (RBDA eq. 2.32): v motion (6,), f force (6,)."""
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    n0, n1, n2, f0, f1, f2 = f[0], f[1], f[2], f[3], f[4], f[5]
    out[0] = w1 * n2 - w2 * n1 + u1 * f2 - u2 * f1
    out[1] = w2 * n0 - w0 * n2 + u2 * f0 - u0 * f2
    out[2] = w0 * n1 - w1 * n0 + u0 * f1 - u1 * f0
    out[3] = w1 * f2 - w2 * f1
    out[4] = w2 * f0 - w0 * f2
    out[5] = w0 * f1 - w1 * f0


@jit
def motion_transform(E, r, m):
    """``X m`` (6,): motion ``m`` (6,) ``[ω; v]`` from A coordinates to B coordinates.

    E (3, 3) rotates A coordinates into B, r (3,) B's origin in A coordinates, m.
    """
    out = np.empty(6)
    motion_transform_into(E, r, m, out)
    return out


@jit
def motion_transform_inverse(E, r, m):
    """``X⁻¹ m`` (6,): motion ``m`` (6,) ``[ω; v]`` from B coordinates to A coordinates.

    E (3, 3) rotates A coordinates into B, r (3,) B's origin in A coordinates, m.
    """
    out = np.empty(6)
    motion_transform_inverse_into(E, r, m, out)
    return out


@jit
def force_transform_transpose(E, r, f):
    """``Xᵀ f`` (6,): force ``f`` (6,) ``[n; f]`` from B coordinates to A coordinates.

    E (3, 3) rotates A coordinates into B, r (3,) B's origin in A coordinates, m.
    """
    out = np.empty(6)
    force_transform_transpose_into(E, r, f, out)
    return out


@jit
def cross_motion(v, m):
    """``v × m`` (6,) for motion vectors v, m (6,)."""
    out = np.empty(6)
    cross_motion_into(v, m, out)
    return out


@jit
def cross_force(v, f):
    """``v ×* f`` (6,) for a motion vector v (6,) and a force vector f (6,)."""
    out = np.empty(6)
    cross_force_into(v, f, out)
    return out


@jit
def xmat(E, r):
    """The 6×6 motion transform ``X = [[E, 0], [-E r̃, E]]`` (A → B) from ``(E, r)``.

    E (3, 3) rotates A coordinates into B, r (3,) B's origin in A coordinates, m.
    """
    X = np.zeros((6, 6))
    for i in range(3):
        for j in range(3):
            X[i, j] = X[3 + i, 3 + j] = E[i, j]
        # row i of −E r̃ is −(E[i] × r)
        X[3 + i, 0] = -(E[i, 1] * r[2] - E[i, 2] * r[1])
        X[3 + i, 1] = -(E[i, 2] * r[0] - E[i, 0] * r[2])
        X[3 + i, 2] = -(E[i, 0] * r[1] - E[i, 1] * r[0])
    return X


@jit
def crm(v):
    """6×6 matrix of ``v ×`` on motion vectors (RBDA eq. 2.31); v (6,)."""
    W = skew(v[:3])
    U = skew(v[3:])
    X = np.zeros((6, 6))
    for i in range(3):
        for j in range(3):
            X[i, j] = X[3 + i, 3 + j] = W[i, j]
            X[3 + i, j] = U[i, j]
    return X


@jit
def crf(v):
    """6×6 matrix of ``v ×*`` on force vectors, ``crf(v) = −crm(v)ᵀ`` (RBDA eq. 2.32); v (6,)
    a motion vector ``[ω; v]``."""
    return -crm(v).T
