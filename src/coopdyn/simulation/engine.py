"""``simulate``: time integration of the closed chain with controllers in the loop.

The state integrates on SE(3) × Rⁿ (the base quaternion is renormalised after each step),
the closure is projected back after each step (positions by damped Newton, velocities in
the kinetic-energy metric, which keeps the momentum), and a fault stops the run with a
diagnostic while keeping the trajectory so far. The work of the joint torques and of the
base wrench is integrated with the state (same stages, same weights), so that the energy
balance of :mod:`coopdyn.simulation.divergence` checks the accuracy of every run.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import time
from typing import Callable

import numba
import numpy as np

from coopdyn._jit import is_compiled
from coopdyn.dynamics import check_baumgarte, forward_dynamics
from coopdyn.kinematics import forward_kinematics, kinetic_energy
from coopdyn.simulation import arguments as _args
from coopdyn.simulation import divergence as _div
from coopdyn.simulation import integrators as _int
from coopdyn.simulation import adaptive as _adaptive
from coopdyn.simulation.adaptive import adaptive_run, stage_status
from coopdyn.simulation.diagnostics import row_diagnostics
from coopdyn.simulation.profile import WrenchProfile, profile_value
from coopdyn.simulation.projection import (
    PROJECTION_FAILED, project_state, rate_closure_error,
)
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


def _profile_arrays(base_wrench, fixed: bool):
    """(times, values, mode, callable or None) of the base-wrench argument (a fixed base
    ignores a table: none is passed on; a callable is still called, its value ignored)."""
    if base_wrench is None:
        return np.zeros(0), np.zeros((0, 6)), 0, None
    if callable(base_wrench) and not isinstance(base_wrench, WrenchProfile):
        return np.zeros(0), np.zeros((0, 6)), 0, base_wrench
    p = base_wrench if isinstance(base_wrench, WrenchProfile) else \
        WrenchProfile.constant(_args.constant_wrench(base_wrench))
    if fixed:
        return np.zeros(0), np.zeros((0, 6)), 0, None
    # writeable copies of the profile's read-only arrays: a read-only array is another type
    # to the compiled loop, which would then compile a second rk4_run (about 15 s)
    return np.array(p.times), np.array(p.values), p.mode, None


class _Run:
    """Buffers and bookkeeping of one run (internal).

    Only the saved rows are stored: step ``g`` is recorded in row :meth:`slot` ``(g)`` =
    ``⌈g / save_every⌉``, so the steps on the saving grid keep their rows and the last step
    recorded always ends the buffers (:func:`~coopdyn.simulation.integrators.saved_row`).
    """

    def __init__(self, system, n_steps, save_every, dt, duration):
        m = system.model
        n, na = m.n_joints, m.n_arms
        nx = 13 + 2 * n
        self.every, self.n_steps, self.dt, self.duration = save_every, n_steps, dt, duration
        rows, size = run_storage(system, n_steps, save_every)
        problem = storage_problem(size)
        try:
            if problem is None:
                self.X = np.empty((rows, nx))
                self.XD = np.empty((rows, nx))
                self.AO = np.empty((rows, 6))
                self.FE = np.empty((rows, m.n_arms, 6))
                self.FB = np.empty((rows, 6))
                self.TAU = np.zeros((rows, m.n_joints))
                self.WK = np.zeros((rows, 2))      # work done up to each row [W, ∫|power|], J
                self.diagnostics = _RowDiagnostics(rows, na)
        except MemoryError:
            problem = "more than can be allocated"
        if problem is not None:
            raise ValueError(
                f"duration {duration:g} s at dt {dt:g} s is {n_steps} steps; with save_every = "
                f"{save_every} that keeps {rows} rows, about {size / 1e9:.3g} GB, "
                f"{problem}: raise save_every, or dt, or shorten the duration") from None
        self.command = np.zeros(m.n_joints + 6)   # the held [tau; base wrench] of the last call
        self.work = np.zeros(4)   # [W, ∫|power| dt] (J), 1.0 once thrust acted, steps in chunk
        self.rows = 0                             # steps recorded (the saved rows are fewer)
        self.chunk = 0                            # the first step of the chunk being run
        self.status = _int.OK
        self.interrupted = False
        self.writing = False                       # a row written but its step not yet counted
        self.diverging = False                     # stopped early: the checks found a breakdown
        self.watch = _div.Watch(system.total_mass)  # the checks, fed the final rows as they come
        self.error = ""                            # what a user callable raised, with its time

    def final_rows(self) -> int:
        """The saved rows no later step can overwrite: those up to the last step recorded."""
        return (self.rows - 1) // self.every + 1 if self.rows else 0

    def diagnose(self, system, T: int) -> None:
        """Fill the diagnostics of the saved rows up to ``T`` (exclusive) not yet done."""
        d = self.diagnostics
        a = d.done
        if T > a:
            m = system.model
            row_diagnostics(m.bodies, m.arms, m.system, self.X[a:T], self.FE[a:T], d.pose[a:T],
                            d.twist[a:T], d.P[a:T], d.KE[a:T], d.PE[a:T], d.closure[a:T],
                            d.internal[a:T])
            d.done = T

    def cut(self) -> None:
        """After an exception or Ctrl-C inside a chunk: count the steps it recorded."""
        self.rows = max(self.rows, self.chunk + int(self.work[3]))

    def slot(self, g: int) -> int:
        """The buffer row of step ``g``."""
        return (g + self.every - 1) // self.every

    def time(self, g: int) -> float:
        """The time of step ``g`` (s): ``g dt``, and exactly ``duration`` at the end."""
        return self.duration if g == self.n_steps else g * self.dt


class _RowDiagnostics:
    """Per saved row (internal): payload pose (4, 4) and twist (6,), momentum (6,), kinetic and
    potential energy (J), closure errors and internal wrenches (m, 6); ``done`` rows filled,
    chunk by chunk, so the accuracy checks can stop a run that has broken down."""

    def __init__(self, rows: int, n_arms: int):
        self.pose = np.zeros((rows, 4, 4))
        self.twist = np.zeros((rows, 6))
        self.P = np.zeros((rows, 6))
        self.KE = np.zeros(rows)
        self.PE = np.zeros(rows)
        self.closure = np.zeros((rows, n_arms, 6))
        self.internal = np.zeros((rows, n_arms, 6))
        self.done = 0


def run_storage(system, n_steps: int, save_every: int) -> tuple[int, int]:
    """``(rows, bytes)`` a run of ``n_steps`` keeping every ``save_every``-th step holds: its
    buffers, the diagnostics of the saved rows, and the Trajectory's own copies."""
    m = system.model
    n, na = m.n_joints, m.n_arms
    nx = 13 + 2 * n
    rows = (n_steps + save_every - 1) // save_every + 1
    per_row = 8 * ((2 * nx + 6 + 6 * na + 6 + n + 2) + (47 + 12 * na) + (79 + 4 * n + 18 * na))
    return rows, rows * per_row


