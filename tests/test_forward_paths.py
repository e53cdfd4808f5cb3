"""The two closed-chain forward-dynamics steps agree: the payload fused to arm 0
(:mod:`coopdyn.algorithms.fused`, the fast path) and the per-grasp superposition
(:mod:`coopdyn.algorithms.constrained`, the general path), at every state: closed or not,
rates consistent with the closure or not, in every base mode."""

import numpy as np
import pytest

import coopdyn as cd
from coopdyn.algorithms import constrained, forward
from coopdyn.model.description import DH, Arm, Base, Description, Grasp, Inertia, Link, Payload, Pose
from tests.systems import CONFIGS, assert_rel, make_case, planar_pair_case, random_description


def _both_paths(system, state_vector, tau, base_wrench):
    """``(fused, per_grasp)`` packed outputs: a zero Baumgarte term (6m,) selects the per-grasp step."""
    m = system.model
    outs = []
    for extra in (np.zeros(0), np.zeros(6 * m.n_arms)):
        out = np.empty(constrained.forward_layout(m.n_joints, m.n_arms))
        forward.forward_state_into(m.bodies, m.arms, m.system, state_vector, tau, base_wrench,
                                   extra, out)
        outs.append(out)
    return outs


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("config", CONFIGS,
                         ids=[f"{'x'.join(map(str, c[0]))}-{c[1]}-p{c[2]}" for c in CONFIGS])
def test_fused_and_per_grasp_steps_agree_off_the_closure(seed, config):
    joints, base, prismatic = config
    rng = np.random.default_rng(3000 + seed)
    desc = random_description(rng, joints, base=base, prismatic=prismatic, gravity=True)
    case = make_case(rng, desc)
    system = case.system
    n = system.n_joints
    fixed = system.fixed_base
    # off the closure (joints moved), with rates that ignore it
    x = case.state.vector.copy()
    x[13:13 + n] += rng.normal(size=n) * 0.05
    x[13 + n:] = rng.normal(size=n)
    if not fixed:
        x[7:13] = rng.normal(size=6) * 0.3
    tau = rng.normal(size=n) * 5.0
    fb = rng.normal(size=6) * 20.0
    fused, per_grasp = _both_paths(system, x, tau, fb)
    assert fused[-1] == per_grasp[-1]
    if fused[-1] == constrained.STATUS_OK:
        assert_rel(fused[:-1], per_grasp[:-1], rtol=1e-10, what="packed FD, fused vs per grasp")
    else:                                # over-constrained: the fused step hands over
        assert fused[-1] == constrained.STATUS_REDUNDANT
        assert_rel(fused, per_grasp, rtol=1e-12, what="the per-grasp step's own answer")


def test_the_public_call_takes_either_path_to_the_same_result():
    """forward_dynamics: without Baumgarte gains the fast path, with zero gains the general
    one; the results agree, at the embedded servicer's closed state."""
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    rng = np.random.default_rng(1)
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * 0.3))
    tau = rng.normal(size=system.n_joints) * 10.0
    fast = cd.forward_dynamics(system, state, tau)
    general = cd.forward_dynamics(system, state, tau, baumgarte=(0.0, 0.0))
    for a, b in zip(fast, general):
        assert_rel(a, b, rtol=1e-11)
    assert fast.regular and general.regular


def test_over_constrained_grasps_fall_back_to_the_least_norm_wrenches():
    """The fused matrix is singular for two planar 3R arms: the per-grasp step answers, with its
    least-norm wrenches, as when it is asked for (to rounding: the restored inertia of arm 0's
    last body is recomputed, and may contract differently)."""
    case = planar_pair_case()
    rng = np.random.default_rng(12)
    tau = rng.normal(size=6)
    fused, per_grasp = _both_paths(case.system, case.state.vector.copy(), tau, np.zeros(6))
    assert fused[-1] == per_grasp[-1] == constrained.STATUS_REDUNDANT
    assert_rel(fused, per_grasp, rtol=1e-12)


def test_a_single_arm_carries_its_payload():
    """m = 1: no multipliers; the EE wrench is the payload's Newton–Euler wrench."""
    rng = np.random.default_rng(13)
    case = make_case(rng, random_description(rng, [6], gravity=True))
    tau = rng.normal(size=6)
    fused, per_grasp = _both_paths(case.system, case.state.vector.copy(), tau, np.zeros(6))
    assert_rel(fused[:-1], per_grasp[:-1], rtol=1e-11, what="single arm")


def test_the_off_closure_cases_mostly_take_the_fast_path():
    """Guard for the test above: most of its systems are regular, so the fused step is what
    it compares (the arms of 1 and 2 joints over-constrain their grasps)."""
    regular = 0
    for seed in range(3):
        for joints, base, prismatic in CONFIGS:
            rng = np.random.default_rng(3000 + seed)
            case = make_case(rng, random_description(rng, joints, base=base,
                                                     prismatic=prismatic, gravity=True))
            fd = cd.forward_dynamics(case.system, case.state, np.zeros(case.system.n_joints))
            regular += fd.regular
    assert regular >= 2 * len(CONFIGS)


