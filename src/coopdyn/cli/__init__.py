"""The ``coopdyn`` command line."""

from coopdyn.cli.app import main

__all__ = ["main"]
