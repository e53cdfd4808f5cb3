"""The user-facing system description: frozen dataclasses that are also the file schema.

The classes follow DESIGN.md's model-file contract field for field. Pydantic validates a
YAML or JSON document straight into them (:mod:`coopdyn.model.schema`), so the schema is
written once. Each class checks its own physics in ``__post_init__``; the same checks run
whether the description comes from a file or from Python.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Annotated, Literal, Union, get_args

import numpy as np
from pydantic import BeforeValidator, ConfigDict, Discriminator, Tag

from coopdyn.model.errors import ModelError
from coopdyn.spatial import homogeneous, rpy_to_rotation

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
Vec3 = tuple[float, float, float]


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _require_finite(name: str, *values: float) -> None:
    """Every value a finite real number (a bool is no number), as fields from Python may not be."""
    bad = next((v for v in values if not _is_number(v)), None)
    if bad is not None:
        raise ModelError(f"must be numbers, got {bad!r}", field=name)
    if not all(math.isfinite(v) for v in values):
        raise ModelError("must be finite numbers", field=name)
    _require_computable(name, *values)


LARGEST = 1e100
"""Model values beyond this magnitude are refused: their products overflow in the dynamics."""


def _require_computable(name: str, *values: float) -> None:
    big = next((v for v in values if abs(v) > LARGEST), None)
    if big is not None:
        raise ModelError(f"{big:g} is too large to compute with (at most {LARGEST:g} in "
                         "magnitude)", field=name)


def _length(value) -> int | None:
    """``len(value)`` for a sequence (list, tuple, array), None for anything else."""
    if isinstance(value, (str, bytes, dict)):
        return None
    try:
        return len(value)
    except TypeError:
        return None


def _require_vector(name: str, value, size: int | None = 3) -> None:
    """``value`` a sequence of ``size`` (any, for None) finite numbers."""
    count = _length(value)
    if count is None:
        what = f"{size} numbers" if size else "numbers"
        raise ModelError(f"must be a list of {what}, got {value!r}", field=name)
    if size is not None and count != size:
        raise ModelError(f"must have {size} entries, got {count}", field=name)
    _require_finite(name, *value)


def _require_positive(name: str, value: float) -> None:
    if not _is_number(value):
        raise ModelError(f"must be a number, got {value!r}", field=name)
    if not (math.isfinite(value) and value > 0.0):
        raise ModelError(f"must be positive, got {value}", field=name)
    _require_computable(name, value)


def _require_type(name: str, value, kind: type | tuple[type, ...], what: str) -> None:
    """A nested field of the right class (the file schema builds them; Python callers may not)."""
    if not isinstance(value, kind):
        raise ModelError(f"must be {what}, got {type(value).__name__}", field=name)


@dataclass(frozen=True)
class Pose:
    """A frame placement: position ``xyz`` (m) and URDF roll-pitch-yaw ``rpy`` (rad)."""

    __pydantic_config__ = _STRICT
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        _require_vector("xyz", self.xyz)
        _require_vector("rpy", self.rpy)

    @property
    def matrix(self) -> np.ndarray:
        """4×4 homogeneous matrix of the frame in its parent frame."""
        # the plain-Python versions: building a model compiles no kernel
        return homogeneous.py_func(rpy_to_rotation.py_func(np.array(self.rpy, float)),
                                   np.array(self.xyz, float))


@dataclass(frozen=True)
class Inertia:
    """Rotational inertia about the centre of mass (kg·m²), URDF entry names.

    ``I = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]``; it must be positive
    definite and its principal moments must satisfy the triangle inequality.
    """

    __pydantic_config__ = _STRICT
    ixx: float
    iyy: float
    izz: float
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def __post_init__(self):
        _require_finite("", self.ixx, self.iyy, self.izz, self.ixy, self.ixz, self.iyz)
        moments = np.linalg.eigvalsh(self.matrix)
        if moments[0] <= 0.0:
            raise ModelError(f"is not positive definite (principal moments {_fmt(moments)})")
        problem = triangle_violation(moments, 1e-12)
        if problem:
            raise ModelError(problem)

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 inertia matrix in kg·m²."""
        return np.array([[self.ixx, self.ixy, self.ixz],
                         [self.ixy, self.iyy, self.iyz],
                         [self.ixz, self.iyz, self.izz]])

    @classmethod
    def from_matrix(cls, matrix) -> "Inertia":
        """From a symmetric 3×3 matrix (kg·m²)."""
        if _length(matrix) != 3 or any(_length(row) != 3 for row in matrix):
            raise ModelError("must be a 3×3 matrix of numbers (three rows of three)")
        _require_finite("", *(v for row in matrix for v in row))
        I = np.array([[float(v) for v in row] for row in matrix])
        if not np.allclose(I, I.T, rtol=1e-12, atol=1e-12 * float(np.abs(I).max())):
            raise ModelError("is not symmetric")
        return cls(ixx=I[0, 0], iyy=I[1, 1], izz=I[2, 2], ixy=I[0, 1], ixz=I[0, 2], iyz=I[1, 2])


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def triangle_violation(moments, rtol: float) -> str | None:
    """What is wrong with principal moments ``moments`` (3,) ascending (kg·m²) that break the
    triangle inequality ``c ≤ a + b`` (a negative second moment of mass) by more than ``rtol c``;
    None when they keep it."""
    a, b, c = moments
    if c > a + b + rtol * c:
        return (f"breaks the triangle inequality (principal moments {_fmt(moments)}: "
                f"{c:.6g} > {a:.6g} + {b:.6g})")
    return None


