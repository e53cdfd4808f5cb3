"""Rotations: skew matrices, axis-angle, SO(3) exp/log, quaternions, roll-pitch-yaw.

Quaternions are scalar last, ``[x, y, z, w]`` (DESIGN.md). A rotation matrix ``R`` maps
coordinates in the rotated (body) frame to the reference (world) frame.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline

_SMALL_ANGLE = 1e-6


@jit
def skew(v):
    """Cross-product matrix ``ṽ`` with ``ṽ u = v × u``. v: (3,) → (3, 3)."""
    S = np.zeros((3, 3))
    S[0, 1] = -v[2]
    S[0, 2] = v[1]
    S[1, 0] = v[2]
    S[1, 2] = -v[0]
    S[2, 0] = -v[1]
    S[2, 1] = v[0]
    return S


@jit
def axis_angle_into(axis, angle, out):
    """Rodrigues' formula into ``out`` (3, 3): rotation by ``angle`` (rad) about unit ``axis`` (3,)."""
    c = np.cos(angle)
    s = np.sin(angle)
    t = 1.0 - c
    x, y, z = axis[0], axis[1], axis[2]
    out[0, 0] = c + t * x * x
    out[0, 1] = t * x * y - s * z
    out[0, 2] = t * x * z + s * y
    out[1, 0] = t * x * y + s * z
    out[1, 1] = c + t * y * y
    out[1, 2] = t * y * z - s * x
    out[2, 0] = t * x * z - s * y
    out[2, 1] = t * y * z + s * x
    out[2, 2] = c + t * z * z


@jit
def axis_angle_rotation(axis, angle):
    """Rotation by ``angle`` (rad) about the unit ``axis`` (3,) → (3, 3)."""
    R = np.empty((3, 3))
    axis_angle_into(axis, angle, R)
    return R


@jit
def skew_squared(w):
    """``w̃ w̃ = w wᵀ − |w|² 1`` (3, 3) for w (3,), written out (no matrix product)."""
    n2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    W2 = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            W2[i, j] = w[i] * w[j] - (n2 if i == j else 0.0)
    return W2


@jit
def so3_exp(w):
    """Exponential map of SO(3): rotation vector ``w`` (3,) (rad) → R (3, 3)."""
    theta = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if theta < _SMALL_ANGLE:
        return np.eye(3) + skew(w) + 0.5 * skew_squared(w)
    return axis_angle_rotation(w / theta, theta)


@jit
def so3_log(R):
    """Logarithm of SO(3): R (3, 3) → rotation vector (3,) in rad, angle in [0, π].

    Uses the antisymmetric part below 90° and the symmetric part above, so that the axis
    stays accurate up to and at π.
    """
    cos_t = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    cos_t = min(1.0, max(-1.0, cos_t))
    u = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # 2 sinθ a
    sin_t = 0.5 * np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    theta = np.arctan2(sin_t, cos_t)
    if theta < _SMALL_ANGLE:
        return (0.5 + theta * theta / 12.0) * u
    if cos_t > 0.0:
        return (0.5 * theta / sin_t) * u
    # R + Rᵀ = 2 cosθ 1 + 2 (1 − cosθ) a aᵀ
    A = (0.5 * (R + R.T) - cos_t * np.eye(3)) / (1.0 - cos_t)
    k = 0
    if A[1, 1] > A[k, k]:
        k = 1
    if A[2, 2] > A[k, k]:
        k = 2
    a = A[:, k] / np.sqrt(A[k, k])
    if a[0] * u[0] + a[1] * u[1] + a[2] * u[2] < 0.0:
        a = -a
    return theta * a


@jit
def quat_normalize(quat):
    """Unit quaternion (4,) ``[x, y, z, w]`` with ``w ≥ 0``."""
    n = np.sqrt(np.sum(quat * quat))
    q = quat / n
    if q[3] < 0.0:
        q = -q
    return q


