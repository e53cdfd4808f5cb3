"""The ``coopdyn`` console script, outside the package so that it loads before the library.

A Ctrl-C while ``coopdyn`` imports NumPy, SciPy and Numba (the first half second) would
otherwise end in a traceback from inside those imports: it ends in one line here, as a
Ctrl-C at any later moment does (:func:`coopdyn.cli.app.main`).
"""

import sys

EXIT_INTERRUPTED = 130


def main() -> int:
    try:
        from coopdyn.cli import main as run
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run()


if __name__ == "__main__":
    sys.exit(main())
