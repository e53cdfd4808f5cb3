"""Public batch dynamics: forward dynamics of many states at once, spread over the cores.

The states are packed into the kernels' (N, 13 + 2n) state vectors (:func:`state_vectors`)
and evaluated by :mod:`coopdyn.algorithms.batch` with ``numba.prange``, each row by the
kernel :func:`~coopdyn.forward_dynamics` calls. The two are compiled separately, with
reassociation allowed (:mod:`coopdyn._jit`), so a row equals the single call to rounding,
not bit for bit (1e-13 relative where the grasps are regular).
"""

from __future__ import annotations

import numpy as np

from coopdyn.algorithms import constrained as _fd
from coopdyn._packed import Packed, slot
from coopdyn.dynamics import ForwardDynamics, _nonfinite
from coopdyn.state import UNIT_QUATERNION_TOLERANCE, check_system, real_array


class ForwardDynamicsBatch(Packed):
    """Result of :func:`forward_dynamics_batch` (read-only): the :class:`~coopdyn.ForwardDynamics`
    of ``N`` states, as a sequence (``len``, ``batch[i]``, iteration, a slice is a batch) and
    as its fields with a leading axis of ``N`` states.

    qdd : (N, n) joint accelerations, rad/s² or m/s².
    base_acc : (N, 6) base-twist derivatives ``[ω̇; v̇]``, base frame, rad/s² and m/s²
        (zeros if fixed).
    payload_acc : (N, 6) ``[ω̇; a_com]``, world frame, rad/s² and m/s² (zeros without a payload).
    ee_wrenches : (N, m, 6) ``[n; f]`` by each EE on the payload, world frame, about the EE
        origin, N·m and N (zeros without a payload).
    regular : (N,) bool, False where the grasps over-constrain the arms (least-norm wrenches).
    """

    __slots__ = ()
    _fields = ForwardDynamics._fields
    _shown = ("regular",)

    def __new__(cls, out: np.ndarray, n: int, m: int):
        out.setflags(False)              # read-only; positional is twice as fast as write=False
        return tuple.__new__(cls, (out, n, m))

    @property
    def base_acc(self) -> np.ndarray:
        return slot(self, 0)[:, :6]

    @property
    def qdd(self) -> np.ndarray:
        return slot(self, 0)[:, 6:6 + slot(self, 1)]

    @property
    def payload_acc(self) -> np.ndarray:
        n = slot(self, 1)
        return slot(self, 0)[:, 6 + n:12 + n]

    @property
    def ee_wrenches(self) -> np.ndarray:
        n, m = slot(self, 1), slot(self, 2)
        return slot(self, 0)[:, 12 + n:12 + n + 6 * m].reshape(-1, m, 6)

    @property
    def regular(self) -> np.ndarray:
        return slot(self, 0)[:, -1] == _fd.STATUS_OK

    def __len__(self) -> int:
        return int(slot(self, 0).shape[0])

    def __getitem__(self, index):
        """State ``index``'s :class:`~coopdyn.ForwardDynamics`, or a slice's batch."""
        out, n, m = tuple.__iter__(self)
        if isinstance(index, slice):
            return ForwardDynamicsBatch(out[index], n, m)
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
            raise TypeError(f"a batch is indexed by a state number or a slice, got {index!r}")
        return ForwardDynamics((out[index], n, m))

    def __iter__(self):
        return (self[i] for i in range(len(self)))


def _batch(name: str, value, rows: int, width: int) -> np.ndarray:
    """``value`` as a (rows, width) float64 writeable C array (the one variant of the kernel
    ``coopdyn compile`` builds); one row may be given as a (width,) vector."""
    a = np.require(real_array(name, value), requirements="CW")
    if rows == 1 and a.shape == (width,):
        a = a.reshape(1, width)
    if a.shape != (rows, width):
        raise ValueError(f"{name} must have shape ({rows}, {width}), got {a.shape}")
    return a


