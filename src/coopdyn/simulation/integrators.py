"""Compiled time stepping: the state vector, its derivative, and the RK4 step with projection.

State vector ``x`` (13 + 2n,): ``[p_b (3) world, quat_b (4) xyzw, V_b (6) body, q (n), q̇ (n)]``.
Its derivative is ``[R_b v_b, ½ quat_b ⊗ (ω_b, 0), V̇_b, q̇, q̈]`` with ``V̇_b, q̈`` from the
closed-chain forward dynamics (Eq. 19–22). RK4 integrates the quaternion as a vector and
renormalises it after each step (the base pose stays on SE(3)); the closure is restored by
:mod:`coopdyn.simulation.projection` after every step (or, without projection, checked). The
work ``W = ∫ (τ·q̇ + V_bᵀ f_b) dt`` of the torques and the base wrench is integrated alongside,
with the same stages and weights, for the energy balance of
:mod:`coopdyn.simulation.divergence`; a run records only its saved rows (:func:`saved_row`).
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline, jit_uncached
from coopdyn.algorithms.baumgarte import baumgarte_rhs
from coopdyn.algorithms.constrained import (
    STATUS_NONFINITE, STATUS_OK, STATUS_REDUNDANT, forward_layout,
)
from coopdyn.algorithms.forward import forward_state_into
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.simulation.profile import HOLD, profile_add_into
from coopdyn.spatial.linalg3 import all_finite
from coopdyn.simulation.projection import PROJECTION_FAILED, closure_error_max, project_state

OK = 0
NAN = 1
CLOSURE = 2
SINGULAR = 3
CONTROLLER = 4
TOO_FAST = 5      # rk45/dop853: the step budget of one output interval spent (adaptive.py)
STATUS_NAMES = ("ok", "nan", "closure", "singular", "controller", "diverged")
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
    if status == STATUS_NONFINITE:         # nothing here is a result: all NaN
        return np.full_like(x, np.nan), np.full(6, np.nan), np.full((m, 6), np.nan), NONFINITE_INPUT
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
def stage_power(x, n, tau, f):
    """Power (W) delivered at the state ``x``: ``τ·q̇ + V_bᵀ f_b`` (joint torques and forces
    ``tau`` (n,); base wrench ``f`` (6,) ``[n; f]`` at the base origin, base frame, with the base
    twist of ``x`` in the same frame; a fixed base has ``V_b = 0``)."""
    p = 0.0
    for i in range(n):
        p += tau[i] * x[13 + n + i]
    for k in range(6):
        p += x[7 + k] * f[k]
    return p


@jit
def derivative_power(bodies, arms, system, x, tau, base_wrench, kp, kd):
    """``(ẋ, fd status, power, finite, thrust)``: :func:`derivative` at ``x`` with the power
    :func:`stage_power` (W) delivered there, whether ``ẋ`` is all finite and whether the base
    wrench is not zero (for the adaptive integrators, which evaluate from Python: one call)."""
    xd, _, _, status = derivative(bodies, arms, system, x, tau, base_wrench, kp, kd)
    thrust = False
    for k in range(6):
        if base_wrench[k] != 0.0:
            thrust = True
    return xd, status, stage_power(x, tau.shape[0], tau, base_wrench), all_finite(xd), thrust


@jit_inline
def stage_into(x, h, k, out):
    """``out = x + h k``: an RK stage state, without temporaries."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@jit
def rk4_segment_into(bodies, arms, system, x, a, h, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
                     allow_redundant, out):
    """``out = x +`` one RK4 step of length ``h`` from time ``a``, over which the profile is
    smooth. Returns ``(status, k1 (ẋ at x), payload_acc, ee_f, base wrench at a, dW, dW_abs,
    thrust)``: ``dW`` (J) the work of ``tau`` and the base wrench over the step, integrated with
    the same stages and weights as the state (the RK4 step of ``Ẇ = τ·q̇ + V_bᵀ f_b``), ``dW_abs``
    the same of ``|power|``, ``thrust`` True when a stage's base wrench was not zero."""
    n = bodies.shape[0]
    f0, fh, f1 = np.empty(6), np.empty(6), np.empty(6)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a, fb_extra, f0)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a + 0.5 * h, fb_extra, fh)
    stage_wrench_into(wtimes, wvalues, wmode, a, a + h, a + h, fb_extra, f1)
    y = np.empty_like(x)
    k1, a_o, f_e, s1 = derivative(bodies, arms, system, x, tau, f0, kp, kd)
    p1 = stage_power(x, n, tau, f0)
    stage_into(x, 0.5 * h, k1, y)
    k2, _, _, s2 = derivative(bodies, arms, system, y, tau, fh, kp, kd)
    p2 = stage_power(y, n, tau, fh)
    stage_into(x, 0.5 * h, k2, y)
    k3, _, _, s3 = derivative(bodies, arms, system, y, tau, fh, kp, kd)
    p3 = stage_power(y, n, tau, fh)
    stage_into(x, h, k3, y)
    k4, _, _, s4 = derivative(bodies, arms, system, y, tau, f1, kp, kd)
    p4 = stage_power(y, n, tau, f1)
    thrust = False
    for k in range(6):
        if f0[k] != 0.0 or fh[k] != 0.0 or f1[k] != 0.0:
            thrust = True
    status = OK
    for s in (s1, s2, s3, s4):
        if s == NONFINITE_INPUT:
            return NAN, k1, a_o, f_e, f0, 0.0, 0.0, thrust
        if s != STATUS_OK and not (s == STATUS_REDUNDANT and allow_redundant):
            status = SINGULAR
    h6 = h / 6.0
    for i in range(x.shape[0]):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    dW = h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
    dW_abs = h6 * (abs(p1) + 2.0 * abs(p2) + 2.0 * abs(p3) + abs(p4))
    return status, k1, a_o, f_e, f0, dW, dW_abs, thrust


