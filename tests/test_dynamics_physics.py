"""Physics checks of the dynamics: momentum balance, the fixed-base limit, consistent
accelerations in every base mode, over-constrained grasps, open chains."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import coopdyn as cd
from coopdyn.model import Base, Inertia
from coopdyn.spatial import se3_exp, rotation_to_quat
from tests.reference.pinocchio_dynamics import closed_chain_kkt, generalized_force
from tests.systems import assert_rel, make_case, planar_pair_case, random_description


def _advance(state, fd, h):
    """Second-order Taylor step of the state by ``h`` (negative allowed)."""
    xi = h * state.base_twist + 0.5 * h * h * fd.base_acc
    T = state.base_pose @ se3_exp(xi)
    return state.replace(base_position=T[:3, 3], base_quaternion=rotation_to_quat(T[:3, :3]),
                         base_twist=state.base_twist + h * fd.base_acc,
                         q=state.q + h * state.qd + 0.5 * h * h * fd.qdd, qd=state.qd + h * fd.qdd)


@pytest.mark.parametrize("seed,joints,gravity", [(1, [7, 7], False), (2, [6, 5, 7], True),
                                                 (3, [7], True), (4, [4, 6, 6, 3], True)])
def test_momentum_rate_equals_external_wrench(seed, joints, gravity):
    rng = np.random.default_rng(seed)
    case = make_case(rng, random_description(rng, joints, gravity=gravity, prismatic=0.3))
    s, st = case.system, case.state
    tau = rng.normal(size=s.n_joints) * 5.0
    fb = rng.normal(size=6) * 20.0
    fd = cd.forward_dynamics(s, st, tau, base_wrench=fb)
    h = 1e-4
    rate = (cd.momentum(s, _advance(st, fd, h)) - cd.momentum(s, _advance(st, fd, -h))) / (2 * h)
    R, p = st.base_rotation, st.base_position
    f_w = R @ fb[3:]
    n_w = R @ fb[:3] + np.cross(p, f_w)
    g = np.array(s.description.gravity)
    M = s.total_mass
    com = pin.centerOfMass(case.ref.model, case.ref.data, case.pin_q)
    expected = np.concatenate([n_w + np.cross(com, M * g), f_w + M * g])
    assert_rel(rate, expected, rtol=1e-6, what="dP/dt")


@pytest.mark.parametrize("seed,joints", [(5, [7, 7]), (6, [6, 7, 5])])
def test_heavy_base_approaches_fixed_base(seed, joints):
    """A free-floating base ``r`` times heavier than what it carries moves by O(1/r), and so do
    the arms' accelerations, grasp wrenches and torques: the error against the fixed base times
    ``r`` is the same at r = 1e6 and 1e9 (first order in 1/r; measured ≤ 0.61 on both systems,
    and equal at the two ratios to 5e-5: the second-order term and rounding). Held still (free-flying, zero base acceleration,
    zero gravity), the heavy base needs exactly the fixed mount's reaction, whatever its mass."""
    rng = np.random.default_rng(seed)
    desc = random_description(rng, joints, base="fixed", prismatic=0.2)
    case = make_case(rng, desc)
    desc = case.system.description            # with the grasps that close at case.state
    arm_mass = sum(l.mass for a in desc.arms for l in a.links) + desc.payload.mass
    tau = rng.normal(size=case.system.n_joints) * 5.0
    fixed = cd.forward_dynamics(case.system, case.state, tau)
    mount = cd.inverse_dynamics(case.system, case.state, fixed.qdd,
                                internal_wrenches=fixed.ee_wrenches)
    assert_rel(mount.tau, tau, what="ID ∘ FD on the fixed base")

    def rel(a, b):
        return np.abs(np.asarray(a) - b).max() / np.abs(b).max()

    scaled = {}
    for ratio in (1e6, 1e9):
        M = ratio * arm_mass
        heavy = cd.System(replace(desc, base=Base(mass=M, inertia=Inertia(M, M, M))))
        floating = cd.forward_dynamics(heavy, case.state, tau)
        inv = cd.inverse_dynamics(heavy, case.state, fixed.qdd, internal_wrenches=fixed.ee_wrenches)
        scaled[ratio] = ratio * np.array([rel(floating.qdd, fixed.qdd),
                                          rel(floating.ee_wrenches, fixed.ee_wrenches),
                                          rel(floating.payload_acc, fixed.payload_acc),
                                          rel(inv.tau, tau)])
        assert np.all(scaled[ratio] <= 5.0), (ratio, scaled[ratio])   # qdd, f_e, a_o, ID τ
        held = cd.inverse_dynamics(heavy, case.state, fixed.qdd, base_acc=np.zeros(6),
                                   internal_wrenches=fixed.ee_wrenches)
        assert_rel(held.tau, tau, what="held base: tau")
        assert_rel(held.base_wrench, mount.base_wrench, what="held base: the mount's reaction")
    assert_rel(scaled[1e9], scaled[1e6], rtol=1e-3, what="error × ratio, the same at both ratios")