def _inertia_input(value):
    """Accept a 3×3 list as well as the ``{ixx: ...}`` mapping."""
    if isinstance(value, (list, tuple)):
        return Inertia.from_matrix(value)
    return value


InertiaInput = Annotated[Inertia, BeforeValidator(_inertia_input)]


@dataclass(frozen=True)
class DH:
    """Modified Denavit-Hartenberg parameters (Craig): ``RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``.

    Angles in rad, lengths in m. The joint variable is added to ``theta`` (revolute) or to
    ``d`` (prismatic).
    """

    __pydantic_config__ = _STRICT
    alpha: float = 0.0
    a: float = 0.0
    d: float = 0.0
    theta: float = 0.0

    def __post_init__(self):
        _require_finite("", self.alpha, self.a, self.d, self.theta)


@dataclass(frozen=True)
class Limits:
    """Joint limits: position (rad or m), speed (rad/s or m/s), effort (N·m or N); all optional."""

    __pydantic_config__ = _STRICT
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None

    def __post_init__(self):
        for name in ("lower", "upper"):
            value = getattr(self, name)
            if value is not None and not (_is_number(value) and not math.isnan(value)):
                raise ModelError(f"must be a number, got {value!r}", field=name)
        if self.lower is not None and self.upper is not None and not self.lower < self.upper:
            raise ModelError(f"lower ({self.lower}) must be below upper ({self.upper})")
        for name in ("velocity", "effort"):
            value = getattr(self, name)
            if value is not None:
                _require_positive(name, value)


JointType = Literal["revolute", "prismatic"]


@dataclass(frozen=True)
class Link:
    """One link of a DH arm and the joint that moves it.

    ``mass`` (kg); ``com`` (m) is in the link frame; ``inertia`` (kg·m²) is about the COM in
    link axes.
    """

    __pydantic_config__ = _STRICT
    joint: JointType
    dh: DH
    mass: float
    inertia: InertiaInput
    com: Vec3 = (0.0, 0.0, 0.0)
    limits: Limits | None = None
    name: str | None = None

    def __post_init__(self):
        if self.joint not in get_args(JointType):
            raise ModelError(f"must be 'revolute' or 'prismatic', got {self.joint!r}",
                             field="joint")
        _require_type("dh", self.dh, DH, "a DH")
        _require_positive("mass", self.mass)
        _require_type("inertia", self.inertia, Inertia, "an Inertia (or Inertia.from_matrix)")
        _require_vector("com", self.com)
        _require_type("limits", self.limits, (Limits, type(None)), "Limits or None")


