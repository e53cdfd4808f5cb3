"""Bad arguments to the public kinematics and dynamics functions: a clear error naming the argument."""

import dataclasses

import numpy as np
import pytest

import coopdyn as cd
from tests.systems import make_case, random_description


@pytest.fixture(scope="module")
def servicer():
    s = cd.examples.load("dual_arm_servicer")
    return s, cd.close_chain(s, cd.State.at_rest(s))


def _bad(n, index=0, value=np.nan):
    a = np.zeros(n)
    a[index] = value
    return a


@pytest.mark.parametrize("call, message", [
    (lambda s, st, n: cd.forward_dynamics(s, st, _bad(n, 3)), "forward_dynamics: tau contains NaN"),
    (lambda s, st, n: cd.forward_dynamics(s, st, np.zeros(n), _bad(6, 1, np.inf)),
     "forward_dynamics: base_wrench contains NaN"),
    (lambda s, st, n: cd.inverse_dynamics(s, st, _bad(n)), "inverse_dynamics: qdd contains NaN"),
    (lambda s, st, n: cd.inverse_dynamics(s, st, np.zeros(n), base_acc=_bad(6)),
     "inverse_dynamics: base_acc contains NaN"),
    (lambda s, st, n: cd.inverse_dynamics(s, st, np.zeros(n), base_wrench=_bad(6)),
     "inverse_dynamics: base_wrench contains NaN"),
    (lambda s, st, n: cd.rnea(s, st, _bad(n)), "rnea: qdd contains NaN"),
    (lambda s, st, n: cd.aba(s, st, np.zeros(n), _bad(6)), "aba: base_wrench contains NaN"),
])
def test_nonfinite_inputs_are_named(servicer, call, message):
    s, st = servicer
    with pytest.raises(ValueError, match=message):
        call(s, st, s.n_joints)


def test_internal_wrenches_are_named_as_such(servicer):
    s, st = servicer
    qdd = np.zeros(s.n_joints)
    with pytest.raises(ValueError, match=r"internal_wrenches must have shape \(2, 6\)"):
        cd.inverse_dynamics(s, st, qdd, internal_wrenches=np.zeros(12))
    with pytest.raises(ValueError, match="internal_wrenches contains NaN"):
        cd.inverse_dynamics(s, st, qdd, internal_wrenches=np.full((2, 6), np.nan))
    with pytest.raises(ValueError, match="internal_wrenches must have shape"):
        cd.load_distribution(s, st, np.zeros(6), np.zeros(3))


def test_inverse_dynamics_rejects_contradictory_base_arguments(servicer):
    s, st = servicer
    with pytest.raises(ValueError, match="not both"):
        cd.inverse_dynamics(s, st, np.zeros(s.n_joints), base_acc=np.zeros(6),
                            base_wrench=np.zeros(6))


def test_payload_functions_name_themselves_without_a_payload():
    s = cd.System(dataclasses.replace(cd.examples.load("single_arm_servicer").description,
                                      payload=None))
    assert not s.has_payload
    st = cd.State.at_rest(s)
    for name, call in (("grasp_map", lambda: cd.grasp_map(s, st)),
                       ("load_distribution", lambda: cd.load_distribution(s, st, np.zeros(6))),
                       ("internal_wrenches", lambda: cd.internal_wrenches(s, st, np.zeros((1, 6)))),
                       ("inverse_dynamics", lambda: cd.inverse_dynamics(
                           s, st, np.zeros(s.n_joints), internal_wrenches=np.zeros((1, 6))))):
        with pytest.raises(ValueError, match=f"{name}.* needs? a payload"):
            call()


def test_baumgarte_gains_are_checked(servicer):
    s, st = servicer
    tau = np.zeros(s.n_joints)
    with pytest.raises(ValueError, match=r"baumgarte must be a pair \(k_p, k_d\)"):
        cd.forward_dynamics(s, st, tau, baumgarte=1.0)
    with pytest.raises(ValueError, match="baumgarte gains must be finite"):
        cd.forward_dynamics(s, st, tau, baumgarte=(np.nan, 1.0))
    with pytest.raises(ValueError, match="baumgarte gains must be finite and ≥ 0"):
        cd.forward_dynamics(s, st, tau, baumgarte=(-1.0, 1.0))
    assert cd.forward_dynamics(s, st, tau, baumgarte=(4.0, 4.0)).regular
    bare = cd.System(dataclasses.replace(s.description, payload=None))
    for gains in [(-1.0, np.nan), ("1", "2"), (True, False), (1.0, 2.0, 3.0)]:
        for system in (s, bare):          # before: without a payload, never checked
            with pytest.raises(ValueError, match="baumgarte"):
                cd.forward_dynamics(system, st, tau, baumgarte=gains)
    assert cd.forward_dynamics(bare, st, tau, baumgarte=(np.float32(4.0), 4)).regular


