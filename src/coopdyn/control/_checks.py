"""Boundary checks of the controllers' and paths' arguments: one error that names the input."""

from __future__ import annotations

import numpy as np

from coopdyn.state import float_array, unit_norm

ROTATION_TOLERANCE = 1e-6   # |RᵀR − 1| and |det R − 1| accepted for a rotation block


def _shape_text(shape) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def as_array(name: str, value, shape, *, hint: str = "", scalar: bool = False) -> np.ndarray:
    """``value`` as a finite float64 array (a fresh copy) of ``shape``.

    ``shape`` holds ints, or a str (``"K"``) for a dimension of any length; ``scalar``
    accepts a number and broadcasts it; ``hint`` follows the expected shape in the message.
    """
    a = float_array(value)
    if a is None:
        raise TypeError(f"{name} must be an array of numbers of shape {_shape_text(shape)}{hint}, "
                        f"got {value!r}")
    if scalar and a.ndim == 0:
        a = np.full(shape, a.item())
    if a.ndim != len(shape) or any(isinstance(d, int) and d != k for d, k in zip(shape, a.shape)):
        got = f"the scalar {a.item()!r}" if a.ndim == 0 else f"shape {a.shape}"
        raise ValueError(f"{name} must have shape {_shape_text(shape)}{hint}, got {got}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def unit_quaternion(name: str, value) -> np.ndarray:
    """A (4,) ``[x, y, z, w]`` of unit norm (to :class:`~coopdyn.State`'s tolerance), normalised."""
    quat = as_array(name, value, (4,), hint=" [x, y, z, w]")
    return quat / unit_norm(name, quat)


def check_poses(name: str, poses: np.ndarray) -> None:
    """Each (4, 4) of ``poses`` (K, 4, 4) is homogeneous: an orthonormal, right-handed
    rotation block and a bottom row ``[0, 0, 0, 1]``, to :data:`ROTATION_TOLERANCE`."""
    bottom = np.abs(poses[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    R = poses[:, :3, :3]
    ortho = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    for k in range(poses.shape[0]):
        if bottom[k] > ROTATION_TOLERANCE:
            raise ValueError(f"{name}[{k}] must have the bottom row [0, 0, 0, 1], got "
                             f"{poses[k, 3].tolist()}")
        if ortho[k] > ROTATION_TOLERANCE or abs(det[k] - 1.0) > ROTATION_TOLERANCE:
            raise ValueError(f"{name}[{k}][:3, :3] must be a rotation (orthonormal, det +1), got "
                             f"max |RᵀR − 1| = {ortho[k]:.3g} and det {det[k]:.9g}")
