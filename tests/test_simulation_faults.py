"""Simulation faults and accuracy checks: a run that meets a singularity, a NaN or a closure
it cannot hold stops with a diagnostic and keeps the trajectory so far, and every row it keeps
is accurate (free-floating momentum, the energy balance of every base mode, the closure)."""

import contextlib
import signal
import warnings

import numpy as np
import pytest

import coopdyn as cd
from coopdyn import scenarios
from coopdyn.algorithms.constrained import STATUS_OK, STATUS_REDUNDANT, STATUS_SINGULAR_MASS
from coopdyn.cli.scenario import load_scenario
from coopdyn.simulation import adaptive, divergence, engine, integrators
from tests.systems import planar_pair_case

F = np.array([0.0, 0.0, 0.0, 200.0, 0.0, 0.0])            # N, along the base x axis


def _moving(name="dual_arm_servicer", seed=5, speed=0.3,
            momentum=(0.5, -0.2, 0.3, 1.0, 0.5, -0.3)):
    """An example system, closed, with random consistent rates (and a total momentum when
    its base floats)."""
    system = cd.examples.load(name)
    state = cd.close_chain(system, cd.State.at_rest(system))
    rng = np.random.default_rng(seed)
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * speed))
    if not system.fixed_base and momentum is not None:
        state = state.replace(base_twist=cd.base_twist_from_momentum(
            system, state, np.asarray(momentum, float)))
    return system, state


