"""``python -m coopdyn``: the ``coopdyn`` command line."""

from coopdyn.cli import main

raise SystemExit(main())