@pytest.mark.parametrize("seed", [11, 12])
def test_solved_base_gives_the_same_motion_as_that_base_acceleration_given(seed):
    """Free-floating ID of an inconsistent q̈ solves a base acceleration; free-flying ID with that
    acceleration given describes the same motion: same closure residual (non-zero), payload
    acceleration and torques."""
    rng = np.random.default_rng(seed)
    case = make_case(rng, random_description(rng, [7, 6], base="light", gravity=True))
    s, st = case.system, case.state
    qdd = rng.normal(size=s.n_joints)
    solved = cd.inverse_dynamics(s, st, qdd)
    given = cd.inverse_dynamics(s, st, qdd, base_acc=solved.base_acc)
    assert np.abs(given.closure_residual).max() > 1e-3
    assert_rel(solved.closure_residual, given.closure_residual, what="closure residual")
    assert_rel(solved.payload_acc, given.payload_acc, what="payload acc")
    assert_rel(solved.tau, given.tau, what="tau")
    assert_rel(given.base_wrench, np.zeros(6), scale=np.abs(given.tau).max(), what="base wrench")


@pytest.mark.parametrize("base", ["light", "fixed"])
@pytest.mark.parametrize("mode", ["free-floating", "free-flying"])
def test_consistent_accelerations_realise_the_payload_motion(base, mode):
    rng = np.random.default_rng(7)
    case = make_case(rng, random_description(rng, [7, 6], base=base, gravity=True))
    s, st = case.system, case.state
    a_o = rng.normal(size=6)
    base_acc = rng.normal(size=6) if mode == "free-flying" and not s.fixed_base else None
    qdd, ab = cd.consistent_accelerations(s, st, a_o, base_acc)
    inv = cd.inverse_dynamics(s, st, qdd, base_acc=base_acc)
    assert_rel(inv.payload_acc, a_o, what="payload acc from ID")
    assert_rel(inv.closure_residual, np.zeros_like(inv.closure_residual), scale=np.abs(qdd).max(),
               what="closure residual")
    fwd = cd.forward_dynamics(s, st, inv.tau, base_wrench=inv.base_wrench)
    assert_rel(fwd.payload_acc, a_o, what="payload acc from FD")
    assert_rel(fwd.qdd, qdd, what="qdd")
    if not s.fixed_base:
        assert_rel(fwd.base_acc, ab, what="base acc")


def test_known_thrust_free_flying_helpers():
    """Base acceleration solved under a given thruster wrench (free-flying, wrench known)."""
    rng = np.random.default_rng(12)
    case = make_case(rng, random_description(rng, [7, 7], gravity=True))
    s, st = case.system, case.state
    fb = rng.normal(size=6) * 30.0
    a_o = rng.normal(size=6)
    qdd, ab = cd.consistent_accelerations(s, st, a_o, base_wrench=fb)
    inv = cd.inverse_dynamics(s, st, qdd, base_wrench=fb)
    assert_rel(inv.base_acc, ab, what="base acc")
    assert_rel(inv.base_wrench, fb, what="the known wrench is what the base gets")
    fwd = cd.forward_dynamics(s, st, inv.tau, base_wrench=fb)
    assert_rel(fwd.payload_acc, a_o, what="payload acc")