@contextlib.contextmanager
def _deadline(seconds):
    """Fail instead of hanging: a TimeoutError after ``seconds`` (POSIX; else no limit)."""
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def expire(signum, frame):
        raise TimeoutError(f"still running after {seconds} s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture
def balance(monkeypatch):
    """What the energy check saw in the last run: ``(T, V, W, W_abs)`` per saved row, J."""
    seen = {}
    cut = engine._cut

    def spy(system, traj, work_abs, thrust, tolerances):
        seen.update(T=traj.kinetic_energy, V=traj.potential_energy, W=traj.work,
                    W_abs=work_abs.copy(), thrust=thrust)
        return cut(system, traj, work_abs, thrust, tolerances)
    monkeypatch.setattr(engine, "_cut", spy)
    return seen


def _balance_error(seen):
    """Largest ``|E − E₀|`` of ``E = T + V − W`` over the rows, relative to the energy in play
    (at least 1 µJ: a system starting at rest has next to none in its first rows)."""
    error, scale = divergence.energy_balance(seen["T"], seen["V"], seen["W"], seen["W_abs"])
    return float(np.max(error / np.maximum(scale, 1e-6)))


# -- 1. the momentum check decides from every step's wrench ---------------------------------
@pytest.mark.parametrize("save_every", [1, 10])
def test_a_thrust_pulse_between_saved_rows_or_inside_a_step_is_no_divergence(save_every):
    """Before: a 200 N pulse between saved rows (or inside one 1 ms step) cut an accurate run
    as "diverged" (2 of 6 rows kept), since only the saved rows' wrench was looked at."""
    system, state = _moving()
    n = system.n_joints
    zero = np.zeros(6)
    inside = cd.WrenchProfile(times=[0.0, 0.0102, 0.0108], values=[zero, F, zero])
    between = cd.WrenchProfile(times=[0.0, 0.012, 0.015], values=[zero, F, zero])
    held = lambda t, s: (np.zeros(n), F if 0.012 <= t < 0.015 else None)  # noqa: E731
    for kwargs, impulse in ((dict(base_wrench=inside), 200.0 * 6e-4),
                            (dict(base_wrench=between), 200.0 * 3e-3),
                            (dict(controller=held), 200.0 * 3e-3)):
        tr = cd.simulate(system, state, duration=0.05, dt=1e-3, save_every=save_every, **kwargs)
        assert tr.ok, tr.message
        assert len(tr) == (51 if save_every == 1 else 6) and tr.t[-1] == 0.05
        # the base is barely turned over 50 ms: the world impulse is about F's
        dp = np.linalg.norm(tr.momentum[-1, 3:] - tr.momentum[0, 3:])
        assert dp == pytest.approx(impulse, rel=1e-2)


def test_a_zero_wrench_keeps_the_momentum_check():
    """A base wrench that is zero at every stage is no thrust: the free-floating momentum
    check still runs, and the run is the same as without the argument."""
    system, state = _moving(seed=0)
    kick = lambda t, s: (np.full(system.n_joints, 5e4 if t >= 0.1 else 0.0), None)  # noqa: E731
    a = cd.simulate(system, state, duration=0.3, dt=1e-2, controller=kick)
    b = cd.simulate(system, state, duration=0.3, dt=1e-2, controller=kick, base_wrench=np.zeros(6))
    assert a.status == b.status == "diverged" and a.message == b.message
    assert np.array_equal(a.q, b.q)


# -- 2. the adaptive integrators meet NaN and singularity as RK4 does ------------------------
@pytest.mark.parametrize("method", ["rk45", "dop853"])
def test_a_nan_in_an_adaptive_run_stops_it_as_rk4_does(method):
    """Before: rk45 labelled a NaN torque "singular"."""
    system, state = _moving()
    n = system.n_joints
    bad_tau = lambda t, s: (np.full(n, np.nan if t >= 0.05 else 0.0), None)  # noqa: E731
    bad_wrench = lambda t: np.full(6, np.nan) if t >= 0.05 else np.zeros(6)  # noqa: E731
    for kwargs, source in ((dict(controller=bad_tau), "the controller returned a non-finite tau"),
                           (dict(base_wrench=bad_wrench), "the base_wrench callable returned")):
        ref = cd.simulate(system, state, duration=0.2, dt=1e-2, **kwargs)
        tr = cd.simulate(system, state, duration=0.2, dt=1e-2, method=method, **kwargs)
        assert ref.status == tr.status == "nan"
        assert tr.message == ref.message and tr.message.startswith(source)
        assert "t = 0.05 s" in tr.message and len(tr) == len(ref) == 6
        assert np.all(np.isfinite(tr.q))


def test_a_nan_on_a_redundant_start_stops_the_adaptive_integrators():
    """Before: over-constrained grasps at the start (rates allowed to be least-norm) let a NaN
    torque into scipy, whose step size turned NaN and shrank forever."""
    case = planar_pair_case()
    n = case.system.n_joints
    assert not cd.forward_dynamics(case.system, case.state, np.zeros(n)).regular
    bad = lambda t, s: (np.full(n, np.nan if t >= 0.05 else 0.0), None)  # noqa: E731
    with _deadline(300):
        for method in ("rk4", "rk45", "dop853"):
            tr = cd.simulate(case.system, case.state, duration=0.2, dt=1e-2, controller=bad,
                             method=method)
            assert tr.status == "nan", method
            assert tr.message == "the controller returned a non-finite tau at t = 0.05 s"
            assert len(tr) == 6
        ok = cd.simulate(case.system, case.state, duration=0.2, dt=1e-2, method="rk45",
                         controller=lambda t, s: (np.full(n, 0.3), None))
        assert ok.ok and ok.closure_error_norm().max() <= 1e-9


def _poisoned_trials(monkeypatch, poisoned):
    """Make ``derivative_power`` (scipy's evaluations) return a NaN ẋ on the calls of each
    output interval for which ``poisoned(k)`` holds, ``k`` counted from 1 after the interval's
    first derivative (``derivative``); calls 1 and 2 are the solver's start and its probe."""
    count = [0]
    first, power = integrators.derivative, integrators.derivative_power

    def derivative(*args):
        count[0] = 0
        return first(*args)

    def derivative_power(*args):
        count[0] += 1
        zd, st, p, finite, pushed = power(*args)
        if poisoned(count[0]):
            zd = np.full_like(zd, np.nan)
            finite = False
        return zd, st, p, finite, pushed
    monkeypatch.setattr(integrators, "derivative", derivative)
    monkeypatch.setattr(integrators, "derivative_power", derivative_power)


@pytest.mark.parametrize("method", ["rk45", "dop853"])
def test_a_nan_in_a_rejected_trial_step_does_not_stop_an_adaptive_run(method, monkeypatch):
    """Before: a non-finite evaluation inside a trial step stopped the run with status nan,
    although scipy would have rejected that trial and retried it shorter."""
    system, state = _moving(seed=3)
    ref = cd.simulate(system, state, duration=0.2, dt=0.02, method=method, rtol=1e-9)
    _poisoned_trials(monkeypatch, lambda k: k == 4)      # inside each interval's first step
    tr = cd.simulate(system, state, duration=0.2, dt=0.02, method=method, rtol=1e-9)
    assert ref.ok and tr.ok and len(tr) == len(ref) == 11
    assert np.abs(tr.q - ref.q).max() < 1e-7 and np.abs(tr.q - ref.q).max() > 0.0


@pytest.mark.parametrize("method", ["rk45", "dop853"])
def test_an_adaptive_step_that_only_meets_nans_stops_with_status_nan(method, monkeypatch):
    system, state = _moving(seed=3)
    _poisoned_trials(monkeypatch, lambda k: k >= 3)      # every trial, however short
    with _deadline(60):
        tr = cd.simulate(system, state, duration=0.2, dt=0.02, method=method)
    assert tr.status == "nan" and len(tr) == 1
    assert tr.message == "a non-finite value appeared in the step from t = 0 s"


def test_the_adaptive_stage_rule_is_rk4s():
    rule = adaptive.stage_status
    assert rule(integrators.NONFINITE_INPUT, True) == integrators.NAN
    assert rule(STATUS_SINGULAR_MASS, True) == integrators.SINGULAR
    assert rule(STATUS_REDUNDANT, False) == integrators.SINGULAR
    assert rule(STATUS_REDUNDANT, True) == rule(STATUS_OK, False) == integrators.OK


# -- 3. the last row is under the same fault handling ---------------------------------------
def test_a_fault_in_the_last_controller_call_is_handled_like_any_other():
    system, state = _moving()
    n = system.n_joints
    end = 0.01

    def raiser(t, s):
        if t >= end:
            raise RuntimeError("boom at the end")
        return np.zeros(n), None

    with pytest.raises(RuntimeError) as info:
        cd.simulate(system, state, duration=end, dt=1e-3, controller=raiser)
    tr = info.value.trajectory
    assert tr.status == "error" and "RuntimeError raised at t = 0.01 s" in tr.message
    assert len(tr) == 10 and np.all(np.isfinite(tr.q))

    def interrupt(t, s):
        if t >= end:
            raise KeyboardInterrupt
        return np.zeros(n), None

    tr = cd.simulate(system, state, duration=end, dt=1e-3, controller=interrupt)
    assert tr.status == "interrupted" and len(tr) == 10

    nan_at_end = lambda t, s: (np.full(n, np.nan if t >= end else 0.0), None)  # noqa: E731
    tr = cd.simulate(system, state, duration=end, dt=1e-3, controller=nan_at_end)
    assert tr.status == "nan"
    assert tr.message == "the controller returned a non-finite tau at t = 0.01 s"
    assert len(tr) == 11 and tr.t[-1] == end and np.all(np.isnan(tr.qdd[-1]))

    def valve(t):
        if t >= end:
            raise KeyError("valve")
        return np.zeros(6)

    with pytest.raises(KeyError) as info:
        cd.simulate(system, state, duration=end, dt=1e-3, base_wrench=valve)
    assert info.value.trajectory.status == "error" and len(info.value.trajectory) == 10


def test_a_system_error_from_a_controller_keeps_the_trajectory_as_any_exception_does():
    """Before: SystemError (which C extensions raise) was taken for a Ctrl-C surfacing from a
    kernel and re-raised bare, without the trajectory so far."""
    system, state = _moving()
    n = system.n_joints
    kept = []
    for error in (RuntimeError("from Python"), SystemError("from C")):
        def raiser(t, s, error=error):
            if t >= 0.005:
                raise error
            return np.zeros(n), None
        with pytest.raises(type(error)) as info:
            cd.simulate(system, state, duration=0.02, dt=1e-3, controller=raiser)
        kept.append(info.value.trajectory)
    assert all(tr.status == "error" for tr in kept) and "SystemError raised at t = 0.005 s" in kept[1].message
    assert np.array_equal(kept[0].t, kept[1].t) and np.array_equal(kept[0].q, kept[1].q)


def test_a_compiled_controller_of_the_wrong_size_at_the_last_instant_stops_the_run():
    """Before: the final row's call went through the Python check and raised ValueError, where
    any earlier instant gave status controller."""
    import numba
    system, state = _moving()
    n = system.n_joints
    late = numba.njit(lambda t, x: (np.zeros(n if t < 0.0195 else n + 1), np.zeros(6)))
    tr = cd.simulate(system, state, duration=0.02, dt=1e-3, controller=late)
    assert tr.status == "controller" and "wrong size at t = 0.02 s" in tr.message
    assert len(tr) == 20 and tr.t[-1] == pytest.approx(0.019)


@pytest.mark.parametrize("method", ["rk4", "rk45"])
def test_ctrl_c_from_a_controller_keeps_the_completed_steps_between_saved_rows(method):
    """Before: with save_every > 1 an interrupt dropped the completed steps after the last row
    on the saving grid, which an exception at the same instant keeps."""
    system, state = _moving()
    n = system.n_joints
    kept = []
    for error in (RuntimeError("x"), KeyboardInterrupt()):
        def ctrl(t, s, error=error):
            if t >= 0.0105:
                raise error
            return np.full(n, 0.3), None
        try:
            kept.append(cd.simulate(system, state, duration=0.03, dt=1e-3, controller=ctrl,
                                    save_every=7, method=method))
        except RuntimeError as err:
            kept.append(err.trajectory)
    assert kept[1].status == "interrupted" and kept[1].message == "interrupted at t = 0.01 s"
    assert np.allclose(kept[1].t, [0.0, 0.007, 0.010]) and np.array_equal(kept[0].q, kept[1].q)


def test_ctrl_c_after_the_final_row_is_counted_keeps_it_at_the_end_time(monkeypatch):
    """Before: the off-grid final row was dropped and the row before it took the label t = T."""
    system, state = _moving()
    ref = cd.simulate(system, state, duration=0.01, dt=1e-3, save_every=3)

    def interrupt(*args):
        raise KeyboardInterrupt
    monkeypatch.setattr(engine, "stage_status", interrupt)      # right after the final row
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3, save_every=3)
    assert tr.status == "interrupted" and np.array_equal(tr.t, ref.t) and tr.t[-1] == 0.01
    assert np.array_equal(tr.q, ref.q)


