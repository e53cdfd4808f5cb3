"""Many independent states at once, spread over the cores (``numba.prange``)."""

from __future__ import annotations

import numba
import numpy as np

from coopdyn._jit import jit_parallel
from coopdyn.algorithms.forward import forward_state_into

@jit_parallel
def forward_batch(bodies, arms, system, X, TAU, FB, OUT):
    """Row ``k`` of ``OUT`` ← :func:`~coopdyn.algorithms.forward.forward_state_into` of state
    ``X[k]`` (13 + 2n,), torques ``TAU[k]`` (n,) and base wrench ``FB[k]`` (6,)."""
    for k in numba.prange(X.shape[0]):
        forward_state_into(bodies, arms, system, X[k], TAU[k], FB[k], np.empty(0), OUT[k])
