"""Simulation: conservation laws, RK4 order, agreement with an independent Pinocchio
integration, free-flying impulse balance, controllers, faults, files."""

from dataclasses import replace

import numpy as np
import pytest

import coopdyn as cd
from coopdyn.control import BaseStationKeeping, JointPD, PayloadTracking, PosePath, ResolvedRate
from coopdyn.simulation import integrators
from coopdyn.spatial import quat_to_rotation, rotation_to_rpy, so3_log
from tests.reference.pinocchio_closed import PinocchioConstrained
from tests.systems import assert_rel, make_case, planar_pair_case, random_description


def _moving_example(seed=0, speed=0.3, momentum=(0.5, -0.2, 0.3, 1.0, 0.5, -0.3)):
    """The servicer, closed, with random consistent rates and a given total momentum."""
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    rng = np.random.default_rng(seed)
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * speed))
    Vb = cd.base_twist_from_momentum(system, state, np.asarray(momentum, float))
    return system, state.replace(base_twist=Vb)


def test_free_floating_conservation_over_ten_seconds():
    system, state = _moving_example()
    tr = cd.simulate(system, state, duration=10.0, dt=1e-3)
    assert tr.ok and len(tr) == 10001
    P = tr.momentum
    assert np.abs(P - P[0]).max() <= 1e-9 * np.abs(P[0]).max()
    E = tr.kinetic_energy
    assert np.abs(E - E[0]).max() <= 1e-9 * E[0]
    assert tr.closure_error_norm().max() <= 1e-9


def test_rk4_converges_at_fourth_order_and_energy_with_it():
    """Three step sizes: the state error against a fine run falls as dt⁴ (RK4), and the
    kinetic-energy error at least as fast (it is the integrator's error, nothing else)."""
    system, state = _moving_example(seed=1, speed=1.5)
    fine = cd.simulate(system, state, duration=2.0, dt=0.00125)
    q_err, e_err = [], []
    for dt in (0.02, 0.01, 0.005):
        tr = cd.simulate(system, state, duration=2.0, dt=dt)
        q_err.append(np.abs(tr.q[-1] - fine.q[-1]).max())
        e_err.append(np.abs(tr.kinetic_energy - tr.kinetic_energy[0]).max())
    order = lambda e: np.log2(np.array(e[:-1]) / np.array(e[1:]))  # noqa: E731
    assert np.all((order(q_err) > 3.5) & (order(q_err) < 4.5)), q_err
    assert np.all(order(e_err) > 3.5), e_err


def test_agrees_with_an_independent_pinocchio_integration():
    """The same RK4 on the same embedded coordinates (quaternion as a vector, renormalised
    per step) over Pinocchio's constraintDynamics, 1000 steps of 1 ms.

    The two differ only where the models do: coopdyn projects the state back onto the closure
    after every step and carries the payload on arm 0, while Pinocchio's payload is a free
    body whose grasps hold at the acceleration level only, so its per-step truncation error
    (~h⁵) drifts off the closure and meets slightly different dynamics there. That leaves
    about the size of the accumulated truncation error plus rounding: measured 5e-13 (q),
    5e-12 (q̇, |q̇| ≈ 12), 2e-14 m, 1e-13 rad, 7e-13 (base twist), hence 1e-10. The former
    Lie-group scheme (second order on SE(3)) missed by 1e-8.
    """
    rng = np.random.default_rng(3)
    case = make_case(rng, random_description(rng, [6, 7], gravity=True), speed=0.5)
    tau = rng.normal(size=case.system.n_joints)
    peer = PinocchioConstrained.build(case.system, case.state, tau)
    q, v = peer.rk4(duration=1.0, dt=1e-3, record=False)
    tr = cd.simulate(case.system, case.state, duration=1.0, dt=1e-3,
                     controller=lambda t, s: (tau, None))
    ref = peer.ref
    base_twist, qd, _ = ref.split_velocity(v)
    assert_rel(tr.q[-1], q[7:7 + ref.n_joints], rtol=1e-10, scale=1.0, what="q")
    assert_rel(tr.qd[-1], qd, rtol=1e-10, scale=1.0, what="qd")
    assert_rel(tr.base_position[-1], q[:3], rtol=1e-10, scale=1.0, what="base position")
    R = quat_to_rotation(q[3:7]) @ quat_to_rotation(tr.base_quaternion[-1]).T
    assert np.linalg.norm(so3_log(R)) < 1e-10
    assert_rel(tr.base_twist[-1], base_twist, rtol=1e-10, scale=1.0, what="base twist")