def test_ctrl_c_amid_an_adaptive_row_write_drops_the_mixed_row(monkeypatch):
    """The adaptive loop writes rows from Python: a Ctrl-C amid the writes of step 8 leaves its
    row, shared with step 7's (save_every = 3), half overwritten; the rows before are kept."""
    system, state = _moving()
    ref = cd.simulate(system, state, duration=0.02, dt=1e-3, method="rk45", save_every=3)
    step = adaptive._adaptive_step

    class Interrupting:                    # Ctrl-C as NumPy reads it into the row
        def __array__(self, dtype=None, copy=None):
            raise KeyboardInterrupt

    def interrupted(system, x, t, *args):
        out = step(system, x, t, *args)
        return out[:4] + (Interrupting(),) + out[5:] if t >= 0.0075 else out
    monkeypatch.setattr(adaptive, "_adaptive_step", interrupted)
    tr = cd.simulate(system, state, duration=0.02, dt=1e-3, method="rk45", save_every=3)
    assert tr.status == "interrupted" and np.allclose(tr.t, [0.0, 0.003, 0.006])
    assert np.array_equal(tr.q, ref.q[:3])


def test_meta_names_the_controller_and_the_hold_of_a_wrench_callable():
    import functools
    system, state = _moving()
    n = system.n_joints

    def my_controller(t, s, gain=0.0):
        return np.full(n, gain), None
    for controller, name in ((my_controller, "my_controller"),
                             (functools.partial(my_controller, gain=0.1), "my_controller"),
                             (lambda t, s: (np.zeros(n), None), "<lambda>"),
                             (cd.control.JointPD(system, state.q, 1.0, 0.1), "JointPD")):
        tr = cd.simulate(system, state, duration=0.004, dt=1e-3, controller=controller)
        assert tr.meta["controller"] == name
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3, control_period=5e-3,
                     base_wrench=lambda t: np.zeros(6))
    assert tr.meta["controller"] is None and tr.meta["control_period"] == pytest.approx(5e-3)