def test_consistent_accelerations_reports_unreachable_motion():
    rng = np.random.default_rng(8)
    case = make_case(rng, random_description(rng, [3, 3], base="fixed"))
    with pytest.raises(ValueError, match="cannot give the payload"):
        cd.consistent_accelerations(case.system, case.state, np.ones(6))


def test_over_constrained_planar_grasp():
    """Two planar 3R arms hold a payload: out-of-plane internal moments are not unique."""
    case = planar_pair_case()
    rng = np.random.default_rng(10)
    tau = rng.normal(size=6)
    fd = cd.forward_dynamics(case.system, case.state, tau)
    assert not fd.regular
    a, lam = closed_chain_kkt(case.ref, case.pin_q, case.pin_v,
                              generalized_force(case.ref, np.zeros(6), tau))
    assert_rel(fd.qdd, a[:6], what="unique motion")
    Jq = cd.ee_jacobians(case.system, case.state)[1]
    assert_rel(Jq.T @ fd.ee_wrenches.ravel(), Jq.T @ lam.ravel(), scale=np.abs(lam).max(),
               what="joint forces of the grasp wrenches")


def test_without_payload_the_arms_move_independently():
    rng = np.random.default_rng(10)
    case = make_case(rng, random_description(rng, [7, 5], payload=False, gravity=True))
    tau = rng.normal(size=case.system.n_joints)
    fb = rng.normal(size=6)
    fd = cd.forward_dynamics(case.system, case.state, tau, base_wrench=fb)
    ab, qdd = cd.aba(case.system, case.state, tau, fb)
    assert_rel(fd.qdd, qdd, what="qdd = ABA")
    assert_rel(fd.base_acc, ab, what="base acc = ABA")
    assert not np.any(fd.ee_wrenches)
    inv = cd.inverse_dynamics(case.system, case.state, qdd, base_acc=ab)   # free-flying
    assert_rel(inv.tau, tau, what="ID ∘ FD without payload")
    assert_rel(inv.base_wrench, fb, what="base wrench without payload")


def test_free_floating_open_chain_inverse_dynamics():
    rng = np.random.default_rng(11)
    case = make_case(rng, random_description(rng, [7, 5], payload=False, gravity=True))
    tau = rng.normal(size=case.system.n_joints)
    ab, qdd = cd.aba(case.system, case.state, tau)
    inv = cd.inverse_dynamics(case.system, case.state, qdd)
    assert_rel(inv.tau, tau, what="τ")
    assert_rel(inv.base_acc, ab, what="base acc")
    assert_rel(inv.base_wrench, np.zeros(6), scale=1.0, what="zero base wrench")


def test_load_distribution_is_least_norm_and_exact():
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    f_o = np.array([1.0, -2.0, 0.5, 10.0, 20.0, -30.0])
    f = cd.load_distribution(system, state, f_o)
    W = cd.grasp_map(system, state)
    assert_rel(W.T @ f.ravel(), f_o, what="Wᵀ f = f_o")
    # a pure force on a symmetric two-arm grasp is shared equally
    f = cd.load_distribution(system, state, np.array([0, 0, 0, 0, 0, -100.0]))
    assert_rel(f[:, 5], [-50.0, -50.0], what="equal share")
    squeeze = np.zeros((2, 6))                # the grippers push the module's sides in ±y
    squeeze[0, 4], squeeze[1, 4] = -40.0, 40.0
    g = cd.load_distribution(system, state, f_o, internal_wrenches=squeeze)
    assert_rel(W.T @ g.ravel(), f_o, what="squeeze leaves the resultant")
    assert_rel(cd.internal_wrenches(system, state, g), squeeze, rtol=1e-6, scale=40.0,
               what="internal part recovered")