def _world_wrench(traj):
    """Base wrench of each row in world coordinates about the origin (T, 6)."""
    out = np.empty_like(traj.base_wrench)
    for k in range(len(traj)):
        R = quat_to_rotation(traj.base_quaternion[k])
        f = R @ traj.base_wrench[k, 3:]
        out[k, 3:] = f
        out[k, :3] = R @ traj.base_wrench[k, :3] + np.cross(traj.base_position[k], f)
    return out


def _simpson(y, dt):
    return dt / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum(axis=0) + 2.0 * y[2:-1:2].sum(axis=0))


def test_free_flying_momentum_change_equals_the_impulse():
    system, state = _moving_example(seed=2)
    profile = cd.WrenchProfile(times=[0.0, 0.4, 1.0],
                               values=[[1, -2, 3, 40, -10, 20], [0, 5, -2, -30, 25, 10],
                                       [2, 1, 0, 5, 5, -40]], interpolation="linear")
    tr = cd.simulate(system, state, duration=1.0, dt=1e-3, base_wrench=profile)
    assert tr.ok
    impulse = _simpson(_world_wrench(tr), 1e-3)
    assert_rel(tr.momentum[-1] - tr.momentum[0], impulse, rtol=1e-7, what="ΔP = ∫ f dt")


def test_a_hold_profile_switches_exactly_at_its_instants():
    """A step that ends on a switch never sees the next value, and a switch between steps
    splits the step: both match a finer run whose grid holds the switch (RK4 and RK45)."""
    system, state = _moving_example()
    n = system.n_joints
    F = np.array([0.5, -0.3, 0.2, 30.0, -20.0, 10.0])
    for switch in (0.01, 0.0105):                        # on the 1 ms grid; between its steps
        profile = cd.WrenchProfile(times=[0.0, switch, 0.016], values=[np.zeros(6), F, -0.5 * F],
                                   interpolation="hold")
        held = cd.simulate(system, state, 0.02, 5e-4,    # the switches on its grid, held per step
                           controller=lambda t, s: (np.zeros(n), profile(t)))
        for method in ("rk4", "rk45"):
            tr = cd.simulate(system, state, 0.02, 1e-3, base_wrench=profile, method=method)
            assert_rel(tr.momentum, held.momentum[::2], rtol=1e-12, what=f"momentum {method}")
            assert_rel(tr.q, held.q[::2], rtol=1e-12, what=f"q {method}")
            np.testing.assert_array_equal(tr.base_wrench[9], np.zeros(6))   # [0.009, 0.010)
            np.testing.assert_array_equal(tr.base_wrench[16], -0.5 * F)


def _transfer_path(system, state, distance=0.5, angle=30.0):
    T0 = cd.forward_kinematics(system, state).payload_pose
    p0, rpy0 = T0[:3, 3], rotation_to_rpy(T0[:3, :3])
    direction = np.array([-0.6, 0.0, 0.8])          # back and up, within both arms' reach
    return PosePath.from_waypoints([(0.0, p0, rpy0),
                                    (10.0, p0 + distance * direction,
                                     rpy0 + np.radians([0.0, angle, 0.0]))])


