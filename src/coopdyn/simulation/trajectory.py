"""The result of a simulation: a frozen record of arrays, one row per saved step."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import numbers
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coopdyn._atomic import atomic_write, atomic_write_text
from coopdyn.simulation.divergence import balance_error

_ARRAYS = ("t", "q", "qd", "qdd", "base_position", "base_quaternion", "base_twist", "base_acc",
           "payload_pose", "payload_twist", "momentum", "kinetic_energy", "closure_error", "tau",
           "base_wrench", "ee_wrenches", "internal_wrenches", "payload_reference",
           "potential_energy", "work")
_SINCE = {"potential_energy", "work"}    # absent from files of earlier versions: NaN there
_ROW = {"t": (), "kinetic_energy": (), "potential_energy": (), "work": (),
        "base_position": (3,), "base_quaternion": (4,), "payload_pose": (4, 4),
        "payload_reference": (4, 4), "q": ("n",), "qd": ("n",), "qdd": ("n",), "tau": ("n",),
        "closure_error": ("m", 6), "ee_wrenches": ("m", 6), "internal_wrenches": ("m", 6)}
"""The shape of one row of each array (``n`` joints, ``m`` arms); the others' is (6,)."""


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Time histories of a run; ``T`` rows, one per saved instant.

    t : (T,) s. q, qd, qdd : (T, n) joint positions (rad, m), rates (rad/s, m/s) and
    accelerations (rad/s², m/s²).
    base_position : (T, 3) m, world. base_quaternion : (T, 4) ``[x, y, z, w]`` base → world.
    base_twist : (T, 6) ``[ω; v]`` base frame, rad/s and m/s. base_acc : (T, 6) its time
    derivative, rad/s² and m/s².
    payload_pose : (T, 4, 4) world, m (identity rows without a payload).
    payload_twist : (T, 6) ``[ω; v_com]`` world, rad/s and m/s.
    momentum : (T, 6) ``[L; p]`` world, about the origin (N·m·s, N·s).
    kinetic_energy : (T,) J. closure_error : (T, m, 6) per arm (rad, m), world.
    tau : (T, n) applied joint torques (N·m, N). base_wrench : (T, 6) applied ``[n; f]``,
    base frame, N·m and N. ee_wrenches : (T, m, 6) ``[n; f]`` by each EE on the payload,
    world, about the EE origin, N·m and N. internal_wrenches : (T, m, 6) the internal
    (squeeze) part of ``ee_wrenches``: their component in the null space of the grasp map
    ``Wᵀ`` (it does not move the payload; see :mod:`coopdyn.dynamics`), same frames and
    units. payload_reference : (T, 4, 4) the controller's desired payload pose, world, m, or
    NaN where there is none.
    potential_energy : (T,) J, of gravity, ``−g · Σ mᵢ cᵢ`` (world COMs; zero without gravity).
    work : (T,) J, done on the system since the run's start by the joint torques and the base
    wrench, integrated with the integrator's own stages. ``kinetic_energy + potential_energy − work``
    is constant in an exact run (:meth:`energy_balance_error`). Both NaN when not known (a
    file of an earlier version, or not given).
    status : ``"ok"``, ``"interrupted"`` or a fault (``"nan"``; ``"closure"``: projection could
    not restore the closure, or without projection its error passed ``failure_tol``;
    ``"singular"``; ``"controller"``: a compiled controller returned arrays of the wrong size;
    ``"diverged"``: the energy balance broke, or a free-floating run's momentum drifted,
    :mod:`coopdyn.simulation.divergence`, or rk45/dop853 needed more than
    :data:`~coopdyn.simulation.adaptive.MAX_STEPS` steps in one output interval; ``"error"``:
    a user callable raised, and the trajectory came with the exception, see
    :func:`~coopdyn.simulate`).
    message : a one-line diagnostic when ``status != "ok"``.
    meta : free-form run information (system name, integrator, step, ...), JSON-serialisable;
    kept as JSON reads it back (tuples and arrays become lists, NumPy numbers Python ones), so
    that :meth:`save` and :meth:`load` give an equal trajectory.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    base_position: np.ndarray
    base_quaternion: np.ndarray
    base_twist: np.ndarray
    base_acc: np.ndarray
    payload_pose: np.ndarray
    payload_twist: np.ndarray
    momentum: np.ndarray
    kinetic_energy: np.ndarray
    closure_error: np.ndarray
    tau: np.ndarray
    base_wrench: np.ndarray
    ee_wrenches: np.ndarray
    internal_wrenches: np.ndarray
    payload_reference: np.ndarray
    status: str = "ok"
    message: str = ""
    meta: dict = field(default_factory=dict)
    potential_energy: np.ndarray | None = None
    work: np.ndarray | None = None

    def __post_init__(self):
        for name in _SINCE:
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(np.shape(self.t)[:1], np.nan))
        for name in _ARRAYS:
            a = np.array(getattr(self, name), dtype=np.float64)
            a.flags.writeable = False
            object.__setattr__(self, name, a)
        try:
            meta = json.loads(json.dumps(dict(self.meta), default=_plain))
        except (TypeError, ValueError) as err:
            raise TypeError(f"Trajectory.meta must be JSON-serialisable: {err}") from None
        object.__setattr__(self, "meta", meta)
        self._check_shapes()

    def _check_shapes(self) -> None:
        """Every array has ``t``'s rows and its own row shape (:data:`_ROW`); ``t`` increases."""
        if self.t.ndim != 1:
            raise ValueError(f"Trajectory.t must have shape (T,), got {self.t.shape}")
        sizes = {"n": self.q.shape[1] if self.q.ndim == 2 else "n",     # a symbol: no match
                 "m": self.closure_error.shape[1] if self.closure_error.ndim == 3 else "m"}
        for name in _ARRAYS:
            a = getattr(self, name)
            row = tuple(sizes.get(k, k) for k in _ROW.get(name, (6,)))
            if a.shape[1:] != row or a.ndim == 0:
                shape = ", ".join(map(str, ("T",) + row))
                raise ValueError(f"Trajectory.{name} must have shape ({shape}), got {a.shape}")
            if a.shape[0] != self.t.shape[0]:
                raise ValueError(f"Trajectory.{name} has {a.shape[0]} rows, t has "
                                 f"{self.t.shape[0]}")
        if not (np.all(np.isfinite(self.t)) and np.all(np.diff(self.t) > 0)):
            raise ValueError("Trajectory.t must be finite and increasing")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def ok(self) -> bool:
        """True when the run reached its end without a fault or interruption."""
        return self.status == "ok"

    def energy_balance_error(self) -> np.ndarray:
        """(T,) J: ``|E(t) − E(t₀)|`` of ``E = kinetic + potential − work`` (zero in an exact run,
        whatever the base mode; :mod:`coopdyn.simulation.divergence`)."""
        if not len(self):
            return np.zeros(0)
        return balance_error(self.kinetic_energy, self.potential_energy, self.work)

    def closure_error_norm(self) -> np.ndarray:
        """(T,) largest absolute closure error over arms and components (rad or m)."""
        return np.abs(self.closure_error).max(axis=(1, 2), initial=0.0)

    def slice(self, rows) -> "Trajectory":
        """The trajectory restricted to ``rows``: a slice, an index array or a boolean mask (an
        integer ``k`` gives the one-row trajectory of row ``k``)."""
        if isinstance(rows, numbers.Integral) and not isinstance(rows, bool):
            rows = [rows]
        elif not (isinstance(rows, slice) or np.asarray(rows).ndim == 1):
            raise TypeError(f"Trajectory.slice takes a slice, an integer or a 1-D index array, got "
                            f"{type(rows).__name__}")
        return dataclasses.replace(self, **{name: getattr(self, name)[rows] for name in _ARRAYS})

    # -- files ------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write an ``.npz`` file atomically; :meth:`load` reads it back equal."""
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        info = json.dumps({"status": self.status, "message": self.message, "meta": self.meta},
                          default=_plain)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays, info=np.array(info))
        with atomic_write(path, "wb") as f:
            f.write(buffer.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        """Read a file written by :meth:`save` (of this version or an earlier one)."""
        with np.load(Path(path), allow_pickle=False) as data:
            info = json.loads(str(data["info"]))
            return cls(**{name: data[name] for name in _ARRAYS
                          if name in data.files or name not in _SINCE}, **info)

    def equals(self, other: "Trajectory") -> bool:
        """Exact equality of every array and of status, message and meta."""
        return (all(np.array_equal(getattr(self, n), getattr(other, n), equal_nan=True)
                    for n in _ARRAYS)
                and (self.status, self.message, self.meta) == (other.status, other.message, other.meta))

    def to_csv(self, path: str | Path, joint_names=None, arm_names=None) -> None:
        """Write a flat CSV (one row per instant, one column per scalar) atomically.

        SI units and the frames of the fields: ``t`` s; ``q``, ``qd``, ``tau`` rad or m,
        rad/s or m/s, N·m or N; ``base_x..z`` m and ``base_wx..vz`` rad/s, m/s (base frame);
        ``payload_x..z`` m (world, COM); ``momentum_Lx..pz`` N·m·s, N·s (world, L about the
        origin); ``kinetic_energy`` J; wrenches ``base_nx..fz`` (base frame), ``ee[arm]_nx..fz``
        and ``internal[arm]_nx..fz`` (world, about each EE origin) N·m, N; ``closure_error``
        rad/m; then ``potential_energy`` and ``work`` J (last, after the columns of earlier
        versions). Arms are named by ``arm_names`` (default ``arm0``, …), joints by
        ``joint_names``.
        Times are written to 12 significant digits (the step grid), the rest in full.
        """
        columns, header = self._columns(joint_names, arm_names)
        table = np.column_stack(columns)
        names = io.StringIO()            # quoted where a name holds a comma or a quote
        csv.writer(names, lineterminator="").writerow(header)
        buffer = io.StringIO()
        fmt = ["%.12g"] + ["%.17g"] * (table.shape[1] - 1)
        np.savetxt(buffer, table, delimiter=",", header=names.getvalue(), comments="", fmt=fmt)
        atomic_write_text(path, buffer.getvalue())

    def _columns(self, joint_names, arm_names):
        n = self.q.shape[1]
        m = self.ee_wrenches.shape[1]
        joints = _names("joint_names", joint_names, [f"q{i}" for i in range(n)])
        arms = _names("arm_names", arm_names, [f"arm{j}" for j in range(m)])
        six_w = ("wx", "wy", "wz", "vx", "vy", "vz")
        six_f = ("nx", "ny", "nz", "fx", "fy", "fz")
        cols, head = [self.t], ["t"]

        def add(values, names):
            cols.extend(values.T)
            head.extend(names)

        add(self.q, [f"q[{j}]" for j in joints])
        add(self.qd, [f"qd[{j}]" for j in joints])
        add(self.tau, [f"tau[{j}]" for j in joints])
        add(self.base_position, ["base_x", "base_y", "base_z"])
        add(self.base_quaternion, ["base_qx", "base_qy", "base_qz", "base_qw"])
        add(self.base_twist, [f"base_{c}" for c in six_w])
        add(self.payload_pose[:, :3, 3], ["payload_x", "payload_y", "payload_z"])
        add(self.momentum, [f"momentum_{c}" for c in ("Lx", "Ly", "Lz", "px", "py", "pz")])
        add(self.kinetic_energy[:, None], ["kinetic_energy"])
        add(self.base_wrench, [f"base_{c}" for c in six_f])
        add(self.ee_wrenches.reshape(len(self), 6 * m), [f"ee[{a}]_{c}" for a in arms for c in six_f])
        add(self.internal_wrenches.reshape(len(self), 6 * m),
            [f"internal[{a}]_{c}" for a in arms for c in six_f])
        add(self.closure_error_norm()[:, None], ["closure_error"])
        add(np.column_stack([self.potential_energy, self.work]), ["potential_energy", "work"])
        return cols, head


def _names(what: str, names, default: list[str]) -> list[str]:
    """Column names: ``names``, as many as ``default`` (used when ``names`` is None)."""
    if names is None:
        return default
    names = [names] if isinstance(names, str) else list(names)
    if len(names) != len(default):
        raise ValueError(f"to_csv: {what} must have {len(default)} entries, got {len(names)}")
    return [str(x) for x in names]


def _plain(value):
    """NumPy scalars and arrays in ``meta`` as JSON numbers and lists."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"Trajectory.meta holds a {type(value).__name__}, which JSON cannot store")