def state_vectors(base_position, base_quaternion, base_twist, q, qd) -> np.ndarray:
    """Pack ``N`` states into the (N, 13 + 2n) vectors the kernels take, rows
    ``[p_b, quat_b, V_b, q, q̇]``.

    base_position (N, 3) base origin, world, m; base_quaternion (N, 4) base → world
    ``[x, y, z, w]``; base_twist (N, 6) ``[ω; v]``, base frame, rad/s and m/s; q (N, n) rad
    or m; qd (N, n) rad/s or m/s. A single state may be given as plain vectors ((3,), (4,),
    (6,), (n,), (n,)). A wrong shape raises ValueError.
    Each quaternion must have unit norm to :class:`~coopdyn.State`'s tolerance; it is then
    normalised exactly.
    """
    given = {"base_position": base_position, "base_quaternion": base_quaternion,
             "base_twist": base_twist, "q": q, "qd": qd}
    arrays = {k: real_array(k, v) for k, v in given.items()}
    N = max((a.shape[0] for a in arrays.values() if a.ndim == 2), default=1)
    q = arrays["q"]
    if q.ndim != 2 and not (N == 1 and q.ndim == 1):
        raise ValueError(f"q must have shape ({N}, n), got {q.shape}")
    n = q.shape[-1]
    q = _batch("q", q, N, n)
    X = np.empty((N, 13 + 2 * n))
    X[:, 0:3] = _batch("base_position", arrays["base_position"], N, 3)
    quat = _batch("base_quaternion", arrays["base_quaternion"], N, 4)
    norm = np.linalg.norm(quat, axis=1, keepdims=True)
    off = np.flatnonzero(~(np.abs(norm[:, 0] - 1.0) <= UNIT_QUATERNION_TOLERANCE))
    if off.size:
        raise ValueError(f"base_quaternion must have unit norm: row {off[0]} has norm "
                         f"{norm[off[0], 0]:.9g}")
    X[:, 3:7] = quat / norm
    X[:, 7:13] = _batch("base_twist", arrays["base_twist"], N, 6)
    X[:, 13:13 + n] = q
    X[:, 13 + n:] = _batch("qd", arrays["qd"], N, n)
    return X


def forward_dynamics_batch(system, base_position, base_quaternion, base_twist, q, qd, tau,
                           base_wrench=None) -> ForwardDynamicsBatch:
    """:func:`~coopdyn.forward_dynamics` of ``N`` states at once, spread over the cores.

    base_position (N, 3), base_quaternion (N, 4), base_twist (N, 6), q (N, n), qd (N, n),
    tau (N, n), base_wrench (N, 6) or None — the frames and units of :class:`~coopdyn.State`
    and :func:`~coopdyn.forward_dynamics`. A NaN or infinite input in any row raises ValueError.

    The states are spread over Numba's threads (OpenMP where it is installed). Threads may
    call it at once; but a process that has called it must not *fork* children that call
    it (GNU OpenMP kills them, and a fork-based ``multiprocessing.Pool`` then waits for
    ever): use the ``"spawn"`` or ``"forkserver"`` start method for such workers.
    """
    m = check_system(system)
    X = state_vectors(base_position, base_quaternion, base_twist, q, qd)
    N = X.shape[0]
    if X.shape[1] != m.state_size:
        raise ValueError(f"q must have {m.n_joints} columns for {system.name!r}")
    if m.fixed_base and np.any(X[:, 7:13]):
        raise ValueError("base_twist must be zero for a fixed-base system")
    T = _batch("tau", tau, N, m.n_joints)
    F = np.zeros((N, 6)) if base_wrench is None else _batch("base_wrench", base_wrench, N, 6)
    out = np.empty((N, m.n_joints + 12 + 6 * m.n_arms + 1))
    _batch_kernels().forward_batch(m.bodies, m.arms, m.system, X, T, F, out)
    status = out[:, -1]
    if np.any(status == _fd.STATUS_NONFINITE):
        rows = np.flatnonzero(status == _fd.STATUS_NONFINITE)
        raise _nonfinite(f"forward_dynamics_batch (rows {rows[:5].tolist()})",
                         **_inputs(X[rows], m.n_joints), tau=T[rows], base_wrench=F[rows])
    if np.any(status == _fd.STATUS_SINGULAR_MASS):
        raise np.linalg.LinAlgError("forward_dynamics_batch: a joint-space inertia is not positive definite")
    return ForwardDynamicsBatch(out, m.n_joints, m.n_arms)


def _inputs(X, n: int) -> dict[str, np.ndarray]:
    """The state arguments of :func:`state_vectors` in the packed rows ``X``, by name."""
    return {"base_position": X[:, 0:3], "base_quaternion": X[:, 3:7], "base_twist": X[:, 7:13],
            "q": X[:, 13:13 + n], "qd": X[:, 13 + n:]}


def _batch_kernels():
    from coopdyn.algorithms import batch   # the parallel kernels compile only when used
    return batch


__all__ = ["ForwardDynamicsBatch", "forward_dynamics_batch", "state_vectors"]
