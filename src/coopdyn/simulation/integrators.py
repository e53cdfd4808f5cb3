"""Compiled time stepping: the state vector, its derivative, and the RK4 step with projection.

State vector ``x`` (13 + 2n,): ``[p_b (3) world, quat_b (4) xyzw, V_b (6) body, q (n), q̇ (n)]``.
Its derivative is ``[R_b v_b, ½ quat_b ⊗ (ω_b, 0), V̇_b, q̇, q̈]`` with ``V̇_b, q̈`` from the
closed-chain forward dynamics (Eq. 19–22). RK4 integrates the quaternion as a vector and
renormalises it after each step (the base pose stays on SE(3)); the closure is restored by
:mod:`coopdyn.simulation.projection` after every step.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline, jit_uncached
from coopdyn.algorithms.baumgarte import baumgarte_rhs
from coopdyn.algorithms.constrained import (
    STATUS_NONFINITE, STATUS_OK, STATUS_REDUNDANT, forward_layout, forward_state_into,
)
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.simulation.profile import HOLD, profile_add_into
from coopdyn.spatial.linalg3 import all_finite
from coopdyn.simulation.projection import PROJECTION_FAILED, project_state

OK = 0
NAN = 1
CLOSURE = 2
SINGULAR = 3
CONTROLLER = 4
STATUS_NAMES = ("ok", "nan", "closure", "singular", "controller")
NONFINITE_INPUT = -1  # derivative status: the state or the inputs held NaN or inf


@jit
def unpack(x, n):
    """``(p_b, quat_b, V_b, q, q̇)`` views of the state vector."""
    return x[0:3], x[3:7], x[7:13], x[13:13 + n], x[13 + n:13 + 2 * n]


@jit
def derivative(bodies, arms, system, x, tau, base_wrench, kp, kd):
    """``(ẋ (13+2n,), payload_acc (6,), ee_f (m,6), fd status)`` of the closed chain at ``x``."""
    n = bodies.shape[0]
    m = arms.shape[0]
    extra = np.empty(0)               # not a global: those are read-only to Numba
    if (kp != 0.0 or kd != 0.0) and system[0].has_payload and all_finite(x):
        extra = baumgarte_rhs(bodies, arms, system, x, kp, kd)
    out = np.empty(forward_layout(n, m))
    forward_state_into(bodies, arms, system, x, tau, base_wrench, extra, out)
    status = int(out[-1])
    if status == STATUS_NONFINITE:
        return np.full_like(x, np.nan), np.zeros(6), np.zeros((m, 6)), NONFINITE_INPUT
    pb, quat, Vb, q, qd = unpack(x, n)
    Rb = base_rotation(quat)
    xd = np.empty_like(x)
    for k in range(3):
        xd[k] = Rb[k, 0] * Vb[3] + Rb[k, 1] * Vb[4] + Rb[k, 2] * Vb[5]
    w = Vb[:3]
    x0, y0, z0, w0 = quat[0], quat[1], quat[2], quat[3]
    xd[3] = 0.5 * (w0 * w[0] + y0 * w[2] - z0 * w[1])      # ½ q ⊗ (ω, 0)
    xd[4] = 0.5 * (w0 * w[1] + z0 * w[0] - x0 * w[2])
    xd[5] = 0.5 * (w0 * w[2] + x0 * w[1] - y0 * w[0])
    xd[6] = -0.5 * (x0 * w[0] + y0 * w[1] + z0 * w[2])
    for k in range(6):
        xd[7 + k] = out[k]                                   # V̇_b
    for i in range(n):
        xd[13 + i] = qd[i]
        xd[13 + n + i] = out[6 + i]                          # q̈
    return xd, out[6 + n:12 + n], out[12 + n:12 + n + 6 * m].reshape(m, 6), status


@jit
def segment_end(times, a, b):
    """The first profile instant inside the step ``(a, b)`` (by more than 1e-9 of its length),
    else ``b``. Between instants a profile is smooth, so each segment is one RK4 step."""
    eps = 1e-9 * (b - a)
    k = np.searchsorted(times, a + eps, side="right")
    if k < times.shape[0] and times[k] < b - eps:
        return times[k]
    return b


@jit
def stage_wrench_into(times, values, mode, a, b, ts, extra, out):
    """``out = extra +`` the profile's wrench at stage time ``ts`` of the segment ``[a, b]``. A
    hold profile gives the segment's own value (at its midpoint): a step that ends on a switch
    never sees the next value, one that starts on it sees it from the first stage."""
    for k in range(6):
        out[k] = extra[k]
    profile_add_into(times, values, mode, 0.5 * (a + b) if mode == HOLD else ts, out)


@jit_inline
def stage_into(x, h, k, out):
    """``out = x + h k``: an RK stage state, without temporaries."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@jit
def rk4_segment_into(bodies, arms, system, x, a, h, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
                     allow_redundant, out):
    """``out = x +`` one RK4 step of length ``h`` from time ``a``, over which the profile is
    smooth. Returns ``(status, k1 (ẋ at x), payload_acc, ee_f, base wrench at a)``."""
    f0, fh, f1 = np.empty(6), np.empty(6), np.empty(6)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a, fb_extra, f0)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a + 0.5 * h, fb_extra, fh)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a + h, fb_extra, f1)
    y = np.empty_like(x)
    k1, a_o, f_e, s1 = derivative(bodies, arms, system, x, tau, f0, kp, kd)
    stage_into(x, 0.5 * h, k1, y)
    k2, _, _, s2 = derivative(bodies, arms, system, y, tau, fh, kp, kd)
    stage_into(x, 0.5 * h, k2, y)
    k3, _, _, s3 = derivative(bodies, arms, system, y, tau, fh, kp, kd)
    stage_into(x, h, k3, y)
    k4, _, _, s4 = derivative(bodies, arms, system, y, tau, f1, kp, kd)
    status = OK
    for s in (s1, s2, s3, s4):
        if s == NONFINITE_INPUT:
            return NAN, k1, a_o, f_e, f0
        if s != STATUS_OK and not (s == STATUS_REDUNDANT and allow_redundant):
            status = SINGULAR
    h6 = h / 6.0
    for i in range(x.shape[0]):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return status, k1, a_o, f_e, f0


