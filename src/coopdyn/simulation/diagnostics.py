"""Per-row diagnostics of a run, evaluated after the integration from the saved states.

For every saved state: payload pose and twist, closure errors, total momentum, kinetic
energy, and the internal (squeeze) part of the recorded end-effector wrenches.
"""

from __future__ import annotations

import numba
import numpy as np

from coopdyn._jit import jit_parallel
from coopdyn.algorithms.distribution import internal_part
from coopdyn.algorithms.kinematics import body_velocities_into, ee_twists_into, forward_kinematics
from coopdyn.algorithms.momentum import kinetic_energy, momentum_matrix
from coopdyn.algorithms.payload import (
    closure_errors_into, grasp_offsets_into, payload_pose, payload_twist, payload_world_inertia,
)
from coopdyn.spatial.rotation import quat_to_rotation


@jit_parallel
def row_diagnostics(bodies, arms, system, X, FE, pose, twist, P, T, closure, internal):
    """Fill the diagnostic arrays for every row of the state history ``X`` (rows, 13 + 2n)."""
    n = bodies.shape[0]
    m = arms.shape[0]
    has_payload = system[0].has_payload
    for k in numba.prange(X.shape[0]):
        x = X[k]
        pb = np.ascontiguousarray(x[0:3])
        Rb = quat_to_rotation(x[3:7])
        Vb = np.ascontiguousarray(x[7:13])
        q = np.ascontiguousarray(x[13:13 + n])
        qd = np.ascontiguousarray(x[13 + n:])
        E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, q, Rb, pb)
        v = np.empty((n, 6))
        body_velocities_into(bodies, E, r, Vb, qd, np.zeros((0, 6)), v)
        R_o = np.eye(3)
        p_o = np.zeros(3)
        Vo = np.zeros(6)
        Io = np.eye(3)
        if has_payload:
            R_o, p_o = payload_pose(arms, ee_R, ee_p)
            ee_V = np.empty((m, 6))
            ee_twists_into(arms, Rw, v, ee_V)
            Vo = payload_twist(ee_V[0], ee_p[0], p_o)
            Io = payload_world_inertia(system, R_o)
            closure_errors_into(arms, ee_R, ee_p, R_o, p_o, closure[k])
            offsets = np.empty((m, 3))
            grasp_offsets_into(arms, R_o, offsets)
            internal[k] = internal_part(offsets, system[0].grasp_length_sq, FE[k])
        pose[k, :3, :3] = R_o
        pose[k, :3, 3] = p_o
        pose[k, 3, 3] = 1.0
        twist[k] = Vo
        A, mc, hc, Ic = momentum_matrix(bodies, arms, system, Rb, pb, Rw, pw, R_o, p_o)
        nu = np.empty(6 + n)
        nu[:6] = Vb
        nu[6:] = qd
        P[k] = A @ nu
        T[k] = kinetic_energy(bodies, system, Vb, v, Vo, Io)
