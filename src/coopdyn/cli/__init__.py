"""The ``coopdyn`` command line: ``run`` a scenario, ``check`` a file, ``compile`` the kernels, ``info``.

One concern per module:

- :mod:`~coopdyn.cli.app`: the Typer commands, error lines and exit codes;
- :mod:`~coopdyn.cli.schema`: the scenario file schema (pydantic) and its error messages;
- :mod:`~coopdyn.cli.scenario`: a scenario file → system, closed initial state, settings;
- :mod:`~coopdyn.cli.controllers`: the controller block and the payload path → objects;
- :mod:`~coopdyn.cli.run`: running a scenario and writing its results folder;
- :mod:`~coopdyn.cli.summary`: the summary table and ``summary.json``;
- :mod:`~coopdyn.cli.check`: the report of ``coopdyn check``;
- :mod:`~coopdyn.cli.compile`: ``coopdyn compile``, the kernel cache built ahead of use.

The schema of scenario files is documented in docs/scenarios.md.
"""

from coopdyn.cli.app import main

__all__ = ["main"]
