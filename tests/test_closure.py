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


def test_close_chain_stays_on_the_nearby_branch():
    """Capped Newton steps: from a start 0.32 rad off the closed home of a 6-joint arm the
    result is that home (an uncapped first step went to another branch, joints 2π away)."""
    system = cd.examples.load("fixed_dual_arm")
    home = cd.close_chain(system, cd.State.at_rest(system))
    q = home.q.copy()
    q[6:] += [-0.31, 0.2, -0.02, 0.32, -0.24, -0.05]            # arm 1 only
    closed = cd.close_chain(system, home.replace(q=q))
    assert np.abs(cd.forward_kinematics(system, closed).closure_error).max() <= 1e-12
    np.testing.assert_allclose(closed.q, home.q, rtol=0, atol=1e-9)
    lower, upper = system.model.bodies["lower"], system.model.bodies["upper"]
    rng = np.random.default_rng(1)
    for _ in range(20):                     # starts within the limits end near them
        q = home.q.copy()
        q[6:] += rng.normal(scale=0.5, size=6)
        try:
            closed = cd.close_chain(system, home.replace(q=np.clip(q, lower, upper)))
        except cd.ClosureError:
            continue
        assert np.all(np.abs(closed.q - np.clip(q, lower, upper)) <= np.pi)
        assert np.all(closed.q >= lower - 0.1) and np.all(closed.q <= upper + 0.1)


def test_a_closure_error_names_the_arm_and_keeps_what_was_reached():
    system = cd.examples.load("three_arm_servicer")
    d = system.description
    grasps = list(d.payload.grasps)
    grasps[2] = cd.model.Grasp(arm=grasps[2].arm, xyz=(5.0, 0.0, 0.0))
    from dataclasses import replace
    far = cd.System(replace(d, payload=replace(d.payload, grasps=tuple(grasps))))
    start = cd.State.at_rest(far)
    with pytest.raises(cd.ClosureError) as info:
        cd.close_chain(far, start)
    err = info.value
    assert err.arm == far.arm_names[2] and f"at arm {far.arm_names[2]!r}" in str(err)
    assert err.closure_errors.shape == (3,) and err.closure_errors[2] == err.closure_errors.max()
    assert isinstance(err.state, cd.State) and err.iterations >= 1
    np.testing.assert_array_equal(err.state.base_position, start.base_position)
    assert err.iterations == 100              # and the likely cause, an unreachable grasp, named
    assert str(err).endswith("and check that every grasp is within its arm's reach")
    with pytest.raises(cd.ClosureError, match="iteration limit \\(1\\) was reached"):
        cd.close_chain(system, cd.State.at_rest(system).replace(
            q=cd.State.at_rest(system).q + 0.05), max_iterations=1)
    with pytest.raises(cd.ClosureError, match="below the rounding level"):
        cd.close_chain(system, cd.State.at_rest(system), tol=1e-18)


def test_load_distribution_with_grasps_near_the_com():
    """The distribution is solved in scaled unknowns: grasps 1e-7…1e-8 m from the COM gave
    wrenches of 1e20 N (an unchecked Cholesky factor of a matrix scaled as ℓ²). What remains
    is rounding amplified by 1 m / ℓ (moments carried as ℓ-scaled forces cancel)."""
    system = cd.examples.load()
    d = system.description
    f_o = np.array([1.0, 2.0, 3.0, 10.0, 20.0, 30.0])
    from dataclasses import replace
    for a in (1e-3, 1e-6, 1e-7, 1e-8):
        grasps = tuple(replace(g, xyz=(a, 0.0, 0.0)) for g in d.payload.grasps)
        near = cd.System(replace(d, payload=replace(d.payload, grasps=grasps)))
        state = cd.State.at_rest(near)
        f_e = cd.load_distribution(near, state, f_o)
        W = cd.grasp_map(near, state)
        assert_rel(W.T @ f_e.ravel(), f_o, rtol=1e-16 / a, what=f"Wᵀ f_e at {a:g} m")
        assert np.abs(f_e).max() < 20.0            # two grasps at one point share f_o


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
