"""The one place that decides how kernels are compiled.

Every kernel in coopdyn is a Numba function compiled ahead of first use and cached on
disk (``cache=True``), so a warm start costs only the cache load.
"""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, nogil=True, error_model="numpy")
"""Decorator for every compiled kernel: no Python objects, cached on disk."""

jit_parallel = numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
"""Decorator for the batch kernels that spread independent states over the cores."""
