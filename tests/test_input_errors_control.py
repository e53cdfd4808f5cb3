"""Bad input to simulate, the controllers and the paths: a clear error that names the argument."""

import numpy as np
import pytest

import coopdyn as cd
from coopdyn.control import BaseStationKeeping, JointPD, PayloadTracking, PosePath, ResolvedRate

BAD = (ValueError, TypeError)


@pytest.fixture(scope="module")
def case():
    system = cd.examples.load("dual_arm_servicer")
    return system, cd.close_chain(system, cd.State.at_rest(system))


@pytest.fixture(scope="module")
def hold(case):
    system, state = case
    return PosePath.hold(cd.forward_kinematics(system, state).payload_pose)


def test_base_wrench_of_the_wrong_shape(case):
    system, state = case
    with pytest.raises(BAD, match=r"base_wrench must be .*\(6,\).*got shape \(5,\)"):
        cd.simulate(system, state, 0.01, base_wrench=np.zeros(5))
    with pytest.raises(BAD, match=r"base_wrench\(t\) must return .*\(6,\).*t = 0 s .*shape \(5,\)"):
        cd.simulate(system, state, 0.01, base_wrench=lambda t: np.zeros(5))
    with pytest.raises(BAD, match=r"WrenchProfile.values must have shape \(1, 6\)"):
        cd.WrenchProfile(times=[0.0], values=np.zeros(5))


def test_a_base_wrench_callable_is_called_every_step(case):
    system, state = case
    tr = cd.simulate(system, state, 0.01, base_wrench=lambda t: [0.0, 0.0, 0.0, t, 0.0, 0.0])
    assert tr.ok and np.allclose(tr.base_wrench[:, 3], tr.t)


def test_baumgarte_that_is_not_a_pair(case):
    system, state = case
    with pytest.raises(BAD, match=r"baumgarte must be a pair \(k_p, k_d\).*got 5.0"):
        cd.simulate(system, state, 0.01, baumgarte=5.0)
    tr = cd.simulate(system, state, 0.01, baumgarte=True)
    assert tr.ok and tr.meta["baumgarte"] == list(cd.simulation.baumgarte_gains(1e-3))


@pytest.mark.parametrize("options, match", [
    (dict(dt="0.001"), r"dt must be a number > 0 \(s\), got '0.001'"),
    (dict(duration=None), r"duration must be a number > 0 \(s\), got None"),
    (dict(dt=-1e-3), r"dt must be finite and > 0"),
    (dict(duration=np.inf), r"duration must be finite and > 0"),
    (dict(dt=0.1), r"duration \(0.01 s\) must be at least one step dt \(0.1 s\)"),
    (dict(control_period=0.0), r"control_period must be finite and > 0"),
    (dict(save_every=0), r"save_every must be a whole number ≥ 1, got 0"),
    (dict(save_every=1.5), r"save_every must be a whole number ≥ 1, got 1.5"),
    (dict(rtol="tight"), r"rtol must be a number > 0"),
    (dict(failure_tol=0.0), r"failure_tol must be finite and > 0"),
    (dict(projection="yes"), r"projection must be True or False"),
    (dict(controller=3), r"controller must be a callable or None, got int"),
    (dict(method="euler"), r"method must be one of"),
])
def test_simulate_scalar_options(case, options, match):
    system, state = case
    args = dict(duration=0.01, dt=1e-3) | options
    with pytest.raises(BAD, match=match):
        cd.simulate(system, state, **args)


def test_squeeze_of_the_wrong_shape(case, hold):
    system, _ = case
    assert np.array_equal(PayloadTracking(system, hold, squeeze=20.0).squeeze,
                          cd.control.radial_squeeze(system, 20.0))   # a number: toward the COM
    with pytest.raises(BAD, match="squeeze must be a finite force"):
        PayloadTracking(system, hold, squeeze=float("inf"))
    for bad in (np.zeros(6), np.zeros(12)):
        with pytest.raises(BAD, match=rf"squeeze must have shape \(2, 6\).*shape \({bad.size},\)"):
            PayloadTracking(system, hold, squeeze=bad)
    with pytest.raises(BAD, match="squeeze contains NaN"):
        PayloadTracking(system, hold, squeeze=np.full((2, 6), np.nan))


