"""Spatial algebra: rotations, 6-D motion and force transforms, cross operators, inertia.

Conventions (DESIGN.md): a motion vector is ``[ω; v]`` and a force vector ``[n; f]``,
angular part first. A coordinate transform is kept as the pair ``(E, r)``: ``E`` rotates
coordinates of frame A into frame B and ``r`` is B's origin in A coordinates, so that

    X = [[E, 0], [-E r̃, E]]                       (RBDA eq. 2.24; the paper's ``ᵢ₋₁X``)

maps motion vectors from A to B and ``Xᵀ`` maps force vectors from B to A.

Every function is a small pure function, compiled with Numba so that the kernels in
:mod:`coopdyn.algorithms` can call it; each is also callable from Python.
"""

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