def test_cooperative_tracking_with_squeeze():
    """A 50 kg payload follows 0.5 m and 30° in 10 s on a free-floating base."""
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    path = _transfer_path(system, state)
    squeeze = np.zeros((2, 6))
    squeeze[0, 4], squeeze[1, 4] = -20.0, 20.0       # the grippers press the module's sides
    ctrl = PayloadTracking(system, path, squeeze=squeeze)
    tr = cd.simulate(system, state, duration=10.0, dt=1e-3, controller=ctrl)
    assert tr.ok, tr.message
    T, T_ref = tr.payload_pose[-1], path.poses[-1]
    assert np.linalg.norm(T[:3, 3] - T_ref[:3, 3]) < 1e-3
    assert np.degrees(np.linalg.norm(so3_log(T_ref[:3, :3] @ T[:3, :3].T))) < 0.1
    expected = np.array([ctrl.internal_wrenches(s) for s in _states(tr)[::100]])
    assert np.abs(tr.internal_wrenches[::100] - expected).max() < 1e-6
    assert abs(np.linalg.norm(tr.internal_wrenches[-1, 0, 3:]) - 20.0) < 1e-6
    assert np.linalg.norm(tr.base_position[-1] - tr.base_position[0]) > 1e-3   # the base reacted
    assert np.abs(tr.momentum).max() < 1e-9 * system.total_mass


def _states(tr):
    return [cd.State(base_position=tr.base_position[k], base_quaternion=tr.base_quaternion[k],
                     base_twist=tr.base_twist[k], q=tr.q[k], qd=tr.qd[k]) for k in range(len(tr))]


def test_station_keeping_holds_a_free_flying_base():
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    disturbance = cd.WrenchProfile.constant([0.5, 0.0, -0.3, 3.0, -2.0, 1.0])
    keeper = BaseStationKeeping(system, initial_state=state, bandwidth=1.0, max_force=20.0,
                                max_torque=5.0)
    tr = cd.simulate(system, state, duration=8.0, dt=2e-3, controller=keeper,
                     base_wrench=disturbance, control_period=1e-2)
    assert tr.ok
    applied = tr.base_wrench - disturbance.values[0]
    assert np.abs(applied[:, 3:]).max() <= 20.0 + 1e-9 and np.abs(applied[:, :3]).max() <= 5.0 + 1e-9
    drift = np.linalg.norm(tr.base_position - state.base_position, axis=1)
    free = cd.simulate(system, state, duration=8.0, dt=2e-3, base_wrench=disturbance)
    assert drift[-1] < 0.05 * np.linalg.norm(free.base_position[-1] - state.base_position)


def test_joint_pd_on_a_single_arm_in_gravity():
    rng = np.random.default_rng(4)
    desc = random_description(rng, [6], base="fixed", payload=False, gravity=True)
    system = cd.System(desc)
    state = cd.State.at_rest(system)
    q_ref = rng.uniform(-0.5, 0.5, 6)
    for compensate, bound in ((True, 1e-4), (False, None)):
        pd = JointPD(system, q_ref, kp=900.0, kd=60.0, bias_compensation=compensate)
        tr = cd.simulate(system, state, duration=4.0, dt=1e-3, controller=pd)
        error = np.abs(tr.q[-1] - q_ref).max()
        assert tr.ok and (error < bound if compensate else error > 1e-2)   # gravity sag without


def test_resolved_rate_through_the_generalized_jacobian():
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    path = _transfer_path(system, state, distance=0.2, angle=10.0)
    rr = ResolvedRate(system, path, gain=2.0, velocity_gain=30.0)
    tr = cd.simulate(system, state, duration=10.0, dt=2e-3, controller=rr, control_period=4e-3)
    assert tr.ok, tr.message
    assert np.linalg.norm(tr.payload_pose[-1][:3, 3] - path.poses[-1][:3, 3]) < 2e-3


