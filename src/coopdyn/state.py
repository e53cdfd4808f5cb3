"""The system state: base pose and twist, joint positions and rates."""

from __future__ import annotations

import dataclasses
import functools
import numbers
from dataclasses import dataclass

import numpy as np

from coopdyn.spatial import homogeneous, quat_to_rotation
from coopdyn.spatial.linalg3 import all_finite

UNIT_QUATERNION_TOLERANCE = 1e-6


_FIELDS = ("base_position", "base_quaternion", "base_twist", "q", "qd")


def _vector(name: str, value, size: int | None, why: str = "") -> np.ndarray:
    """``value`` as a float64 vector (a view when it already is one), its shape checked
    (``why`` the size is what it is, for the message)."""
    if value is None:
        raise ValueError(f"State.{name} is required")
    a = value if type(value) is np.ndarray and value.dtype is _F64 else float_array(value)
    if a is None:
        raise ValueError(f"State.{name} must be a vector of numbers, got {_not_real(value)}")
    if a.ndim != 1 or (size is not None and a.shape[0] != size):
        raise ValueError(f"State.{name} must have shape ({'n' if size is None else size},)"
                         f"{why}, got {a.shape}")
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

    vector : (13 + 2n,) all of the above packed ``[p_b, quat_b, V_b, q, q̇]``; the fields are
        read-only views into it (the kernels take it whole).

    Arrays are copied and made read-only; use :meth:`replace` for a changed state.
    """

    base_position: np.ndarray
    base_quaternion: np.ndarray
    base_twist: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    vector: np.ndarray = dataclasses.field(init=False, repr=False)
    _buffer: np.ndarray = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        q = _vector("q", self.q, None)
        n = q.shape[0]
        qd = _vector("qd", self.qd, n, " to match State.q")
        x = np.empty(13 + 2 * n)          # one buffer; the fields are views into it
        x[0:3] = _vector("base_position", self.base_position, 3)
        x[3:7] = _vector("base_quaternion", self.base_quaternion, 4)
        x[7:13] = _vector("base_twist", self.base_twist, 6)
        x[13:13 + n] = q
        x[13 + n:] = qd
        view = x.view()
        view.flags.writeable = False
        fields = (view[0:3], view[3:7], view[7:13], view[13:13 + n], view[13 + n:])
        if not all_finite(x):             # one check of the whole buffer; then name the field
            name = next(k for k, a in zip(_FIELDS, fields) if not np.all(np.isfinite(a)))
            raise ValueError(f"State.{name} contains NaN or infinite values")
        x[3:7] /= unit_norm("State.base_quaternion", x[3:7])
        set_("_buffer", x)               # writeable, for the kernels only (one compiled variant)
        set_("vector", view)
        for name, a in zip(_FIELDS, fields):
            set_(name, a)

    @classmethod
    def at_rest(cls, system, q=None, *, base_position=(0.0, 0.0, 0.0),
                base_quaternion=(0.0, 0.0, 0.0, 1.0)) -> "State":
        """A state with zero velocities.

        q : (n,) joint positions, rad or m (default: the model's home configuration).
        base_position : (3,) world frame, m. base_quaternion : (4,) base → world ``[x, y, z, w]``.
        """
        n = system.n_joints
        q = system.model.home if q is None else _vector("q", q, None)
        if q.shape != (n,):
            raise ValueError(f"State.at_rest: q must have shape ({n},) for {system.name!r}, got "
                             f"{q.shape}")
        return cls(base_position=base_position, base_quaternion=base_quaternion,
                   base_twist=np.zeros(6), q=q, qd=np.zeros(n))

    def replace(self, **changes) -> "State":
        """A copy with the given fields replaced."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_vector(cls, x) -> "State":
        """The state of a packed vector ``[p_b (3), quat_b (4), V_b (6), q (n), q̇ (n)]``, checked
        as :class:`State` checks its fields (the quaternion of unit norm within
        :data:`UNIT_QUATERNION_TOLERANCE`, then normalised)."""
        x = real_array("State.from_vector: x", x)
        if x.ndim != 1 or x.shape[0] < 13 or (x.shape[0] - 13) % 2:
            raise ValueError(f"a state vector has 13 + 2n entries, got shape {x.shape}")
        n = (x.shape[0] - 13) // 2
        return cls(base_position=x[0:3], base_quaternion=x[3:7], base_twist=x[7:13],
                   q=x[13:13 + n], qd=x[13 + n:])

    def __reduce__(self):
        """Pickle and deepcopy as the packed vector: the copy is a State like any other, its
        fields read-only views of its own buffer."""
        return State.from_vector, (np.array(self.vector),)

    @functools.cached_property
    def _arrays(self):
        """``(p_b, quat_b, V_b, q, q̇)`` as writeable views of the kernels' buffer (internal:
        read-only and writeable arrays are distinct types to the compiler; one set is kept)."""
        x = self._buffer
        n = (x.shape[0] - 13) // 2
        return x[0:3], x[3:7], x[7:13], x[13:13 + n], x[13 + n:]

    @property
    def base_rotation(self) -> np.ndarray:
        """(3, 3) base → world rotation."""
        return quat_to_rotation(self._buffer[3:7])       # compiled; the buffer's type

    @property
    def base_pose(self) -> np.ndarray:
        """(4, 4) base frame in the world frame."""
        return homogeneous.py_func(self.base_rotation, self.base_position)


def check_state(system, state: State) -> None:
    """Boundary check: ``state`` fits ``system``. Raises ValueError with the field named."""
    if not isinstance(state, State):
        raise TypeError(f"expected a coopdyn.State, got {type(state).__name__}")
    model = check_system(system)
    if state.vector.shape[0] != model.state_size:
        raise ValueError(f"State.q has {state.q.shape[0]} entries but {system.name!r} has "
                         f"{model.n_joints} joints")
    if model.fixed_base and state.vector[7:13].any():
        raise ValueError("State.base_twist must be zero for a fixed-base system")


def check_system(system):
    """Boundary check: ``system`` is a :class:`~coopdyn.System` (TypeError otherwise); returns
    its compiled model."""
    try:
        return system.model
    except AttributeError:
        raise TypeError(f"expected a coopdyn.System (coopdyn.load_system), got "
                        f"{type(system).__name__}") from None


def require_payload(system, what: str) -> None:
    """Boundary check: ``system`` has a payload, which ``what`` (a function or an argument,
    e.g. ``"inverse_dynamics: internal_wrenches"``) needs."""
    check_system(system)
    if not system.has_payload:
        raise ValueError(f"{what} needs a payload, and {system.name!r} has none")


_F64 = np.dtype(np.float64)


def check_vector(name: str, value, size: int, *, finite: bool = True,
                 read_only: bool = False) -> np.ndarray:
    """Boundary check of an input vector: float64, shape (size,), finite.

    ``finite=False`` leaves the NaN check to a kernel that reports it (the fast paths).
    ``read_only=True``: the kernel takes it as a read-only input (``Entry(inputs=...)``), so a
    read-only array passes without a copy; otherwise kernels take writeable C arrays.
    """
    a = value if type(value) is np.ndarray and value.dtype is _F64 else real_array(name, value)
    if a.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {a.shape}")
    flags = a.flags
    if not (flags.c_contiguous and (read_only or flags.writeable)):
        a = np.array(a, dtype=np.float64, order="C")
    if finite and not all_finite(a):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def is_number(value) -> bool:
    """A real number that is no bool (``True`` is an int to Python, not a number here)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_positive(name: str, value, unit: str = "", *, zero: bool = False) -> float:
    """Boundary check of a scalar option: a real number, finite and > 0 (≥ 0 with ``zero``;
    ``unit`` follows it in the message, e.g. ``" (s)"``). TypeError for a non-number,
    ValueError otherwise."""
    bound = "≥ 0" if zero else "> 0"
    if not is_number(value):
        raise TypeError(f"{name} must be a number {bound}{unit}, got {value!r}")
    if not (np.isfinite(value) and (value >= 0 if zero else value > 0)):
        raise ValueError(f"{name} must be finite and {bound}{unit}, got {value!r}")
    return float(value)


def check_count(name: str, value) -> int:
    """Boundary check of a count option: a whole number ≥ 1 (an int or a NumPy integer)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a whole number ≥ 1, got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a whole number ≥ 1, got {value!r}")
    return int(value)


def unit_norm(name: str, quat: np.ndarray) -> float:
    """The norm of the quaternion ``quat`` (4,), checked to be 1 within
    :data:`UNIT_QUATERNION_TOLERANCE` (ValueError naming ``name`` otherwise)."""
    norm = float(np.sqrt(quat @ quat))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise ValueError(f"{name} must have unit norm, got norm {norm:.9g}")
    return norm


def float_array(value) -> np.ndarray | None:
    """``value`` as a fresh writeable float64 C array, or None when it does not hold real
    numbers (complex ones included: their imaginary part would be lost)."""
    if value is None:                    # NumPy would make it a NaN
        return None
    try:
        if np.iscomplexobj(value):
            return None
        return np.array(value, dtype=np.float64, order="C")
    except (TypeError, ValueError):
        return None


def real_array(name: str, value) -> np.ndarray:
    """Boundary conversion of the argument ``name``: a float64 array (``value`` itself when it
    is one), else TypeError naming it (text, complex numbers, ragged lists, None)."""
    if type(value) is np.ndarray and value.dtype is _F64:
        return value
    a = float_array(value)
    if a is None:
        raise TypeError(f"{name} must be an array of real numbers, got {_not_real(value)}")
    return a


def _not_real(value) -> str:
    """What a value that :func:`float_array` refused holds, for a message."""
    try:
        if np.iscomplexobj(value):
            return "complex numbers"
    except (TypeError, ValueError):
        pass
    return f"{value!r:.60}" if isinstance(value, str) else f"type {type(value).__name__}"


def described(value) -> str:
    """What a value looks like, for a message: ``shape (k,)``, or its type if not numbers."""
    a = float_array(value)
    return f"type {type(value).__name__}" if a is None else f"shape {a.shape}"


def check_returned(what: str, value, size: int, t: float, meaning: str = "") -> np.ndarray:
    """What a user callable ``what`` returned at time ``t`` (s), checked: (size,) numbers
    (``meaning`` follows the shape in the message, e.g. ``" wrench [n; f] (N·m, N)"``)."""
    a = float_array(value)
    if a is None or a.shape != (size,):
        raise ValueError(f"{what} must return a ({size},){meaning}; at t = {t:.6g} s it "
                         f"returned {described(value)}")
    return a
