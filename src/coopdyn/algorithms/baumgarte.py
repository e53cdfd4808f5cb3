"""Baumgarte stabilisation of the grasp closure: ``ë + k_d ė + k_p e = 0``.

The constraint acceleration target becomes ``−k_d e_v − k_p e_p`` instead of zero, with
``e_v`` the EE twists relative to the payload's grasp points and ``e_p`` the closure pose
errors (Baumgarte 1972). In the forward step (:mod:`coopdyn.algorithms.constrained`) this
adds ``k_d e_v + k_p e_p`` to the right-hand side; it is computed here, separately, so the
plain step does not carry it.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.cframe import ee_twists_c_into
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.algorithms.payload import closure_errors_into, payload_terms
from coopdyn.algorithms.cframe import tree_state


@jit
def baumgarte_rhs(bodies, arms, system, x, kp, kd):
    """``k_d e_v − k_p e`` (6m,) at the state vector ``x``; ``e`` = closure error (target − actual)."""
    n = bodies.shape[0]
    m = arms.shape[0]
    pb = x[0:3]
    Rb = base_rotation(x[3:7])
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, x[13:13 + n],
                                                          x[13 + n:13 + 2 * n], Rb, pb, x[7:13])
    ee_V = np.empty((m, 6))
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    R_o, p_o, offsets, I_o, v_o, b_o = payload_terms(arms, system, ee_R, ee_p, ee_V)
    err = np.empty((m, 6))
    closure_errors_into(arms, ee_R, ee_p, R_o, p_o, err)
    out = np.empty(6 * m)
    w = v_o[:3]
    for j in range(m):
        r = offsets[j]
        o = 6 * j
        for k in range(3):
            out[o + k] = kd * (ee_V[j, k] - w[k]) - kp * err[j, k]
        out[o + 3] = kd * (ee_V[j, 3] - v_o[3] - (w[1] * r[2] - w[2] * r[1])) - kp * err[j, 3]
        out[o + 4] = kd * (ee_V[j, 4] - v_o[4] - (w[2] * r[0] - w[0] * r[2])) - kp * err[j, 4]
        out[o + 5] = kd * (ee_V[j, 5] - v_o[5] - (w[0] * r[1] - w[1] * r[0])) - kp * err[j, 5]
    return out