def test_resolved_rate_damps_a_payload_target_near_a_singularity():
    """The single arm where its Jacobian is singular (σ_min 4e-10; found by a helper's search),
    a constant payload twist. Before: the payload's acceleration was asked for the raw twist,
    so the damping only broke ties; the run diverged at t = 0.26 s with rates of 19 rad/s."""
    system = cd.examples.load("single_arm_servicer")
    q = [0.751501967, 0.0, -0.111686961, 2.67459113, -3.36035095e-4, -0.406924871, 0.706980052]
    state = cd.close_chain(system, cd.State.at_rest(system, q=np.array(q)))
    assert np.linalg.svd(cd.ee_jacobians(system, state)[1], compute_uv=False).min() < 1e-8
    v = np.array([0.0, 0.0, 0.0, 0.02, 0.02, 0.02])
    rr = ResolvedRate(system, lambda t: v)
    tr = cd.simulate(system, state, duration=1.0, dt=1e-3, controller=rr, save_every=10)
    assert tr.ok, tr.message
    assert np.abs(tr.qd).max() < 0.3                           # the damped rates: 0.23 rad/s
    far = cd.close_chain(system, cd.State.at_rest(system))     # away from it, v is followed
    tr = cd.simulate(system, far, duration=0.5, dt=1e-3, controller=ResolvedRate(system, lambda t: v))
    assert tr.ok and np.abs(tr.payload_twist[-1] - v).max() < 1e-4


def test_station_keeping_bandwidths_count_the_payload():
    """J is the locked system's inertia about the base origin, payload included (before: the
    joint-space inertia's, without the payload: 231 instead of 405 kg·m² about y)."""
    from coopdyn.control.station_keeping import locked_inertia
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    state = cd.close_chain(system, state.replace(base_position=[1.0, -2.0, 0.5],
                                                 base_quaternion=[0.1, 0.2, 0.3, np.sqrt(0.86)]))
    J = locked_inertia(system, state)
    bare = cd.System(replace(system.description, payload=None))
    assert_rel(locked_inertia(bare, state), np.diag(cd.mass_matrix(bare, state))[:3],
               what="without a payload: the base block of H")
    # with it: the payload's inertia about the base origin, in base axes, on top
    T = cd.forward_kinematics(system, state).payload_pose
    p = system.description.payload
    R_b = state.base_rotation
    d = R_b.T @ (T[:3, 3] - state.base_position)
    I_o = R_b.T @ T[:3, :3] @ np.asarray(p.inertia.matrix) @ T[:3, :3].T @ R_b
    shifted = I_o + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    assert_rel(J - locked_inertia(bare, state), np.diag(shifted), what="the payload's part")


def test_adaptive_integration_matches_rk4():
    system, state = _moving_example(seed=5)
    ref = cd.simulate(system, state, duration=1.0, dt=1e-3)
    rtol = 1e-10
    for method in ("rk45", "dop853"):
        tr = cd.simulate(system, state, duration=1.0, dt=0.05, method=method, rtol=rtol)
        assert tr.ok and tr.meta["method"] == method
        assert_rel(tr.q[-1], ref.q[-1], rtol=1e-6, scale=1.0, what=method)
        # momentum is kept to the integrator's error tolerance
        assert np.abs(tr.momentum - tr.momentum[0]).max() <= 20 * rtol * np.abs(tr.momentum[0]).max()


def test_baumgarte_keeps_the_closure_without_projection():
    system, state = _moving_example(seed=6, speed=1.0)
    stopped = cd.simulate(system, state, duration=4.0, dt=5e-3, projection=False)
    assert stopped.status == "closure" and "with projection off" in stopped.message
    assert stopped.closure_error_norm().max() <= 1e-6 < 4.0 - stopped.t[-1]   # the default tol
    loose = dict(duration=4.0, dt=5e-3, projection=False, failure_tol=1e-3)
    drift = cd.simulate(system, state, **loose)
    tr = cd.simulate(system, state, baumgarte=True, **loose)
    assert drift.ok and tr.ok and tr.meta["baumgarte"] == list(cd.simulation.baumgarte_gains(5e-3))
    free, held = drift.closure_error_norm(), tr.closure_error_norm()
    assert free[-1] > 1e-5 and held[-1] < 1e-3 * free[-1]      # drift grows; Baumgarte pulls back
    assert held.max() < 1e-5