def test_momentum_argument_is_checked(servicer):
    s, st = servicer
    with pytest.raises(ValueError, match="momentum contains NaN"):
        cd.base_twist_from_momentum(s, st, np.full(6, np.nan))
    with pytest.raises(ValueError, match=r"momentum must have shape \(6,\)"):
        cd.base_twist_from_momentum(s, st, np.zeros(5))


def test_a_system_that_is_not_one_is_named(servicer):
    _, st = servicer
    with pytest.raises(TypeError, match="expected a coopdyn.System.*got str"):
        cd.forward_kinematics("dual_arm_servicer", st)


def test_state_shapes_are_checked_not_flattened(servicer):
    s, st = servicer
    with pytest.raises(ValueError, match=r"State.at_rest: q must have shape \(14,\)"):
        cd.State.at_rest(s, q=np.zeros(3))
    with pytest.raises(ValueError, match=r"State.qd must have shape \(3,\) to match State.q"):
        st.replace(q=np.zeros(3))
    with pytest.raises(ValueError, match=r"State.q must have shape \(n,\), got \(2, 7\)"):
        st.replace(q=st.q.reshape(2, 7))
    with pytest.raises(ValueError, match=r"State.base_position must have shape \(3,\), got \(1, 3\)"):
        st.replace(base_position=[[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="State.q is required"):
        st.replace(q=None)
    with pytest.raises(ValueError, match="State.q must be a vector of numbers"):
        st.replace(q="abc")


def test_close_chain_options_are_checked(servicer):
    s, st = servicer
    for tol in (-1.0, 0.0, float("nan")):
        with pytest.raises(ValueError, match=r"close_chain: tol must be finite and > 0 \(rad, m\)"):
            cd.close_chain(s, st, tol=tol)
    with pytest.raises(TypeError, match=r"close_chain: tol must be a number > 0 \(rad, m\)"):
        cd.close_chain(s, st, tol="1e-9")
    for it, error in ((0, ValueError), (2.5, TypeError), (True, TypeError)):
        with pytest.raises(error, match="close_chain: max_iterations must be a whole number ≥ 1"):
            cd.close_chain(s, st, max_iterations=it)


def test_batch_quaternions_are_held_to_the_state_tolerance(servicer):
    s, st = servicer
    n = s.n_joints
    X = np.tile(st.vector, (3, 1))
    quat = X[:, 3:7].copy()

    def batch(quat):
        return cd.forward_dynamics_batch(s, X[:, 0:3], quat, X[:, 7:13], X[:, 13:13 + n],
                                         X[:, 13 + n:], np.zeros((3, n)))

    quat[2] = 0.0
    with pytest.raises(ValueError, match="base_quaternion must have unit norm: row 2"):
        batch(quat)
    quat[2] = 2.0 * X[2, 3:7]
    with pytest.raises(ValueError, match="row 2 has norm 2"):
        batch(quat)
    quat[2] = (1.0 + 1e-9) * X[2, 3:7]   # within the tolerance: normalised, as State does
    assert batch(quat).regular.all()


def _batch_arguments(st, n, rows=3):
    X = np.tile(st.vector, (rows, 1))
    return dict(base_position=X[:, 0:3], base_quaternion=X[:, 3:7], base_twist=X[:, 7:13],
                q=X[:, 13:13 + n], qd=X[:, 13 + n:], tau=np.zeros((rows, n)))


def test_a_batch_names_the_argument_at_fault(servicer):
    """Before: a 1-D q beside 3-row arrays set the batch size to 1 and blamed base_position,
    and a NaN named its row but not its argument."""
    s, st = servicer
    n = s.n_joints
    args = _batch_arguments(st, n)
    with pytest.raises(ValueError, match=r"^q must have shape \(3, n\), got \(14,\)$"):
        cd.forward_dynamics_batch(s, **{**args, "q": st.q})
    with pytest.raises(ValueError, match=r"^tau must have shape \(3, 14\), got \(14,\)$"):
        cd.forward_dynamics_batch(s, **{**args, "tau": np.zeros(n)})
    for name, row in (("tau", 2), ("qd", 1), ("base_twist", 0)):
        bad = {k: v.copy() for k, v in args.items()}
        bad[name][row, -1] = np.nan
        with pytest.raises(ValueError, match=rf"\(rows \[{row}\]\): {name} contains NaN"):
            cd.forward_dynamics_batch(s, **bad)
    one = {k: v[0] for k, v in args.items()}                  # a single state as vectors
    assert cd.forward_dynamics_batch(s, **one).qdd.shape == (1, n)


@pytest.mark.parametrize("value, words", [(1j, "complex numbers"), ("abc", "'abc'"),
                                          (None, "type NoneType")])
def test_arguments_that_are_not_real_numbers_are_named(servicer, value, words):
    """Before: complex arguments lost their imaginary part with only a ComplexWarning, and text
    gave NumPy's message, which names no argument."""
    s, st = servicer
    n = s.n_joints
    tau = np.zeros(n) + value if isinstance(value, complex) else value
    calls = [("tau", lambda: cd.forward_dynamics(s, st, tau)),
             ("qdd", lambda: cd.inverse_dynamics(s, st, tau)),
             ("ee_wrenches", lambda: cd.internal_wrenches(
                 s, st, np.zeros((2, 6)) + value if isinstance(value, complex) else value)),
             ("tau", lambda: cd.forward_dynamics_batch(s, **{**_batch_arguments(st, n),
                                                              "tau": np.tile(tau, (3, 1))
                                                              if isinstance(value, complex)
                                                              else value}))]
    for name, call in calls if value is not None else calls[:2] + calls[3:]:  # None: no wrenches
        with pytest.raises(TypeError, match=f"^{name} must be an array of real numbers, got {words}"):
            call()
    with pytest.raises(ValueError, match="State.q must be a vector of numbers, got complex"):
        st.replace(q=st.q + 1j)


def test_a_fixed_base_ignores_base_arguments_alike():
    """A fixed base checks the shape and type of base_acc and base_wrench, as forward_dynamics
    checks base_wrench, and ignores their values, NaN included. Before, inverse_dynamics
    checked base_acc only, rnea and consistent_accelerations took anything (text included)."""
    system = cd.examples.load("fixed_dual_arm")
    state = cd.close_chain(system, cd.State.at_rest(system))
    qdd = cd.consistent_accelerations(system, state, np.zeros(6))[0]
    plain = cd.inverse_dynamics(system, state, qdd)
    for kwargs in (dict(base_acc=np.ones(6)), dict(base_wrench=[np.nan] * 6)):
        other = cd.inverse_dynamics(system, state, qdd, **kwargs)
        assert np.array_equal(other.tau, plain.tau), kwargs
        assert np.array_equal(cd.consistent_accelerations(system, state, np.zeros(6), **kwargs)[0],
                              qdd)
    for got, want in zip(cd.rnea(system, state, qdd, base_acc=[np.nan] * 6),
                         cd.rnea(system, state, qdd)):
        np.testing.assert_array_equal(got, want)
    calls = [lambda **kw: cd.inverse_dynamics(system, state, qdd, **kw),
             lambda **kw: cd.consistent_accelerations(system, state, np.zeros(6), **kw),
             lambda **kw: cd.forward_dynamics(system, state, qdd, **kw)]
    for call in calls:
        for name in ("base_acc", "base_wrench"):
            if name == "base_acc" and call is calls[2]:
                continue
            with pytest.raises(ValueError, match=fr"{name} must have shape \(6,\)"):
                call(**{name: np.zeros(3)})
            with pytest.raises(TypeError, match=name):
                call(**{name: "hello"})
    with pytest.raises(ValueError, match=r"base_acc must have shape \(6,\)"):
        cd.rnea(system, state, qdd, base_acc=np.zeros(3))


def test_arm_indices_may_be_numpy_integers(servicer):
    s, _ = servicer
    assert s.joint_slice(np.int64(1)) == s.joint_slice(1) == s.joint_slice(s.arm_names[1])
    with pytest.raises(IndexError):
        s.joint_slice(np.int64(2))


def test_state_from_vector_checks_as_state_does(servicer):
    s, st = servicer
    x = st.vector.copy()
    x[3:7] = [0.0, 0.0, 0.0, 2.0]
    with pytest.raises(ValueError, match="base_quaternion must have unit norm, got norm 2"):
        cd.State.from_vector(x)
    x[3:7] = 0.0
    with pytest.raises(ValueError, match="unit norm, got norm 0"):
        cd.State.from_vector(x)
    for size in (5, 12, 14):           # 5 = 13 + 2·(−4): no negative joint count
        with pytest.raises(ValueError, match="13 \\+ 2n entries"):
            cd.State.from_vector(np.zeros(size))
    x = st.vector.copy()
    x[3:7] *= 1.0 + 1e-9                # within the tolerance: normalised, as State does
    assert cd.State.from_vector(x).base_quaternion @ cd.State.from_vector(x).base_quaternion == \
        pytest.approx(1.0, abs=1e-15)


def test_trajectory_csv_names_and_rows_are_checked(servicer, tmp_path):
    s, st = servicer
    tr = cd.simulate(s, st, duration=0.003, dt=1e-3)
    for names, message in ((dict(joint_names=["a", "b"]), "joint_names must have 14 entries, got 2"),
                           (dict(arm_names=["x"]), "arm_names must have 2 entries, got 1")):
        with pytest.raises(ValueError, match=message):
            tr.to_csv(tmp_path / "t.csv", **names)
    assert not (tmp_path / "t.csv").exists()
    tr.to_csv(tmp_path / "t.csv", arm_names=["base", "payload"])   # names that could collide
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert len(set(header)) == len(header) and "ee[base]_fx" in header and "base_fx" in header
    import csv
    tr.to_csv(tmp_path / "t.csv", arm_names=['arm, "A"', "b"])          # quoted, not split
    rows = list(csv.reader((tmp_path / "t.csv").open()))
    assert len(rows[0]) == len(rows[1]) and 'ee[arm, "A"]_nx' in rows[0]
    one = tr.slice(2)
    assert len(one) == 1 and one.t[0] == tr.t[2] and tr.slice(np.int64(-1)).t[0] == tr.t[-1]
    with pytest.raises(TypeError, match="a slice, an integer or a 1-D index array"):
        tr.slice(np.zeros((2, 2), dtype=int))


def test_a_state_survives_pickle_and_deepcopy_read_only(servicer):
    import copy
    import pickle
    _, st = servicer
    for twin in (pickle.loads(pickle.dumps(st)), copy.deepcopy(st)):
        np.testing.assert_array_equal(twin.vector, st.vector)
        for name in ("base_position", "base_quaternion", "base_twist", "q", "qd", "vector"):
            assert not getattr(twin, name).flags.writeable, name
        assert np.shares_memory(twin.q, twin.vector)
        with pytest.raises(ValueError):
            twin.q[0] = 1.0


def test_consistent_accelerations_arguments(servicer):
    s, st = servicer
    with pytest.raises(ValueError, match="consistent_accelerations: give base_acc .* not both"):
        cd.consistent_accelerations(s, st, np.zeros(6), base_acc=np.zeros(6),
                                    base_wrench=np.zeros(6))
    rng = np.random.default_rng(11)
    case = make_case(rng, random_description(rng, [3, 3], base="fixed"))   # 3 + 3 joints, 2 arms
    for demand in (1.0, 1e-9):         # infeasible either way: the test is relative to it
        with pytest.raises(ValueError, match="cannot give the payload this acceleration"):
            cd.consistent_accelerations(case.system, case.state, np.r_[0, 0, 0, demand, 0, 0])


def test_empty_trajectories_and_numpy_meta(servicer, tmp_path):
    """A trajectory with no rows (a run stopped at its first call) still reports and writes;
    NumPy numbers in ``meta`` are saved as plain JSON."""
    import dataclasses
    s, st = servicer
    tr = cd.simulate(s, st, duration=0.003, dt=1e-3)
    empty = tr.slice(slice(0, 0))
    assert empty.closure_error_norm().shape == (0,)
    empty.to_csv(tmp_path / "empty.csv")
    assert len((tmp_path / "empty.csv").read_text().splitlines()) == 1     # the header
    tagged = dataclasses.replace(tr, meta={**tr.meta, "gain": np.float64(2.5), "ids": np.arange(3)})
    tagged.save(tmp_path / "t.npz")
    meta = cd.Trajectory.load(tmp_path / "t.npz").meta
    assert meta["gain"] == 2.5 and meta["ids"] == [0, 1, 2]



def test_internal_wrenches_requires_its_wrenches(servicer):
    """Before: None became the empty "none given" array, and the kernel read past it."""
    s, st = servicer
    with pytest.raises(TypeError, match="internal_wrenches: ee_wrenches must be an"):
        cd.internal_wrenches(s, st, None)


def test_a_preferred_qdd_does_not_loosen_the_refusal():
    """The residual does not depend on qdd_preferred, so neither does its scale (before: a
    preference of 1e8 raised the demand until an impossible motion passed; found by a helper)."""
    rng = np.random.default_rng(8)
    case = make_case(rng, random_description(rng, [3, 3], base="fixed"))
    for pref in (None, np.full(6, 1e8)):
        with pytest.raises(ValueError, match="cannot give the payload this acceleration"):
            cd.consistent_accelerations(case.system, case.state, np.ones(6), qdd_preferred=pref)


def test_simulate_takes_numpy_booleans_for_baumgarte(servicer):
    """As ``projection`` does (before: ``np.True_`` was refused as "not a pair of numbers")."""
    s, st = servicer
    on = cd.simulate(s, st, 0.002, 1e-3, baumgarte=np.True_)
    assert on.meta["baumgarte"] == list(cd.simulation.baumgarte_gains(1e-3))
    assert cd.simulate(s, st, 0.002, 1e-3, baumgarte=np.False_).meta["baumgarte"] == [0.0, 0.0]


def test_project_velocity_checks_its_metric_on_every_system():
    """Before: a single arm, or arms without a payload, returned early and took any metric."""
    for name in ("single_arm_servicer", "dual_arm_servicer"):
        s = cd.examples.load(name)
        for system in (s, cd.System(dataclasses.replace(s.description, payload=None))):
            with pytest.raises(ValueError, match="metric must be 'kinetic' or 'euclidean'"):
                cd.project_velocity(system, cd.State.at_rest(system), metric="bogus")


def test_ragged_joint_arrays_are_named(servicer):
    """Before: NumPy's "inhomogeneous shape" message, which names no field."""
    s, _ = servicer
    with pytest.raises(ValueError, match="^State.qd must be a vector of numbers"):
        cd.State(base_position=[0, 0, 0], base_quaternion=[0, 0, 0, 1], base_twist=[0] * 6,
                 q=[0.1, 0.2], qd=[[1, 2], [3]])
    with pytest.raises(ValueError, match=r"^State.qd must have shape \(2,\) to match State.q, "
                                         r"got \(1,\)"):
        cd.State(base_position=[0, 0, 0], base_quaternion=[0, 0, 0, 1], base_twist=[0] * 6,
                 q=[0.1, 0.2], qd=[1.0])
    with pytest.raises(ValueError, match="^State.q must be a vector of numbers"):
        cd.State.at_rest(s, q=[[1, 2], [3]])


def test_a_state_given_as_the_system_is_named(servicer):
    """Before: an AttributeError from deep inside (found by a helper's docstring audit)."""
    _, st = servicer
    calls = [lambda: cd.payload_twist(st, st), lambda: cd.base_twist_from_momentum(st, st),
             lambda: cd.constraint_jacobian(st, st), lambda: cd.grasp_map(st, st),
             lambda: cd.nonlinear_effects(st, st),
             lambda: cd.forward_dynamics_batch(st, st.base_position, st.base_quaternion,
                                               st.base_twist, st.q, st.qd, np.zeros(14))]
    for call in calls:
        with pytest.raises(TypeError, match=r"expected a coopdyn.System \(coopdyn.load_system\), "
                                            "got State"):
            call()
