"""Named YAML files shipped as package data (example models, example scenarios)."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path


@dataclass(frozen=True)
class PackagedFiles:
    """The ``*.yaml`` files of ``package``, by stem; ``what`` and ``plural`` name them in errors."""

    package: str
    what: str
    plural: str

    def directory(self) -> Path:
        """The folder holding the files."""
        return Path(str(resources.files(self.package)))

    def names(self) -> tuple[str, ...]:
        """The file stems, sorted."""
        return tuple(sorted(p.stem for p in self.directory().glob("*.yaml")))

    def path(self, name: str) -> Path:
        """Path of file ``name``; KeyError listing the names when there is none."""
        p = self.directory() / f"{name}.yaml"
        if not p.is_file():
            raise KeyError(f"no {self.what} {name!r}; {self.plural} are {list(self.names())}")
        return p