@jit
def rk4_step(bodies, arms, system, x, t, dt, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
             project, proj_tol, fail_tol, allow_redundant):
    """One RK4 step with held ``tau`` and ``fb_extra``, and the profile's base wrench at the
    stage times (base frame; summed). A profile instant inside the step splits it, so the step
    integrates a smooth wrench on each part. With ``project`` the closure is restored after the
    step; without, a closure error above ``fail_tol`` stops the run (status ``CLOSURE``).

    Returns ``(x_next, status, k1 (ẋ at x), payload_acc, ee_f, base wrench at t, dW, dW_abs,
    thrust)``; the accelerations and wrenches are those at the start of the step, ``dW`` (J)
    the work done over it and ``dW_abs`` that of ``|power|``, ``thrust`` whether any base wrench
    acted (:func:`rk4_segment_into`).
    """
    end = t + dt
    b = segment_end(wtimes, t, end)
    x_next = np.empty_like(x)
    status, k1, a_o, f_e, f0, dW, dW_abs, thrust = rk4_segment_into(
        bodies, arms, system, x, t, b - t, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
        allow_redundant, x_next)
    while status == OK and b < end:                          # on from a switch inside the step
        a, start = b, x_next.copy()
        b = segment_end(wtimes, a, end)
        status, _, _, _, _, dW2, dW2_abs, thrust2 = rk4_segment_into(
            bodies, arms, system, start, a, b - a, tau, fb_extra, wtimes, wvalues, wmode, kp, kd,
            allow_redundant, x_next)
        dW += dW2
        dW_abs += dW2_abs
        thrust = thrust or thrust2
    if status == NAN:
        return x, NAN, k1, a_o, f_e, f0, dW, dW_abs, thrust
    if not all_finite(x_next):
        return x_next, NAN, k1, a_o, f_e, f0, dW, dW_abs, thrust
    if status != OK:
        return x_next, status, k1, a_o, f_e, f0, dW, dW_abs, thrust
    norm = np.sqrt(x_next[3] ** 2 + x_next[4] ** 2 + x_next[5] ** 2 + x_next[6] ** 2)
    for k in range(3, 7):
        x_next[k] /= norm
    if project:
        x_next, flag = project_state(bodies, arms, system, x_next, proj_tol, fail_tol)
        if flag == PROJECTION_FAILED:
            return x_next, CLOSURE, k1, a_o, f_e, f0, dW, dW_abs, thrust
    elif not closure_error_max(bodies, arms, system, x_next) <= fail_tol:
        return x_next, CLOSURE, k1, a_o, f_e, f0, dW, dW_abs, thrust
    return x_next, OK, k1, a_o, f_e, f0, dW, dW_abs, thrust


@jit_inline
def record_into(r, x, xd, a_o, f_e, fb, W, W_abs, X, XD, AO, FE, FB, WK):
    """Row ``r`` of the run's records: state, its derivative, payload acc, EE and base wrenches,
    and the work done up to it ``[W, W_abs]`` (J)."""
    for i in range(x.shape[0]):
        X[r, i] = x[i]
        XD[r, i] = xd[i]
    for i in range(6):
        AO[r, i] = a_o[i]
        FB[r, i] = fb[i]
        for j in range(f_e.shape[0]):
            FE[r, j, i] = f_e[j, i]
    WK[r, 0] = W
    WK[r, 1] = W_abs


