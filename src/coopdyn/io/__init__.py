"""Files: atomic writes (``WriteError`` names the file that could not be written), and the
YAML files shipped as package data.

The implementations are layer-free private modules (:mod:`coopdyn._atomic`,
:mod:`coopdyn._packaged`), so that lower layers (``Trajectory.save``, the examples) may use
them without importing this top layer.
"""

from coopdyn._atomic import WriteError, atomic_write, atomic_write_text, temporary_names
from coopdyn._packaged import PackagedFiles

__all__ = ["PackagedFiles", "WriteError", "atomic_write", "atomic_write_text", "temporary_names"]