def test_a_nan_stops_the_run_and_keeps_the_trajectory():
    system, state = _moving_example()
    bad = lambda t, s: (np.full(system.n_joints, np.nan if t >= 0.05 else 0.0), None)  # noqa: E731
    tr = cd.simulate(system, state, duration=1.0, dt=1e-3, controller=bad)
    assert tr.status == "nan" and "t = 0.05" in tr.message
    assert 40 < len(tr) <= 52 and np.all(np.isfinite(tr.q))


def test_an_exception_in_a_callable_keeps_the_trajectory_with_it():
    system, state = _moving_example()
    n = system.n_joints

    def dropout(t, s):
        if t > 0.0045:
            raise RuntimeError("sensor dropout")
        return np.zeros(n), None

    def thruster(t):
        if t > 0.0075:
            raise KeyError("valve")
        return np.zeros(6)

    for kwargs, kind, t_fail, rows in ((dict(controller=dropout), RuntimeError, "0.005", 5),
                                       (dict(base_wrench=thruster), KeyError, "0.008", 8)):
        with pytest.raises(kind) as info:
            cd.simulate(system, state, duration=0.02, dt=1e-3, **kwargs)
        tr = info.value.trajectory
        assert tr.status == "error" and f"{kind.__name__} raised at t = {t_fail} s" in tr.message
        assert len(tr) == rows and np.all(np.isfinite(tr.q))
        assert f"stopped at t = {t_fail} s" in info.value.__notes__[0]


def test_the_last_row_holds_the_command_between_control_instants():
    """The controller is called every control_period, never at the end off its schedule."""
    import numba
    system, state = _moving_example()
    n = system.n_joints
    calls = []

    def ramp(t, s):
        calls.append(t)
        return np.full(n, t), None

    compiled = numba.njit(lambda t, x: (np.full(n, t), np.zeros(6)))
    for duration, instants in ((0.010, [0.0, 0.003, 0.006, 0.009]),   # ends between instants
                               (0.009, [0.0, 0.003, 0.006, 0.009])):  # ends on one
        calls.clear()
        tr = cd.simulate(system, state, duration=duration, dt=1e-3, controller=ramp,
                         control_period=3e-3)
        np.testing.assert_allclose(calls, instants, rtol=0, atol=1e-15)
        held = np.floor(tr.t / 3e-3 + 1e-9) * 3e-3
        np.testing.assert_allclose(tr.tau[:, 0], held, rtol=0, atol=1e-15)
        inside = cd.simulate(system, state, duration=duration, dt=1e-3, controller=compiled,
                             control_period=3e-3)
        np.testing.assert_array_equal(inside.tau, tr.tau)
        assert_rel(inside.qdd, tr.qdd, rtol=1e-12, what="qdd")


def _kick(system, base_wrench=None):
    """A torque step far too large for the step: the integration breaks down after t = 0.1 s."""
    return lambda t, s: (np.full(system.n_joints, 5e4 if t >= 0.1 else 0.0), base_wrench)


def test_a_closure_that_cannot_be_restored_stops_the_run():
    system, state = _moving_example()
    # a thruster wrench: momentum is not conserved, but the energy balance (kinetic + potential
    # − the work of the torques and the thrust) shows the breakdown, before the closure fails
    tr = cd.simulate(system, state, duration=1.0, dt=1e-2, controller=_kick(system, np.full(6, 1e-3)))
    assert tr.status == "diverged" and "energy balance error" in tr.message
    assert "the closure could not be restored" in tr.message
    assert 0.1 <= tr.t[-1] < 1.0 and np.all(np.isfinite(tr.q))