@dataclass(frozen=True)
class Arm:
    """An arm given by modified-DH links, base to tip.

    ``mount`` places arm frame 0 in the base frame; ``tool`` places the end-effector
    frame in the last link frame.
    """

    __pydantic_config__ = _STRICT
    name: str
    links: tuple[Link, ...]
    mount: Pose = Pose()
    tool: Pose = Pose()

    def __post_init__(self):
        _check_arm_name(self.name)
        if not self.links:
            raise ModelError("an arm needs at least one link", field="links")
        seen: dict[str, int] = {}
        for i, link in enumerate(self.links):
            _require_type(f"links[{i}]", link, Link, "a Link")
            name = link_name(link, i)
            if name in seen:
                default = "" if link.name else " (its default name)"
                raise ModelError(f"duplicate joint name {name!r}{default}: links[{seen[name]}] "
                                 "has it too", field=f"links[{i}].name")
            seen[name] = i
        _check_poses(self)


def link_name(link: "Link", index: int) -> str:
    """The joint name of ``link``, the arm's link ``index`` (from 0): its ``name``, or
    ``joint{index + 1}``."""
    return link.name or f"joint{index + 1}"


def _check_arm_name(name: str) -> None:
    if not name:
        raise ModelError("must not be empty", field="name")
    if "/" in name:
        raise ModelError(f"{name!r} must not contain '/': it separates the arm from the joint "
                         "in joint names ('left/joint1')", field="name")


def _check_poses(arm) -> None:
    _require_type("mount", arm.mount, Pose, "a Pose")
    _require_type("tool", arm.tool, Pose, "a Pose")


@dataclass(frozen=True)
class UrdfArm:
    """An arm taken from a URDF file: the chain of joints from ``root_link`` to ``tip_link``.

    ``mount`` places ``root_link`` in the base frame; ``tool`` places the end-effector
    frame in ``tip_link``. A relative ``urdf`` path resolves against the model file.
    """

    __pydantic_config__ = _STRICT
    name: str
    urdf: str
    root_link: str
    tip_link: str
    mount: Pose = Pose()
    tool: Pose = Pose()

    def __post_init__(self):
        _check_arm_name(self.name)
        for name in ("urdf", "root_link", "tip_link"):
            _require_type(name, getattr(self, name), str, "a string")
        _check_poses(self)


def _arm_kind(value) -> str:
    if isinstance(value, UrdfArm) or (isinstance(value, dict) and "urdf" in value):
        return "urdf-arm"
    return "dh-arm"


AnyArm = Annotated[Union[Annotated[Arm, Tag("dh-arm")], Annotated[UrdfArm, Tag("urdf-arm")]],
                   Discriminator(_arm_kind)]


@dataclass(frozen=True)
class Base:
    """The base (spacecraft bus). A fixed base ignores mass and inertia.

    ``mass`` (kg); ``com`` (m) is in the base frame; ``inertia`` (kg·m²) is about the COM in
    base axes.
    """

    __pydantic_config__ = _STRICT
    fixed: bool = False
    mass: float | None = None
    com: Vec3 = (0.0, 0.0, 0.0)
    inertia: InertiaInput | None = None

    def __post_init__(self):
        _require_vector("com", self.com)
        if self.fixed:                   # ignored, but a mass given must still be one
            if self.mass is not None:
                _require_positive("mass", self.mass)
            return
        if self.mass is None:
            raise ModelError("a floating base needs a mass", field="mass")
        _require_positive("mass", self.mass)
        if self.inertia is None:
            raise ModelError("a floating base needs an inertia", field="inertia")
        _require_type("inertia", self.inertia, Inertia, "an Inertia (or Inertia.from_matrix)")