@jit
def rk4_step(bodies, arms, system, x, t, dt, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
             project, proj_tol, fail_tol, allow_redundant):
    """One RK4 step with held ``tau`` and ``fb_extra``, and the profile's base wrench at the
    stage times (base frame; summed). A profile instant inside the step splits it, so the step
    integrates a smooth wrench on each part.

    Returns ``(x_next, status, k1 (ẋ at x), payload_acc, ee_f, base wrench at t)``; the
    accelerations and wrenches are those at the start of the step.
    """
    end = t + dt
    b = segment_end(wtimes, t, end)
    x_next = np.empty_like(x)
    status, k1, a_o, f_e, f0 = rk4_segment_into(bodies, arms, system, x, t, b - t, tau, fb_extra,
                                                wtimes, wvalues, wmode, kp, kd, allow_redundant,
                                                x_next)
    while status == OK and b < end:                          # on from a switch inside the step
        a, start = b, x_next.copy()
        b = segment_end(wtimes, a, end)
        status = rk4_segment_into(bodies, arms, system, start, a, b - a, tau, fb_extra, wtimes,
                                  wvalues, wmode, kp, kd, allow_redundant, x_next)[0]
    if status == NAN:
        return x, NAN, k1, a_o, f_e, f0
    if not all_finite(x_next):
        return x_next, NAN, k1, a_o, f_e, f0
    if status != OK:
        return x_next, status, k1, a_o, f_e, f0
    norm = np.sqrt(x_next[3] ** 2 + x_next[4] ** 2 + x_next[5] ** 2 + x_next[6] ** 2)
    for k in range(3, 7):
        x_next[k] /= norm
    if project:
        x_next, flag = project_state(bodies, arms, system, x_next, proj_tol, fail_tol)
        if flag == PROJECTION_FAILED:
            return x_next, CLOSURE, k1, a_o, f_e, f0
    return x_next, OK, k1, a_o, f_e, f0


@jit_inline
def record_into(k, x, xd, a_o, f_e, fb, X, XD, AO, FE, FB):
    """Row ``k`` of the run's records: state, its derivative, payload acc, EE and base wrenches."""
    for i in range(x.shape[0]):
        X[k, i] = x[i]
        XD[k, i] = xd[i]
    for i in range(6):
        AO[k, i] = a_o[i]
        FB[k, i] = fb[i]
        for j in range(f_e.shape[0]):
            FE[k, j, i] = f_e[j, i]


@jit
def rk4_run(bodies, arms, system, x, t0, dt, n_steps, tau, fb_extra, wtimes, wvalues, wmode, kp,
            kd, project, proj_tol, fail_tol, allow_redundant, X, XD, AO, FE, FB):
    """``n_steps`` RK4 steps without a controller, recording the start of every step.

    Row ``k`` of ``X`` (state), ``XD`` (its derivative), ``AO`` (payload acc), ``FE`` (EE
    wrenches), ``FB`` (base wrench) is filled for ``t0 + k dt``. Returns
    ``(rows filled, status, x after the last good step)``.
    """
    for k in range(n_steps):
        x_next, status, k1, a_o, f_e, fb = rk4_step(bodies, arms, system, x, t0 + k * dt, dt, tau,
                                                    fb_extra, wtimes, wvalues, wmode, kp, kd,
                                                    project, proj_tol, fail_tol, allow_redundant)
        record_into(k, x, k1, a_o, f_e, fb, X, XD, AO, FE, FB)
        if status != OK:
            return k + 1, status, x
        x = x_next
    return n_steps, OK, x


@jit_uncached
def rk4_run_controlled(controller, every, bodies, arms, system, x, t0, dt, n_steps, wtimes,
                       wvalues, wmode, kp, kd, project, proj_tol, fail_tol, allow_redundant, X,
                       XD, AO, FE, FB, TAU, command):
    """:func:`rk4_run` with a compiled controller ``(t, x) -> (tau (n,), base_wrench (6,))``
    called every ``every`` steps (from step 0) and held in between; ``TAU`` records ``tau``,
    ``command`` (n + 6,) holds the held ``[tau; base_wrench]``.

    Status ``CONTROLLER`` when the controller returns arrays of the wrong size.
    """
    n = bodies.shape[0]
    tau = command[:n]
    fb = command[n:]
    for k in range(n_steps):
        if k % every == 0:
            tau_c, fb_c = controller(t0 + k * dt, x.copy())     # a copy: x stays ours
            if tau_c.shape[0] != n or fb_c.shape[0] != 6:
                return k, CONTROLLER, x
            for i in range(n):
                tau[i] = tau_c[i]
            for i in range(6):
                fb[i] = fb_c[i]
        x_next, status, k1, a_o, f_e, f0 = rk4_step(bodies, arms, system, x, t0 + k * dt, dt, tau,
                                                    fb, wtimes, wvalues, wmode, kp, kd, project,
                                                    proj_tol, fail_tol, allow_redundant)
        record_into(k, x, k1, a_o, f_e, f0, X, XD, AO, FE, FB)
        TAU[k] = tau
        if status != OK:
            return k + 1, status, x
        x = x_next
    return n_steps, OK, x