@jit_inline
def saved_row(g, save_every):
    """The record row of step ``g``: ``⌈g / save_every⌉``. A step on the saving grid has its own
    row; one between writes the next row, which the next grid step overwrites, so the last step
    of a run is always kept."""
    return (g + save_every - 1) // save_every


@jit
def rk4_run(bodies, arms, system, x, g0, t0, dt, n_steps, tau, fb_extra, wtimes, wvalues, wmode,
            kp, kd, project, proj_tol, fail_tol, allow_redundant, save_every, X, XD, AO, FE, FB,
            WK, work):
    """``n_steps`` RK4 steps without a controller, from step ``g0`` of the run at ``t0``.

    The start of step ``g0 + k`` (``t0 + k dt``) is recorded in row
    :func:`saved_row` ``(g0 + k, save_every)`` of ``X`` (state), ``XD`` (its derivative),
    ``AO`` (payload acc), ``FE`` (EE wrenches), ``FB`` (base wrench) and ``WK`` (work so far).
    ``work`` (4,) ``[W, W_abs, thrust, recorded]`` carries the run's accumulated work (J) and
    whether a base wrench acted, in and out, and counts the steps recorded so far in this call
    (so a run cut by an exception or Ctrl-C inside it knows its rows). Returns ``(steps recorded, status, x after the last good
    step)``.
    """
    W, W_abs, thrust = work[0], work[1], work[2] != 0.0
    for k in range(n_steps):
        x_next, status, k1, a_o, f_e, fb, dW, dW_abs, pushed = rk4_step(
            bodies, arms, system, x, t0 + k * dt, dt, tau, fb_extra, wtimes, wvalues, wmode, kp,
            kd, project, proj_tol, fail_tol, allow_redundant)
        record_into(saved_row(g0 + k, save_every), x, k1, a_o, f_e, fb, W, W_abs, X, XD, AO, FE,
                    FB, WK)
        work[3] = k + 1                                    # steps recorded, for a cut run
        if status != OK:
            work[0], work[1], work[2] = W, W_abs, 1.0 if thrust else 0.0
            return k + 1, status, x
        W += dW
        W_abs += dW_abs
        thrust = thrust or pushed
        x = x_next
    work[0], work[1], work[2] = W, W_abs, 1.0 if thrust else 0.0
    return n_steps, OK, x


@jit_uncached
def rk4_run_controlled(controller, every, bodies, arms, system, x, g0, t0, dt, n_steps, wtimes,
                       wvalues, wmode, kp, kd, project, proj_tol, fail_tol, allow_redundant,
                       save_every, X, XD, AO, FE, FB, WK, TAU, command, work):
    """:func:`rk4_run` with a compiled controller ``(t, x) -> (tau (n,), base_wrench (6,))``
    called every ``every`` steps (from step 0) and held in between; ``TAU`` records ``tau``,
    ``command`` (n + 6,) holds the held ``[tau; base_wrench]`` (a fixed base ignores the wrench).

    Status ``CONTROLLER`` when the controller returns arrays of the wrong size.
    """
    n = bodies.shape[0]
    fixed = system[0].fixed_base
    tau = command[:n]
    fb = command[n:]
    W, W_abs, thrust = work[0], work[1], work[2] != 0.0
    for k in range(n_steps):
        if k % every == 0:
            tau_c, fb_c = controller(t0 + k * dt, x.copy())     # a copy: x stays ours
            if tau_c.shape[0] != n or fb_c.shape[0] != 6:
                work[0], work[1], work[2] = W, W_abs, 1.0 if thrust else 0.0
                return k, CONTROLLER, x
            for i in range(n):
                tau[i] = tau_c[i]
            for i in range(6):
                fb[i] = 0.0 if fixed else fb_c[i]
        x_next, status, k1, a_o, f_e, f0, dW, dW_abs, pushed = rk4_step(
            bodies, arms, system, x, t0 + k * dt, dt, tau, fb, wtimes, wvalues, wmode, kp, kd,
            project, proj_tol, fail_tol, allow_redundant)
        r = saved_row(g0 + k, save_every)
        record_into(r, x, k1, a_o, f_e, f0, W, W_abs, X, XD, AO, FE, FB, WK)
        for i in range(n):
            TAU[r, i] = tau[i]
        work[3] = k + 1                                    # steps recorded, for a cut run
        if status != OK:
            work[0], work[1], work[2] = W, W_abs, 1.0 if thrust else 0.0
            return k + 1, status, x
        W += dW
        W_abs += dW_abs
        thrust = thrust or pushed
        x = x_next
    work[0], work[1], work[2] = W, W_abs, 1.0 if thrust else 0.0
    return n_steps, OK, x