def _near_planar_pair(eps):
    """Two 3R arms on a fixed base, planar but for a twist ``eps`` (rad) out of the plane: the
    grasps over-constrain the arms at ``eps = 0`` and nearly do for small ``eps``."""
    def arm(name, sign):
        def link(a, alpha=0.0):
            return Link(joint="revolute", dh=DH(a=a, alpha=alpha), mass=2.0, com=(a / 2, 0, 0),
                        inertia=Inertia(0.01, 0.05, 0.05))
        return Arm(name=name, links=(link(0.0, eps), link(0.5, eps), link(0.4)),
                   mount=Pose(xyz=(0.0, sign * 0.3, 0.0)), tool=Pose(xyz=(0.3, 0, 0)))
    desc = Description(base=Base(fixed=True), arms=(arm("a", 1.0), arm("b", -1.0)),
                       payload=Payload(mass=3.0, inertia=Inertia(0.1, 0.1, 0.1),
                                       grasps=(Grasp(arm="a"), Grasp(arm="b"))))
    return make_case(np.random.default_rng(9), desc)


def test_near_singular_grasps_are_judged_by_the_general_step():
    """Near a singularity the fused matrix's pivots are orders of magnitude larger than the
    per-grasp one's: the fast path hands over early (HANDOVER_TOLERANCE), so the per-grasp
    step's test alone says whether the grasps over-constrain the arms (before, 6 of these 40
    twists were regular on the fast path and redundant on the general one)."""
    tau = np.random.default_rng(12).normal(size=6)
    statuses = set()
    for eps in np.geomspace(1e-6, 1e-5, 40):
        case = _near_planar_pair(eps)
        fused, per_grasp = _both_paths(case.system, case.state.vector.copy(), tau, np.zeros(6))
        assert fused[-1] == per_grasp[-1], f"eps = {eps:.3g}"
        statuses.add(int(fused[-1]))
    assert statuses == {constrained.STATUS_OK, constrained.STATUS_REDUNDANT}   # both occur


def _grasps_at(spread):
    """Two 6R arms whose EE origins sit at (0, ±spread, 0.2), the payload COM at (0, 0, 0.2),
    closed by construction (a helper's case)."""
    from dataclasses import replace

    from scipy.spatial.transform import Rotation

    def arm(name, mount):
        def link(alpha, a, theta=0.0, mass=3.0):
            return Link(joint="revolute", dh=DH(alpha=alpha, a=a, theta=theta), mass=mass,
                        com=(0.1, 0.01, 0.02), inertia=Inertia(0.02, 0.05, 0.05))
        h = np.pi / 2
        return Arm(name=name, mount=mount, links=(link(0, 0), link(h, 0), link(0, 0.4),
                                                  link(h, 0.4), link(-h, 0, h, 1.0),
                                                  link(h, 0, 0, 1.0)))
    d = Description(base=Base(mass=40.0, com=(0, 0.05, 0.1), inertia=Inertia(4.0, 5.0, 6.0)),
                    arms=(arm("a", Pose(xyz=(-0.9, 0, 0))),
                          arm("b", Pose(xyz=(0.9, 0, 0), rpy=(0, 0, np.pi)))))
    q = np.r_[0, -0.3, 0.6, 0.3, 0.8, -0.4, 0, -0.3, 0.6, -0.21, -0.56, 0.28]
    state = cd.State(base_position=np.zeros(3), base_quaternion=[0, 0, 0, 1.0],
                     base_twist=np.zeros(6), q=q, qd=np.zeros(12))
    T = cd.forward_kinematics(cd.System(d), state).ee_poses
    arms = tuple(replace(a, tool=Pose(xyz=tuple(Tj[:3, :3].T @ (np.r_[0, y, 0.2] - Tj[:3, 3]))))
                 for a, Tj, y in zip(d.arms, T, (spread, -spread)))
    d = replace(d, arms=arms)
    T = cd.forward_kinematics(cd.System(d), state).ee_poses
    grasps = tuple(Grasp(arm=a.name, xyz=tuple(Tj[:3, 3] - [0, 0, 0.2]),
                         rpy=tuple(Rotation.from_matrix(Tj[:3, :3]).as_euler("xyz")))
                   for a, Tj in zip(arms, T))
    return cd.System(replace(d, payload=Payload(mass=5.0, inertia=Inertia(0.1, 0.12, 0.14),
                                                grasps=grasps))), state


def test_grasps_at_the_payload_com_are_regular_at_every_spread():
    """The metric's length ℓ has a floor of 1 cm. Before, ℓ was the grasps' own spread: from
    1e-7 m down to 1e-9 m the scaled moment rows fell below the pivot test, the grasps were
    called redundant and q̈ was off by 30 (FD(ID(q̈)) by 17); and inverse dynamics shared a
    moment as a force couple growing as 1/spread (2.6e5 N·m of torque at 1 µm, 4.7 at 0)."""
    tau = np.random.default_rng(7).normal(size=12) * 2.0
    at_com, state = _grasps_at(0.0)
    ref = cd.forward_dynamics(at_com, state, tau).qdd
    for spread in (1e-3, 1e-6, 1e-7, 1e-8, 2e-9, 5e-10):
        system, state = _grasps_at(spread)
        fd = cd.forward_dynamics(system, state, tau)
        assert fd.regular, spread
        assert_rel(fd.qdd, ref, rtol=1e-12, what=f"qdd at a spread of {spread:g} m")
        inv = cd.inverse_dynamics(system, state, fd.qdd)
        assert np.abs(inv.tau).max() < 10.0, spread
        assert_rel(cd.forward_dynamics(system, state, inv.tau).qdd, fd.qdd, rtol=1e-12,
                   what="FD(ID(qdd))")