def test_forward_dynamics_batch_matches_single_calls():
    rng = np.random.default_rng(13)
    cases = [make_case(rng, random_description(rng, [6, 7], gravity=True)) for _ in range(1)]
    case = cases[0]
    s = case.system
    states = [case.state.replace(qd=case.state.qd * k) for k in (0.0, 0.5, 1.0, 2.0)]
    tau = rng.normal(size=(4, s.n_joints))
    fb = rng.normal(size=(4, 6))
    batch = cd.forward_dynamics_batch(
        s, [x.base_position for x in states], [x.base_quaternion for x in states],
        [x.base_twist for x in states], [x.q for x in states], [x.qd for x in states], tau, fb)
    assert len(batch) == 4 and batch.qdd.shape == (4, s.n_joints)
    assert batch.ee_wrenches.shape == (4, s.n_arms, 6) and batch.regular.all()
    # the same kernel, so equal up to the rounding that LLVM's contraction and reassociation
    # may change when it inlines the kernel into the parallel loop
    for k, x in enumerate(states):
        one = cd.forward_dynamics(s, x, tau[k], base_wrench=fb[k])
        assert_rel(batch.qdd[k], one.qdd, rtol=1e-13, what="qdd")
        assert_rel(batch.base_acc[k], one.base_acc, rtol=1e-13, what="base_acc")
        assert_rel(batch.ee_wrenches[k], one.ee_wrenches, rtol=1e-13, what="ee_wrenches")
    tau[2, 0] = np.nan
    with pytest.raises(ValueError, match="rows \\[2\\]"):
        cd.forward_dynamics_batch(s, [x.base_position for x in states],
                                  [x.base_quaternion for x in states],
                                  [x.base_twist for x in states], [x.q for x in states],
                                  [x.qd for x in states], tau, fb)


def test_nonfinite_inputs_are_rejected_by_the_kernels():
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    tau = np.zeros(system.n_joints)
    tau[3] = np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        cd.forward_dynamics(system, state, tau)
    with pytest.raises(ValueError, match="NaN or infinite"):
        cd.inverse_dynamics(system, state, tau)
    with pytest.raises(ValueError, match="shape"):
        cd.forward_dynamics(system, state, np.zeros(3))


def test_results_are_read_only():
    s = cd.examples.load()
    st = cd.close_chain(s, cd.State.at_rest(s))
    kin = cd.forward_kinematics(s, st)
    fd = cd.forward_dynamics(s, st, np.zeros(s.n_joints))
    inv = cd.inverse_dynamics(s, st, fd.qdd)
    X = np.tile(st.vector, (2, 1))
    n = s.n_joints
    batch = cd.forward_dynamics_batch(s, X[:, 0:3], X[:, 3:7], X[:, 7:13], X[:, 13:13 + n],
                                      X[:, 13 + n:], np.zeros((2, n)))
    for array in (kin.ee_poses, kin.closure_error, fd.qdd, fd.ee_wrenches, inv.tau,
                  inv.base_wrench, batch.qdd):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


def test_result_objects_print_and_compare_by_identity():
    """The packed results (a tuple of arrays underneath) print every field by name, and
    compare by identity: element-wise array equality has no single truth value."""
    s = cd.examples.load()
    bare = cd.System(replace(s.description, payload=None))
    st = cd.close_chain(s, cd.State.at_rest(s))
    kin, bare_kin = cd.forward_kinematics(s, st), cd.forward_kinematics(bare, st)
    fd = cd.forward_dynamics(s, st, np.zeros(s.n_joints))
    assert bare_kin.payload_pose is None and "payload_pose=None" in repr(bare_kin)
    np.testing.assert_array_equal(bare_kin.ee_poses, kin.ee_poses)
    for result in (kin, fd):
        text = repr(result)
        assert all(f"{name}=" in text for name in result._fields)
        assert result == result and result != type(result)(tuple(result))
    assert len({kin, fd}) == 2


