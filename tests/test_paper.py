"""The paper layer (coopdyn.paper, Eq. 1–22 in composite-matrix form) against Pinocchio.

Every quantity is compared with an independent Pinocchio model built from the same
description (tests/reference), at 1e-9 relative, on seeded random systems: 1–4 arms,
revolute and prismatic joints, light, heavy and fixed bases, gravity on and off.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest

import coopdyn as cd
from coopdyn import paper
from coopdyn.algorithms.crba import crba
from coopdyn.algorithms.kinematics import forward_kinematics
from coopdyn.paper.composite import blk
from tests import paper_helpers as ph
from tests.reference.pinocchio_dynamics import pinocchio_momentum
from tests.systems import CONFIGS, assert_rel, make_case, random_description

CASES = [(seed, tuple(j), base, pr, grav) for seed in range(2) for (j, base, pr) in CONFIGS
         for grav in (False, True)]
IDS = [f"s{s}-{'x'.join(map(str, j))}-{b}-p{p}-{'g' if g else 'nog'}" for s, j, b, p, g in CASES]

# Grasps by arms with fewer than six joints: the closed chain keeps few or no internal
# degrees of freedom, and for (2, 3) and (1, 2, 7, 4) the grasp constraints are redundant,
# so that the EE wrenches are not unique (the paper form takes the minimum norm).
OVER = [(3, (3, 4), "light", 0.3, True), (4, (3, 4), "fixed", 0.3, True),
        (5, (2, 3), "light", 0.5, True), (6, (2, 3), "fixed", 0.0, False),
        (7, (1, 2, 7, 4), "heavy", 0.5, True)]
OVER_IDS = [f"s{s}-{'x'.join(map(str, j))}-{b}" for s, j, b, _, _ in OVER]


@lru_cache(maxsize=None)
def _case(seed, joints, base, prismatic, gravity, payload=True):
    rng = np.random.default_rng(4000 + seed)
    desc = random_description(rng, list(joints), base=base, prismatic=prismatic,
                              gravity=gravity, payload=payload)
    case = make_case(rng, desc)
    return case, paper.composite_matrices(case.system, case.state)


@pytest.fixture(params=CASES, ids=IDS)
def case(request):
    return _case(*request.param)


@pytest.fixture(params=OVER, ids=OVER_IDS)
def over(request):
    return _case(*request.param)


def _rng(case):
    return np.random.default_rng(int(abs(case.state.q[0]) * 1e6) % 2**32)


def _inputs(case, cm):
    """Random joint torques (n,), base wrench (6,) and EE wrenches (m, 6)."""
    rng = _rng(case)
    return rng.normal(size=cm.n) * 5.0, rng.normal(size=6) * 20.0, rng.normal(size=(cm.m, 6)) * 3.0


def _pin_fext(case, cm, base_wrench, ee_wrenches):
    """Pinocchio external forces (local joint frames): f_b on the base, −f_e on each EE."""
    ref = case.ref
    fext = pin.StdVec_Force()
    for _ in range(ref.model.njoints):
        fext.append(pin.Force.Zero())
    if ref.floating:
        fext[1] = ph.pin_force(base_wrench)
    on_links = -cm.D @ paper.ee_wrenches_to_paper(cm, ee_wrenches)   # the payload pushes back
    for j, jid in enumerate(ref.last_joints):
        last = int(case.system.model.arms[j]["last"])
        fext[jid] = fext[jid] + ph.pin_force(on_links[blk(last)])
    return fext


def _aba(case, cm, tau, base_wrench, ee_wrenches):
    ref = case.ref
    a = pin.aba(ref.model, ref.data, case.pin_q, case.pin_v, ph.pin_tau(ref, tau),
                _pin_fext(case, cm, base_wrench, ee_wrenches))
    return ref.split_velocity(a)[:2]


# -- composite matrices: kinematics (Eq. 1–4) --------------------------------------------

def test_structure(case):
    case, cm = case
    N, m = cm.N, cm.m
    assert cm.X.shape == (6 * N, 6 * N) and cm.X_b.shape == (6 * N, 6)
    assert cm.Phi.shape == (6 * N, N) and cm.D.shape == (6 * N, 6 * m)
    arm = case.system.model.bodies["arm"]
    for i in range(N):
        for k in range(N):
            if k > i or arm[i] != arm[k]:
                assert not cm.X[blk(i), blk(k)].any(), "X is block lower triangular per arm"
    if cm.has_payload:
        assert cm.W.shape == (6 * m, 6)


def test_link_velocities(case):
    case, cm = case
    pin.forwardKinematics(case.ref.model, case.ref.data, case.pin_q, case.pin_v)
    V = cm.X_b @ cm.V_b + cm.X @ cm.Phi @ cm.qd                       # Eq. 2
    assert_rel(V, ph.link_motion(case.ref, case.ref.data.v), what="V = X_b V_b + X Φ q̇")
    assert_rel(cm.V, V, what="cm.V")


def test_link_velocities_with_xi(case):
    case, _ = case
    xi = _rng(case).normal(size=(case.system.n_joints, 6))
    cm = paper.composite_matrices(case.system, case.state, xi=xi)
    assert_rel(cm.V.reshape(-1, 6),
               cd.link_velocities(case.system, case.state, prescribed_motion=xi), what="V with ξ")
    assert_rel(cm.ee_twists.reshape(-1, 6),
               cd.ee_twists(case.system, case.state, prescribed_motion=xi), what="v_e with ξ")


def test_link_accelerations(case):
    """V̇ = X_b V̇_b + Ẋ_b V_b + X Φ q̈ + ζ (Eq. 8's line) against Pinocchio's data.a."""
    case, cm = case
    ref = case.ref
    a = _rng(case).normal(size=ref.nv)
    pin.forwardKinematics(ref.model, ref.data, case.pin_q, case.pin_v, a)
    Vb_dot, qdd, _ = ref.split_velocity(a)
    Vdot = cm.X_b @ Vb_dot + cm.Xdot_b @ cm.V_b + cm.X @ cm.Phi @ qdd + cm.zeta
    assert_rel(Vdot, ph.link_motion(ref, ref.data.a), what="V̇")


def test_ee_jacobians(case):
    """Eq. 3–4: J_b, J_q in world coordinates at each EE origin."""
    case, cm = case
    ref = case.ref
    for j, f in enumerate(ref.ee_frames):
        J = ref.coopdyn_columns(ref.motion_rows(
            pin.computeFrameJacobian(ref.model, ref.data, case.pin_q, f, pin.LOCAL_WORLD_ALIGNED)))
        if ref.floating:
            assert_rel(cm.J_b[blk(j)], J[:, :6], what=f"J_b {j}")
        assert_rel(cm.J_q[blk(j)], J[:, ref.nb:], what=f"J_q {j}")
    Jb, Jq = cd.ee_jacobians(case.system, case.state)
    assert_rel(cm.J_b, Jb, what="J_b vs coopdyn")
    assert_rel(cm.J_q, Jq, what="J_q vs coopdyn")


def test_payload_kinematics(case):
    case, cm = case
    if not cm.has_payload:
        pytest.skip("no payload")
    assert_rel(cm.v_o, cd.payload_twist(case.system, case.state), what="v_o")
    assert_rel(cm.W @ cm.v_o, cm.ee_twists, what="v_e = W v_o (Eq. 16)")


# -- inertia (Eq. 12–15) -----------------------------------------------------------------

def test_inertia(case):
    case, cm = case
    H_pin = ph.tree_inertia(case.ref, case.pin_q)
    nb = case.ref.nb
    H_qq = cm.Phi.T @ cm.X.T @ cm.M_q @ cm.X @ cm.Phi
    assert_rel(H_qq, H_pin[nb:, nb:], what="Φᵀ Xᵀ M_q X Φ")
    m = case.system.model
    E, r, *_ = forward_kinematics(m.bodies, m.arms, np.ascontiguousarray(case.state.q),
                                  case.state.base_rotation,
                                  np.ascontiguousarray(case.state.base_position))
    H_cd = crba(m.bodies, m.system, E, r)
    if nb:
        H_bq = paper.coupling_matrix(cm).T
        H = np.block([[paper.base_inertia(cm), H_bq], [H_bq.T, H_qq]])
        assert_rel(H, H_pin, what="tree H")
    else:
        H = H_qq
    assert_rel(H, H_cd, what="tree H vs coopdyn crba")


def test_reduced_inertia(case):
    case, cm = case
    H = ph.tree_inertia(case.ref, case.pin_q)
    M = paper.reduced_inertia(cm)
    if case.ref.floating:
        expected = H[6:, 6:] - H[6:, :6] @ np.linalg.solve(H[:6, :6], H[:6, 6:])
        assert_rel(paper.reaction_matrix(cm), -np.linalg.solve(H[:6, :6], H[:6, 6:]),
                   what="reaction matrix")
        assert_rel(paper.coupling_matrix(cm), H[6:, :6], what="coupling matrix")
    else:
        expected = H
        assert not paper.reaction_matrix(cm).any()
    assert_rel(M, expected, what="Eq. 15 M")


# -- Eq. 12–15 against ABA with external forces ------------------------------------------

def test_eq15_against_aba(case):
    """q̈ from T − Jᵀ f_e = M q̈ + C and V̇_b from Eq. 12 for random T, f_b, f_e."""
    case, cm = case
    tau, f_b, f_w = _inputs(case, cm)
    red = paper.reduced_dynamics(cm, f_b)
    f_e = paper.ee_wrenches_to_paper(cm, f_w)
    qdd = np.linalg.solve(red.M, tau - red.C - red.J.T @ f_e)                # Eq. 15
    assert_rel(np.linalg.solve(red.M, tau - red.C - red.J_world.T @ f_w.ravel()), qdd,
               what="J_world pairs with world wrenches")
    base_exp, qdd_exp = _aba(case, cm, tau, f_b, f_w)
    assert_rel(qdd, qdd_exp, what="Eq. 15 q̈")
    Vb_dot = paper.base_acceleration(cm, qdd, f_e, f_b)
    assert_rel(Vb_dot, base_exp, scale=max(np.abs(base_exp).max(), 1e-12), what="Eq. 12 V̇_b")
    ref = case.ref
    a = np.zeros(ref.nv)
    a[:ref.nb] = np.concatenate([base_exp[3:], base_exp[:3]])[:ref.nb]
    a[ref.nb:ref.nb + cm.n] = qdd_exp
    pin.forwardKinematics(ref.model, ref.data, case.pin_q, case.pin_v, a)
    assert_rel(paper.link_accelerations(cm, qdd, f_e, f_b), ph.link_motion(ref, ref.data.a),
               what="Eq. 13 V̇ (slip 3)")


def test_eq15_J_is_the_payload_free_generalized_jacobian(case):
    """Eq. 15's J (world) is Eq. 7's J of the same tree without the payload."""
    case, cm = case
    bare = cd.System(replace(case.system.description, payload=None))
    assert_rel(paper.reduced_dynamics(cm).J_world, cd.generalized_jacobian(bare, case.state),
               what="Eq. 15 J")


# -- momentum and the generalized Jacobian (Eq. 5–8) -------------------------------------

def test_momentum(case):
    case, cm = case
    mm = paper.momentum_matrices(cm)
    assert_rel(mm.P, pinocchio_momentum(case.ref, case.pin_q, case.pin_v), what="Eq. 5 P")
    A_b, A_q = cd.momentum_matrix(case.system, case.state)
    if not cm.fixed_base:
        assert_rel(mm.A_b, A_b, what="A_b")
    assert_rel(mm.A_q, A_q, what="A_q")
    xi = _rng(case).normal(size=(cm.N, 6))
    cm_xi = paper.composite_matrices(case.system, case.state, xi=xi)
    assert_rel(paper.momentum_matrices(cm_xi).P,
               cd.momentum(case.system, case.state, prescribed_motion=xi), what="P with ξ")


def test_generalized_jacobian(case):
    case, cm = case
    gj = paper.generalized_jacobian(cm)
    assert_rel(gj.J, cd.generalized_jacobian(case.system, case.state), what="Eq. 7 J")
    if cm.fixed_base:                    # the base cannot move, whatever the momentum
        assert not gj.base_twist(np.eye(6), cm.qd, P0=np.ones(6)).any()
        return
    mm = paper.momentum_matrices(cm)
    P0 = pinocchio_momentum(case.ref, case.pin_q, case.pin_v)
    assert_rel(gj.base_twist(mm.A_b, cm.qd, P0=P0), cm.V_b, what="Eq. 6 V_b (slip 7)")
    xi = _rng(case).normal(size=6 * cm.N)
    cm_xi = paper.composite_matrices(case.system, case.state, xi=xi)
    gx = paper.generalized_jacobian(cm_xi)
    Vb = gx.base_twist(mm.A_b, cm.qd, xi)                           # zero momentum with ξ
    moved = cd.State(base_position=case.state.base_position,
                     base_quaternion=case.state.base_quaternion, base_twist=Vb,
                     q=case.state.q, qd=case.state.qd)
    assert_rel(cd.momentum(case.system, moved, prescribed_motion=xi.reshape(-1, 6)),
               np.zeros(6), scale=np.abs(mm.P).max() + 1.0, what="Eq. 6 with ξ")
    assert_rel(gx.J @ cm.qd + gx.k_o @ xi,
               cd.ee_twists(case.system, moved, prescribed_motion=xi.reshape(-1, 6)).ravel(),
               what="Eq. 7 with ξ")


def test_eq8_momentum_rate(case):
    """ᵇX_wᵀ f_b = A_b V̇_b + A_q q̈ + b_r at the paper FD solution (support wrench if fixed)."""
    case, cm = case
    tau, f_b, _ = _inputs(case, cm)
    fd = paper.forward_dynamics(cm, tau, f_b)
    mm = paper.momentum_matrices(cm)
    b_r = paper.momentum_bias(cm)
    rate = mm.A_b @ fd.base_acc + mm.A_q @ fd.qdd + b_r                     # Eq. 8
    if cm.fixed_base:
        f_b = paper.inverse_dynamics(cm, fd.qdd, fd.ee_wrenches).base_wrench
    assert_rel(rate, cm.X_bw.T @ f_b, scale=np.abs(rate).max() + np.abs(b_r).max(),
               what="Eq. 8")


# -- forward dynamics (Eq. 19–22) --------------------------------------------------------

def _scale_qdd(case, cm, tau, f_b, expected):
    """Relative scale for q̈: what the torques would produce without the payload."""
    free = _aba(case, cm, tau, f_b, np.zeros((cm.m, 6)))[1]
    return max(np.abs(expected).max(), np.abs(free).max())


def _check_fd(case, cm, fd, ref_result, tau, f_b, what):
    base, qdd, payload_acc, f_e = ref_result
    assert_rel(fd.qdd, qdd, scale=_scale_qdd(case, cm, tau, f_b, qdd), what=f"{what} q̈")
    if not cm.fixed_base:
        assert_rel(fd.base_acc, base, what=f"{what} base acceleration")
    if cm.has_payload:
        assert_rel(fd.payload_acc, payload_acc, scale=max(np.abs(payload_acc).max(), 1.0),
                   what=f"{what} payload acceleration")
        assert_rel(fd.ee_wrenches, f_e, what=f"{what} EE wrenches")


@pytest.mark.parametrize("free_flying", [False, True], ids=["floating", "flying"])
def test_forward_dynamics(case, free_flying):
    case, cm = case
    tau, f_b, _ = _inputs(case, cm)
    f_b = f_b if free_flying else np.zeros(6)
    fd = paper.forward_dynamics(cm, tau, f_b if free_flying else None)
    t = ph.pin_tau(case.ref, tau, f_b)
    _check_fd(case, cm, fd, ph.kkt_dynamics(case.ref, case.pin_q, case.pin_v, t), tau, f_b, "KKT")
    # Pinocchio's solver needs a full-rank constraint at μ = 0
    if cm.has_payload and fd.constraint_rank == 6 * cm.m:
        _check_fd(case, cm, fd, ph.constrained_dynamics(case.ref, case.pin_q, case.pin_v, t),
                  tau, f_b, "constraintDynamics")


def test_forward_dynamics_without_payload():
    for seed, (joints, base, pr) in enumerate(CONFIGS[:6]):
        case, cm = _case(seed, tuple(joints), base, pr, True, payload=False)
        tau, f_b, _ = _inputs(case, cm)
        fd = paper.forward_dynamics(cm, tau, f_b)
        base_exp, qdd_exp = _aba(case, cm, tau, f_b, np.zeros((cm.m, 6)))
        assert_rel(fd.qdd, qdd_exp, what="q̈ without payload")
        assert_rel(fd.base_acc, base_exp, scale=max(np.abs(base_exp).max(), 1e-12), what="V̇_b")
        assert not fd.ee_wrenches.any() and not fd.payload_acc.any()


def _motion_residuals(cm, fd, tau, f_b):
    """Residuals of Eq. 15, Eq. 12, Eq. 18 and the rigid-grasp acceleration constraint."""
    red = paper.reduced_dynamics(cm, f_b)
    f_e = paper.ee_wrenches_to_paper(cm, fd.ee_wrenches)
    r15 = red.M @ fd.qdd + red.C + red.J.T @ f_e - tau
    r12 = fd.base_acc - paper.base_acceleration(cm, fd.qdd, f_e, f_b)
    r18 = cm.M_o @ fd.payload_acc + cm.b_o - cm.W.T @ fd.ee_wrenches.ravel()
    rc = cm.W @ fd.payload_acc + cm.Wdot @ cm.v_o - paper.ee_accelerations(cm, fd.base_acc, fd.qdd)
    return r15, r12, r18, rc


def test_over_constrained_grasps(over):
    case, cm = over
    tau, f_b, _ = _inputs(case, cm)
    fd = paper.forward_dynamics(cm, tau, f_b)
    for r, what in zip(_motion_residuals(cm, fd, tau, f_b), ("Eq. 15", "Eq. 12", "Eq. 18",
                                                            "grasp acceleration")):
        assert np.abs(r).max() <= 1e-9 * (1.0 + np.abs(tau).max() + np.abs(f_b).max()), what
    t = ph.pin_tau(case.ref, tau, f_b)
    _check_fd(case, cm, fd, ph.kkt_dynamics(case.ref, case.pin_q, case.pin_v, t), tau, f_b,
              "KKT (minimum-norm)")


def test_over_constrained_cases_are_rank_deficient():
    """(2, 3) and (1, 2, 7, 4) grasps make Λ⁻¹ + W M_o⁻¹ Wᵀ singular: f_e is not unique."""
    for params in OVER[2:]:
        case, cm = _case(*params)
        fd = paper.forward_dynamics(cm, np.zeros(cm.n))
        assert fd.constraint_rank < 6 * cm.m, params


def test_motion_equations_hold(case):
    case, cm = case
    if not cm.has_payload:
        pytest.skip("no payload")
    tau, f_b, _ = _inputs(case, cm)
    fd = paper.forward_dynamics(cm, tau, f_b)
    scale = 1.0 + np.abs(tau).max() + np.abs(f_b).max() + np.abs(fd.ee_wrenches).max()
    for r, what in zip(_motion_residuals(cm, fd, tau, f_b), ("Eq. 15", "Eq. 12", "Eq. 18",
                                                            "grasp acceleration")):
        assert np.abs(r).max() <= 1e-9 * scale, what


# -- inverse dynamics (Eq. 8–18) ---------------------------------------------------------

@pytest.mark.parametrize("free_flying", [False, True], ids=["floating", "flying"])
def test_inverse_dynamics_identity(case, free_flying):
    case, cm = case
    tau, f_b, _ = _inputs(case, cm)
    f_b = f_b if free_flying and not cm.fixed_base else np.zeros(6)
    fd = paper.forward_dynamics(cm, tau, f_b)
    id_ = paper.inverse_dynamics(cm, fd.qdd, fd.ee_wrenches,
                                 base_acc=fd.base_acc if free_flying else None)
    assert_rel(id_.tau, tau, what="T")
    assert_rel(cm.Phi.T @ id_.link_forces, tau, what="T = Φᵀ f (Eq. 10)")
    f_e = paper.ee_wrenches_to_paper(cm, fd.ee_wrenches)
    assert_rel(paper.link_forces(cm, fd.qdd, f_e, id_.base_wrench), id_.link_forces,
               what="Eq. 14 f = Eq. 10 f")
    if not cm.fixed_base:
        assert_rel(id_.base_acc, fd.base_acc, what="V̇_b")
        assert_rel(id_.base_wrench, f_b, scale=max(np.abs(f_b).max(), 1.0), what="f_b")
    if cm.has_payload:
        assert_rel(id_.payload_acc, fd.payload_acc, scale=max(np.abs(fd.payload_acc).max(), 1.0),
                   what="payload acceleration (Eq. 18)")


def test_inverse_dynamics_against_rnea(case):
    """T and f_b for random q̈, V̇_b and f_e equal Pinocchio's RNEA with external forces."""
    case, cm = case
    ref = case.ref
    rng = _rng(case)
    _, _, f_w = _inputs(case, cm)
    a = rng.normal(size=ref.nv)
    Vb_dot, qdd, _ = ref.split_velocity(a)
    if not ref.floating:
        Vb_dot = None
    id_ = paper.inverse_dynamics(cm, qdd, f_w, base_acc=Vb_dot)
    fext = _pin_fext(case, cm, np.zeros(6), f_w)
    t = pin.rnea(ref.model, ref.data, case.pin_q, case.pin_v, a, fext)
    assert_rel(id_.tau, t[ref.nb:ref.nb + cm.n], what="T vs RNEA")
    if ref.floating:
        assert_rel(id_.base_wrench, np.concatenate([t[3:6], t[:3]]), what="f_b vs RNEA")
    else:    # the support wrench: the forces the root joints transmit, in the base frame
        F = pin.Force.Zero()
        for arm in ref.arm_joint_ids:
            F += ref.data.oMi[arm[0]].act(ref.data.f[arm[0]])
        F = pin.SE3(case.state.base_rotation, case.state.base_position).actInv(F)
        assert_rel(id_.base_wrench, np.concatenate([F.angular, F.linear]), what="support wrench")


def test_a_urdf_arms_paper_frames_are_its_link_frames_turned_by_link_R():
    """The paper's link frames have the joint axis as z; a URDF link need not (UR5's
    shoulder turns about y). ``link_R`` carries the one into the other, as documented."""
    from tests.urdf_cases import build_case
    case = build_case("ur5")
    R = case.system.model.bodies["link_R"]
    assert not np.allclose(R, np.eye(3))                # the case where the frames differ
    cm = paper.composite_matrices(case.system, case.state)
    V = cm.V.reshape(-1, 6)
    turned = np.concatenate([np.einsum("nij,nj->ni", R, V[:, :3]),
                             np.einsum("nij,nj->ni", R, V[:, 3:])], axis=1)
    assert_rel(turned, cd.link_velocities(case.system, case.state), what="link_R V")


def test_the_papers_functions_check_their_arguments():
    """Before: a scalar tau was broadcast, any 6m values were reshaped into wrenches, a NaN
    rcond dropped the grasps, and a state of the wrong size read past the joint arrays."""
    s = cd.examples.load()
    st = cd.close_chain(s, cd.State.at_rest(s))
    cm = paper.composite_matrices(s, st)
    n = s.n_joints
    bad = [(lambda: paper.forward_dynamics(cm, 1.0), r"tau must have shape \(14,\)"),
           (lambda: paper.forward_dynamics(cm, np.ones(n), rcond=np.nan), "rcond must be in"),
           (lambda: paper.reduced_dynamics(cm, 5.0), r"base_wrench must have shape \(6,\)"),
           (lambda: paper.inverse_dynamics(cm, np.zeros(n), np.arange(12.0).reshape(6, 2)),
            r"ee_wrenches must have shape \(2, 6\)"),
           (lambda: paper.inverse_dynamics(cm, np.full(n, np.nan)), "qdd contains NaN"),
           (lambda: paper.link_forces(cm, np.zeros(n), f_e=np.zeros(6)),
            r"f_e must have shape \(12,\)"),
           (lambda: paper.composite_matrices(s, st, xi=np.zeros((6, n))),
            r"xi must have shape \(14, 6\)"),
           (lambda: paper.composite_matrices(s, cd.State.at_rest(
               cd.examples.load("fixed_dual_arm"))), "state.q has 12 entries but")]
    for call, message in bad:
        with pytest.raises(ValueError, match=message):
            call()
