"""Dynamics against Pinocchio (Eq. 8–22): tree algorithms and the closed chain."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import coopdyn as cd
from tests.reference.pinocchio_dynamics import (
    closed_chain_kkt, generalized_force, payload_world_acceleration, tip_forces,
)
from tests.reference.pinocchio_closed import PinocchioConstrained
from tests.reference.pinocchio_model import build_reference
from tests.systems import CONFIGS, assert_rel, make_case, random_description
from tests.urdf_cases import CASE_NAMES, build_case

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


def _tree_reference(case):
    """Pinocchio model of the tree alone (no payload), same base pose."""
    desc = replace(case.system.description, payload=None)
    ref = build_reference(desc, base_pose=case.state.base_pose)
    q = ref.configuration(case.state.base_position, case.state.base_quaternion, case.state.q)
    v = ref.velocity(case.state.base_twist, case.state.qd)
    return ref, q, v


def _swap(x):
    """[a; b] halves swapped: coopdyn [ω; v] ↔ Pinocchio [v; ω]."""
    return np.concatenate([x[3:6], x[0:3]])


def test_mass_matrix_and_bias(case):
    ref, q, v = _tree_reference(case)
    Hp = pin.crba(ref.model, ref.data, q)
    Hp = np.triu(Hp) + np.triu(Hp, 1).T
    P = np.eye(ref.nv)
    if ref.floating:
        P[:6, :6] = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
    assert_rel(cd.mass_matrix(case.system, case.state), P @ Hp @ P, what="H")
    nle = pin.nonLinearEffects(ref.model, ref.data, q, v)
    # C is quadratic in v (plus gravity): relative to the size of its terms
    scale = max(np.abs(nle).max(), np.abs(Hp).max() * (np.abs(v).max() ** 2 + 1e-6))
    assert_rel(cd.nonlinear_effects(case.system, case.state), P @ nle, scale=scale, what="C")


def test_rnea_and_aba_with_ee_wrenches(case):
    rng = np.random.default_rng(3)
    n, m = case.system.n_joints, case.system.n_arms
    qdd = rng.normal(size=n)
    base_acc = rng.normal(size=6) if not case.system.fixed_base else None
    f_e = rng.normal(size=(m, 6)) * 5.0
    fb, tau = cd.rnea(case.system, case.state, qdd, base_acc, ee_wrenches=f_e)
    ref, q, v = _tree_reference(case)
    fext = tip_forces(ref, q, f_e)
    a = np.concatenate([_swap(base_acc), qdd]) if ref.floating else qdd
    tau_pin = pin.rnea(ref.model, ref.data, q, v, a, fext)
    assert_rel(tau, tau_pin[ref.nb:], what="rnea τ")
    if ref.floating:
        assert_rel(fb, _swap(tau_pin[:6]), what="rnea base wrench")
    # ABA with the same wrenches inverts RNEA; Pinocchio's aba agrees
    ab, qdd2 = cd.aba(case.system, case.state, tau, fb, ee_wrenches=f_e)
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
    rank = np.linalg.matrix_rank(J if not case.system.fixed_base else Jq, tol=1e-9)
    assert fd.regular == (rank == J.shape[0] or case.system.fixed_base and fd.regular)
    if fd.regular:
        assert_rel(fd.ee_wrenches, lam, what="ee wrenches")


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
    assert_rel(fd.qdd, qdd, rtol=1e-8, what="qdd vs constraintDynamics")
    if not case.system.fixed_base:
        assert_rel(fd.base_acc, base_acc, rtol=1e-8, what="base acc vs constraintDynamics")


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
        assert_rel(idy.base_wrench, fb, rtol=1e-8, what="free-flying base wrench")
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
    assert_rel(back.qdd, fd.qdd, rtol=1e-8, what="motion unchanged")
    if m > 1 and all(n_j >= 6 for n_j in (s.stop - s.start for s in map(case.system.joint_slice, range(m)))):
        assert_rel(back.ee_wrenches, sq.ee_wrenches, rtol=1e-8, what="FD sees the squeeze")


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