def test_radial_squeeze_checks_its_force(case, hold):
    """Before: NaN gave NaN pushes, True pushed with 1 N, text raised from NumPy, a system
    without a payload gave zeros; a 0-d array was refused as a squeeze (found by a helper)."""
    import dataclasses
    system, _ = case
    radial = cd.control.radial_squeeze
    with pytest.raises(ValueError, match="squeeze must be a finite force"):
        radial(system, float("nan"))
    for force in (True, "20"):
        with pytest.raises(TypeError, match="the squeeze force must be a number"):
            radial(system, force)
    bare = cd.System(dataclasses.replace(system.description, payload=None))
    with pytest.raises(ValueError, match="radial_squeeze needs a payload"):
        radial(bare, 20.0)
    np.testing.assert_array_equal(PayloadTracking(system, hold, squeeze=np.array(20.0)).squeeze,
                                  radial(system, 20.0))


def test_posture_of_the_wrong_shape(case, hold):
    system, _ = case
    with pytest.raises(BAD, match=r"posture must have shape \(14,\).*got shape \(3,\)"):
        PayloadTracking(system, hold, posture=np.zeros(3))


def test_joint_pd_targets_and_gains(case):
    system, _ = case
    with pytest.raises(BAD, match=r"q_ref must have shape \(14,\).*scalar.*got shape \(3,\)"):
        JointPD(system, np.zeros(3), 10, 1)
    with pytest.raises(BAD, match=r"kd must have shape \(14,\).*got shape \(2,\)"):
        JointPD(system, 0.0, 10, [1.0, 2.0])
    pd = JointPD(system, 0.0, np.full(14, 10.0), 1)
    assert pd.q_ref.shape == pd.kd.shape == (14,)


def test_station_keeping_target(case):
    system, state = case
    with pytest.raises(BAD, match="needs target_position.*initial_state"):
        BaseStationKeeping(system)
    with pytest.raises(BAD, match="needs target_quaternion"):
        BaseStationKeeping(system, target_position=np.zeros(3))
    with pytest.raises(BAD, match=r"target_quaternion must have unit norm, got norm 2.0024"):
        BaseStationKeeping(system, np.zeros(3), [0.0, 0.0, 0.1, 2.0])
    with pytest.raises(BAD, match=r"target_position must have shape \(3,\)"):
        BaseStationKeeping(system, np.zeros(2), [0.0, 0.0, 0.0, 1.0])
    keeper = BaseStationKeeping(system, np.zeros(3), [0.0, 0.0, 0.0, 1.0 + 1e-8])
    assert np.allclose(keeper.R_ref @ keeper.R_ref.T, np.eye(3), atol=1e-14)


def test_resolved_rate_twist_of_the_wrong_shape(case):
    system, state = case
    with pytest.raises(BAD, match=r"twist\(t\) must return a \(6,\).*t = 0 s .* shape \(5,\)"):
        ResolvedRate(system, lambda t: np.zeros(5))(0.0, state)
    with pytest.raises(BAD, match="twist must be a PosePath or a callable"):
        ResolvedRate(system, np.zeros(6))


def test_pose_path_times_and_poses():
    eye = np.eye(4)
    with pytest.raises(BAD, match=r"PosePath.poses must have shape \(1, 4, 4\).*\(1, 3, 3\)"):
        PosePath(times=[0.0], poses=[np.eye(3)])
    with pytest.raises(BAD, match="PosePath.times contains NaN"):
        PosePath(times=[0.0, np.nan], poses=[eye, eye])
    with pytest.raises(BAD, match="PosePath.poses contains NaN"):
        PosePath(times=[0.0, 1.0], poses=[eye, np.full((4, 4), np.nan)])
    with pytest.raises(BAD, match=r"PosePath.times must be strictly increasing.*times\[1\]"):
        PosePath(times=[0.0, 1.0, 1.0], poses=[eye] * 3)
    scaled = np.diag([1.5, 1.5, 1.5, 1.0])
    with pytest.raises(BAD, match=r"PosePath.poses\[1\]\[:3, :3\] must be a rotation"):
        PosePath(times=[0.0, 1.0], poses=[eye, scaled])
    bottom = eye.copy()
    bottom[3, 0] = 0.5
    with pytest.raises(BAD, match=r"PosePath.poses\[0\] must have the bottom row"):
        PosePath(times=[0.0], poses=[bottom])