def test_entry_points_receive_only_checked_arrays():
    """The API calls its hot kernels past Numba's per-call typing (:class:`coopdyn._jit.Entry`),
    which converts arguments without checking them. Every input form must therefore reach the
    kernel as the checked float64 C array: lists, float32, read-only and strided inputs give
    exactly the result of the plain array, and the kernel's own dispatcher agrees."""
    from coopdyn._jit import Entry
    from coopdyn._packed import slot
    from coopdyn.algorithms import constrained, forward

    s = cd.examples.load()
    st = cd.close_chain(s, cd.State.at_rest(s))
    rng = np.random.default_rng(5)
    tau = rng.normal(size=s.n_joints).astype(np.float32).astype(np.float64)
    read_only = tau.copy()
    read_only.flags.writeable = False
    fb = rng.normal(size=6)
    ref = cd.forward_dynamics(s, st, tau, base_wrench=fb)
    for form in (tau.tolist(), tau.astype(np.float32), read_only, np.repeat(tau, 2)[::2]):
        got = cd.forward_dynamics(s, st, form, base_wrench=np.repeat(fb, 3)[::3])
        np.testing.assert_array_equal(slot(got, 0), slot(ref, 0))
    f_int = rng.normal(size=(s.n_arms, 6))
    inv = cd.inverse_dynamics(s, st, ref.qdd, internal_wrenches=f_int)
    for form in (f_int.tolist(), np.asfortranarray(f_int)):
        got = cd.inverse_dynamics(s, st, np.repeat(ref.qdd, 2)[::2], internal_wrenches=form)
        np.testing.assert_array_equal(slot(got, 0), slot(inv, 0))
    # read-only inputs (other results, State fields) reach the kernels declared to only read
    # them (Entry(inputs=...)) without a copy, and give the writeable copy's result exactly
    writeable = ref.qdd.copy()
    moving = st.replace(qd=rng.normal(size=s.n_joints))
    f_e = inv.ee_wrenches
    for call in (lambda v: cd.inverse_dynamics(s, moving, v, internal_wrenches=f_e)[0],
                 lambda v: cd.rnea(s, moving, v, ee_wrenches=f_e),
                 lambda v: cd.aba(s, moving, v, base_wrench=ref.base_acc, ee_wrenches=f_e),
                 lambda v: cd.consistent_accelerations(s, moving, v[:6], qdd_preferred=v)):
        for a, b in zip(np.atleast_2d(*call(ref.qdd)), np.atleast_2d(*call(writeable))):
            np.testing.assert_array_equal(a, b)
    m = s.model
    args = (m.bodies, m.arms, m.system, st._buffer, tau, fb, np.zeros(0))
    outs = [np.empty(constrained.forward_layout(m.n_joints, m.n_arms)) for _ in range(3)]
    entry = Entry(forward.forward_state_into)
    entry.call(*args, outs[0])                       # binds the entry point
    entry.call(*args, outs[1])                       # and calls it
    forward.forward_state_into(*args, outs[2])       # through the dispatcher
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[1], outs[2])
    np.testing.assert_array_equal(outs[2], slot(ref, 0))


def test_base_rows_from_composites_equal_crba():
    """``consistent_accelerations`` takes the base rows of ``H`` from the composite inertias in
    ``C`` (``H_bb = Xᵀ I^c_0 X``, ``H_bq = Xᵀ I^c_i S_i``); they are CRBA's base rows."""
    from coopdyn.algorithms.cframe import c_frame_into
    from coopdyn.algorithms.consistent import base_inertia_rows_into
    from coopdyn.algorithms.kinematics import world_frames

    rng = np.random.default_rng(21)
    case = make_case(rng, random_description(rng, [7, 4, 5], base="light"))
    s, st = case.system, case.state
    m, n = s.model, s.n_joints
    Rb, pb = np.ascontiguousarray(st.base_rotation), st._arrays[0]
    Rw, pw, _, _ = world_frames(m.bodies, m.arms, st._arrays[3], Rb, pb)
    S, mass, h, Ib = np.empty((n, 6)), np.empty(n + 1), np.empty((n + 1, 3)), np.empty((n + 1, 3, 3))
    c_frame_into(m.bodies, m.system, Rb, pb, Rw, pw, S, mass, h, Ib)
    Hbb, Hbq = np.empty((6, 6)), np.empty((6, n))
    base_inertia_rows_into(m.bodies, Rb, S, mass, h, Ib, Hbb, Hbq)
    H = cd.mass_matrix(s, st)
    assert_rel(Hbb, H[:6, :6], rtol=1e-12, what="H_bb")
    assert_rel(Hbq, H[:6, 6:], rtol=1e-12, what="H_bq")
