"""The one place that decides how kernels are compiled.

Every kernel in coopdyn is a Numba function compiled ahead of first use and cached on
disk (``cache=True``), so a warm start costs only the cache load. Floating-point
contraction (FMA) and reassociation are allowed; NaN and infinity keep their meaning, so
faults are still detected.

Kernels copy arrays element by element, never by slice assignment from an array
(``a[:3] = b``): Numba compiles a formatted shape-error message for each such assignment and
links it into every caller, which made a cold start several seconds slower. Nor do they
use ``@`` on 3×3 blocks (BLAS): :mod:`coopdyn.spatial.linalg3` has the written-out products.
``benchmarks/kernel_lint.py`` lists the lines that break either rule.
"""

from __future__ import annotations

import numba

_MATH = {"contract", "reassoc", "nsz", "arcp"}

jit = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_MATH)
"""Decorator for every compiled kernel: no Python objects, cached on disk."""

jit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_MATH,
                        inline="always")
"""Decorator for the small per-body helpers called inside the recursions. Inlined into the
caller's IR: a non-inlined call that takes array views pays ~50 ns of reference counting,
more than the helper's own arithmetic."""

jit_parallel = numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy",
                          fastmath=_MATH)
"""Decorator for the batch kernels that spread independent states over the cores."""

jit_uncached = numba.njit(nogil=True, error_model="numpy", fastmath=_MATH)
"""Decorator for kernels specialised on a user's compiled function (a Numba dispatcher
argument): compiled once per process and per function, not cached on disk."""


def is_compiled(function) -> bool:
    """True for a Numba ``@njit`` function, which compiled kernels can call."""
    return isinstance(function, numba.core.registry.CPUDispatcher)
