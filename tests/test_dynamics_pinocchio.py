"""Dynamics against Pinocchio (Eq. 8–22): tree algorithms, the closed chain, inverse dynamics,
consistent accelerations and load distribution."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space

import coopdyn as cd
from tests.reference.pinocchio_dynamics import (
    carried_accelerations, centroidal_rows, closed_chain_kkt, generalized_force,
    payload_world_acceleration, tip_forces,
)
from tests.reference.pinocchio_closed import PinocchioConstrained
from tests.reference.pinocchio_model import build_reference
from tests.pinocchio_checks import fused_reference, pin_resultant
from tests.systems import CONFIGS, assert_rel, make_case, random_description, random_pose
from tests.urdf_cases import CASE_NAMES, build_case, describe, make_urdf_case, panda_arm, ur5_arm

GRAVITY = [False, True]
CASES = [(seed, cfg, g) for seed in range(2) for cfg in CONFIGS for g in GRAVITY]
IDS = [f"seed{s}-{'x'.join(map(str, c[0]))}-{c[1]}-p{c[2]}-{'g' if g else 'zg'}" for s, c, g in CASES]
URDF = [name for name in CASE_NAMES if not name.endswith("free")]


@pytest.fixture(params=CASES + [("urdf", name, True) for name in URDF],
                ids=IDS + [f"urdf-{name}" for name in URDF])
def case(request, tmp_path):
    seed, config, gravity = request.param
    if seed == "urdf":                       # Panda, UR5, mixed DH + URDF, random URDFs
        return build_case(config, seed=1, directory=tmp_path, gravity=gravity)
    joints, base, prismatic = config
    rng = np.random.default_rng(2000 + seed)
    desc = random_description(rng, joints, base=base, prismatic=prismatic, gravity=gravity)
    return make_case(rng, desc)


def _free_rates(case, seed):
    """The case's state with seeded random rates, *not* closure-consistent: the tree algorithms
    need no closure, and consistent rates can make velocity terms vanish (prismatic-only arms
    on a fixed base, say)."""
    rng = np.random.default_rng(seed)
    twist = rng.normal(size=6) if not case.system.fixed_base else np.zeros(6)
    return case.state.replace(base_twist=twist, qd=rng.normal(size=case.system.n_joints))


def _tree_reference(case, state=None):
    """Pinocchio model of the tree alone (no payload), same base pose, at ``state`` (default
    the case's)."""
    state = case.state if state is None else state
    desc = replace(case.system.description, payload=None)
    ref = build_reference(desc, base_pose=state.base_pose)
    q = ref.configuration(state.base_position, state.base_quaternion, state.q)
    v = ref.velocity(state.base_twist, state.qd)
    return ref, q, v


def _swap(x):
    """[a; b] halves swapped: coopdyn [ω; v] ↔ Pinocchio [v; ω]."""
    return np.concatenate([x[3:6], x[0:3]])


def test_mass_matrix_and_bias(case):
    state = _free_rates(case, 2)
    ref, q, v = _tree_reference(case, state)
    Hp = pin.crba(ref.model, ref.data, q)
    Hp = np.triu(Hp) + np.triu(Hp, 1).T
    P = np.eye(ref.nv)
    if ref.floating:
        P[:6, :6] = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
    assert_rel(cd.mass_matrix(case.system, state), P @ Hp @ P, what="H")
    nle = pin.nonLinearEffects(ref.model, ref.data, q, v)
    # C is quadratic in v (plus gravity): relative to the size of its terms
    scale = max(np.abs(nle).max(), np.abs(Hp).max() * np.abs(v).max() ** 2)
    assert_rel(cd.nonlinear_effects(case.system, state), P @ nle, scale=scale, what="C")


def test_rnea_and_aba_with_ee_wrenches(case):
    rng = np.random.default_rng(3)
    n, m = case.system.n_joints, case.system.n_arms
    qdd = rng.normal(size=n)
    base_acc = rng.normal(size=6) if not case.system.fixed_base else None
    f_e = rng.normal(size=(m, 6)) * 5.0
    state = _free_rates(case, 4)
    fb, tau = cd.rnea(case.system, state, qdd, base_acc, ee_wrenches=f_e)
    ref, q, v = _tree_reference(case, state)
    fext = tip_forces(ref, q, f_e)
    a = np.concatenate([_swap(base_acc), qdd]) if ref.floating else qdd
    tau_pin = pin.rnea(ref.model, ref.data, q, v, a, fext)
    assert_rel(tau, tau_pin[ref.nb:], what="rnea τ")
    if ref.floating:
        assert_rel(fb, _swap(tau_pin[:6]), what="rnea base wrench")
    # ABA with the same wrenches inverts RNEA; Pinocchio's aba agrees
    ab, qdd2 = cd.aba(case.system, state, tau, fb, ee_wrenches=f_e)
    assert_rel(qdd2, qdd, what="aba ∘ rnea")
    a_pin = pin.aba(ref.model, ref.data, q, v, tau_pin, fext)
    assert_rel(qdd2, a_pin[ref.nb:], what="aba vs Pinocchio")
    if ref.floating:
        assert_rel(ab, _swap(a_pin[:6]), what="aba base acc")
        assert_rel(ab, base_acc, what="aba base acc round trip")


def _pin_closed(case, tau, base_wrench):
    return closed_chain_kkt(case.ref, case.pin_q, case.pin_v,
                            generalized_force(case.ref, base_wrench, tau))


def test_forward_dynamics_against_kkt(case):
    rng = np.random.default_rng(4)
    n = case.system.n_joints
    tau = rng.normal(size=n) * 5.0
    fb = rng.normal(size=6) * 20.0 if not case.system.fixed_base else np.zeros(6)
    fd = cd.forward_dynamics(case.system, case.state, tau, base_wrench=fb)
    a, lam = _pin_closed(case, tau, fb)
    base_acc, qdd, _ = case.ref.split_velocity(a)
    assert_rel(fd.qdd, qdd, what="qdd")
    if not case.system.fixed_base:
        assert_rel(fd.base_acc, base_acc, what="base acc")
    assert_rel(fd.payload_acc, payload_world_acceleration(case.ref, case.pin_q, case.pin_v, a),
               what="payload acc")
    # the generalized forces of the grasp wrenches are unique; the wrenches themselves only
    # when the grasps do not over-constrain the arms
    Jb, Jq = cd.ee_jacobians(case.system, case.state)
    J = np.hstack([Jb, Jq])
    W = cd.grasp_map(case.system, case.state)
    scale = np.abs(lam).max()
    assert_rel(J.T @ fd.ee_wrenches.ravel(), J.T @ lam.ravel(), scale=scale * np.abs(J).max(),
               what="Jᵀ f_e")
    assert_rel(W.T @ fd.ee_wrenches.ravel(), W.T @ lam.ravel(), scale=scale, what="Wᵀ f_e")
    assert_rel(pin_resultant(case, fd.ee_wrenches), pin_resultant(case, lam), scale=scale,
               what="payload wrench, summed by Pinocchio")
    # the grasp wrenches are unique iff Pinocchio's closure Jacobian has full row rank
    Jc = case.ref.closure_constraint_jacobian(case.pin_q)
    assert fd.regular == (np.linalg.matrix_rank(Jc, tol=1e-9) == Jc.shape[0])
    if fd.regular:
        assert_rel(fd.ee_wrenches, lam, what="ee wrenches")
    if not case.system.fixed_base:            # base_wrench None: free-floating
        free = cd.forward_dynamics(case.system, case.state, tau)
        a0, lam0 = _pin_closed(case, tau, np.zeros(6))
        base_acc0, qdd0, _ = case.ref.split_velocity(a0)
        assert_rel(free.qdd, qdd0, what="qdd, free-floating")
        assert_rel(free.base_acc, base_acc0, what="base acc, free-floating")
        assert_rel(free.payload_acc, payload_world_acceleration(
            case.ref, case.pin_q, case.pin_v, a0), what="payload acc, free-floating")


def test_a_stiff_four_arm_system_against_the_refined_kkt():
    """Two Pandas and two UR5s on a heavy base at 30 rad/s, under gravity: without refinement
    the reference KKT solve was itself off by 1e-9 in the torques it implies (found by a
    helper's fuzzing); refined, coopdyn agrees with it to 1e-12."""
    rng = np.random.default_rng(900)
    mount = lambda: random_pose(rng, 0.6)  # noqa: E731
    arms = [panda_arm("p0", mount()), ur5_arm("u0", mount(), random_pose(rng, 0.2)),
            panda_arm("p1", mount()), ur5_arm("u1", mount())]
    case = make_urdf_case(rng, describe(rng, arms, base="heavy", gravity=True), speed=30.0)
    tau = np.random.default_rng(2).normal(size=case.system.n_joints) * 5.0
    a, lam = _pin_closed(case, tau, np.zeros(6))
    _, qdd, _ = case.ref.split_velocity(a)
    assert_rel(cd.forward_dynamics(case.system, case.state, tau).qdd, qdd, what="qdd")
    inv = cd.inverse_dynamics(case.system, case.state, qdd, internal_wrenches=lam)
    assert_rel(inv.tau, tau, what="tau back from the reference's accelerations")


def test_forward_dynamics_against_constraint_dynamics(case):
    """Pinocchio's own constrained-dynamics algorithm (proximal, converged tightly)."""
    rng = np.random.default_rng(5)
    n = case.system.n_joints
    tau = rng.normal(size=n) * 5.0
    fb = rng.normal(size=6) * 20.0 if not case.system.fixed_base else np.zeros(6)
    ref = case.ref
    cms = ref.constraint_models()
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(ref.model, ref.data, cms, cds)
    settings = pin.ProximalSettings(1e-13, 1e-10, 1000)
    a = pin.constraintDynamics(ref.model, ref.data, case.pin_q, case.pin_v,
                               generalized_force(ref, fb, tau), cms, cds, settings)
    fd = cd.forward_dynamics(case.system, case.state, tau, base_wrench=fb)
    base_acc, qdd, _ = ref.split_velocity(a)
    assert_rel(fd.qdd, qdd, what="qdd vs constraintDynamics")
    if not case.system.fixed_base:
        assert_rel(fd.base_acc, base_acc, what="base acc vs constraintDynamics")


def test_forward_dynamics_against_the_fused_payload_model(case):
    """The benchmarks' peer: the payload fixed to arm 0's last link, one constraint per other
    arm (proximal iterations for the over-constrained cases, as above)."""
    rng = np.random.default_rng(7)
    n = case.system.n_joints
    tau = rng.normal(size=n) * 5.0
    fb = rng.normal(size=6) * 20.0 if not case.system.fixed_base else np.zeros(6)
    peer = PinocchioConstrained.build(case.system, case.state, tau, fuse_payload=True)
    assert peer.ref.nv == (0 if case.system.fixed_base else 6) + n
    assert len(peer.cmodels) == (case.system.n_arms - 1 if case.system.has_payload else 0)
    peer.prox = pin.ProximalSettings(1e-13, 1e-10, 1000)
    a = peer.forward(tau=generalized_force(peer.ref, fb, tau))
    fd = cd.forward_dynamics(case.system, case.state, tau, base_wrench=fb)
    base_acc, qdd = peer.split(a)
    assert_rel(fd.qdd, qdd, rtol=1e-9, what="qdd vs constraintDynamics (payload fused)")
    if not case.system.fixed_base:
        assert_rel(fd.base_acc, base_acc, rtol=1e-9, what="base acc (payload fused)")


def test_inverse_dynamics_round_trip(case):
    """forward_dynamics(inverse_dynamics(q̈)) == q̈, free-floating and free-flying.

    With the forward solution's own squeeze requested, inverse dynamics gives back the
    very torques and wrenches (the map τ → (q̈, f_e) is one-to-one for regular grasps).
    """
    rng = np.random.default_rng(6)
    n = case.system.n_joints
    tau = rng.normal(size=n) * 5.0
    fd = cd.forward_dynamics(case.system, case.state, tau)
    idf = cd.inverse_dynamics(case.system, case.state, fd.qdd)          # free-floating
    assert_rel(idf.closure_residual, np.zeros_like(idf.closure_residual),
               scale=max(1.0, np.abs(fd.qdd).max()), what="closure residual")
    back = cd.forward_dynamics(case.system, case.state, idf.tau)
    assert_rel(back.qdd, fd.qdd, what="FD ∘ ID (free-floating)")
    if fd.regular:
        same = cd.inverse_dynamics(case.system, case.state, fd.qdd, internal_wrenches=fd.ee_wrenches)
        assert_rel(same.ee_wrenches, fd.ee_wrenches, what="ID reproduces FD wrenches")
        assert_rel(same.tau, tau, scale=np.abs(tau).max(), what="ID ∘ FD τ")
    if not case.system.fixed_base:
        assert_rel(idf.base_acc, fd.base_acc, what="base acc solved")
        assert_rel(idf.base_wrench, np.zeros(6), scale=max(1.0, np.abs(idf.tau).max()),
                   what="free-floating base wrench")
        # free-flying: prescribe a base acceleration, get the thruster wrench back
        fb = rng.normal(size=6) * 20.0
        fly = cd.forward_dynamics(case.system, case.state, rng.normal(size=n), base_wrench=fb)
        idy = cd.inverse_dynamics(case.system, case.state, fly.qdd, base_acc=fly.base_acc)
        assert_rel(idy.base_wrench, fb, what="free-flying base wrench")
        back = cd.forward_dynamics(case.system, case.state, idy.tau, base_wrench=idy.base_wrench)
        assert_rel(back.qdd, fly.qdd, what="FD ∘ ID (free-flying)")


def test_internal_wrenches_change_forces_not_motion(case):
    rng = np.random.default_rng(7)
    n, m = case.system.n_joints, case.system.n_arms
    fd = cd.forward_dynamics(case.system, case.state, rng.normal(size=n))
    plain = cd.inverse_dynamics(case.system, case.state, fd.qdd)
    squeeze = rng.normal(size=(m, 6)) * 30.0
    sq = cd.inverse_dynamics(case.system, case.state, fd.qdd, internal_wrenches=squeeze)
    W = cd.grasp_map(case.system, case.state)
    assert_rel(W.T @ sq.ee_wrenches.ravel(), W.T @ plain.ee_wrenches.ravel(), rtol=1e-9,
               scale=np.abs(sq.ee_wrenches).max(), what="same payload wrench")
    internal = cd.internal_wrenches(case.system, case.state, sq.ee_wrenches)
    expected = cd.internal_wrenches(case.system, case.state, squeeze)
    assert_rel(internal, expected, scale=np.abs(squeeze).max(), what="squeeze delivered")
    if m > 1:
        assert np.abs(sq.tau - plain.tau).max() > 1e-6
    back = cd.forward_dynamics(case.system, case.state, sq.tau)
    assert_rel(back.qdd, fd.qdd, what="motion unchanged")
    if m > 1 and all(n_j >= 6 for n_j in (s.stop - s.start for s in map(case.system.joint_slice, range(m)))):
        assert_rel(back.ee_wrenches, sq.ee_wrenches, what="FD sees the squeeze")


def test_crba_columns_equal_rnea(case):
    n = case.system.n_joints
    nb = 0 if case.system.fixed_base else 6
    H = cd.mass_matrix(case.system, case.state)
    rest = case.state.replace(qd=np.zeros(n), base_twist=np.zeros(6))
    g_free = replace(case.system.description, gravity=(0.0, 0.0, 0.0))
    sys0 = cd.System(g_free)
    for k in range(nb + n):
        e = np.zeros(nb + n)
        e[k] = 1.0
        fb, tau = cd.rnea(sys0, rest, e[nb:], e[:6] if nb else None)
        col = np.concatenate([fb, tau]) if nb else tau
        assert_rel(col, H[:, k], what=f"H column {k}")


# -- inverse dynamics, consistent accelerations, load distribution against Pinocchio -------

def _mount_reaction(case, qdd, ee_wrenches) -> np.ndarray:
    """The wrench the mount applies to a fixed base (base frame, at its origin): Pinocchio's
    RNEA of the tree with the grasp reactions on the tips, the joint wrenches into every arm
    summed."""
    ref, q, v = _tree_reference(case)
    fext = tip_forces(ref, q, ee_wrenches)
    pin.rnea(ref.model, ref.data, q, v, qdd, fext)
    F = pin.Force.Zero()
    for ids in ref.arm_joint_ids:
        F += ref.data.oMi[ids[0]].act(ref.data.f[ids[0]])
    F = pin.SE3(case.state.base_rotation, case.state.base_position).actInv(F)
    return np.concatenate([F.angular, F.linear])


def test_inverse_dynamics_against_pinocchio(case):
    """Inverse dynamics of the motion Pinocchio's KKT gives for some ``τ``, with its
    multipliers ``λ`` as the requested squeeze, returns that ``τ`` and ``λ`` (the least-norm
    part plus the null-space part of ``λ`` is ``λ``, over-constrained or not), the payload
    acceleration, and per base mode the solved base acceleration, the thrust that drives the
    given one, or (fixed) the mount reaction."""
    rng = np.random.default_rng(8)
    s, st, ref = case.system, case.state, case.ref
    tau = rng.normal(size=s.n_joints) * 5.0
    thrust = rng.normal(size=6) * 20.0
    if s.fixed_base:
        modes = [("fixed", np.zeros(6), lambda ab, fb: {})]
    else:
        modes = [("free-floating", np.zeros(6), lambda ab, fb: {}),
                 ("free-flying", thrust, lambda ab, fb: {"base_acc": ab}),
                 ("known thrust", thrust, lambda ab, fb: {"base_wrench": fb})]
    for mode, fb, given in modes:
        a, lam = _pin_closed(case, tau, fb)
        base_acc, qdd, _ = ref.split_velocity(a)
        inv = cd.inverse_dynamics(s, st, qdd, internal_wrenches=lam, **given(base_acc, fb))
        assert_rel(inv.tau, tau, what=f"τ ({mode})")
        assert_rel(inv.ee_wrenches, lam, what=f"ee wrenches ({mode})")
        assert_rel(inv.payload_acc, payload_world_acceleration(ref, case.pin_q, case.pin_v, a),
                   what=f"payload acc ({mode})")
        assert_rel(inv.closure_residual, np.zeros((s.n_arms, 6)),
                   scale=max(1.0, np.abs(qdd).max()), what=f"closure residual ({mode})")
        if s.fixed_base:
            assert_rel(inv.base_wrench, _mount_reaction(case, qdd, lam), what="mount reaction")
        else:
            assert_rel(inv.base_acc, base_acc, what=f"base acc ({mode})")
            assert_rel(inv.base_wrench, fb, scale=np.abs(thrust).max(), what=f"base wrench ({mode})")


def test_inverse_dynamics_of_an_inconsistent_motion(case):
    """A ``q̈`` that breaks the closure: the payload rides on arm 0, the closure residual is the
    EE acceleration relative to the payload's grasp point, the free-floating base acceleration
    keeps the momentum rate equal to gravity; all from Pinocchio's model with the payload on
    arm 0."""
    rng = np.random.default_rng(9)
    s, st = case.system, case.state
    qdd = rng.normal(size=s.n_joints)
    fref, fq = fused_reference(case)
    fv = fref.velocity(st.base_twist, st.qd)
    given = {}
    if s.fixed_base:
        a = qdd
    else:
        Ag, dh0, _, mass = centroidal_rows(fref, fq, fv)
        gravity = np.concatenate([mass * np.array(s.description.gravity), np.zeros(3)])
        floating = np.linalg.solve(Ag[:, :6], gravity - dh0 - Ag[:, 6:] @ qdd)   # Pinocchio order
        inv = cd.inverse_dynamics(s, st, qdd)
        assert_rel(inv.base_acc, np.concatenate([floating[3:], floating[:3]]),
                   what="free-floating base acc of an inconsistent q̈")
        base_acc = rng.normal(size=6)
        given = {"base_acc": base_acc}
        a = np.concatenate([base_acc[3:], base_acc[:3], qdd])
    inv = cd.inverse_dynamics(s, st, qdd, **given)
    residual, a_o = carried_accelerations(fref, fq, fv, a)
    if s.n_arms > 1:
        assert np.abs(residual).max() > 1e-3          # really inconsistent
    assert_rel(inv.closure_residual, residual, scale=max(1.0, np.abs(residual).max()),
               what="closure residual")
    assert_rel(inv.payload_acc, a_o, what="payload acc carried by arm 0")


def _pin_consistent(case, a_o, pref, base_acc=None, base_wrench=None):
    """Pinocchio's answer to ``consistent_accelerations``: the ``a`` nearest ``q̈_pref`` in its
    joints among those with closure (``J_c a = −J̇_c v``), the payload acceleration ``a_o``,
    and the base mode (free-flying: ``base_acc``; else momentum rate = gravity + thrust).
    Returns ``(base_acc [ω̇; v̇] body, qdd)``."""
    ref, q, v = case.ref, case.pin_q, case.pin_v
    nv, nb, n = ref.nv, ref.nb, ref.n_joints
    rows, rhs = [], []
    Jc = ref.closure_constraint_jacobian(q)
    pin.forwardKinematics(ref.model, ref.data, q, v, np.zeros(nv))
    pin.updateFramePlacements(ref.model, ref.data)
    bias = [pin.getFrameClassicalAcceleration(ref.model, ref.data, fe, pin.LOCAL_WORLD_ALIGNED).vector
            - pin.getFrameClassicalAcceleration(ref.model, ref.data, fg, pin.LOCAL_WORLD_ALIGNED).vector
            for fe, fg in zip(ref.ee_frames, ref.grasp_frames)]
    rows.append(Jc)
    rhs.append(-np.concatenate(bias))
    k = nb + n                           # payload: local [v̇; ω̇] from world [ω̇; a_com]
    R = case.payload_pose[:3, :3]
    vl, wl = v[k:k + 3], v[k + 3:k + 6]
    rows.append(np.eye(nv)[k:k + 6])
    rhs.append(np.concatenate([R.T @ a_o[3:] - np.cross(wl, vl), R.T @ a_o[:3]]))
    if nb and base_acc is not None:
        rows.append(np.eye(nv)[:6])
        rhs.append(np.concatenate([base_acc[3:], base_acc[:3]]))
    elif nb:
        Ag, dh0, com, mass = centroidal_rows(ref, q, v)
        f, n_c = mass * np.array(case.system.description.gravity), np.zeros(3)
        if base_wrench is not None:
            Rb, pb = case.state.base_rotation, case.state.base_position
            thrust = Rb @ base_wrench[3:]
            f, n_c = f + thrust, Rb @ base_wrench[:3] + np.cross(pb - com, thrust)
        rows.append(Ag)
        rhs.append(np.concatenate([f, n_c]) - dh0)
    C, d = np.vstack(rows), np.concatenate(rhs)
    w = 1.0 / np.abs(C).max(axis=1)      # equilibrated rows: heavy bases give large momentum rows
    C, d = C * w[:, None], d * w
    a = np.linalg.lstsq(C, d, rcond=1e-12)[0]
    N = null_space(C, rcond=1e-10)
    if N.shape[1]:
        a = a + N @ np.linalg.lstsq(N[nb:k], pref - a[nb:k], rcond=1e-12)[0]
    base, qdd, _ = ref.split_velocity(a)
    return base, qdd


def test_consistent_accelerations_against_pinocchio(case):
    """``consistent_accelerations`` with ``qdd_preferred`` in every base mode, for a payload
    acceleration the arms can give (Pinocchio's KKT motion under some torque): Pinocchio's
    least-squares solution of the same conditions. Case seed1-6-light (one 6R arm, cond(J*)
    = 1.4e4) failed this at 1.7e-9 while coopdyn solved the normal equations (error ∝ cond²)."""
    rng = np.random.default_rng(10)
    s, st = case.system, case.state
    tau = rng.normal(size=s.n_joints) * 5.0
    pref = rng.normal(size=s.n_joints)
    thrust = rng.normal(size=6) * 20.0
    modes = [("fixed" if s.fixed_base else "free-floating", np.zeros(6), {})]
    if not s.fixed_base:
        modes += [("free-flying", thrust, None), ("known thrust", thrust, {"base_wrench": thrust})]
    for mode, fb, given in modes:
        a, _ = _pin_closed(case, tau, fb)
        a_o = payload_world_acceleration(case.ref, case.pin_q, case.pin_v, a)
        if given is None:                               # free-flying: that motion's base acc
            given = {"base_acc": case.ref.split_velocity(a)[0]}
        qdd, base_acc = cd.consistent_accelerations(s, st, a_o, qdd_preferred=pref, **given)
        base_pin, qdd_pin = _pin_consistent(case, a_o, pref, **given)
        assert_rel(qdd, qdd_pin, what=f"qdd ({mode})")
        if not s.fixed_base:
            assert_rel(base_acc, base_pin, what=f"base acc ({mode})")


def test_load_distribution_is_the_least_norm_in_its_metric(case):
    """``load_distribution`` is the least ``‖f‖_Q`` (``Q = diag(1/ℓ², 1)`` per grasp, ``ℓ²``
    the mean squared grasp offset, at least (1 cm)²; :mod:`coopdyn.algorithms.distribution`)
    with the Pinocchio resultant ``f_o``: an independent minimum-norm least-squares solve in
    ``g = Q^½ f``; the internal part is the ``Q``-orthogonal complement; a squeeze adds
    exactly that part."""
    rng = np.random.default_rng(11)
    s, st = case.system, case.state
    m = s.n_arms
    Wt = np.column_stack([pin_resultant(case, e.reshape(m, 6)) for e in np.eye(6 * m)])
    ref = case.ref                        # placements from pin_resultant's forward kinematics
    com = ref.data.oMi[ref.payload_joint].translation
    l2 = max(np.mean([np.sum((ref.data.oMf[f].translation - com) ** 2) for f in ref.ee_frames]),
             0.01 ** 2)                                       # at least 1 cm (the documented floor)
    root = np.tile([np.sqrt(l2)] * 3 + [1.0] * 3, m)          # Q^-½
    B = Wt * root                                             # Wᵀ Q^-½: g ↦ f_o
    f_o = rng.normal(size=6) * 10.0
    least = root * np.linalg.lstsq(B, f_o, rcond=1e-12)[0]
    assert_rel(cd.load_distribution(s, st, f_o).ravel(), least, what="least-norm distribution")
    squeeze = rng.normal(size=(m, 6)) * 10.0
    g = squeeze.ravel() / root
    internal = root * (g - np.linalg.lstsq(B, B @ g, rcond=1e-12)[0])
    assert_rel(cd.internal_wrenches(s, st, squeeze).ravel(), internal,
               scale=np.abs(squeeze).max(), what="internal part")
    assert_rel(cd.load_distribution(s, st, f_o, internal_wrenches=squeeze).ravel(),
               least + internal, scale=np.abs(squeeze).max(), what="least norm plus the squeeze")