def test_a_non_finite_command_is_named_and_the_trajectory_kept(case):
    system, state = case
    n = system.n_joints
    bad_tau = lambda t, s: (np.full(n, np.nan if t >= 0.005 else 0.0), None)  # noqa: E731
    tr = cd.simulate(system, state, 0.02, controller=bad_tau)
    assert tr.status == "nan"
    assert "the controller returned a non-finite tau at t = 0.005" in tr.message
    assert len(tr) == 6 and np.all(np.isfinite(tr.q))
    bad_fb = lambda t, s: (np.zeros(n), np.full(6, np.nan if t >= 0.005 else 0.0))  # noqa: E731
    tr = cd.simulate(system, state, 0.02, controller=bad_fb)
    assert tr.status == "nan" and "the controller returned a non-finite base_wrench" in tr.message
    bad_profile = lambda t: np.full(6, np.nan if t >= 0.005 else 0.0)  # noqa: E731
    tr = cd.simulate(system, state, 0.02, base_wrench=bad_profile)
    assert tr.status == "nan" and "the base_wrench callable returned a non-finite" in tr.message


def test_controller_output_as_list_or_wrong_kind(case):
    system, state = case
    n = system.n_joints
    tr = cd.simulate(system, state, 0.005, controller=lambda t, s: [np.zeros(n), None])
    assert tr.ok
    with pytest.raises(BAD, match=r"must return \(tau, base_wrench\).*returned a ndarray"):
        cd.simulate(system, state, 0.005, controller=lambda t, s: np.zeros(n))
    with pytest.raises(BAD, match=r"list of length 3"):
        cd.simulate(system, state, 0.005, controller=lambda t, s: [np.zeros(n), None, None])
    with pytest.raises(BAD, match=r"controller returned tau of type str.*expected \(14,\)"):
        cd.simulate(system, state, 0.005, controller=lambda t, s: ("a", None))


def test_valid_inputs_still_work(case, hold):
    system, state = case
    squeeze = np.zeros((2, 6))
    squeeze[0, 4], squeeze[1, 4] = -5.0, 5.0
    ctrl = PayloadTracking(system, hold, squeeze=squeeze.tolist(), posture=list(system.model.home))
    tr = cd.simulate(system, state, duration=0.01, dt=1e-3, controller=ctrl, save_every=np.int64(2),
                     base_wrench=[0.0] * 6, baumgarte=(1.0, 2.0), control_period=2e-3)
    assert tr.ok and len(tr) == 6
    keeper = BaseStationKeeping(system, initial_state=state)
    assert np.allclose(keeper(0.0, state)[1], 0.0, atol=1e-9)
    path = PosePath(times=[0.0, 1.0], poses=[hold.poses[0], hold.poses[0]])
    assert path.duration == 1.0


def test_bandwidths_are_numbers(case, hold):
    system, _ = case
    for bad, error in (("4", TypeError), (True, TypeError), (-1.0, ValueError),
                       (float("nan"), ValueError)):
        with pytest.raises(error, match=r"a bandwidth must be (a number|finite and) > 0 \(rad/s\)"):
            PayloadTracking(system, hold, bandwidth=bad)


def test_gains_limits_and_squeeze_options_are_checked(case, hold):
    """Options that were taken as given: a negative saturation, an attitude bandwidth of 0
    (read as 'none'), negative or NaN resolved-rate gains, a squeeze no single arm can exert."""
    system, state = case
    target = dict(target_position=np.zeros(3), target_quaternion=[0.0, 0.0, 0.0, 1.0])
    for kwargs, match in ((dict(max_force=-5.0), r"max_force must be finite and > 0 \(N\)"),
                          (dict(max_torque=0.0), r"max_torque must be finite and > 0 \(N·m\)"),
                          (dict(attitude_bandwidth=0.0), r"a bandwidth must be finite and > 0")):
        with pytest.raises(ValueError, match=match):
            BaseStationKeeping(system, **target, **kwargs)
    with pytest.raises(ValueError, match="a bandwidth must be finite and > 0"):
        PayloadTracking(system, hold, attitude_bandwidth=0.0)
    for kwargs, match in ((dict(gain=-5.0), r"gain must be finite and > 0 \(1/s\)"),
                          (dict(velocity_gain=float("nan")), r"velocity_gain must be finite"),
                          (dict(damping=-0.1), "damping must be finite and ≥ 0"),
                          (dict(threshold="x"), "threshold must be a number ≥ 0")):
        with pytest.raises(BAD, match=match):
            ResolvedRate(system, hold, **kwargs)
    one = cd.examples.load("single_arm_servicer")
    closed = cd.close_chain(one, cd.State.at_rest(one))
    one_hold = PosePath.hold(cd.forward_kinematics(one, closed).payload_pose)
    for squeeze in (20.0, np.ones((1, 6))):
        with pytest.raises(ValueError, match="squeeze needs two or more arms"):
            PayloadTracking(one, one_hold, squeeze=squeeze)
    PayloadTracking(one, one_hold, squeeze=0.0)         # nothing asked: fine


