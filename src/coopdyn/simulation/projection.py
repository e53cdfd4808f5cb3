"""Closure projection after each step: positions by damped Newton, velocities by the
kinetic-energy-metric projection (which leaves the total momentum unchanged).

The metric is the inertia of the closed system with the payload carried by arm 0
(:func:`coopdyn.algorithms.closure.kinetic_metric`). Projection is skipped when the
closure already holds to ``tol``; it fails when it cannot bring the error below ``fail_tol``.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.algorithms.closure import (
    close_chain_newton, closure_residual, constraint_jacobian, kinetic_metric,
    project_velocity_kernel,
)
from coopdyn.algorithms.dense import cholesky_solve_columns
from coopdyn.algorithms.cframe import (
    base_motion_to_c, c_velocities_into, ee_twists_c_into, joint_motions_into,
)
from coopdyn.algorithms.kinematics import forward_kinematics
from coopdyn.spatial.rotation import quat_to_rotation, rotation_to_quat

PROJECTION_SKIPPED = 0
PROJECTION_APPLIED = 1
PROJECTION_FAILED = 2


@jit
def _metric_inverse(bodies, arms, system, q, Rb, pb):
    E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, q, Rb, pb)
    H = kinetic_metric(bodies, arms, system, E, r, Rb, pb, Rw, pw, ee_R, ee_p)
    Winv, ok = cholesky_solve_columns(H, np.eye(H.shape[0]))
    return Winv


@jit
def relative_twist_error(bodies, arms, Rb, pb, Vb, qd, Rw, pw, ee_p):
    """Largest entry of ``G ν``: each EE's twist relative to arm 0's carried to it (rad/s, m/s).

    The same residual as :func:`coopdyn.algorithms.closure.constraint_jacobian` gives, from the
    EE twists alone (no Jacobian is built), at the body frames ``Rw, pw`` and EE positions ``ee_p``.
    """
    n = bodies.shape[0]
    m = arms.shape[0]
    S = np.empty((n, 6))
    joint_motions_into(bodies, Rw, pw, pb, S)
    v = np.empty((n, 6))
    c_velocities_into(bodies, S, base_motion_to_c(Rb, Vb), qd, v)
    ee_V = np.empty((m, 6))
    ee_twists_c_into(arms, ee_p, pb, v, ee_V)
    w = ee_V[0, :3]
    worst = 0.0
    rel = np.empty(6)
    for j in range(1, m):
        d0, d1, d2 = ee_p[j, 0] - ee_p[0, 0], ee_p[j, 1] - ee_p[0, 1], ee_p[j, 2] - ee_p[0, 2]
        for k in range(3):
            rel[k] = ee_V[j, k] - w[k]
        rel[3] = ee_V[j, 3] - ee_V[0, 3] - (w[1] * d2 - w[2] * d1)
        rel[4] = ee_V[j, 4] - ee_V[0, 4] - (w[2] * d0 - w[0] * d2)
        rel[5] = ee_V[j, 5] - ee_V[0, 5] - (w[0] * d1 - w[1] * d0)
        for k in range(6):
            worst = max(worst, abs(rel[k]))
    return worst


@jit
def closure_error_max(bodies, arms, system, x):
    """Largest closure error (rad, m) of the state vector ``x``: the measure
    :func:`project_state` restores, and the trajectories' ``closure_error`` (0 without a closure)."""
    if not system[0].has_payload or arms.shape[0] < 2:
        return 0.0
    n = bodies.shape[0]
    e, Rw, pw, ee_p = closure_residual(bodies, arms, np.ascontiguousarray(x[13:13 + n]),
                                       quat_to_rotation(x[3:7]), np.ascontiguousarray(x[0:3]))
    return np.max(np.abs(e))


@jit
def rate_closure_error(bodies, arms, system, x):
    """Largest entry of ``G ν`` of the state vector ``x`` over its largest rate ``max(1e-3,
    |ν|_∞)`` (dimensionless): how far its rates are from the closure's tangent space, as
    :func:`project_state` measures it (0 without a closure)."""
    s = system[0]
    if not s.has_payload or arms.shape[0] < 2:
        return 0.0
    n = bodies.shape[0]
    nb = 0 if s.fixed_base else 6
    pb = np.ascontiguousarray(x[0:3])
    Rb = quat_to_rotation(x[3:7])
    e, Rw, pw, ee_p = closure_residual(bodies, arms, np.ascontiguousarray(x[13:13 + n]), Rb, pb)
    scale = 1e-3
    for k in range(nb + n):
        scale = max(scale, abs(x[_rate_index(k, nb, n)]))
    return relative_twist_error(bodies, arms, Rb, pb, np.ascontiguousarray(x[7:13]),
                                np.ascontiguousarray(x[13 + n:]), Rw, pw, ee_p) / scale


@jit_inline
def _rate_index(k, nb, n):
    """Index in the state vector of entry ``k`` of the rates ``ν = [V_b (if floating); q̇]``."""
    return 7 + k if k < nb else 13 + n + k - nb


@jit
def project_state(bodies, arms, system, x, tol, fail_tol):
    """Project the state vector ``x`` onto the closure manifold; returns ``(x, flag)``."""
    s = system[0]
    if not s.has_payload or arms.shape[0] < 2:
        return x, PROJECTION_SKIPPED
    n = bodies.shape[0]
    nb = 0 if s.fixed_base else 6
    y = x.copy()
    pb = np.ascontiguousarray(y[0:3])
    Rb = quat_to_rotation(y[3:7])
    q = np.ascontiguousarray(y[13:13 + n])
    flag = PROJECTION_SKIPPED
    e, Rw, pw, ee_p = closure_residual(bodies, arms, q, Rb, pb)
    if np.max(np.abs(e)) > tol:
        Winv = _metric_inverse(bodies, arms, system, q, Rb, pb)
        # the step's drift is small; no trust region (a large one is a broken run, and the
        # momentum check or the failure below reports it)
        q, Rb, pb, err, it = close_chain_newton(bodies, arms, system, q, Rb, pb, Winv, tol,
                                                np.int64(20), np.inf)  # not literals: one variant
        if not err <= fail_tol:
            return y, PROJECTION_FAILED
        quat = rotation_to_quat(Rb)
        sign = -1.0 if np.sum(quat * x[3:7]) < 0.0 else 1.0    # stay on the integrated branch
        for k in range(3):
            y[k] = pb[k]
        for k in range(4):
            y[3 + k] = sign * quat[k]
        for i in range(n):
            y[13 + i] = q[i]
        e, Rw, pw, ee_p = closure_residual(bodies, arms, q, Rb, pb)
        flag = PROJECTION_APPLIED
    nu = np.empty(nb + n)
    for k in range(nb + n):
        nu[k] = y[_rate_index(k, nb, n)]
    scale = max(1e-3, np.max(np.abs(nu)))
    if relative_twist_error(bodies, arms, Rb, pb, y[7:13], y[13 + n:], Rw, pw, ee_p) > tol * scale:
        G = constraint_jacobian(bodies, arms, system, Rb, pb, Rw, pw, ee_p)
        Winv = _metric_inverse(bodies, arms, system, q, Rb, pb)
        nu = project_velocity_kernel(G, Winv, nu)
        for k in range(nb + n):
            y[_rate_index(k, nb, n)] = nu[k]
        flag = PROJECTION_APPLIED
    return y, flag