def storage_problem(size: int) -> str | None:
    """Why ``size`` bytes cannot be held (more than the machine's memory), or None."""
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):     # not a POSIX system: the allocation decides
        return None
    if size > memory:
        return f"more than this machine's {memory / 1e9:.3g} GB of memory"
    return None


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
    save_every : keep every k-th step, an int ≥ 1 (the last one is always kept); only the kept
        rows are stored, and a run whose rows would not fit in memory is refused (ValueError).
    progress : called with the completed fraction as the run advances.

    The state must be closed to ``failure_tol`` (rad, m; use :func:`coopdyn.close_chain`); it
    is projected once before the first step. Without projection its rates must be consistent
    with the closure to ``failure_tol`` relative to the largest rate (use
    :func:`coopdyn.project_velocity`), and a closure error above ``failure_tol`` stops the run.
    A NaN (the message names the controller or the base_wrench callable when their output was
    not finite), a closure that projection cannot restore, or a constraint that turns singular
    stops the run: the returned trajectory then has ``status`` set and a one-line ``message``,
    and ends at the last good state. A run whose energy balance breaks (or, free-floating
    without gravity, whose momentum drifts: :mod:`coopdyn.simulation.divergence`) is cut at its
    last accurate row with status ``"diverged"``; the checks also run on the rows so far
    every ``CHUNK`` (250) steps, so such a run stops soon after it broke down. Ctrl-C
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
    save_every = int(save_every)
    profile = _profile_arrays(base_wrench, system.model.fixed_base)
    every = 1 if control_period is None else _args.whole_steps(
        check_positive("control_period", control_period, " (s)"), dt, "control_period")
    if controller is None and control_period is None and profile[3] is None:
        every = CHUNK          # nothing to call between steps: long compiled chunks
    kp, kd = _baumgarte(baumgarte, dt)
    x0, opts = _initial(system, state, kp, kd, projection, projection_tol, failure_tol)
    meta = dict(system=system.name, method=method, dt=dt, duration=duration, steps=n_steps,
                control_period=every * dt if controller is not None or profile[3] is not None
                else None,                       # the hold of a controller or wrench callable
                projection=projection, baumgarte=[kp, kd], controller=_controller_name(controller))
    # an error-controlled integrator is as accurate as asked: its tolerance bounds the checks'
    adaptive = 0.0 if method == "rk4" else 1e3 * rtol
    tolerances = dict(drift=max(_div.DRIFT_TOLERANCE, adaptive),
                      energy=max(_div.ENERGY_TOLERANCE, adaptive),
                      closure=None if projection else failure_tol)
    run = _Run(system, n_steps, save_every, dt, duration)
    wall = time.perf_counter()

    def trajectory() -> Trajectory:
        return _trajectory(system, run, controller, profile[3],
                           {**meta, "wall_time": time.perf_counter() - wall}, tolerances)

    try:
        x = _loop(system, run, x0, dt, n_steps, every, controller, profile, opts, progress,
                  method, rtol, atol, tolerances)
        if run.status == _int.OK and not run.diverging:
            _final_row(system, run, x, controller, profile, opts, on_schedule=n_steps % every == 0,
                       inside=_inside(controller, method, profile))
    except KeyboardInterrupt:
        run.interrupted = True
        run.cut()
    except Exception as err:
        run.cut()
        if isinstance(err, SystemError) and _interrupted(err):
            run.interrupted = True     # Ctrl-C landing while a kernel runs surfaces so
            return trajectory()
        t = run.time(run.rows)
        run.error = f"{type(err).__name__} raised at t = {t:.6g} s: {err}"
        _keep_with(err, trajectory(), t)
        raise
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
    else:                               # nothing would correct them: inconsistent rates are refused
        rate = float(rate_closure_error(m.bodies, m.arms, m.system, x0))
        if not rate <= failure_tol:
            raise ValueError(f"the initial rates are not consistent with the closure (relative "
                             f"error {rate:.3g} > failure_tol {failure_tol:g}) and projection is "
                             "off; call coopdyn.project_velocity first")
    start = unpack_state(x0, m.n_joints)
    problem = overflowing_rates(system, start)
    if problem is not None:
        raise ValueError(problem)
    opts = dict(kp=kp, kd=kd, project=projection, proj_tol=projection_tol, fail_tol=failure_tol,
                allow_redundant=not forward_dynamics(system, start, np.zeros(m.n_joints)).regular)
    return x0, opts


