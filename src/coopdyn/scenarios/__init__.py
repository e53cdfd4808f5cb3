"""Example scenarios shipped with coopdyn as package data (YAML files in this folder).

A scenario says what to simulate: a system (an example model or a model file), its
initial state, the base mode, the controller and its payload path, the run and the
outputs (docs/scenarios.md). The model files themselves live in
:mod:`coopdyn.model.examples`.

>>> from coopdyn import scenarios
>>> scenarios.DEFAULT
'servicer_transfer'
>>> scenarios.path("servicer_transfer").name
'servicer_transfer.yaml'
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

DEFAULT = "servicer_transfer"
"""The scenario ``coopdyn run`` runs without an argument."""


def directory() -> Path:
    """The folder holding the example scenario files."""
    return Path(str(resources.files(__name__)))


def names() -> tuple[str, ...]:
    """Names of the shipped scenarios (file stems), sorted."""
    return tuple(sorted(p.stem for p in directory().glob("*.yaml")))


def path(name: str) -> Path:
    """Path of scenario ``name``'s file."""
    p = directory() / f"{name}.yaml"
    if not p.is_file():
        raise KeyError(f"no example scenario {name!r}; scenarios are {list(names())}")
    return p


__all__ = ["DEFAULT", "directory", "names", "path"]