# -- 4. the energy balance checks every base mode ------------------------------------------
def test_a_fixed_base_run_that_breaks_down_is_cut_before_its_garbage_rows():
    """fixed_dual_arm, a 50 N·m step at 0.1 s, dt = 10 ms: before, rows with a kinetic energy
    of 1.7e6 J and then 2.5e28 J were kept until the closure failed (the momentum check
    cannot see a fixed base)."""
    system, state = _moving("fixed_dual_arm", seed=2, momentum=None)
    n = system.n_joints
    step = lambda t, s: (np.full(n, 50.0 if t >= 0.1 else 0.0), None)  # noqa: E731
    tr = cd.simulate(system, state, duration=3.0, dt=1e-2, controller=step)
    assert tr.status == "diverged" and "energy balance error" in tr.message
    assert "the run went on to" in tr.message and "closure" in tr.message
    assert 0.2 < tr.t[-1] < 1.0 and tr.kinetic_energy.max() < 2e3
    fine = cd.simulate(system, state, duration=float(np.round(tr.t[-1], 6)), dt=2.5e-4,
                       controller=step)
    assert fine.ok
    assert np.abs(tr.q - fine.q[::40]).max() < 1e-2            # what is kept is accurate


def test_the_work_is_integrated_with_the_state(balance):
    """W = ∫(τ·q̇ + V_bᵀ f_b) dt, accumulated with the RK4 stages, balances the energy to the
    integrator's order (the error falls 16× when dt halves) and agrees with an independent
    Simpson quadrature of the recorded power."""
    system, state = _moving(seed=2)
    rng = np.random.default_rng(4)
    tau = rng.normal(size=system.n_joints) * 3
    wrench = np.array([3.0, -2.0, 1.0, 40.0, -20.0, 30.0])
    errors = []
    for dt in (2e-3, 1e-3):
        tr = cd.simulate(system, state, duration=2.0, dt=dt, controller=lambda t, s: (tau, None),
                         base_wrench=wrench)
        assert tr.ok and balance["thrust"]
        errors.append(_balance_error(balance))
        power = tr.qd @ tau + tr.base_twist @ wrench
        simpson = dt / 3 * (power[0] + power[-1] + 4 * power[1:-1:2].sum() + 2 * power[2:-1:2].sum())
        assert balance["W"][-1] == pytest.approx(simpson, rel=1e-7)
        assert not balance["V"].any()                            # no gravity
    assert errors[1] < 1e-7 and errors[0] / errors[1] > 10


