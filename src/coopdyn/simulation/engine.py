"""``simulate``: time integration of the closed chain with controllers in the loop.

The state integrates on SE(3) × Rⁿ (the base quaternion is renormalised after each step),
the closure is projected back after each step (positions by damped Newton, velocities in
the kinetic-energy metric, which keeps the momentum), and a fault stops the run with a
diagnostic while keeping the trajectory so far.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numba
import numpy as np

from coopdyn._jit import is_compiled
from coopdyn.algorithms.constrained import STATUS_OK
from coopdyn.dynamics import check_baumgarte, forward_dynamics
from coopdyn.kinematics import forward_kinematics
from coopdyn.simulation import arguments as _args
from coopdyn.simulation import divergence as _div
from coopdyn.simulation import integrators as _int
from coopdyn.simulation.diagnostics import row_diagnostics
from coopdyn.simulation.profile import WrenchProfile, profile_value
from coopdyn.simulation.projection import PROJECTION_FAILED, project_state
from coopdyn.simulation.trajectory import Trajectory
from coopdyn.state import State, check_count, check_positive, check_state

METHODS = ("rk4", "rk45", "dop853")
CHUNK = 250  # compiled steps between progress reports and interrupt checks (no controller)


def baumgarte_gains(dt: float, omega: float | None = None) -> tuple[float, float]:
    """Critically damped Baumgarte gains ``(k_p, k_d) = (ω², 2ω)``; default ``ω = 0.1 / dt`` (rad/s)."""
    w = 0.1 / dt if omega is None else float(omega)
    return w * w, 2.0 * w


def pack_state(state: State) -> np.ndarray:
    """State vector (13 + 2n,) ``[p_b, quat_b, V_b, q, q̇]`` of :mod:`coopdyn.simulation.integrators`.

    p_b (3) base origin, world, m; quat_b (4) base → world ``[x, y, z, w]``; V_b (6) base
    twist ``[ω; v]``, base frame, rad/s and m/s; q (n) rad or m; q̇ (n) rad/s or m/s.
    """
    return np.concatenate([state.base_position, state.base_quaternion, state.base_twist,
                           state.q, state.qd])


def unpack_state(x: np.ndarray, n: int) -> State:
    """The :class:`State` of a state vector ``x`` (13 + 2n,) or longer: its first ``13 + 2n``
    entries, laid out as :func:`pack_state` (p_b world, m; quat_b base → world; V_b base
    frame, rad/s and m/s; q rad or m; q̇ rad/s or m/s). n : number of joints."""
    return State.from_vector(x[:13 + 2 * n])


def _profile_arrays(base_wrench):
    """(times, values, mode, callable or None) of the base-wrench argument."""
    if base_wrench is None:
        return np.zeros(0), np.zeros((0, 6)), 0, None
    if callable(base_wrench) and not isinstance(base_wrench, WrenchProfile):
        return np.zeros(0), np.zeros((0, 6)), 0, base_wrench
    p = base_wrench if isinstance(base_wrench, WrenchProfile) else \
        WrenchProfile.constant(_args.constant_wrench(base_wrench))
    # writeable copies of the profile's read-only arrays: a read-only array is another type
    # to the compiled loop, which would then compile a second rk4_run (about 15 s)
    return np.array(p.times), np.array(p.values), p.mode, None


class _Run:
    """Buffers and bookkeeping of one run (internal)."""

    def __init__(self, system, n_steps):
        m = system.model
        nx = 13 + 2 * m.n_joints
        self.X = np.empty((n_steps + 1, nx))
        self.XD = np.empty((n_steps + 1, nx))
        self.AO = np.empty((n_steps + 1, 6))
        self.FE = np.empty((n_steps + 1, m.n_arms, 6))
        self.FB = np.empty((n_steps + 1, 6))
        self.TAU = np.zeros((n_steps + 1, m.n_joints))
        self.command = np.zeros(m.n_joints + 6)   # the held [tau; base wrench] of the last call
        self.rows = 0
        self.status = _int.OK
        self.interrupted = False
        self.error = ""                            # what a user callable raised, with its time


def simulate(system, state: State, duration: float = 10.0, dt: float = 1e-3,
             controller: Callable | None = None, base_wrench=None, *, method: str = "rk4",
             control_period: float | None = None, projection: bool = True,
             baumgarte: tuple[float, float] | bool | None = None, save_every: int = 1,
             rtol: float = 1e-9, atol: float = 1e-12, projection_tol: float = 1e-12,
             failure_tol: float = 1e-6, progress: Callable[[float], None] | None = None) -> Trajectory:
    """Simulate the closed chain for ``duration`` seconds.

    duration, dt : s, finite and > 0; ``duration`` a whole number of steps ``dt`` (defaults
        10 s at 1 ms, as in DESIGN.md's contract).
    controller : ``(t, state) -> (tau, base_wrench)`` (a tuple or list of two): ``tau`` (n,)
        joint torques and forces (N·m, N), ``base_wrench`` (6,) ``[n; f]`` on the base, base
        frame (N·m, N), or None. Called every ``control_period`` seconds (default: every step
        ``dt``) and held in between, as a digital controller is. None: zero torques. Between
        controller calls the steps run compiled. A Numba ``@njit`` controller is called as
        ``(t, x) -> (tau, base_wrench)`` with ``x`` (13 + 2n,) the packed state
        ``[p_b, quat_b, V_b, q, q̇]`` (as :attr:`State.vector`), and with RK4 the whole loop,
        controller included, stays compiled (about 2× faster per step than a Python
        controller called every step; compiling the loop for a new controller takes a few
        seconds once per process).
    base_wrench : thruster wrench ``[n; f]`` on the base, base frame, N·m and N: None, a (6,)
        constant, a :class:`WrenchProfile` (evaluated at the RK4 stage times), or a callable
        ``t → (6,)`` (held over each control period). Summed with the controller's. Ignored
        for a fixed base.
    method : ``"rk4"`` (fixed step ``dt``) or ``"rk45"`` / ``"dop853"`` (scipy's error-
        controlled integrators with ``rtol``, ``atol`` > 0; ``dt`` is then the output interval).
    projection : restore the closure after every step (default), to ``projection_tol``
        (rad, m). baumgarte : ``(k_p, k_d)`` gains ≥ 0 (1/s², 1/s), or True for
        :func:`baumgarte_gains`; off by default (None or False).
    save_every : keep every k-th step, an int ≥ 1 (the last one is always kept).
    progress : called with the completed fraction as the run advances.

    The state must be closed to ``failure_tol`` (rad, m; use :func:`coopdyn.close_chain`); it
    is projected once before the first step. A NaN (the message names the controller or the
    base_wrench callable when their output was not finite), a closure that projection cannot
    restore, or a constraint that turns singular stops the run: the returned trajectory then
    has ``status`` set and a one-line ``message``, and ends at the last good state. Ctrl-C
    returns what was computed with ``status == "interrupted"``. An exception raised by the
    controller or a ``base_wrench`` callable propagates unchanged, with the trajectory up to the
    call that raised it as its ``trajectory`` attribute (status ``"error"``).
    """
    check_state(system, state)
    _check_options(method, controller, progress, projection, save_every)
    duration, dt = check_positive("duration", duration, " (s)"), check_positive("dt", dt, " (s)")
    rtol, atol = check_positive("rtol", rtol), check_positive("atol", atol)
    projection_tol = check_positive("projection_tol", projection_tol, " (rad, m)")
    failure_tol = check_positive("failure_tol", failure_tol, " (rad, m)")
    n_steps = _args.whole_steps(duration, dt, "duration")
    profile = _profile_arrays(base_wrench)
    every = 1 if control_period is None else _args.whole_steps(
        check_positive("control_period", control_period, " (s)"), dt, "control_period")
    if controller is None and control_period is None and profile[3] is None:
        every = CHUNK          # nothing to call between steps: long compiled chunks
    kp, kd = _baumgarte(baumgarte, dt)
    x0, opts = _initial(system, state, kp, kd, projection, projection_tol, failure_tol)
    meta = dict(system=system.name, method=method, dt=dt, duration=duration, steps=n_steps,
                control_period=every * dt if controller is not None else None,
                projection=projection, baumgarte=[kp, kd], controller=_controller_name(controller))
    drift_tol = _div.DRIFT_TOLERANCE if method == "rk4" else max(_div.DRIFT_TOLERANCE, 1e3 * rtol)
    run = _Run(system, n_steps)
    wall = time.perf_counter()

    def trajectory() -> Trajectory:
        return _trajectory(system, run, dt, save_every, controller, profile[3],
                           {**meta, "wall_time": time.perf_counter() - wall}, drift_tol)

    try:
        x = _loop(system, run, x0, dt, n_steps, every, controller, profile, opts, progress,
                  method, rtol, atol)
    except (KeyboardInterrupt, SystemError) as err:
        # Ctrl-C that lands while a kernel runs surfaces as a SystemError caused by it
        if not isinstance(err, KeyboardInterrupt) and not _interrupted(err):
            raise
        run.interrupted = True
        x = run.X[run.rows - 1] if run.rows else x0
    except Exception as err:
        t = run.rows * dt
        run.error = f"{type(err).__name__} raised at t = {t:.6g} s: {err}"
        _keep_with(err, trajectory(), t)
        raise
    if run.status == _int.OK and not run.interrupted:
        _final_row(system, run, x, n_steps * dt, controller, profile, kp, kd,
                   on_schedule=n_steps % every == 0)
    return trajectory()


def _initial(system, state, kp, kd, projection, projection_tol, failure_tol):
    """The packed initial state (projected onto the closure) and the step options."""
    m = system.model
    err = float(np.abs(forward_kinematics(system, state).closure_error).max(initial=0.0))
    if err > failure_tol:
        raise ValueError(f"the initial state is not closed (closure error {err:.3g} > "
                         f"{failure_tol:g}); call coopdyn.close_chain first")
    x0 = pack_state(state)
    if projection:
        x0, flag = project_state(m.bodies, m.arms, m.system, x0, projection_tol, failure_tol)
        if flag == PROJECTION_FAILED:
            raise ValueError("the initial state could not be projected onto the closure")
    start = unpack_state(x0, m.n_joints)
    opts = dict(kp=kp, kd=kd, project=projection, proj_tol=projection_tol, fail_tol=failure_tol,
                allow_redundant=not forward_dynamics(system, start, np.zeros(m.n_joints)).regular)
    return x0, opts


def _keep_with(err: Exception, trajectory: Trajectory, t: float) -> None:
    """Attach the trajectory so far to the exception a user callable raised at ``t``."""
    try:
        err.trajectory = trajectory
    except AttributeError:              # an exception class without a __dict__: nothing kept
        return
    err.add_note(f"coopdyn.simulate stopped at t = {t:.6g} s; the trajectory up to there is in "
                 "this exception's .trajectory")


def _controller_name(controller) -> str | None:
    if controller is None:
        return None
    return controller.py_func.__name__ if is_compiled(controller) else type(controller).__name__


def _interrupted(err: BaseException) -> bool:
    """True when ``err`` is, or was caused by, a KeyboardInterrupt."""
    while err is not None:
        if isinstance(err, KeyboardInterrupt):
            return True
        err = err.__cause__ or err.__context__
    return False


def _check_options(method, controller, progress, projection, save_every) -> None:
    """Boundary checks of simulate's non-numeric options."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    for name, f in (("controller", controller), ("progress", progress)):
        if f is not None and not callable(f):
            raise TypeError(f"{name} must be a callable or None, got {type(f).__name__}")
    if not isinstance(projection, (bool, np.bool_)):
        raise TypeError(f"projection must be True or False, got {projection!r}")
    check_count("save_every", save_every)


def _baumgarte(gains, dt) -> tuple[float, float]:
    """``(k_p, k_d)``: zero when off (None or False), :func:`baumgarte_gains` for True."""
    if gains is None or gains is False:
        return 0.0, 0.0
    return baumgarte_gains(dt) if gains is True else check_baumgarte(gains)


def _command(controller, t, x, n, wfun):
    """The held command ``(tau, base wrench)`` at ``t``: controller plus callable profile."""
    if controller is None:
        tau, fb = np.zeros(n), np.zeros(6)
    else:
        arg = x.copy() if is_compiled(controller) else unpack_state(x, n)
        tau, fb = _args.controller_output(controller, t, arg, n)
    if wfun is not None:
        fb = fb + _args.profile_output(wfun, t)
    return tau, fb


def _loop(system, run, x, dt, n_steps, every, controller, profile, opts, progress, method,
          rtol, atol):
    """Chunks of whole control periods: a Python controller is called once per period with
    the steps compiled in between; a compiled one runs inside the compiled loop."""
    inside = is_compiled(controller) and method == "rk4" and profile[3] is None
    if inside:
        _command(controller, 0.0, x, system.model.n_joints, None)   # outputs checked once, here
    span = every * max(1, CHUNK // every) if inside else every
    advance = _compiled_chunk if inside else _held_chunk
    k = 0
    while k < n_steps:
        steps = min(span, n_steps - k)
        rows, status, x = advance(system, run, x, k, dt, steps, every, controller, profile, opts,
                                  method, rtol, atol)
        run.rows = k + rows
        if status != _int.OK:
            run.status = status
            return x
        k += steps
        if progress is not None:
            progress(k / n_steps)
    return x


def _held_chunk(system, run, x, k, dt, steps, every, controller, profile, opts, method, rtol,
                atol):
    """One control period: the command at its start, held over ``steps`` steps."""
    m = system.model
    wt, wv, wmode, wfun = profile
    tau, fb = _command(controller, k * dt, x, m.n_joints, wfun)
    run.command[:m.n_joints], run.command[m.n_joints:] = tau, fb
    sl = slice(k, k + steps)
    run.TAU[sl] = tau
    if method != "rk4":
        return _adaptive_run(system, run, x, k, dt, steps, tau, fb, profile, opts, method, rtol,
                             atol)
    return _int.rk4_run(
        m.bodies, m.arms, m.system, x, k * dt, dt, steps, tau, fb, wt, wv, wmode, opts["kp"],
        opts["kd"], opts["project"], opts["proj_tol"], opts["fail_tol"], opts["allow_redundant"],
        run.X[sl], run.XD[sl], run.AO[sl], run.FE[sl], run.FB[sl])


def _compiled_chunk(system, run, x, k, dt, steps, every, controller, profile, opts, method, rtol,
                    atol):
    """``steps`` RK4 steps with the compiled controller called inside the compiled loop."""
    m = system.model
    wt, wv, wmode, _ = profile
    sl = slice(k, k + steps)
    try:
        return _int.rk4_run_controlled(
            controller, every, m.bodies, m.arms, m.system, x, k * dt, dt, steps, wt, wv, wmode,
            opts["kp"], opts["kd"], opts["project"], opts["proj_tol"], opts["fail_tol"],
            opts["allow_redundant"], run.X[sl], run.XD[sl], run.AO[sl], run.FE[sl], run.FB[sl],
            run.TAU[sl], run.command)
    except numba.core.errors.TypingError as err:
        raise TypeError("a compiled controller must be f(t, x) -> (tau (n,), base_wrench (6,)) "
                        f"of float64 arrays; Numba could not call it: {str(err).splitlines()[0]}"
                        ) from None


def _adaptive_run(system, run, x, k0, dt, steps, tau, fb, profile, opts, method, rtol, atol):
    for i in range(steps):
        k = k0 + i
        x_next, status, run.XD[k], run.AO[k], run.FE[k], run.FB[k] = _adaptive_step(
            system, x, k * dt, dt, tau, fb, profile, opts, method, rtol, atol)
        run.X[k] = x
        if status != _int.OK:
            return i + 1, status, x
        x = x_next
    return steps, _int.OK, x


def _adaptive_step(system, x, t, dt, tau, fb, profile, opts, method, rtol, atol):
    """One output interval with scipy's error-controlled integrator (split at the profile's
    instants inside it, as :func:`~coopdyn.simulation.integrators.rk4_step` is), then projection."""
    from scipy.integrate import solve_ivp   # imported on first use: a quarter second saved at import
    m = system.model
    wt, wv, wmode, _ = profile
    kp, kd = opts["kp"], opts["kd"]

    def wrench(a, b, s):
        f = np.empty(6)
        _int.stage_wrench_into(wt, wv, wmode, a, b, s, fb, f)
        return f

    end = t + dt
    a, b = t, _int.segment_end(wt, t, end)
    f0 = wrench(a, b, t)
    k1, a_o, f_e, s1 = _int.derivative(m.bodies, m.arms, m.system, x, tau, f0, kp, kd)
    if s1 != STATUS_OK and not (opts["allow_redundant"]):
        return x, _int.SINGULAR, k1, a_o, f_e, f0
    y = x
    while True:
        sol = solve_ivp(lambda s, z: _int.derivative(m.bodies, m.arms, m.system, z, tau,
                                                     wrench(a, b, s), kp, kd)[0],
                        (a, b), y, method=method.upper(), rtol=rtol, atol=atol)
        y = sol.y[:, -1].copy()
        if not sol.success or not np.all(np.isfinite(y)):
            return x, _int.NAN, k1, a_o, f_e, f0
        if b >= end:
            break
        a, b = b, _int.segment_end(wt, b, end)
    y[3:7] /= np.linalg.norm(y[3:7])
    if opts["project"]:
        y, flag = project_state(m.bodies, m.arms, m.system, y, opts["proj_tol"], opts["fail_tol"])
        if flag == PROJECTION_FAILED:
            return x, _int.CLOSURE, k1, a_o, f_e, f0
    return y, _int.OK, k1, a_o, f_e, f0


def _final_row(system, run, x, t, controller, profile, kp, kd, *, on_schedule: bool):
    """Accelerations and wrenches at the last state ``t``: under a new command when ``t`` is a
    control instant, else under the one held since the last instant."""
    m = system.model
    wt, wv, wmode, wfun = profile
    n = m.n_joints
    tau, fb = _command(controller, t, x, n, wfun) if on_schedule else \
        (run.command[:n].copy(), run.command[n:].copy())
    f0 = profile_value(wt, wv, wmode, t) + fb
    k1, a_o, f_e, _ = _int.derivative(m.bodies, m.arms, m.system, x, tau, f0, kp, kd)
    k = run.rows
    run.X[k], run.XD[k], run.AO[k], run.FE[k], run.FB[k], run.TAU[k] = x, k1, a_o, f_e, f0, tau
    run.rows = k + 1


_MESSAGES = {
    _int.NAN: "a non-finite value appeared in the step from t = {t:.6g} s",
    _int.CLOSURE: "the closure could not be restored after the step from t = {t:.6g} s",
    _int.SINGULAR: "the constraint became singular at t = {t:.6g} s (an arm lost rank at its "
                   "grasp, or the joint-space inertia is singular)",
    _int.CONTROLLER: "the compiled controller returned arrays of the wrong size at t = {t:.6g} s "
                     "(the trajectory ends at the step before)",
}


def _fault_message(run, dt, controller, wfun) -> str:
    """The one-line diagnostic of the fault in the step from the last row (a non-finite step
    names the command; a wrong-size command names the time of the call, the next step)."""
    k = run.rows - 1
    t = (k + (run.status == _int.CONTROLLER)) * dt
    if run.status == _int.NAN and not np.all(np.isfinite(run.TAU[k])):
        return f"the controller returned a non-finite tau at t = {t:.6g} s"
    if run.status == _int.NAN and not np.all(np.isfinite(run.FB[k])):
        source = "the base_wrench callable" if controller is None else \
            "the controller" if wfun is None else "the controller or the base_wrench callable"
        return f"{source} returned a non-finite base_wrench at t = {t:.6g} s"
    return _MESSAGES[run.status].format(t=t)


def _trajectory(system, run, dt, save_every, controller, wfun, meta, drift_tol) -> Trajectory:
    m = system.model
    n, na = m.n_joints, m.n_arms
    rows = run.rows
    keep = np.unique(np.concatenate([np.arange(0, rows, save_every), [rows - 1]])) if rows else \
        np.zeros(0, dtype=int)
    X, XD = run.X[keep], run.XD[keep]
    FE = np.ascontiguousarray(run.FE[keep])
    T = len(keep)
    pose = np.zeros((T, 4, 4))
    twist = np.zeros((T, 6))
    P = np.zeros((T, 6))
    KE = np.zeros(T)
    closure = np.zeros((T, na, 6))
    internal = np.zeros((T, na, 6))
    row_diagnostics(m.bodies, m.arms, m.system, np.ascontiguousarray(X), FE, pose, twist, P, KE,
                    closure, internal)
    t = keep * dt
    reference = np.full((T, 4, 4), np.nan)
    if controller is not None and hasattr(controller, "reference"):
        for i, ti in enumerate(t):
            ref = controller.reference(ti)
            if ref is not None:
                reference[i] = ref
    status = "interrupted" if run.interrupted else "error" if run.error else \
        _int.STATUS_NAMES[run.status]
    message = ""
    if run.interrupted:
        message = f"interrupted at t = {t[-1] if T else 0.0:.6g} s"
    elif run.error:
        message = run.error
    elif run.status != _int.OK:
        message = _fault_message(run, dt, controller, wfun)
    traj = Trajectory(
        t=t, q=X[:, 13:13 + n], qd=X[:, 13 + n:], qdd=XD[:, 13 + n:],
        base_position=X[:, 0:3], base_quaternion=X[:, 3:7], base_twist=X[:, 7:13],
        base_acc=XD[:, 7:13], payload_pose=pose, payload_twist=twist, momentum=P,
        kinetic_energy=KE, closure_error=closure, tau=run.TAU[keep],
        base_wrench=run.FB[keep] if not m.fixed_base else np.zeros((T, 6)),
        ee_wrenches=FE, internal_wrenches=internal, payload_reference=reference,
        status=status, message=message, meta=meta)
    return _cut_at_divergence(system, traj, drift_tol)


def _cut_at_divergence(system, traj: Trajectory, tolerance: float) -> Trajectory:
    """``traj`` up to its last accurate row, when momentum should be conserved and is not
    (:mod:`coopdyn.simulation.divergence`); a later fault is kept in the message."""
    if not (len(traj) and _div.conserves_momentum(system, traj.base_wrench)):
        return traj
    k = _div.first_drifting_row(system, traj.momentum, traj.kinetic_energy, tolerance)
    if k is None:
        return traj
    last = State(base_position=traj.base_position[k - 1], base_quaternion=traj.base_quaternion[k - 1],
                 base_twist=traj.base_twist[k - 1], q=traj.q[k - 1], qd=traj.qd[k - 1])
    drift = float(np.linalg.norm(traj.momentum[k, 3:] - traj.momentum[0, 3:]))
    message = _div.drift_message(system, float(traj.t[k]), drift, last,
                                 traj.meta["control_period"])
    if traj.status != "ok":
        message += f"; the run went on to t = {traj.t[-1]:.6g} s: {traj.message}"
    return dataclasses.replace(traj.slice(slice(0, k)), status="diverged", message=message)
