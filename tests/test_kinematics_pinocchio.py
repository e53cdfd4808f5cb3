"""Kinematics, Jacobians, momentum and the generalized Jacobian against Pinocchio (Eq. 1–7)."""

import numpy as np
import pinocchio as pin
import pytest

import coopdyn as cd
from tests.systems import CONFIGS, assert_rel, make_case, random_description

CASES = [(seed, cfg) for seed in range(3) for cfg in CONFIGS]
IDS = [f"seed{s}-{'x'.join(map(str, c[0]))}-{c[1]}-p{c[2]}" for s, c in CASES]


@pytest.fixture(params=CASES, ids=IDS)
def case(request):
    seed, (joints, base, prismatic) = request.param
    rng = np.random.default_rng(1000 + seed)
    return make_case(rng, random_description(rng, joints, base=base, prismatic=prismatic))


def _pin_forward(case):
    ref = case.ref
    pin.forwardKinematics(ref.model, ref.data, case.pin_q, case.pin_v)
    pin.updateFramePlacements(ref.model, ref.data)
    return ref


def test_poses(case):
    ref = _pin_forward(case)
    kin = cd.forward_kinematics(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        assert_rel(kin.ee_poses[j], ref.data.oMf[f].homogeneous, what=f"ee pose {j}")
    for k, jid in enumerate(i for ids in ref.arm_joint_ids for i in ids):
        assert_rel(kin.link_poses[k], ref.data.oMi[jid].homogeneous, what=f"link {k}")
    if case.payload_pose is not None:
        assert_rel(kin.payload_pose, ref.data.oMi[ref.payload_joint].homogeneous, what="payload")
        assert_rel(kin.closure_error, np.zeros_like(kin.closure_error), scale=1.0, rtol=1e-12)


def test_link_velocities(case):
    ref = _pin_forward(case)
    v = cd.link_velocities(case.system, case.state)
    ids = [i for ids in ref.arm_joint_ids for i in ids]
    expected = np.array([np.concatenate([ref.data.v[i].angular, ref.data.v[i].linear]) for i in ids])
    assert_rel(v, expected, what="link velocities")


def test_ee_twists_and_jacobians(case):
    ref = _pin_forward(case)
    V = cd.ee_twists(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        m = pin.getFrameVelocity(ref.model, ref.data, f, pin.LOCAL_WORLD_ALIGNED)
        assert_rel(V[j], np.concatenate([m.angular, m.linear]), what=f"ee twist {j}")
    Jb, Jq = cd.ee_jacobians(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        J = ref.motion_rows(pin.computeFrameJacobian(ref.model, ref.data, case.pin_q, f,
                                                     pin.LOCAL_WORLD_ALIGNED))
        J = ref.coopdyn_columns(J)
        if ref.floating:
            assert_rel(Jb[6 * j:6 * j + 6], J[:, :6], what=f"Jb {j}")
        assert_rel(Jq[6 * j:6 * j + 6], J[:, ref.nb:], what=f"Jq {j}")
    assert_rel(Jb @ case.state.base_twist + Jq @ case.state.qd, V.ravel(), what="J ν")


def test_payload_twist(case):
    if case.payload_pose is None:
        pytest.skip("no payload")
    ref = _pin_forward(case)
    v = ref.data.v[ref.payload_joint]
    R = case.payload_pose[:3, :3]
    expected = np.concatenate([R @ v.angular, R @ v.linear])
    assert_rel(cd.payload_twist(case.system, case.state), expected, what="payload twist")


def _pin_momentum(case):
    ref = case.ref
    pin.computeCentroidalMomentum(ref.model, ref.data, case.pin_q, case.pin_v)
    c = ref.data.com[0]
    h = ref.data.hg
    return np.concatenate([h.angular + np.cross(c, h.linear), h.linear])


def test_momentum_and_energy(case):
    P = cd.momentum(case.system, case.state)
    assert_rel(P, _pin_momentum(case), what="momentum")
    A_b, A_q = cd.momentum_matrix(case.system, case.state)
    assert_rel(A_b @ case.state.base_twist + A_q @ case.state.qd, P, what="momentum matrix")
    T = pin.computeKineticEnergy(case.ref.model, case.ref.data, case.pin_q, case.pin_v)
    assert_rel(cd.kinetic_energy(case.system, case.state), T, what="kinetic energy")


def test_generalized_jacobian_at_zero_momentum(case):
    """Rates sampled in the joint null space of closure and of Pinocchio's centroidal map."""
    rng = np.random.default_rng(7)
    desc = case.system.description
    zero = make_case(rng, desc, zero_momentum=True)
    if not desc.base.fixed:
        assert_rel(_pin_momentum(zero), np.zeros(6), scale=1.0, rtol=1e-10)
        assert_rel(cd.base_twist_from_momentum(zero.system, zero.state), zero.state.base_twist,
                   what="base twist from zero momentum")
    Jstar = cd.generalized_jacobian(zero.system, zero.state)
    ref = _pin_forward(zero)
    for j, f in enumerate(ref.ee_frames):
        m = pin.getFrameVelocity(ref.model, ref.data, f, pin.LOCAL_WORLD_ALIGNED)
        assert_rel((Jstar @ zero.state.qd)[6 * j:6 * j + 6], np.concatenate([m.angular, m.linear]),
                   what=f"J* q̇, arm {j}")


def test_base_twist_from_nonzero_momentum(case):
    if case.system.fixed_base:
        with pytest.raises(ValueError):
            cd.base_twist_from_momentum(case.system, case.state)
        return
    P0 = _pin_momentum(case)
    Vb = cd.base_twist_from_momentum(case.system, case.state, P0)
    assert_rel(Vb, case.state.base_twist, what="base twist from P₀")
