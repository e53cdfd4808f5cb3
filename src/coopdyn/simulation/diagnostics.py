"""Per-row diagnostics of a run, evaluated after the integration from the saved states.

For every saved state: payload pose and twist, closure errors, total momentum, kinetic
energy, and the internal (squeeze) part of the recorded end-effector wrenches. The rows are
independent; one serial pass costs a few microseconds per row.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.distribution import internal_part
from coopdyn.algorithms.observables import c_state, momentum_c
from coopdyn.algorithms.payload import closure_errors_into, grasp_offsets_into, payload_pose
from coopdyn.spatial.linalg3 import zero_fill


@jit
def row_diagnostics(bodies, arms, system, X, FE, pose, twist, P, T, closure, internal):
    """Fill the diagnostic arrays for every row of the state history ``X`` (rows, 13 + 2n).

    One pass of the kinematics per row (:func:`~coopdyn.algorithms.observables.c_state`)
    serves the payload pose, the closure errors and the momentum alike.
    """
    m = arms.shape[0]
    s = system[0]
    offsets = np.empty((m, 3))
    no_xi = np.empty((0, 6))
    for k in range(X.shape[0]):
        Rb, pb, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = c_state(bodies, arms, system, X[k],
                                                                   no_xi)
        Pk, Tk, Vo = momentum_c(arms, system, pb, ee_R, ee_p, mass, h, Ib, v0, v)
        for c in range(6):
            twist[k, c] = Vo[c]
            P[k, c] = Pk[c]
        T[k] = Tk
        pose_k = pose[k]
        zero_fill(pose_k)
        if not s.has_payload:
            for a in range(4):
                pose_k[a, a] = 1.0
            continue
        R_o, p_o = payload_pose(arms, ee_R, ee_p)
        for a in range(3):
            for b in range(3):
                pose_k[a, b] = R_o[a, b]
            pose_k[a, 3] = p_o[a]
        pose_k[3, 3] = 1.0
        closure_errors_into(arms, ee_R, ee_p, R_o, p_o, closure[k])
        grasp_offsets_into(arms, R_o, offsets)
        part = internal_part(offsets, s.grasp_length_sq, FE[k])
        for j in range(m):
            for c in range(6):
                internal[k, j, c] = part[j, c]
