"""close_chain, project_velocity and the closure constraint."""

import numpy as np
import pytest

import coopdyn as cd
from tests.systems import assert_rel, make_case, perturb_and_close, random_description


def _case(seed, joints, base="light", prismatic=0.0):
    rng = np.random.default_rng(seed)
    return make_case(rng, random_description(rng, joints, base=base, prismatic=prismatic))


@pytest.mark.parametrize("seed,joints,base", [(1, [7, 7], "light"), (2, [6, 6, 6], "fixed"),
                                              (3, [7, 6, 7, 7], "heavy"), (9, [7, 6], "light")])
def test_close_chain_recovers_a_perturbed_configuration(seed, joints, base):
    case = _case(seed, joints, base)
    closed, q = perturb_and_close(case, np.random.default_rng(seed), 0.05)
    assert np.abs(closed.q - q).max() < 0.5, "a nearby solution"
    Jq = cd.ee_jacobians(case.system, case.state)[1]
    conditioned = all(np.linalg.svd(Jq[6 * j:6 * j + 6, case.system.joint_slice(j)],
                                    compute_uv=False).min() > 0.05 for j in range(1, len(joints)))
    if conditioned and all(n == 6 for n in joints[1:]):   # the closed q is then locally unique
        assert_rel(closed.q, case.state.q, rtol=1e-9, what="back to the sampled closed q")


def test_close_chain_on_the_example():
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    assert np.abs(cd.forward_kinematics(system, state).closure_error).max() <= 1e-12


def test_close_chain_moves_the_first_arm_when_others_cannot():
    case = _case(4, [6, 3])
    q = case.state.q.copy()
    q += np.random.default_rng(0).normal(scale=0.02, size=q.size)
    with pytest.raises(cd.ClosureError, match="move_first_arm"):
        cd.close_chain(case.system, case.state.replace(q=q))
    closed = cd.close_chain(case.system, case.state.replace(q=q), move_first_arm=True)
    assert np.abs(cd.forward_kinematics(case.system, closed).closure_error).max() <= 1e-12


def test_close_chain_reports_an_unreachable_grasp():
    case = _case(5, [7, 7])
    far = case.system.description
    grasps = list(far.payload.grasps)
    grasps[1] = cd.model.Grasp(arm=grasps[1].arm, xyz=(50.0, 0.0, 0.0))
    from dataclasses import replace
    system = cd.System(replace(far, payload=replace(far.payload, grasps=tuple(grasps))))
    with pytest.raises(cd.ClosureError, match="did not close"):
        cd.close_chain(system, case.state)


@pytest.mark.parametrize("metric", ["kinetic", "euclidean"])
@pytest.mark.parametrize("seed,joints,base", [(6, [7, 7], "light"), (7, [6, 5, 7], "fixed"),
                                              (8, [3, 7], "light")])
def test_project_velocity(seed, joints, base, metric):
    case = _case(seed, joints, base, prismatic=0.3)
    rng = np.random.default_rng(seed)
    nb = 0 if case.system.fixed_base else 6
    raw = case.state.replace(qd=rng.normal(size=case.system.n_joints),
                             base_twist=rng.normal(size=6) if nb else np.zeros(6))
    proj = cd.project_velocity(case.system, raw, metric=metric)
    # consistent for Pinocchio: EE and grasp frames move together
    C = case.ref.closure_constraint_jacobian(case.pin_q)
    Vo = cd.payload_twist(case.system, proj)
    v = case.ref.velocity(proj.base_twist, proj.qd, Vo, case.payload_pose)
    assert_rel(C @ v, np.zeros(C.shape[0]), scale=np.abs(v).max(), what="closure residual")
    G = cd.constraint_jacobian(case.system, proj)
    assert_rel(G @ np.concatenate([proj.base_twist[:nb], proj.qd]), np.zeros(G.shape[0]),
               scale=np.abs(proj.qd).max(), what="G ν")
    again = cd.project_velocity(case.system, proj, metric=metric)
    assert_rel(again.qd, proj.qd, what="idempotent")
    if metric == "kinetic" and nb:
        assert_rel(cd.momentum(case.system, proj), cd.momentum(case.system, raw),
                   what="momentum kept by the kinetic projection")
    if metric == "euclidean":   # the change is orthogonal to the constraint null space
        dnu = np.concatenate([proj.base_twist[:nb] - raw.base_twist[:nb], proj.qd - raw.qd])
        nu = np.concatenate([proj.base_twist[:nb], proj.qd])
        assert abs(dnu @ nu) <= 1e-9 * np.linalg.norm(dnu) * np.linalg.norm(nu) + 1e-12