@dataclass(frozen=True)
class Grasp:
    """Pose of arm ``arm``'s end-effector frame in the payload frame: ``xyz`` (3,) m and URDF
    roll-pitch-yaw ``rpy`` (3,) rad."""

    __pydantic_config__ = _STRICT
    arm: str
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        _require_vector("xyz", self.xyz)
        _require_vector("rpy", self.rpy)

    @property
    def pose(self) -> Pose:
        """The grasp as a :class:`Pose`."""
        return Pose(xyz=self.xyz, rpy=self.rpy)


@dataclass(frozen=True)
class Payload:
    """The commonly held object: ``mass`` (kg), ``inertia`` about its COM (kg·m²), one grasp
    per arm. Its frame origin is its COM."""

    __pydantic_config__ = _STRICT
    mass: float
    inertia: InertiaInput
    grasps: tuple[Grasp, ...]

    def __post_init__(self):
        _require_positive("mass", self.mass)
        _require_type("inertia", self.inertia, Inertia, "an Inertia (or Inertia.from_matrix)")
        if not self.grasps:
            raise ModelError("a payload needs one grasp per arm", field="grasps")
        for i, grasp in enumerate(self.grasps):
            _require_type(f"grasps[{i}]", grasp, Grasp, "a Grasp")


@dataclass(frozen=True)
class Description:
    """A whole system: base, arms in file order, optional payload, gravity (world, m/s²).

    ``home`` optionally gives a named configuration per arm (rad or m, base to tip): the
    default joint positions of :meth:`coopdyn.State.at_rest`.
    """

    __pydantic_config__ = _STRICT
    base: Base
    arms: tuple[AnyArm, ...]
    name: str = "system"
    gravity: Vec3 = (0.0, 0.0, 0.0)
    payload: Payload | None = None
    home: dict[str, tuple[float, ...]] | None = None

    def __post_init__(self):
        _require_type("base", self.base, Base, "a Base")
        _require_vector("gravity", self.gravity)
        if not self.arms:
            raise ModelError("a system needs at least one arm", field="arms")
        seen: dict[str, int] = {}
        for i, arm in enumerate(self.arms):
            _require_type(f"arms[{i}]", arm, (Arm, UrdfArm), "an Arm or a UrdfArm")
            if arm.name in seen:
                raise ModelError(f"duplicate arm name {arm.name!r} (also arms[{seen[arm.name]}])",
                                 field=f"arms[{i}].name")
            seen[arm.name] = i
        _require_type("payload", self.payload, (Payload, type(None)), "a Payload or None")
        if self.payload is not None:
            _check_grasps(self.payload.grasps, seen)
        for name, q in (self.home or {}).items():
            if name not in seen:
                raise ModelError(f"names no arm: {name!r} (arms are {sorted(seen)})",
                                 field=f"home.{name}")
            _require_vector(f"home.{name}", q, None)


def _check_grasps(grasps: tuple[Grasp, ...], arm_index: dict[str, int]) -> None:
    held: dict[str, int] = {}
    for g, grasp in enumerate(grasps):
        where = f"payload.grasps[{g}].arm"
        if grasp.arm not in arm_index:
            raise ModelError(f"names no arm: {grasp.arm!r} (arms are {sorted(arm_index)})",
                             field=where)
        if grasp.arm in held:
            raise ModelError(f"arm {grasp.arm!r} already has a grasp (payload.grasps[{held[grasp.arm]}])",
                             field=where)
        held[grasp.arm] = g
    free = [name for name in arm_index if name not in held]
    if free:
        raise ModelError(f"every arm must grasp the payload; no grasp for {free}",
                         field="payload.grasps")


def grasp_for(payload: Payload, arm_name: str) -> Grasp:
    """The grasp of arm ``arm_name``."""
    return next(g for g in payload.grasps if g.arm == arm_name)


__all__ = ["Arm", "Base", "DH", "Description", "Grasp", "Inertia", "Limits", "Link", "Payload",
           "Pose", "UrdfArm", "grasp_for"]
