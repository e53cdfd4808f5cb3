"""The :class:`System`: a validated description together with its compiled :class:`Model`."""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coopdyn.model.compile import compile_model
from coopdyn.model.compiled import Model
from coopdyn.model.description import Description
from coopdyn.model.errors import ModelError
from coopdyn.model.schema import parse_description, read_document, resolve_paths


@dataclass(frozen=True, eq=False)
class System:
    """A co-operative multi-arm system on a mobile base, ready for computation.

    Immutable: the description (:attr:`description`) and the flat kernel arrays
    (:attr:`model`) never change; derive a new system with :meth:`replace`.
    """

    description: Description
    source: str | None = None
    model: Model = field(init=False, repr=False)

    def __post_init__(self):
        try:
            object.__setattr__(self, "model", compile_model(self.description))
        except ModelError as err:
            raise err.located(source=self.source) from None

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str | None = None,
                  base_dir: str | Path | None = None) -> "System":
        """Build from a mapping that follows DESIGN.md's model-file schema.

        Relative ``urdf:`` paths resolve against ``base_dir`` (default: the working directory).
        """
        if isinstance(data, dict):
            data = resolve_paths(data, Path(base_dir) if base_dir is not None else Path.cwd(),
                                 source=source)
        return cls(parse_description(data, source=source), source=source)

    @classmethod
    def from_file(cls, path: str | Path) -> "System":
        """Load a YAML or JSON model file; see :func:`load_system`."""
        path = Path(path)
        return cls.from_dict(read_document(path), source=str(path), base_dir=path.parent)

    def to_dict(self) -> dict[str, Any]:
        """The description as plain data; ``System.from_dict(s.to_dict())`` rebuilds ``s``."""
        return _plain(dataclasses.asdict(self.description))

    def replace(self, **changes) -> "System":
        """A new system whose description has the given fields replaced."""
        return System(dataclasses.replace(self.description, **changes), source=self.source)

    # -- sizes and names ----------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.description.name

    @property
    def n_arms(self) -> int:
        """Number of arms ``m``."""
        return self.model.n_arms

    @property
    def n_joints(self) -> int:
        """Number of joint variables ``n``, all arms."""
        return self.model.n_joints

    @property
    def arm_names(self) -> tuple[str, ...]:
        """Arm names in file order."""
        return self.model.arm_names

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names ``arm/joint`` in ``q`` order."""
        return self.model.joint_names

    @property
    def fixed_base(self) -> bool:
        return self.model.fixed_base

    @property
    def has_payload(self) -> bool:
        return self.model.has_payload

    def arm_index(self, arm: str | int) -> int:
        """Index of an arm given by name or index."""
        if isinstance(arm, numbers.Integral) and not isinstance(arm, bool):
            arm = int(arm)
            if not 0 <= arm < self.n_arms:
                raise IndexError(f"arm index {arm} out of range for {self.n_arms} arms")
            return arm
        try:
            return self.arm_names.index(arm)
        except ValueError:
            raise KeyError(f"no arm named {arm!r}; arms are {list(self.arm_names)}") from None

    def joint_slice(self, arm: str | int) -> slice:
        """Slice of one arm's joints in ``q`` (and ``q̇``, ``q̈``, ``τ``)."""
        return self.model.arm_slice(self.arm_index(arm))

    @property
    def total_mass(self) -> float:
        """Mass of base (0 if fixed), arms and payload, kg."""
        return self.model.total_mass

    def __repr__(self) -> str:
        base = "fixed" if self.fixed_base else f"{self.description.base.mass:g} kg"
        payload = f", payload {self.description.payload.mass:g} kg" if self.has_payload else ""
        arms = f"{self.n_arms} arm" + "s" * (self.n_arms != 1)
        joints = f"{self.n_joints} joint" + "s" * (self.n_joints != 1)
        return f"System({self.name!r}: base {base}, {arms}, {joints}{payload})"


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def load_system(path: str | Path) -> System:
    """Load a system from a YAML or JSON model file (DESIGN.md schema).

    Raises :class:`ModelError` naming the file, the field path and the problem.
    """
    return System.from_file(path)
