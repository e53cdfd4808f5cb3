"""Example systems shipped with coopdyn as package data.

>>> import coopdyn as cd
>>> cd.examples.names()
('dual_arm_servicer', ...)
>>> system = cd.examples.load("dual_arm_servicer")
"""

from __future__ import annotations

from coopdyn._packaged import PackagedFiles
from coopdyn.model import System, load_system

_FILES = PackagedFiles("coopdyn.model.examples", "example system", "examples")
directory = _FILES.directory    # the folder holding the example model files
names = _FILES.names            # names of the shipped example systems
path = _FILES.path              # path of an example's model file


def load(name: str = "dual_arm_servicer") -> System:
    """Load a shipped example system (default: the dual-arm servicer)."""
    return load_system(path(name))
