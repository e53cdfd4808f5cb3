"""``python -m coopdyn``: the command line (see :mod:`coopdyn.cli`)."""

from coopdyn.cli import main

raise SystemExit(main())