@pytest.mark.parametrize("method", ["rk45", "dop853"])
def test_the_adaptive_integrators_balance_the_energy_too(method, balance):
    system, state = _moving("fixed_dual_arm", seed=2, momentum=None)
    tau = np.random.default_rng(4).normal(size=system.n_joints) * 3
    tr = cd.simulate(system, state, duration=1.0, dt=0.05, method=method, rtol=1e-9,
                     controller=lambda t, s: (tau, None))
    assert tr.ok and np.ptp(balance["V"]) > 1.0                # gravity does work here
    assert _balance_error(balance) < 1e-7


def test_gravity_enters_the_balance_as_potential_energy(balance):
    """Zero torque, fixed base under gravity: T + V is constant (V = −g·Σ m c; a wrong sign
    would leave an error of the order of the energy itself)."""
    system, state = _moving("fixed_dual_arm", seed=2, momentum=None)
    for dt in (1e-3, 5e-4):
        tr = cd.simulate(system, state, duration=1.0, dt=dt)
        assert tr.ok and not balance["W"].any()
        span = np.ptp(balance["V"])
        assert span > 10.0
        assert np.abs(tr.kinetic_energy + balance["V"] - tr.kinetic_energy[0]
                      - balance["V"][0]).max() < 1e-5 * span


@pytest.mark.parametrize("name", scenarios.names())
def test_the_shipped_scenarios_are_not_cut(name, balance):
    s = load_scenario(name)
    tr = cd.simulate(s.system, s.state, controller=s.controller, base_wrench=s.base_wrench,
                     **s.settings)
    assert tr.ok, tr.message
    assert tr.t[-1] == s.settings["duration"]
    assert _balance_error(balance) < 1e-6 * divergence.ENERGY_TOLERANCE


@pytest.mark.parametrize("name", cd.examples.names())
def test_accurate_runs_of_every_example_are_not_cut(name, balance):
    system, state = _moving(name, seed=2)
    tau = np.random.default_rng(4).normal(size=system.n_joints) * 3
    pd = lambda t, s: (-20.0 * (s.q - state.q) - 2.0 * s.qd, None)  # noqa: E731
    for kwargs in (dict(), dict(controller=lambda t, s: (tau, None), base_wrench=F),
                   dict(controller=pd, control_period=5e-3)):
        tr = cd.simulate(system, state, duration=1.0, dt=1e-3, **kwargs)
        assert tr.ok, tr.message
        assert _balance_error(balance) < 1e-3 * divergence.ENERGY_TOLERANCE


# -- 5. without projection the closure is checked ------------------------------------------
def test_without_projection_a_closure_beyond_failure_tol_stops_the_run():
    """Before: 4 s at dt = 20 ms without projection ended "ok" (or "diverged") with a closure
    error of 6e-3 m."""
    system, state = _moving(seed=1, speed=1.5)
    for kwargs in (dict(), dict(baumgarte=True)):
        tr = cd.simulate(system, state, duration=4.0, dt=0.02, projection=False, **kwargs)
        assert tr.status == "closure" and tr.t[-1] < 4.0
        assert "exceeded failure_tol (1e-06 rad, m)" in tr.message and "projection off" in tr.message
        assert tr.closure_error_norm().max() <= 1e-6
    loose = cd.simulate(system, state, duration=1.0, dt=0.02, projection=False, failure_tol=1e-2)
    assert loose.ok and 1e-6 < loose.closure_error_norm().max() <= 1e-2


