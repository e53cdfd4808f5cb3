"""scipy's error-controlled integrators (RK45, DOP853) for :func:`coopdyn.simulate`.

One output interval at a time, split at the thrust profile's instants and followed by the
closure projection, as the compiled RK4 step is; the work of the torques and the thrust is
integrated with the method's own stages and weights. scipy's ``RungeKutta`` is driven step by
step (its ``K`` stages and ``B`` weights, pinned in constraints.txt and checked on every step)
rather than through ``solve_ivp``: a NaN would otherwise shrink the step forever.
"""

from __future__ import annotations

import numpy as np

from coopdyn.algorithms.constrained import STATUS_OK, STATUS_REDUNDANT
from coopdyn.simulation import integrators as _int
from coopdyn.simulation.projection import PROJECTION_FAILED, closure_error_max, project_state


MAX_STEPS = 10_000
"""Steps the error-controlled integrator may take in one output interval ``dt``. A motion that
needs more (joint rates growing without bound in an unstable loop, say) stops the run with
status ``TOO_FAST`` ("diverged") instead of crawling on at steps of nanoseconds."""


def stage_status(fd_status: int, allow_redundant: bool) -> int:
    """The step status a forward-dynamics status gives (the rule of
    :func:`~coopdyn.simulation.integrators.rk4_segment_into`)."""
    if fd_status == _int.NONFINITE_INPUT:
        return _int.NAN
    if fd_status != STATUS_OK and not (fd_status == STATUS_REDUNDANT and allow_redundant):
        return _int.SINGULAR
    return _int.OK


def adaptive_run(system, run, x, k0, dt, steps, tau, fb, profile, opts, method, rtol, atol):
    """``steps`` output intervals of :func:`_adaptive_step` recorded into ``run``. An overflow
    inside a step is reported by its status, as by rk4's compiled loop, without the NumPy
    warnings scipy's solver would print."""
    for i in range(steps):
        k = k0 + i
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            x_next, status, xd, a_o, f_e, f0, dW, dW_abs, thrust = _adaptive_step(
                system, x, k * dt, dt, tau, fb, profile, opts, method, rtol, atol)
        r = run.slot(k)
        run.writing = True                    # a Ctrl-C until the count leaves row r mixed
        run.X[r], run.XD[r], run.AO[r], run.FE[r], run.FB[r] = x, xd, a_o, f_e, f0
        run.WK[r] = run.work[:2]
        run.work[3] = i + 1                                # steps recorded, for a cut run
        run.writing = False
        if status != _int.OK:
            return i + 1, status, x
        run.work[0] += dW
        run.work[1] += dW_abs
        if thrust:
            run.work[2] = 1.0
        x = x_next
    return steps, _int.OK, x


class _NonFinite(Exception):
    """An evaluation inside scipy's integrator met NaN or inf (internal: ends the step)."""


