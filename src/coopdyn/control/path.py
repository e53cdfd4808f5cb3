"""Payload pose paths through waypoints: minimum-jerk timing, orientation on SO(3).

Between waypoints ``k`` and ``k+1`` the path follows the minimum-jerk profile
``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` (the quintic with zero velocity and acceleration at both
ends), the position on the straight line and the orientation on the geodesic
``R(s) = R_k exp(s û)``, ``u = log(R_kᵀ R_{k+1})``. The world angular velocity is then
``ω = R_k u ṡ`` and its derivative ``R_k u s̈``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn._jit import jit
from coopdyn.control._checks import as_array, check_poses
from coopdyn.spatial import homogeneous, rpy_to_rotation, so3_log
from coopdyn.spatial.rotation import so3_exp
from coopdyn.state import is_number


@jit
def minimum_jerk(tau: float) -> tuple[float, float, float]:
    """``(s, ds/dτ, d²s/dτ²)`` of the minimum-jerk profile at ``τ ∈ [0, 1]``."""
    t2 = tau * tau
    return (t2 * tau * (10 - 15 * tau + 6 * t2), 30 * t2 * (1 - 2 * tau + t2),
            60 * tau * (1 - 3 * tau + 2 * t2))


@jit
def sample_into(times, poses, log, axis, step, t, pose, twist, acc):
    """The path at ``t`` into ``pose`` (4, 4), ``twist`` (6,) ``[ω; v]`` and ``acc`` (6,) ``[ω̇; a]``,
    world: segment ``k`` is ``(R_k exp(s û_k), p_k + s Δp_k)`` with ``ω = R_k u_k ṡ`` (``axis``)."""
    K = times.shape[0]
    held = not times[0] < t < times[K - 1]          # before the first or after the last waypoint
    if held:
        k = 0 if t <= times[0] else K - 1
    else:
        k = np.searchsorted(times, t, side="right") - 1
    span = 1.0 if held else times[k + 1] - times[k]
    s, ds, dds = (0.0, 0.0, 0.0) if held else minimum_jerk((t - times[k]) / span)
    rate, rate2 = ds / span, dds / (span * span)
    for i in range(3):
        twist[i], twist[3 + i] = 0.0, 0.0
        acc[i], acc[3 + i] = 0.0, 0.0
        pose[3, i] = 0.0
        pose[i, 3] = poses[k, i, 3]
    pose[3, 3] = 1.0
    for i in range(3):
        for j in range(3):
            pose[i, j] = poses[k, i, j]
    if held:
        return
    E = so3_exp(s * log[k])
    for i in range(3):                                 # R_k exp(s û_k)
        r0, r1, r2 = poses[k, i, 0], poses[k, i, 1], poses[k, i, 2]
        for j in range(3):
            pose[i, j] = r0 * E[0, j] + r1 * E[1, j] + r2 * E[2, j]
        pose[i, 3] += s * step[k, i]
        twist[i], twist[3 + i] = axis[k, i] * rate, step[k, i] * rate
        acc[i], acc[3 + i] = axis[k, i] * rate2, step[k, i] * rate2


@dataclass(frozen=True, eq=False)
class PosePath:
    """A pose trajectory through waypoints (world frame).

    times : (K,) finite, strictly increasing, s (K ≥ 1). poses : (K, 4, 4) homogeneous
    payload poses at those times, world frame, translation in m (rotation blocks
    orthonormal with det +1, bottom rows ``[0, 0, 0, 1]``).
    Before the first and after the last waypoint the pose holds.
    """

    times: np.ndarray
    poses: np.ndarray

    def __post_init__(self):
        t = as_array("PosePath.times", self.times, ("K",), hint=", s")
        if t.shape[0] < 1:
            raise ValueError("PosePath.times needs at least one waypoint time, got none")
        step = np.flatnonzero(np.diff(t) <= 0.0)
        if step.size:
            k = int(step[0])
            raise ValueError(f"PosePath.times must be strictly increasing, got times[{k}] = "
                             f"{t[k]:g} then times[{k + 1}] = {t[k + 1]:g}")
        T = as_array("PosePath.poses", self.poses, (t.shape[0], 4, 4),
                     hint=" (one 4×4 pose per time, world, m)")
        check_poses("PosePath.poses", T)
        # per segment, derived once: the rotation log u (world: R_k u) and the displacement
        u = np.array([so3_log(np.ascontiguousarray(Ta[:3, :3].T @ Tb[:3, :3]))
                      for Ta, Tb in zip(T[:-1], T[1:])]).reshape(-1, 3)
        axis = np.ascontiguousarray(np.einsum("kij,kj->ki", T[:-1, :3, :3], u))
        dp = T[1:, :3, 3] - T[:-1, :3, 3]
        for name, a in (("times", t), ("poses", T), ("_log", u), ("_axis", axis), ("_step", dp)):
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __reduce__(self):
        """Pickled and copied by its waypoints: rebuilt through the checks, read-only."""
        return type(self), (np.array(self.times), np.array(self.poses))

    @classmethod
    def from_waypoints(cls, waypoints) -> "PosePath":
        """From ``[(t, xyz, rpy), ...]`` (s, m, rad; URDF roll-pitch-yaw)."""
        times = [w[0] for w in waypoints]
        poses = [homogeneous(rpy_to_rotation(as_array(f"waypoints[{k}] rpy", w[2], (3,))),
                             as_array(f"waypoints[{k}] xyz", w[1], (3,)))
                 for k, w in enumerate(waypoints)]
        return cls(times=times, poses=poses)

    @classmethod
    def hold(cls, pose) -> "PosePath":
        """A path that stays at ``pose`` (4, 4), world frame, translation in m."""
        return cls(times=[0.0], poses=[pose])

    @property
    def duration(self) -> float:
        """Time of the last waypoint, s."""
        return float(self.times[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pose (4, 4), twist (6,) [ω; v], acceleration (6,) [ω̇; a])`` at ``t`` (s), world:
        m; rad/s and m/s; rad/s² and m/s² (``v``, ``a`` of the pose's origin)."""
        if not is_number(t):
            raise TypeError(f"PosePath.sample: t must be a number (s), got {t!r}")
        t = float(t)
        if t != t:
            raise ValueError("PosePath.sample: t is NaN")
        pose, twist, acc = np.empty((4, 4)), np.empty(6), np.empty(6)
        sample_into(self.times, self.poses, self._log, self._axis, self._step, t, pose, twist, acc)
        return pose, twist, acc