def test_without_projection_inconsistent_initial_rates_are_refused():
    system, state = _moving(seed=1, speed=1.5)
    rng = np.random.default_rng(0)
    bad = state.replace(qd=state.qd + 0.1 * rng.normal(size=system.n_joints))
    with pytest.raises(ValueError, match="initial rates are not consistent.*project_velocity"):
        cd.simulate(system, bad, duration=0.1, dt=1e-3, projection=False)
    tr = cd.simulate(system, bad, duration=0.1, dt=1e-3)          # projection makes them so
    assert tr.ok and tr.closure_error_norm().max() < 1e-12


# -- 6. memory follows save_every -----------------------------------------------------------
def test_only_the_saved_rows_are_stored():
    system = cd.examples.load()
    run = engine._Run(system, 10 ** 7, 1000, 1e-3, 1e4)
    assert run.X.shape[0] == run.TAU.shape[0] == run.WK.shape[0] == 10001
    assert run.slot(0) == 0 and run.slot(1000) == 1 and run.slot(1001) == 2
    state = cd.close_chain(system, cd.State.at_rest(system))
    with pytest.raises(ValueError, match=r"duration 1000 s at dt 1e-09 s .* save_every = 1 .*GB"):
        cd.simulate(system, state, duration=1e3, dt=1e-9)


def test_thinned_rows_are_the_full_run_s_rows():
    system, state = _moving()
    n = system.n_joints
    ctrl = lambda t, s: (np.full(n, np.nan if t >= 0.0235 else 0.1), None)  # noqa: E731
    for kwargs in (dict(), dict(controller=lambda t, s: (-s.qd, F), control_period=3e-3),
                   dict(controller=ctrl)):
        full = cd.simulate(system, state, duration=0.05, dt=1e-3, **kwargs)
        thin = cd.simulate(system, state, duration=0.05, dt=1e-3, save_every=7, **kwargs)
        keep = np.unique(np.r_[np.arange(0, len(full), 7), len(full) - 1])
        assert thin.status == full.status and thin.message == full.message
        for name in ("t", "q", "qd", "qdd", "tau", "base_wrench", "ee_wrenches", "momentum"):
            assert np.array_equal(getattr(thin, name), getattr(full, name)[keep], equal_nan=True), name


# -- 7. nothing in a NaN fault's last row is a result ------------------------------------
def test_the_last_row_of_a_nan_fault_holds_no_results():
    system, state = _moving()
    n = system.n_joints
    bad = lambda t, s: (np.full(n, np.nan if t >= 0.005 else 0.0), None)  # noqa: E731
    tr = cd.simulate(system, state, duration=0.02, dt=1e-3, controller=bad)
    assert tr.status == "nan" and len(tr) == 6
    for name in ("qdd", "base_acc", "ee_wrenches", "internal_wrenches", "tau"):
        assert np.all(np.isnan(getattr(tr, name)[-1])), name
        assert np.all(np.isfinite(getattr(tr, name)[:-1])), name
    assert np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.momentum))


# -- minor ----------------------------------------------------------------------------------
def test_the_last_time_is_the_duration():
    system, state = _moving()
    for duration, dt in ((0.3, 0.1), (0.7, 0.1), (0.0105, 0.0005)):
        tr = cd.simulate(system, state, duration=duration, dt=dt, save_every=3)
        assert tr.t[-1] == duration


def test_complex_or_boolean_commands_are_refused():
    system, state = _moving()
    n = system.n_joints
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for tau, kind in ((np.zeros(n) + 0j, "complex"), (np.zeros(n, bool), "boolean")):
            with pytest.raises(TypeError, match=f"the controller's tau must hold real numbers.*"
                                                f"{kind}"):
                cd.simulate(system, state, duration=0.003, dt=1e-3,
                            controller=lambda t, s, tau=tau: (tau, None))
        with pytest.raises(TypeError, match="base_wrench must hold real numbers"):
            cd.simulate(system, state, duration=0.003, dt=1e-3,
                        controller=lambda t, s: (np.zeros(n), [0j] * 6))
        with pytest.raises(TypeError, match=r"base_wrench\(t\) must hold real numbers"):
            cd.simulate(system, state, duration=0.003, dt=1e-3,
                        base_wrench=lambda t: np.zeros(6, complex))
        assert cd.simulate(system, state, duration=0.003, dt=1e-3,
                           controller=lambda t, s: ([0] * n, None)).ok    # ints are numbers


