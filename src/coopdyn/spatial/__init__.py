"""Spatial algebra: rotations, 6-D motion and force transforms, cross operators, inertia.

Conventions (DESIGN.md): a motion vector is ``[ω; v]`` and a force vector ``[n; f]``,
angular part first. A coordinate transform is kept as the pair ``(E, r)``: ``E`` rotates
coordinates of frame A into frame B and ``r`` is B's origin in A coordinates, so that

    X = [[E, 0], [-E r̃, E]]                       (RBDA eq. 2.24; the paper's ``ᵢ₋₁X``)

maps motion vectors from A to B and ``Xᵀ`` maps force vectors from B to A.

Every function is a small pure function, compiled with Numba so that the kernels in
:mod:`coopdyn.algorithms` can call it (from the submodules). The names exported here are
their Python faces: lists, tuples, integers and read-only or strided arrays are turned
into float64 arrays first, so ``homogeneous(R, [0, 0, 1])`` works and every kernel keeps
one compiled variant. ``f.kernel`` is the compiled function, ``f.py_func`` its plain-Python
body (no compilation).
"""

import functools
import inspect

import numpy as np

from coopdyn.spatial.rotation import (
    axis_angle_rotation,
    quat_multiply,
    quat_normalize,
    quat_to_rotation,
    rotation_to_quat,
    rotation_to_rpy,
    rpy_to_rotation,
    skew,
    so3_exp,
    so3_log,
)
from coopdyn.spatial.motion import (
    cross_force,
    cross_motion,
    crf,
    crm,
    force_transform_transpose,
    motion_transform,
    motion_transform_inverse,
    xmat,
)
from coopdyn.spatial.inertia import (
    rigid_inertia_apply,
    rigid_inertia_to_parent,
    spatial_inertia,
    spatial_inertia_parameters,
)
from coopdyn.spatial.pose import (
    homogeneous,
    pose_error,
    pose_inverse,
    se3_exp,
)



def _argument(value):
    """A kernel argument: float64 C-contiguous writeable arrays pass as they are."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        if value.dtype == np.float64 and flags.c_contiguous and flags.writeable:
            return value
        return np.array(value, dtype=np.float64, order="C")
    if isinstance(value, (list, tuple)):
        return np.array(value, dtype=np.float64)
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return float(value)
    return value


V3, V4, V6, M3, M4, SCALAR = (3,), (4,), (6,), (3, 3), (4, 4), ()
_SHAPES = {
    "axis_angle_rotation": (V3, SCALAR), "cross_force": (V6, V6), "cross_motion": (V6, V6),
    "crf": (V6,), "crm": (V6,), "force_transform_transpose": (M3, V3, V6),
    "homogeneous": (M3, V3), "motion_transform": (M3, V3, V6),
    "motion_transform_inverse": (M3, V3, V6), "pose_error": (M4, M4), "pose_inverse": (M4,),
    "quat_multiply": (V4, V4), "quat_normalize": (V4,), "quat_to_rotation": (V4,),
    "rigid_inertia_apply": (SCALAR, V3, M3, V6),
    "rigid_inertia_to_parent": (SCALAR, V3, M3, M3, V3),
    "rotation_to_quat": (M3,), "rotation_to_rpy": (M3,), "rpy_to_rotation": (V3,),
    "se3_exp": (V6,), "skew": (V3,), "so3_exp": (V3,), "so3_log": (M3,),
    "spatial_inertia": (SCALAR, V3, M3), "spatial_inertia_parameters": (SCALAR, V3, M3),
    "xmat": (M3, V3),
}
"""The shape of each argument of each exported function (the kernels do not check them)."""


def _python_face(kernel, shapes):
    signature = inspect.signature(kernel.py_func)
    names = list(signature.parameters)

    @functools.wraps(kernel)
    def call(*args, **kwargs):
        if kwargs or len(args) != len(shapes):     # by name, as help() shows them
            args = signature.bind(*args, **kwargs).args
        for name, value, shape in zip(names, args, shapes):
            if np.shape(value) != shape:
                raise ValueError(f"{kernel.__name__}: {name} must have shape {shape}, got "
                                 f"{np.shape(value)}")
        return kernel(*map(_argument, args))

    call.kernel = kernel
    call.py_func = kernel.py_func
    return call


__all__ = [
    "axis_angle_rotation",
    "cross_force",
    "cross_motion",
    "crf",
    "crm",
    "force_transform_transpose",
    "homogeneous",
    "motion_transform",
    "motion_transform_inverse",
    "pose_error",
    "pose_inverse",
    "quat_multiply",
    "quat_normalize",
    "quat_to_rotation",
    "rigid_inertia_apply",
    "rigid_inertia_to_parent",
    "rotation_to_quat",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "se3_exp",
    "skew",
    "so3_exp",
    "so3_log",
    "spatial_inertia",
    "spatial_inertia_parameters",
    "xmat",
]

for _name in __all__:
    globals()[_name] = _python_face(globals()[_name], _SHAPES[_name])
del _name