def overflowing_rates(system, state: State) -> str | None:
    """Why the rates of ``state`` cannot be simulated (their kinetic energy overflows), or
    None."""
    energy = kinetic_energy(system, state)
    if np.isfinite(energy):
        return None
    return f"the initial rates are too large: the kinetic energy is {energy:g} J (it overflows)"


def _keep_with(err: Exception, trajectory: Trajectory, t: float) -> None:
    """Attach the trajectory so far to the exception a user callable raised at ``t``."""
    try:
        err.trajectory = trajectory
    except AttributeError:              # an exception class without a __dict__: nothing kept
        return
    err.add_note(f"coopdyn.simulate stopped at t = {t:.6g} s; the trajectory up to there is in "
                 "this exception's .trajectory")


def _controller_name(controller) -> str | None:
    """The function's name (through ``functools.partial``), or a controller object's class."""
    if controller is None:
        return None
    if is_compiled(controller):
        return controller.py_func.__name__
    if isinstance(controller, functools.partial):
        return _controller_name(controller.func)
    name = getattr(controller, "__name__", None)
    return name if isinstance(name, str) else type(controller).__name__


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
    if isinstance(gains, (bool, np.bool_)):
        return baumgarte_gains(dt) if gains else (0.0, 0.0)
    return (0.0, 0.0) if gains is None else check_baumgarte(gains)


