"""The one place that decides how kernels are compiled.

Every kernel in coopdyn is a Numba function compiled ahead of first use and cached on
disk (``cache=True``), so a warm start costs only the cache load. Floating-point
contraction (FMA) and reassociation are allowed; NaN and infinity keep their meaning, so
faults are still detected.

Kernels copy arrays element by element, never by slice assignment from an array
(``a[:3] = b``): Numba compiles a formatted shape-error message for each such assignment and
links it into every caller, which made a cold start several seconds slower. Nor do they
use ``@`` on 3×3 blocks (BLAS): :mod:`coopdyn.spatial.linalg3` has the written-out products.

Reference counting is the hidden cost at these sizes: a compiled call increfs and decrefs
each array argument (two atomic calls, about 9 ns), and a view chosen by a condition inside a
loop (``X0 if p < 0 else X[p]``) pays both on every pass. The recursions therefore give the
base a slot of its own (entry ``n``) or read the parent's entries as scalars, index instead of
slicing in their loops, and the kernels with many array arguments that a hot caller calls
are inlined into it (``jit_inline``). ``benchmarks/kernel_lint.py`` lists the lines that
break these rules (slice assignment, ``@``, an array chosen by a condition in a loop).

Each array a kernel allocates costs about 30 ns (allocation, free and its reference count):
small temporaries are scalars, and results are written into the caller's arrays
(``*_into``). Carving many arrays out of one block is no cure: the views lose the no-alias
facts separate allocations give LLVM, and measured slower.

From Python, Numba's dispatcher types every argument on every call to choose the compiled
variant (about 0.1 µs per array, 0.5–0.9 µs per call here). The public functions check their
arguments anyway, so they call their hottest kernels through :class:`Entry` instead.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numba

_MATH = {"contract", "reassoc", "nsz", "arcp"}


def writable(folder: str | Path) -> bool:
    """Whether files can be made in ``folder`` (made if missing), as Numba's cache needs."""
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _numba_user_cache() -> str:
    """Numba's user-wide cache folder (its second choice, after ``__pycache__``)."""
    from numba.misc.appdirs import AppDirs
    return AppDirs(appname="numba", appauthor=False).user_cache_dir


def fallback_cache_dir(can_write=writable) -> str | None:
    """Where Numba must cache when it can write neither beside the sources (``__pycache__``)
    nor in its user-wide cache (a read-only install run by a user without a home): a folder
    of the user's in the temporary directory. None when Numba has a place of its own;
    without one it refused to compile at all, and ``import coopdyn`` failed."""
    if can_write(Path(__file__).parent / "__pycache__") or can_write(_numba_user_cache()):
        return None
    return _private_folder(f"coopdyn-numba-{getattr(os, 'getuid', str)()}")


def _private_folder(name: str) -> str:
    """``name`` in the temporary directory, made ``0o700``, if it is the user's own and no one
    else's to write (Numba unpickles its cache index: a folder another user planted would run
    their code); otherwise a fresh private one (no cache across runs, but safe)."""
    folder = os.path.join(tempfile.gettempdir(), name)
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
        st = os.lstat(folder)
        mine = not hasattr(os, "getuid") or st.st_uid == os.getuid()
        if mine and not os.path.islink(folder) and not st.st_mode & 0o077:
            return folder
    except OSError:
        pass
    return tempfile.mkdtemp(prefix=f"{name}-")


if not numba.config.CACHE_DIR:           # NUMBA_CACHE_DIR, when set, is the user's choice
    numba.config.CACHE_DIR = fallback_cache_dir() or ""


def cache_location(kernel) -> str:
    """Where the kernels are cached, in words (``kernel``: any of them, all are cached alike):
    beside the sources, or the folder that holds them."""
    folder = Path(kernel._cache._cache_path)
    if folder == Path(kernel.py_func.__code__.co_filename).parent / "__pycache__":
        return f"__pycache__ beside the sources in {Path(__file__).parent}"
    return numba.config.CACHE_DIR or _numba_user_cache()

jit = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_MATH)
"""Decorator for every compiled kernel: no Python objects, cached on disk."""

jit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_MATH,
                        inline="always")
"""Decorator for the small per-body helpers called inside the recursions, and for the
tree-state kernels called by every evaluation. Inlined into the caller's IR: a non-inlined
call pays reference counting on every array argument, more than a helper's own arithmetic.
Inlining a large kernel into several callers costs compile time; use it where it pays."""

jit_parallel = numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy",
                          fastmath=_MATH)
"""Decorator for the batch kernels that spread independent states over the cores."""

jit_uncached = numba.njit(nogil=True, error_model="numpy", fastmath=_MATH)
"""Decorator for kernels specialised on a user's compiled function (a Numba dispatcher
argument): compiled once per process and per function, not cached on disk."""


def is_compiled(function) -> bool:
    """True for a Numba ``@njit`` function, which compiled kernels can call."""
    return isinstance(function, numba.core.registry.CPUDispatcher)


class Entry:
    """A kernel as the public API calls it: straight into its compiled code, after the first call.

    Numba's dispatcher types every argument on every call (about 0.1 µs per array) to choose
    the compiled variant. The API has already checked each argument it passes (float64,
    shape, C-contiguous, writeable), so the variant can never change between calls: the first
    call looks it up (loading or compiling it), and later calls go to its entry point, which
    converts the arguments without checking their types. Use it only where every argument is
    built or checked by the caller just before the call; anything else goes through the
    kernel itself.

    ``inputs`` lists the positions of the arrays the kernel only reads. They are compiled as
    read-only, so the caller may pass a read-only array (another result, a State field) as it
    is instead of copying it: to compiled code the two differ only in what it may do to them.
    Give it only for kernels no other compiled code calls with writeable arrays, or the
    kernel is compiled twice.
    """

    __slots__ = ("kernel", "inputs", "call")

    def __init__(self, kernel, *, inputs: tuple[int, ...] = ()):
        self.kernel = kernel
        self.inputs = frozenset(inputs)
        self.call = self._first

    def _first(self, *args):
        types = tuple(self._type(i, a) for i, a in enumerate(args))
        self.call = self.kernel.compile(types)
        return self.call(*args)

    def _type(self, position: int, value):
        t = numba.typeof(value)
        if position in self.inputs and isinstance(t, numba.types.Array):
            return t.copy(readonly=True)
        return t