def _adaptive_step(system, x, t, dt, tau, fb, profile, opts, method, rtol, atol):
    """One output interval with scipy's error-controlled integrator (split at the profile's
    instants inside it, as :func:`~coopdyn.simulation.integrators.rk4_step` is), then projection.

    Returns what ``rk4_step`` does: ``(x_next, status, ẋ, payload_acc, ee_f, base wrench at t,
    dW, dW_abs, thrust)``. The work ``dW`` (J) is integrated with the method's own stages and
    weights (what integrating ``Ẇ = τ·q̇ + V_bᵀ f_b`` with the state would give, without
    letting ``W`` into the error control, which would change the steps). A non-finite
    evaluation inside a trial step rejects that trial (scipy retries it shorter); one in the
    initial-step probe, or a step that shrinks below scipy's minimum, ends the step with status
    NAN (a NaN initial step would shrink forever), more than :data:`MAX_STEPS` steps with
    status TOO_FAST, and the forward-dynamics status of every stage of an accepted step
    follows ``rk4_step``'s rule.
    """
    from scipy.integrate import DOP853, RK45   # imported on first use: a quarter second saved
    m = system.model
    wt, wv, wmode, _ = profile
    kp, kd, allow = opts["kp"], opts["kd"], opts["allow_redundant"]

    def wrench(a, b, s):
        f = np.empty(6)
        _int.stage_wrench_into(wt, wv, wmode, a, b, s, fb, f)
        return f

    end = t + dt
    a, b = t, _int.segment_end(wt, t, end)
    f0 = wrench(a, b, t)
    k1, a_o, f_e, s1 = _int.derivative(m.bodies, m.arms, m.system, x, tau, f0, kp, kd)
    status = stage_status(s1, allow)
    if status != _int.OK:
        return x, status, k1, a_o, f_e, f0, 0.0, 0.0, False
    solver_class = RK45 if method == "rk45" else DOP853
    W = W_abs = 0.0
    thrust = False
    y = x
    taken = 0
    while True:
        calls = []                             # (ẋ, power, fd status, thrust) per evaluation
        probing = [True]                       # inside the solver's constructor

        def fun(s, z, a=a, b=b):
            f = wrench(a, b, s)
            zd, st, power, finite, pushed = _int.derivative_power(m.bodies, m.arms, m.system, z,
                                                                 tau, f, kp, kd)
            if st == _int.NONFINITE_INPUT or not finite:
                if probing[0]:                 # a NaN initial step would never shrink
                    raise _NonFinite
                zd[:] = np.nan                 # a trial step: its error is NaN, scipy rejects
                return zd                      # and shrinks it (fails below its minimum step)
            calls.append((zd, power, st, pushed))
            return zd

        try:
            solver = solver_class(fun, a, y, b, rtol=rtol, atol=atol)
            probing[0] = False
            start = calls[0]                   # at (a, y); the initial-step probe follows
            while solver.status == "running":
                taken += 1
                if taken > MAX_STEPS:
                    return x, _int.TOO_FAST, k1, a_o, f_e, f0, W, W_abs, thrust
                calls.clear()
                solver.step()
                if solver.status == "failed":
                    break
                stages = [start] + calls[len(calls) - solver.n_stages:]
                _check_stages(solver, stages, method)
                h = solver.t - solver.t_old
                dW = dW_abs = 0.0
                for weight, (_, p, st, pushed) in zip(solver.B, stages):
                    dW += weight * p
                    dW_abs += abs(weight * p)
                    thrust = thrust or pushed
                    if st != STATUS_OK and stage_status(st, allow) != _int.OK:
                        return x, stage_status(st, allow), k1, a_o, f_e, f0, W, W_abs, thrust
                W += h * dW
                W_abs += h * dW_abs
                start = stages[-1]             # the next step's first stage (FSAL)
        except _NonFinite:
            return x, _int.NAN, k1, a_o, f_e, f0, W, W_abs, thrust
        if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
            return x, _int.NAN, k1, a_o, f_e, f0, W, W_abs, thrust
        y = solver.y.copy()
        if b >= end:
            break
        a, b = b, _int.segment_end(wt, b, end)
    y[3:7] /= np.linalg.norm(y[3:7])
    if opts["project"]:
        y, flag = project_state(m.bodies, m.arms, m.system, y, opts["proj_tol"], opts["fail_tol"])
        if flag == PROJECTION_FAILED:
            return x, _int.CLOSURE, k1, a_o, f_e, f0, W, W_abs, thrust
    elif not closure_error_max(m.bodies, m.arms, m.system, y) <= opts["fail_tol"]:
        return x, _int.CLOSURE, k1, a_o, f_e, f0, W, W_abs, thrust
    return y, _int.OK, k1, a_o, f_e, f0, W, W_abs, thrust


def _check_stages(solver, stages, method) -> None:
    """The evaluations taken as the accepted step's stages are the ones scipy combined (its
    ``K`` rows; the last is the derivative at the new state), else a RuntimeError: the work
    would not be integrated with the state."""
    K = solver.K              # (stages + 1, n); spot checks: rows 0, 1 and the last, q̈ entry
    same = len(stages) == K.shape[0] and all(
        stages[i][0][-1] == K[i, -1] for i in (0, 1, len(stages) - 1))
    if not same:
        raise RuntimeError(f"coopdyn: scipy's {method.upper()} did not evaluate its stages in the "
                           "order coopdyn relies on to integrate the work; use method='rk4'")