def test_a_diverging_free_floating_run_is_cut_at_its_last_accurate_state():
    """The same kick free-floating: the momentum drift shows the breakdown before the closure
    fails, and the trajectory keeps only the rows within the drift tolerance."""
    system, state = _moving_example()
    tr = cd.simulate(system, state, duration=1.0, dt=1e-2, controller=_kick(system))
    assert tr.status == "diverged" and "the integration diverged at t = " in tr.message
    assert "the run went on to" in tr.message and "closure" in tr.message
    assert 0.1 <= tr.t[-1] < 1.0
    M = system.total_mass
    bound = np.sqrt(2.0 * M * np.maximum.accumulate(tr.kinetic_energy))
    drift = np.linalg.norm(tr.momentum[:, 3:] - tr.momentum[0, 3:], axis=1)
    assert np.all(drift <= cd.simulation.divergence.DRIFT_TOLERANCE * bound + 1e-9)
    fine = cd.simulate(system, state, duration=0.1, dt=1e-2, controller=_kick(system))
    assert fine.ok                                   # before the kick: accurate, not flagged


def test_a_constraint_turning_singular_stops_the_run():
    """Over-constrained grasps are accepted when a run starts so; a regular run that meets
    them is stopped (here forced by telling the step the start was regular)."""
    case = planar_pair_case()
    m = case.system.model
    x = cd.simulation.pack_state(case.state)
    tau = np.zeros(m.n_joints)
    args = (m.bodies, m.arms, m.system, x, 0.0, 1e-3, tau, np.zeros(6), np.zeros(0),
            np.zeros((0, 6)), 0, 0.0, 0.0, True, 1e-12, 1e-6)
    assert integrators.rk4_step(*args, False)[1] == integrators.SINGULAR
    assert integrators.rk4_step(*args, True)[1] == integrators.OK
    tr = cd.simulate(case.system, case.state, duration=0.2, dt=1e-3)
    assert tr.ok


def test_ctrl_c_returns_what_was_computed():
    system, state = _moving_example()

    def interrupt(t, s):
        if t >= 0.03:
            raise KeyboardInterrupt
        return np.zeros(system.n_joints), None

    tr = cd.simulate(system, state, duration=1.0, dt=1e-3, controller=interrupt)
    assert tr.status == "interrupted" and 25 <= len(tr) <= 31


def test_unclosed_initial_state_is_rejected():
    system = cd.examples.load()
    with pytest.raises(ValueError, match="close_chain"):
        cd.simulate(system, cd.State.at_rest(system, q=np.zeros(system.n_joints)), 0.1, 1e-3)
    with pytest.raises(ValueError, match="whole number"):
        cd.simulate(system, cd.close_chain(system, cd.State.at_rest(system)), 0.1, 0.03)


