"""Per-row diagnostics of a run, evaluated after the integration from the saved states.

For every saved state: payload pose and twist, closure errors, total momentum, kinetic
energy, and the internal (squeeze) part of the recorded end-effector wrenches. The rows are
independent; one serial pass costs a few microseconds per row.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.distribution import internal_part
from coopdyn.algorithms.observables import momentum_state, poses_state
from coopdyn.algorithms.payload import grasp_offsets_into


@jit
def row_diagnostics(bodies, arms, system, X, FE, pose, twist, P, T, closure, internal):
    """Fill the diagnostic arrays for every row of the state history ``X`` (rows, 13 + 2n)."""
    m = arms.shape[0]
    s = system[0]
    offsets = np.empty((m, 3))
    for k in range(X.shape[0]):
        base, links, ees, payload, err = poses_state(bodies, arms, system, X[k])
        Pk, Tk, Vo = momentum_state(bodies, arms, system, X[k], np.empty((0, 6)))
        for a in range(4):
            for b in range(4):
                pose[k, a, b] = payload[a, b]
        for c in range(6):
            twist[k, c] = Vo[c]
            P[k, c] = Pk[c]
            for j in range(m):
                closure[k, j, c] = err[j, c]
        T[k] = Tk
        if s.has_payload:
            grasp_offsets_into(arms, np.ascontiguousarray(payload[:3, :3]), offsets)
            part = internal_part(offsets, s.grasp_length_sq, FE[k])
            for j in range(m):
                for c in range(6):
                    internal[k, j, c] = part[j, c]