def _command(controller, t, x, n, wfun, fixed):
    """The held command ``(tau, base wrench)`` at ``t``: controller plus callable profile (a
    fixed base ignores the wrench: zeros)."""
    if controller is None:
        tau, fb = np.zeros(n), np.zeros(6)
    else:
        arg = x.copy() if is_compiled(controller) else unpack_state(x, n)
        tau, fb = _args.controller_output(controller, t, arg, n)
    if wfun is not None:
        fb = fb + _args.profile_output(wfun, t)
    return tau, np.zeros(6) if fixed else fb


def _inside(controller, method, profile) -> bool:
    """Whether the controller runs inside the compiled loop: a compiled one, with RK4 and no
    base_wrench callable."""
    return is_compiled(controller) and method == "rk4" and profile[3] is None


def _loop(system, run, x, dt, n_steps, every, controller, profile, opts, progress, method,
          rtol, atol, tolerances):
    """Chunks of whole control periods: a Python controller is called once per period with
    the steps compiled in between; a compiled one runs inside the compiled loop. Every
    ``CHUNK`` steps the rows so far are checked (:func:`_broken_down`): a run that has broken
    down stops there, not at its end or its fault."""
    inside = _inside(controller, method, profile)
    if inside:                                                      # outputs checked once, here
        _command(controller, 0.0, x, system.model.n_joints, None, system.model.fixed_base)
    span = every * max(1, CHUNK // every) if inside else every
    advance = _compiled_chunk if inside else _held_chunk
    k = checked = 0
    while k < n_steps:
        steps = min(span, n_steps - k)
        run.chunk, run.work[3] = k, 0.0
        rows, status, x = advance(system, run, x, k, dt, steps, every, controller, profile, opts,
                                  method, rtol, atol)
        run.rows = k + rows
        if status != _int.OK:
            run.status = status
            return x
        k += steps
        if k - checked >= CHUNK and k < n_steps:
            checked = k
            if _broken_down(system, run, tolerances):
                run.diverging = True
                return x
        if progress is not None:
            progress(k / n_steps)
    return x


def _broken_down(system, run, tolerances) -> bool:
    """True when a final row since the last check fails the momentum or energy-balance test
    of :func:`_cut` (which then cuts the trajectory and writes the message)."""
    a, T = run.diagnostics.done, run.final_rows()
    run.diagnose(system, T)
    d, w = run.diagnostics, run.watch
    bad = w.balance(d.KE[a:T], d.PE[a:T], run.WK[a:T, 0], run.WK[a:T, 1],
                    tolerances["energy"]) is not None
    if _div.conserves_momentum(system, run.work[2] != 0.0):   # no thrust so far (it is sticky)
        bad |= w.drift(d.P[a:T], d.KE[a:T], tolerances["drift"]) is not None
    return bad


def _held_chunk(system, run, x, k, dt, steps, every, controller, profile, opts, method, rtol,
                atol):
    """One control period: the command at its start, held over ``steps`` steps."""
    m = system.model
    wt, wv, wmode, wfun = profile
    tau, fb = _command(controller, k * dt, x, m.n_joints, wfun, m.fixed_base)
    run.command[:m.n_joints], run.command[m.n_joints:] = tau, fb
    run.TAU[run.slot(k):run.slot(k + steps - 1) + 1] = tau
    if method != "rk4":
        return adaptive_run(system, run, x, k, dt, steps, tau, fb, profile, opts, method, rtol,
                             atol)
    return _int.rk4_run(
        m.bodies, m.arms, m.system, x, k, k * dt, dt, steps, tau, fb, wt, wv, wmode, opts["kp"],
        opts["kd"], opts["project"], opts["proj_tol"], opts["fail_tol"], opts["allow_redundant"],
        run.every, run.X, run.XD, run.AO, run.FE, run.FB, run.WK, run.work)


def _compiled_chunk(system, run, x, k, dt, steps, every, controller, profile, opts, method, rtol,
                    atol):
    """``steps`` RK4 steps with the compiled controller called inside the compiled loop."""
    m = system.model
    wt, wv, wmode, _ = profile
    try:
        return _int.rk4_run_controlled(
            controller, every, m.bodies, m.arms, m.system, x, k, k * dt, dt, steps, wt, wv, wmode,
            opts["kp"], opts["kd"], opts["project"], opts["proj_tol"], opts["fail_tol"],
            opts["allow_redundant"], run.every, run.X, run.XD, run.AO, run.FE, run.FB, run.WK,
            run.TAU, run.command, run.work)
    except numba.core.errors.TypingError as err:
        raise TypeError("a compiled controller must be f(t, x) -> (tau (n,), base_wrench (6,)) "
                        f"of float64 arrays; Numba could not call it: {str(err).splitlines()[0]}"
                        ) from None


def _final_row(system, run, x, controller, profile, opts, *, on_schedule: bool, inside: bool):
    """Accelerations and wrenches at the last state, at ``t = duration``: under a new command
    when ``t`` is a control instant, else under the one held since the last instant. Its
    status follows the steps' rule (a NaN command stops the run with status nan; with the
    controller ``inside`` the compiled loop, a command of the wrong size with status
    controller)."""
    m = system.model
    wt, wv, wmode, wfun = profile
    n = m.n_joints
    t = run.duration
    try:
        tau, fb = _command(controller, t, x, n, wfun, m.fixed_base) if on_schedule else \
            (run.command[:n].copy(), run.command[n:].copy())
    except _args.WrongSize:
        if not inside:
            raise
        run.status = _int.CONTROLLER
        return
    f0 = profile_value(wt, wv, wmode, t) + fb
    k1, a_o, f_e, s = _int.derivative(m.bodies, m.arms, m.system, x, tau, f0, opts["kp"],
                                      opts["kd"])
    r = run.slot(run.rows)
    run.writing = True
    run.X[r], run.XD[r], run.AO[r], run.FE[r], run.FB[r], run.TAU[r] = x, k1, a_o, f_e, f0, tau
    run.WK[r] = run.work[:2]
    run.rows += 1
    run.writing = False
    run.status = stage_status(s, opts["allow_redundant"])


_MESSAGES = {
    _int.NAN: "a non-finite value appeared in the step from t = {t:.6g} s",
    _int.CLOSURE: "the closure could not be restored after the step from t = {t:.6g} s",
    _int.SINGULAR: "the constraint became singular at t = {t:.6g} s (an arm lost rank at its "
                   "grasp, or the joint-space inertia is singular)",
    _int.CONTROLLER: "the compiled controller returned arrays of the wrong size at t = {t:.6g} s "
                     "(the trajectory ends at the step before)",
}


def _fault_message(run, controller, wfun, failure_tol) -> str:
    """The one-line diagnostic of the fault in the step from the last row (a non-finite step
    names the command; a wrong-size command names the time of the call, the next step;
    ``failure_tol`` is given when projection is off)."""
    k = run.rows - 1
    r = run.slot(k)
    t = run.time(k + (run.status == _int.CONTROLLER))
    if run.status == _int.NAN and not np.all(np.isfinite(run.TAU[r])):
        return f"the controller returned a non-finite tau at t = {t:.6g} s"
    if run.status == _int.NAN and not np.all(np.isfinite(run.FB[r])):
        source = "the base_wrench callable" if controller is None else \
            "the controller" if wfun is None else "the controller or the base_wrench callable"
        return f"{source} returned a non-finite base_wrench at t = {t:.6g} s"
    if run.status == _int.TOO_FAST:
        n = (run.X.shape[1] - 13) // 2
        rate = float(np.abs(run.X[r, 13 + n:]).max(initial=0.0))
        return (f"the motion became too fast to follow in the step from t = {t:.6g} s: the "
                f"integrator took more than {_adaptive.MAX_STEPS} steps in it, with joint rates up to "
                f"{rate:.3g} rad/s or m/s (an unstable control loop, e.g. gains too high for the "
                "control period, or a singularity)")
    if run.status == _int.CLOSURE and failure_tol is not None:
        return (f"the closure error exceeded failure_tol ({failure_tol:g} rad, m) in the step "
                f"from t = {t:.6g} s, with projection off (the trajectory ends before it)")
    return _MESSAGES[run.status].format(t=t)


def _trajectory(system, run, controller, wfun, meta, tolerances) -> Trajectory:
    m = system.model
    n = m.n_joints
    rows = run.rows
    T = run.slot(rows - 1) + 1 if rows else 0
    final = rows == run.n_steps + 1
    if rows and run.writing and (rows - 1) % run.every:
        # Ctrl-C landed between a step's row writes and its count (in the adaptive loop or
        # the final row, which run in Python): the last counted step's row is shared with the
        # one being written, so keep the saved rows before it
        T = (rows - 1) // run.every + 1
        final = False
    steps = np.minimum(np.arange(T) * run.every, rows - 1)
    X, XD, FE = run.X[:T], run.XD[:T], run.FE[:T]
    run.diagnose(system, T)
    d = run.diagnostics
    pose, twist, P, KE, PE = d.pose[:T], d.twist[:T], d.P[:T], d.KE[:T], d.PE[:T]
    closure, internal = d.closure[:T], d.internal[:T]
    t = steps * run.dt
    if final:
        t[-1] = run.duration                      # not n_steps * dt, which may miss it by an ulp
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
        message = _fault_message(run, controller, wfun, tolerances["closure"])
    traj = Trajectory(
        t=t, q=X[:, 13:13 + n], qd=X[:, 13 + n:], qdd=XD[:, 13 + n:],
        base_position=X[:, 0:3], base_quaternion=X[:, 3:7], base_twist=X[:, 7:13],
        base_acc=XD[:, 7:13], payload_pose=pose, payload_twist=twist, momentum=P,
        kinetic_energy=KE, closure_error=closure, tau=run.TAU[:T],
        base_wrench=run.FB[:T] if not m.fixed_base else np.zeros((T, 6)),
        ee_wrenches=FE, internal_wrenches=internal, payload_reference=reference,
        potential_energy=PE, work=run.WK[:T, 0], status=status, message=message, meta=meta)
    return _cut(system, traj, run.WK[:T, 1], run.work[2] != 0.0, tolerances)


def _cut(system, traj: Trajectory, work_abs: np.ndarray, thrust: bool,
         tolerances: dict) -> Trajectory:
    """``traj`` up to its last accurate row (:mod:`coopdyn.simulation.divergence`): the first
    row where the momentum should be conserved and is not, where the energy balance
    ``T + V − W`` breaks (``work_abs`` (rows,) ``∫|power| dt``, J, its scale), or, with
    projection off, where the closure error exceeds ``failure_tol``. A later fault is kept in
    the message."""
    if not len(traj):
        return traj
    found = []                                  # (row, which)
    if _div.conserves_momentum(system, thrust):
        k = _div.first_drifting_row(system, traj.momentum, traj.kinetic_energy,
                                    tolerances["drift"])
        if k is not None:
            found.append((k, 0))
    k = _div.first_unbalanced_row(traj.kinetic_energy, traj.potential_energy, traj.work,
                                  work_abs, tolerances["energy"])
    if k is not None:
        found.append((k, 1))
    failure_tol = tolerances["closure"]
    if failure_tol is not None:
        bad = np.flatnonzero(~(traj.closure_error_norm() <= failure_tol))
        if bad.size:
            found.append((int(bad[0]), 2))
    if not found:
        return traj
    k, which = min(found)
    t = float(traj.t[k])
    if which == 2:
        status = "closure"
        message = (f"the closure error reached {traj.closure_error_norm()[k]:.3g} at t = "
                   f"{t:.6g} s, above failure_tol ({failure_tol:g} rad, m), with projection off "
                   "(the trajectory ends at the last state within it)")
    else:
        status = "diverged"
        last = State(base_position=traj.base_position[k - 1],
                     base_quaternion=traj.base_quaternion[k - 1],
                     base_twist=traj.base_twist[k - 1], q=traj.q[k - 1], qd=traj.qd[k - 1])
        period = traj.meta["control_period"] if traj.meta["controller"] is not None else None
        if which == 0:
            drift = float(np.linalg.norm(traj.momentum[k, 3:] - traj.momentum[0, 3:]))
            message = _div.drift_message(system, t, drift, last, period)
        else:
            error, scale = _div.energy_balance(traj.kinetic_energy[:k + 1],
                                               traj.potential_energy[:k + 1], traj.work[:k + 1],
                                               work_abs[:k + 1])
            message = _div.energy_message(system, t, float(error[k]), float(scale[k]), last,
                                          period)
    if traj.status != "ok":
        message += f"; the run went on to t = {traj.t[-1]:.6g} s: {traj.message}"
    return dataclasses.replace(traj.slice(slice(0, k)), status=status, message=message)