def test_a_fixed_base_ignores_even_a_nan_base_wrench():
    system, state = _moving("fixed_dual_arm", seed=2, momentum=None)
    n = system.n_joints
    plain = cd.simulate(system, state, duration=0.02, dt=1e-3)
    for kwargs in (dict(controller=lambda t, s: (np.zeros(n), np.full(6, np.nan))),
                   dict(base_wrench=lambda t: np.full(6, np.inf)),
                   dict(base_wrench=np.ones(6))):
        tr = cd.simulate(system, state, duration=0.02, dt=1e-3, **kwargs)
        assert tr.ok and not tr.base_wrench.any()
        assert np.array_equal(tr.q, plain.q) and np.array_equal(tr.qdd, plain.qdd)


def test_meta_round_trips_through_a_file(tmp_path):
    system, state = _moving()
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3)
    odd = engine.dataclasses.replace(tr, meta={**tr.meta, "x": np.float32(0.5),
                                               "pair": (1, 2), "arr": np.arange(3)})
    assert odd.meta["pair"] == [1, 2] and type(odd.meta["x"]) is float
    odd.save(tmp_path / "run.npz")
    back = cd.Trajectory.load(tmp_path / "run.npz")
    assert back.equals(odd) and back.meta == odd.meta
    with pytest.raises(TypeError, match="JSON"):
        engine.dataclasses.replace(tr, meta={"f": object()})


@pytest.mark.parametrize("save_every", [1, 3, 7])
def test_an_exception_inside_a_compiled_chunk_keeps_every_step_it_recorded(save_every):
    # A compiled controller raises mid-chunk: the trajectory attached to the error ends at the
    # last step recorded before the call that raised (not at the chunk's start), and each kept
    # row is that step's state (rows are shared between saved steps when save_every > 1).
    import numba

    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    n = system.n_joints

    @numba.njit
    def flaky(t, x):
        if t > 0.1234:
            raise ValueError("sensor lost")
        return np.full(n, 0.5), np.zeros(6)

    reference = cd.simulate(system, state, duration=0.2, dt=1e-3,
                            controller=lambda t, s: (np.full(n, 0.5), np.zeros(6)))
    with pytest.raises(ValueError, match="sensor lost") as info:
        cd.simulate(system, state, duration=0.2, dt=1e-3, controller=flaky, save_every=save_every)
    tr = info.value.trajectory
    assert tr.status == "error" and "raised at t = 0.124 s" in tr.message
    steps = np.rint(tr.t / 1e-3).astype(int)
    assert steps[-1] == 123 and np.all(np.diff(steps[:-1]) == save_every)
    np.testing.assert_array_equal(tr.q, reference.q[steps])


# -- 5. a run that has broken down stops at the next check, not at its end or its fault ------
@pytest.mark.parametrize("save_every", [1, 4])
def test_a_broken_down_run_stops_at_the_next_check(monkeypatch, save_every):
    """The servicer kicked by 300 N·m at t = 0.1 s, dt = 10 ms: its momentum drifts from
    t ≈ 0.4 s, and the closure fails at 0.61 s. Checked every 5 steps, the run stops a few
    steps after the breakdown; never checked (CHUNK beyond the run), it goes on to the fault.
    Both keep the same rows."""
    system, state = _moving(seed=2)
    n = system.n_joints

    def run(chunk):
        calls = []

        def kick(t, s):
            calls.append(t)
            return np.full(n, 300.0 if t >= 0.1 else 0.0), None

        monkeypatch.setattr(engine, "CHUNK", chunk)
        return cd.simulate(system, state, duration=2.0, dt=1e-2, controller=kick,
                           save_every=save_every), len(calls)

    late, late_calls = run(10 ** 9)
    early, early_calls = run(5)
    assert late.status == early.status == "diverged"
    assert "the run went on to" in late.message and "went on" not in early.message
    assert early.message == late.message.split("; the run went on to")[0]
    np.testing.assert_array_equal(early.t, late.t)
    np.testing.assert_array_equal(early.q, late.q)
    # the diagnostics, computed chunk by chunk, agree to rounding (fastmath: the rows' alignment)
    np.testing.assert_allclose(early.kinetic_energy, late.kinetic_energy, rtol=1e-12)
    kept = round(late.t[-1] / 1e-2)
    assert early_calls <= kept + 1 + 5 + save_every + 1 < late_calls