def test_trajectory_files_round_trip(tmp_path):
    system, state = _moving_example()
    tr = cd.simulate(system, state, duration=0.05, dt=1e-3, save_every=10)
    assert len(tr) == 6 and tr.t[-1] == pytest.approx(0.05)
    tr.save(tmp_path / "run.npz")
    back = cd.Trajectory.load(tmp_path / "run.npz")
    assert back.equals(tr) and back.meta == tr.meta
    tr.to_csv(tmp_path / "run.csv", joint_names=system.joint_names, arm_names=system.arm_names)
    lines = (tmp_path / "run.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("t,q[left/joint1]")
    assert "momentum_px" in lines[0].split(",") and lines[2].startswith("0.01,")  # not 0.01000…02
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz"]


def test_wrench_profile():
    p = cd.WrenchProfile(times=[0.0, 1.0], values=[np.zeros(6), np.ones(6)], interpolation="linear")
    assert_rel(p(0.25), np.full(6, 0.25))
    assert_rel(p(2.0), np.ones(6))
    h = replace(p, interpolation="hold")
    assert_rel(h(0.99), np.zeros(6), scale=1.0)
    with pytest.raises(ValueError):
        cd.WrenchProfile(times=[1.0, 0.0], values=np.zeros((2, 6)))


def test_pose_path_minimum_jerk_on_so3():
    path = PosePath.from_waypoints([(0.0, [0, 0, 0], [0, 0, 0]), (2.0, [1, 2, 3], [0.3, -0.2, 1.0]),
                                    (3.0, [0, 1, 0], [0, 0, 0])])
    T, V, A = path.sample(2.0)
    assert_rel(T, path.poses[1], what="pose at a waypoint")
    assert_rel(V, np.zeros(6), scale=1.0, what="at rest at a waypoint")
    h = 1e-6
    for t in (0.3, 1.1, 2.5):
        Tm, Tp = path.sample(t - h)[0], path.sample(t + h)[0]
        _, V, A = path.sample(t)
        w = so3_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        assert_rel(V, np.concatenate([w, (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)]), rtol=1e-6,
                   scale=1.0 + np.abs(V).max())
        Vm, Vp = path.sample(t - h)[1], path.sample(t + h)[1]
        assert_rel(A, (Vp - Vm) / (2 * h), rtol=1e-5, scale=1.0 + np.abs(A).max())
    for t, k in ((-1.0, 0), (0.0, 0), (3.0, 2), (7.0, 2)):        # held before and after
        T, V, A = path.sample(t)
        assert np.array_equal(T, path.poses[k]) and not V.any() and not A.any()
    assert np.array_equal(PosePath.hold(path.poses[1]).sample(1.0)[0], path.poses[1])
    with pytest.raises(ValueError, match="NaN"):
        path.sample(float("nan"))


def test_a_real_sigint_during_compiled_steps_keeps_the_trajectory(tmp_path):
    """Ctrl-C arriving while a kernel runs (no Python controller) still returns the run so far."""
    import subprocess
    import sys
    import textwrap
    script = tmp_path / "run.py"
    # The script sets up Ctrl-C as an interactive Python has it: a process started by a test
    # runner may inherit SIGINT ignored or blocked (seen once under pytest-xdist: the run then
    # finished untouched); what it inherited goes to stderr for the failure message.
    script.write_text(textwrap.dedent("""
        import os, signal, sys, threading
        print("inherited SIGINT:", signal.getsignal(signal.SIGINT),
              signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []), file=sys.stderr)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
        import coopdyn as cd
        system = cd.examples.load()
        state = cd.close_chain(system, cd.State.at_rest(system))
        cd.simulate(system, state, duration=0.05, dt=1e-3)          # compile first
        def interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            print("SIGINT sent", file=sys.stderr, flush=True)
        threading.Timer(0.5, interrupt).start()
        tr = cd.simulate(system, state, duration=600.0, dt=1e-3)
        print(tr.status, len(tr) > 10, tr.t[-1] < 600.0)
    """))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["interrupted", "True", "True"], out.stderr[-2000:]


def _joint_damper(n, gain):
    """A joint damper and a small base torque: ``tau = −gain q̇``, ``[n; f] = [0.2 e_z; 0]``."""
    def law(t, x):
        tau = -gain * x[13 + n:13 + 2 * n]
        fb = np.zeros(6)
        fb[2] = 0.2
        return tau, fb
    return law


def test_a_compiled_controller_runs_inside_the_compiled_loop():
    import numba
    system, state = _moving_example(seed=3)
    law = _joint_damper(system.n_joints, 4.0)
    compiled = numba.njit(law)
    python = lambda t, s: law(t, s.vector)                             # noqa: E731
    for period in (None, 5e-3):
        a = cd.simulate(system, state, duration=0.3, dt=1e-3, controller=compiled,
                        control_period=period)
        b = cd.simulate(system, state, duration=0.3, dt=1e-3, controller=python,
                        control_period=period)
        assert a.ok and b.ok and len(a) == len(b) == 301
        assert a.meta["controller"] == "law"
        for name in ("q", "qd", "tau", "base_wrench", "ee_wrenches", "momentum"):
            assert_rel(getattr(a, name), getattr(b, name), rtol=1e-12, what=name)
        assert np.abs(a.tau[1:]).max() > 0.0 and np.abs(a.base_wrench[:, 2] - 0.2).max() == 0.0


def test_a_compiled_controller_of_the_wrong_size_is_refused():
    import numba
    system, state = _moving_example()
    bad = numba.njit(lambda t, x: (np.zeros(3), np.zeros(6)))
    with pytest.raises(ValueError, match="expected \\(14,\\) and \\(6,\\)"):
        cd.simulate(system, state, duration=0.01, dt=1e-3, controller=bad)
    # right size at t = 0, wrong later: the run stops with the diagnostic and keeps its rows
    n = system.n_joints
    late = numba.njit(lambda t, x: (np.zeros(n if t < 0.0045 else n + 1), np.zeros(6)))
    tr = cd.simulate(system, state, duration=0.02, dt=1e-3, controller=late)
    assert tr.status == "controller" and "wrong size at t = 0.005 s" in tr.message
    assert len(tr) == 5 and tr.t[-1] == pytest.approx(0.004)


@pytest.mark.parametrize("name", ["dual_arm_servicer", "three_arm_servicer", "single_arm_servicer",
                                  "fixed_dual_arm"])
def test_trajectory_diagnostics_equal_the_api_at_each_saved_state(name):
    """The per-row diagnostics (computed after the run, in one kernel) are the public
    functions' values at the saved states: payload pose and twist, closure error,
    momentum, kinetic energy and the internal part of the recorded EE wrenches."""
    system = cd.examples.load(name)
    state = cd.close_chain(system, cd.State.at_rest(system))
    rng = np.random.default_rng(3)
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * 0.2))
    if not system.fixed_base:
        state = state.replace(base_twist=cd.base_twist_from_momentum(system, state))
    tr = cd.simulate(system, state, duration=0.05, dt=1e-3, save_every=10)
    assert tr.ok
    for k, s in enumerate(_states(tr)):
        kin = cd.forward_kinematics(system, s)
        # closure error, momentum and squeeze are ~0 on these states, and two compiled paths
        # agree only to the last bits: each is compared on the scale of what it measures —
        # poses of order 1 m, the momentum the motion could carry (sqrt(2 M T)), the EE wrenches
        assert_rel(tr.closure_error[k], kin.closure_error, 1e-12, scale=1.0)
        T = cd.kinetic_energy(system, s)
        assert_rel(tr.momentum[k], cd.momentum(system, s), 1e-12,
                   scale=np.sqrt(2.0 * system.total_mass * T))
        assert_rel(tr.kinetic_energy[k], T, 1e-12)
        if system.has_payload:
            assert_rel(tr.payload_pose[k], kin.payload_pose, 1e-12)
            assert_rel(tr.payload_twist[k], cd.payload_twist(system, s), 1e-12)
            assert_rel(tr.internal_wrenches[k],
                       cd.internal_wrenches(system, s, tr.ee_wrenches[k]), 1e-12,
                       scale=np.abs(tr.ee_wrenches[k]).max())
        else:
            assert_rel(tr.payload_pose[k], np.eye(4), 0.0)


def test_a_trajectory_checks_the_shape_of_every_array():
    """Before: only the row counts were checked, and ``to_csv`` failed later with an IndexError."""
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    tr = cd.simulate(system, state, 0.003, 1e-3)
    n = system.n_joints
    bad = {"qd": (np.zeros((4, 3)), rf"qd must have shape \(T, {n}\)"),
           "payload_pose": (np.zeros((4, 2)), r"payload_pose must have shape \(T, 4, 4\)"),
           "q": (np.zeros(4), r"q must have shape \(T, n\)"),
           "ee_wrenches": (np.zeros((4, 3, 6)), r"ee_wrenches must have shape \(T, 2, 6\)"),
           "kinetic_energy": (np.zeros((4, 1)), r"kinetic_energy must have shape \(T\)"),
           "tau": (np.zeros((3, n)), "tau has 3 rows, t has 4"),
           "t": (np.array([0.0, 1.0, 1.0, 2.0]), "t must be finite and increasing")}
    for name, (value, message) in bad.items():
        with pytest.raises(ValueError, match=f"^Trajectory.{message}"):
            replace(tr, **{name: value})
    assert len(replace(tr, q=tr.q.copy())) == 4 and len(tr.slice(slice(0, 0))) == 0
