"""The system state: base pose and twist, joint positions and rates."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from coopdyn.spatial import homogeneous, quat_to_rotation

_UNIT_QUATERNION_TOLERANCE = 1e-6


def _vector(name: str, value, size: int | None) -> np.ndarray:
    a = np.array(value, dtype=np.float64).reshape(-1) if np.ndim(value) else np.array([value], float)
    if size is not None and a.shape != (size,):
        raise ValueError(f"State.{name} must have shape ({size},), got {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"State.{name} contains NaN or infinite values")
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class State:
    """Where the system is and how it moves.

    Attributes
    ----------
    base_position : (3,) base-frame origin in the world frame, m.
    base_quaternion : (4,) base → world rotation, ``[x, y, z, w]``, unit norm.
    base_twist : (6,) ``[ω; v]`` of the base in base-frame coordinates, rad/s and m/s
        (``v`` is the velocity of the base-frame origin). Zero for a fixed base.
    q : (n,) joint positions, all arms in file order, rad or m.
    qd : (n,) joint rates, rad/s or m/s.

    Arrays are copied and made read-only; use :meth:`replace` for a changed state.
    """

    base_position: np.ndarray
    base_quaternion: np.ndarray
    base_twist: np.ndarray
    q: np.ndarray
    qd: np.ndarray

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("base_position", _vector("base_position", self.base_position, 3))
        quat = _vector("base_quaternion", self.base_quaternion, 4)
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > _UNIT_QUATERNION_TOLERANCE:
            raise ValueError(f"State.base_quaternion must have unit norm, got norm {norm:.9g}")
        quat = quat / norm
        quat.flags.writeable = False
        set_("base_quaternion", quat)
        set_("base_twist", _vector("base_twist", self.base_twist, 6))
        set_("q", _vector("q", self.q, None))
        set_("qd", _vector("qd", self.qd, self.q.shape[0]))

    @classmethod
    def at_rest(cls, system, q=None, *, base_position=(0.0, 0.0, 0.0),
                base_quaternion=(0.0, 0.0, 0.0, 1.0)) -> "State":
        """A state with zero velocities; ``q`` (n,) defaults to the model's home configuration."""
        n = system.n_joints
        return cls(base_position=base_position, base_quaternion=base_quaternion,
                   base_twist=np.zeros(6), q=system.model.home if q is None else q,
                   qd=np.zeros(n))

    def replace(self, **changes) -> "State":
        """A copy with the given fields replaced."""
        return dataclasses.replace(self, **changes)

    @property
    def base_rotation(self) -> np.ndarray:
        """(3, 3) base → world rotation."""
        return quat_to_rotation(self.base_quaternion)

    @property
    def base_pose(self) -> np.ndarray:
        """(4, 4) base frame in the world frame."""
        return homogeneous(self.base_rotation, self.base_position)


def check_state(system, state: State) -> None:
    """Boundary check: ``state`` fits ``system``. Raises ValueError with the field named."""
    if not isinstance(state, State):
        raise TypeError(f"expected a coopdyn.State, got {type(state).__name__}")
    n = system.n_joints
    if state.q.shape != (n,):
        raise ValueError(f"State.q has {state.q.shape[0]} entries but {system.name!r} has {n} joints")
    if system.fixed_base and np.any(state.base_twist != 0.0):
        raise ValueError("State.base_twist must be zero for a fixed-base system")


def check_vector(name: str, value, size: int) -> np.ndarray:
    """Boundary check of an input vector: float64, shape (size,), finite."""
    a = np.ascontiguousarray(value, dtype=np.float64)
    if a.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a