def test_an_accurate_long_run_is_checked_without_effect(monkeypatch):
    """Checks every 7 steps leave an accurate run whole: the states equal an unchecked run's,
    the diagnostics (computed chunk by chunk) to rounding."""
    system, state = _moving()
    monkeypatch.setattr(engine, "CHUNK", 7)
    checked = cd.simulate(system, state, duration=0.2, dt=1e-3)
    monkeypatch.setattr(engine, "CHUNK", 10 ** 9)
    unchecked = cd.simulate(system, state, duration=0.2, dt=1e-3)
    assert checked.ok and len(checked) == len(unchecked) == 201
    np.testing.assert_array_equal(checked.q, unchecked.q)
    for a, b in ((checked.momentum, unchecked.momentum), (checked.kinetic_energy,
                 unchecked.kinetic_energy), (checked.payload_pose, unchecked.payload_pose)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("cuts", [[1], [7, 8, 250], list(range(1, 400, 37))])
def test_the_watch_fed_in_pieces_finds_the_rows_of_the_whole_history(cuts):
    """divergence.Watch carries row 0 and the running scales, so the engine can feed each
    chunk's new rows (linear in the run) and find the row the whole history gives."""
    rng = np.random.default_rng(3)
    rows = 400
    T = np.abs(np.cumsum(rng.normal(size=rows))) + 1.0
    V = np.cumsum(rng.normal(size=rows))
    W = np.cumsum(rng.normal(size=rows)) * 1e-3
    P = np.tile([0.5, -0.2, 0.3, 1.0, 0.5, -0.3], (rows, 1))
    for k in (150, 330):                         # a breakdown, and a NaN later
        T[k:] *= 1.2 if k == 150 else np.nan
        P[k:, 3] += 1e-2
    E = T + V - W                                # balance held but for the breakdown above
    V = V - (E - E[0]) * (np.arange(rows) < 150)
    W_abs = np.cumsum(np.abs(rng.normal(size=rows)))
    whole = (divergence.first_drifting_row(type("S", (), {"total_mass": 20.0})(), P, T),
             divergence.first_unbalanced_row(T, V, W, W_abs))
    watch = divergence.Watch(20.0)
    found = [None, None]
    for a, b in zip([0] + cuts, cuts + [rows]):
        d = watch.drift(P[a:b], T[a:b])
        e = watch.balance(T[a:b], V[a:b], W[a:b], W_abs[a:b])
        found[0] = d if found[0] is None else found[0]
        found[1] = e if found[1] is None else found[1]
    assert tuple(found) == whole and whole[0] is not None and whole[1] == 150


def test_an_adaptive_run_that_cannot_keep_up_stops_instead_of_crawling(monkeypatch):
    """Before: JointPD 400/40 held over 1 ms on the fixed arm's light wrist is an unstable
    sampled loop; rk45 followed the blow-up at steps of nanoseconds for minutes (the energy
    balance holds: the controller pumps the energy in). Now a step budget per output interval
    (here lowered from 10000 to 300, to keep the test short) stops it, naming the rates."""
    monkeypatch.setattr(adaptive, "MAX_STEPS", 300)
    system, state = _moving("fixed_dual_arm", seed=2, momentum=None)
    pd = cd.control.JointPD(system, state.q + 0.2, 400.0, 40.0)
    with _deadline(120):
        tr = cd.simulate(system, state, duration=5.0, dt=1e-3, controller=pd, method="rk45",
                         control_period=1e-3)
    assert tr.status == "diverged" and "too fast to follow" in tr.message
    assert "more than 300 steps" in tr.message and "joint rates up to" in tr.message
    assert tr.t[-1] < 0.1 and np.all(np.isfinite(tr.q))


@pytest.mark.parametrize("method", ["rk4", "rk45", "dop853"])
def test_an_overflowing_command_is_a_status_without_numpy_warnings(method):
    """Before: rk45 and dop853 also printed NumPy's overflow warnings from scipy's solver."""
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    n = system.n_joints

    def huge(t, x):
        return np.full(n, 1e200 if t >= 0.005 else 0.0), None

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tr = cd.simulate(system, state, duration=0.01, dt=1e-3, controller=huge, method=method)
    assert tr.status == "nan" and 0.004 <= tr.t[-1] <= 0.006, (tr.status, tr.t[-1])
