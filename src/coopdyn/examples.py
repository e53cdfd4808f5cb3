"""Example systems shipped with coopdyn as package data.

>>> import coopdyn as cd
>>> cd.examples.names()
('dual_arm_servicer', ...)
>>> system = cd.examples.load("dual_arm_servicer")
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from coopdyn.model import System, load_system

_PACKAGE = "coopdyn.model.examples"


def directory() -> Path:
    """The folder holding the example model files."""
    return Path(str(resources.files(_PACKAGE)))


def names() -> tuple[str, ...]:
    """Names of the shipped example systems."""
    return tuple(sorted(p.stem for p in directory().glob("*.yaml")))


def path(name: str) -> Path:
    """Path of example ``name``'s model file."""
    p = directory() / f"{name}.yaml"
    if not p.exists():
        raise KeyError(f"no example system {name!r}; examples are {list(names())}")
    return p


def load(name: str = "dual_arm_servicer") -> System:
    """Load a shipped example system (default: the dual-arm servicer)."""
    return load_system(path(name))
