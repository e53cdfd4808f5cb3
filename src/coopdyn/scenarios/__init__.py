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

from coopdyn._packaged import PackagedFiles

DEFAULT = "servicer_transfer"
"""The scenario ``coopdyn run`` runs without an argument."""

_FILES = PackagedFiles(__name__, "example scenario", "scenarios")
directory = _FILES.directory    # the folder holding the example scenario files
names = _FILES.names            # names of the shipped scenarios (file stems), sorted
path = _FILES.path              # path of a scenario's file


__all__ = ["DEFAULT", "directory", "names", "path"]
