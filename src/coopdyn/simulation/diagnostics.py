"""Per-row diagnostics of a run, evaluated after the integration from the saved states.

For every saved state: payload pose and twist, closure errors, total momentum, kinetic
and gravitational potential energy, and the internal (squeeze) part of the recorded
end-effector wrenches. The rows are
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
def row_diagnostics(bodies, arms, system, X, FE, pose, twist, P, T, V, closure, internal):
    """Fill the diagnostic arrays for every row of the state history ``X`` (rows, 13 + 2n).

    ``T`` (rows,) kinetic energy and ``V`` (rows,) the potential energy of gravity
    ``−g · Σ mᵢ cᵢ`` (J; world COM positions ``cᵢ``, the base's only when it moves, the
    payload's included; zero without gravity).

    One pass of the kinematics per row (:func:`~coopdyn.algorithms.observables.c_state`)
    serves the payload pose, the closure errors and the momentum alike.
    """
    m = arms.shape[0]
    n = bodies.shape[0]
    s = system[0]
    g = s.gravity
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
        mc0, mc1, mc2 = 0.0, 0.0, 0.0             # Σ m c, world (h is about the base origin)
        for i in range(n if s.fixed_base else n + 1):
            mc0 += h[i, 0] + mass[i] * pb[0]
            mc1 += h[i, 1] + mass[i] * pb[1]
            mc2 += h[i, 2] + mass[i] * pb[2]
        pose_k = pose[k]
        zero_fill(pose_k)
        if not s.has_payload:
            V[k] = -(g[0] * mc0 + g[1] * mc1 + g[2] * mc2)
            for a in range(4):
                pose_k[a, a] = 1.0
            continue
        R_o, p_o = payload_pose(arms, ee_R, ee_p)
        mo = s.payload_mass
        V[k] = -(g[0] * (mc0 + mo * p_o[0]) + g[1] * (mc1 + mo * p_o[1]) + g[2] * (mc2 + mo * p_o[2]))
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
