"""Poses as 4×4 homogeneous matrices, the SE(3) exponential, and pose errors."""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.spatial.linalg3 import matmul3_abt_into, matvec3_add_into
from coopdyn.spatial.rotation import skew, skew_squared, so3_exp, so3_log


@jit
def homogeneous(R, p):
    """4×4 pose from a rotation (3, 3) and a position (3,) in m."""
    T = np.eye(4)
    for i in range(3):
        for j in range(3):
            T[i, j] = R[i, j]
        T[i, 3] = p[i]
    return T


@jit
def pose_inverse(T):
    """Inverse of a 4×4 pose: T of frame B in frame A → the pose of A in B; translation in m."""
    Ti = np.eye(4)
    for i in range(3):
        for j in range(3):
            Ti[i, j] = T[j, i]
            Ti[i, 3] -= T[j, i] * T[j, 3]
    return Ti


@jit
def pose_error(T, T_target):
    """Error (6,) that moves pose ``T`` onto ``T_target``, both (4, 4) in one reference frame.

    ``[log(R_target Rᵀ); p_target − p]``: rad and m, reference-frame coordinates, so that
    the first-order correction is a world twist ``[ω; v]`` at the frame's origin.
    """
    D = np.empty((3, 3))
    matmul3_abt_into(T_target[:3, :3], T[:3, :3], D)          # R_target Rᵀ
    w = so3_log(D)
    e = np.empty(6)
    for k in range(3):
        e[k] = w[k]
        e[3 + k] = T_target[k, 3] - T[k, 3]
    return e


@jit
def se3_exp(xi):
    """Exponential of a twist ``[ω; v]`` (6,) in body coordinates → 4×4 pose increment.

    xi is a twist times a time step: rad and m. The increment is the new body frame in the
    old one, translation in m. ``exp([ω̃, v; 0, 0])`` with the left Jacobian ``V`` of SO(3)
    for the translation.
    """
    w = xi[:3]
    v = xi[3:]
    theta = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    half = 0.5 * theta
    a = 0.5 if theta < 1e-8 else 0.5 * (np.sin(half) / half) ** 2   # (1 − cos θ)/θ², no cancellation
    t2 = theta * theta
    if theta < 1e-2:                                     # (θ − sin θ)/θ³ by its series
        b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        b = (theta - np.sin(theta)) / (t2 * theta)
    V = np.eye(3) + a * skew(w) + b * skew_squared(w)
    t = np.zeros(3)
    matvec3_add_into(V, v, 1.0, t)                          # t = V v
    return homogeneous(so3_exp(w), t)