@jit_inline
def _quat_rotation(quat, s):
    """``R = 1 + s (w q̃ + q̃ q̃)`` (3, 3) of ``quat`` ``[x, y, z, w]``: ``s = 2`` for a unit
    quaternion, ``2 / |q|²`` for the rotation of ``q / |q|``."""
    x, y, z, w = quat[0], quat[1], quat[2], quat[3]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - s * (y * y + z * z)
    R[0, 1] = s * (x * y - z * w)
    R[0, 2] = s * (x * z + y * w)
    R[1, 0] = s * (x * y + z * w)
    R[1, 1] = 1.0 - s * (x * x + z * z)
    R[1, 2] = s * (y * z - x * w)
    R[2, 0] = s * (x * z - y * w)
    R[2, 1] = s * (y * z + x * w)
    R[2, 2] = 1.0 - s * (x * x + y * y)
    return R


@jit
def quat_to_rotation(quat):
    """Unit quaternion ``[x, y, z, w]`` (4,) → rotation matrix (3, 3)."""
    return _quat_rotation(quat, 2.0)


@jit
def normalized_quat_to_rotation(quat):
    """Quaternion ``[x, y, z, w]`` (4,) of any non-zero norm → the rotation (3, 3) of ``q / |q|``,
    without forming ``q / |q|``."""
    return _quat_rotation(quat, 2.0 / (quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2]
                                       + quat[3] * quat[3]))


@jit
def rotation_to_quat(R):
    """Rotation matrix (3, 3) → unit quaternion ``[x, y, z, w]`` (4,) with ``w ≥ 0`` (Shepperd)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    q = np.empty(4)
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + tr)
        q[3] = 0.25 * s
        q[0] = (R[2, 1] - R[1, 2]) / s
        q[1] = (R[0, 2] - R[2, 0]) / s
        q[2] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q[3] = (R[2, 1] - R[1, 2]) / s
        q[0] = 0.25 * s
        q[1] = (R[0, 1] + R[1, 0]) / s
        q[2] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q[3] = (R[0, 2] - R[2, 0]) / s
        q[0] = (R[0, 1] + R[1, 0]) / s
        q[1] = 0.25 * s
        q[2] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q[3] = (R[1, 0] - R[0, 1]) / s
        q[0] = (R[0, 2] + R[2, 0]) / s
        q[1] = (R[1, 2] + R[2, 1]) / s
        q[2] = 0.25 * s
    return quat_normalize(q)


@jit
def quat_multiply(a, b):
    """Hamilton product ``a ⊗ b`` of quaternions ``[x, y, z, w]`` (4,)."""
    ax, ay, az, aw = a[0], a[1], a[2], a[3]
    bx, by, bz, bw = b[0], b[1], b[2], b[3]
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])


@jit
def rpy_to_rotation(rpy):
    """URDF roll-pitch-yaw (3,) in rad → ``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` (3, 3)."""
    cr, sr = np.cos(rpy[0]), np.sin(rpy[0])
    cp, sp = np.cos(rpy[1]), np.sin(rpy[1])
    cy, sy = np.cos(rpy[2]), np.sin(rpy[2])
    R = np.empty((3, 3))
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr
    return R


@jit
def rotation_to_rpy(R):
    """Rotation matrix (3, 3) → URDF roll-pitch-yaw (3,) in rad; roll = 0 at gimbal lock.

    The pitch is ``atan2(−R₂₀, |(R₀₀, R₁₀)|)``, exact to rounding up to the lock (``arcsin``
    amplified rounding by 1/cos(pitch) there). Roll is taken from ``Rz(yaw)ᵀ R = Ry Rx``,
    whose row 1 is ``[0, cos r, −sin r]``: near the lock yaw comes from entries of the size of
    cos(pitch) and loses digits, and roll then makes up for them, so the angles still give
    ``R`` back to rounding (roll from ``R₂₁, R₂₂`` alone was off by 1e-3 at 1e-13 rad).
    """
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[2, 1], R[2, 2]) < 1e-14:              # the lock: roll and yaw are one angle
        return np.array([0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])])
    yaw = np.arctan2(R[1, 0], R[0, 0])
    cy, sy = np.cos(yaw), np.sin(yaw)
    roll = np.arctan2(sy * R[0, 2] - cy * R[1, 2], cy * R[1, 1] - sy * R[0, 1])
    return np.array([roll, pitch, yaw])