def test_waypoints_of_the_wrong_length_are_named():
    """Before: a short xyz or rpy was read past its end (uninitialised memory in the pose), a
    long one truncated."""
    for waypoint, field in (((1.0, [1.0, 2.0], [0, 0, 0]), "waypoints\\[0\\] xyz"),
                            ((1.0, [0, 0, 0], [0.3, 0.2]), "waypoints\\[0\\] rpy"),
                            ((1.0, [0, 0, 0, 1], [0, 0, 0]), "waypoints\\[0\\] xyz")):
        with pytest.raises(BAD, match=rf"{field} must have shape \(3,\)"):
            PosePath.from_waypoints([waypoint])


def test_gains_must_not_be_negative_and_states_must_fit(case, hold):
    system, state = case
    with pytest.raises(ValueError, match="kp must be ≥ 0 at every joint, got -1 at joint 0"):
        JointPD(system, 0.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="kd must be ≥ 0 at every joint, got -5 at joint 3"):
        JointPD(system, 0.0, 1.0, [0, 0, 0, -5] + [0] * 10)
    from coopdyn.control.gains import second_order
    for zeta in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="a damping ratio must be finite and > 0"):
            second_order(1.0, zeta)
    other = cd.examples.load("three_arm_servicer")
    alien = cd.State.at_rest(other)
    with pytest.raises(ValueError, match="State.q has 21 entries"):
        JointPD(system, 0.0, 1.0, 1.0)(0.0, alien)
    with pytest.raises(ValueError, match="State.q has 21 entries"):
        BaseStationKeeping(system, initial_state=state)(0.0, alien)


def test_a_base_controller_is_checked(case, hold):
    system, state = case
    with pytest.raises(TypeError, match="base_controller must be a controller"):
        PayloadTracking(system, hold, base_controller=5)
    fixed = cd.examples.load("fixed_dual_arm")
    fixed_hold = PosePath.hold(cd.forward_kinematics(
        fixed, cd.close_chain(fixed, cd.State.at_rest(fixed))).payload_pose)
    with pytest.raises(ValueError, match="base_controller drives a floating base"):
        PayloadTracking(fixed, fixed_hold, base_controller=lambda t, s: (None, np.zeros(6)))
    bare = PayloadTracking(system, hold, base_controller=lambda t, s: np.zeros(6))
    with pytest.raises(TypeError, match="base_controller must return \\(tau, base_wrench\\), a "
                                        "pair; at t = 0 s it returned a ndarray"):
        bare(0.0, state)


def test_a_non_finite_twist_is_named(case):
    system, state = case
    with pytest.raises(ValueError, match="twist\\(t\\) returned NaN or infinite values at t = 0.5 s"):
        ResolvedRate(system, lambda t: np.full(6, np.nan))(0.5, state)


def test_a_path_samples_numbers_and_pickles_read_only():
    """Before: sample('1.0s') gave float()'s message, and an unpickled path was writeable."""
    import copy
    import pickle
    path = PosePath(times=[0.0, 1.0], poses=[np.eye(4), np.eye(4)])
    for t in ("1.0s", np.array([1.0, 2.0]), True):
        with pytest.raises(TypeError, match="PosePath.sample: t must be a number"):
            path.sample(t)
    for twin in (pickle.loads(pickle.dumps(path)), copy.deepcopy(path)):
        assert not (twin.times.flags.writeable or twin.poses.flags.writeable
                    or twin._log.flags.writeable)
        np.testing.assert_array_equal(twin.sample(0.4)[1], path.sample(0.4)[1])
