"""The MuJoCo twin of benchmarks/mjcf.py must be the same system, or the benchmarks lie.

Checked on the shipped dual-arm servicer and on seeded random systems (tests/systems.py):

(a) poses and velocities after ``set_state`` match coopdyn's kinematics (1e-9), and the
    site welds are satisfied at a closed state;
(b) the unconstrained tree dynamics match Pinocchio: MuJoCo's mass matrix (``mj_fullM``,
    free-joint dofs reordered) equals Pinocchio's ``crba`` of the tree with the payload
    removed, the payload block is ``diag(m 1, I_c)``, and MuJoCo's unconstrained
    accelerations equal Pinocchio's ``aba`` (Coriolis and gravity included);
(c) with the welds, a short RK4 run keeps the closure error small and follows
    Pinocchio's exact constrained dynamics (errors are printed; run ``pytest -s``).

MuJoCo's free-joint convention, verified in ``test_free_joint_convention``:
``qvel = [ṗ (world); ω (local body frame)]``.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import coopdyn as cd
from benchmarks.mjcf import MUJOCO_DEFAULT_WELD, MujocoSystem, full_mass_matrix, wxyz_to_mat
from benchmarks.peers import PinocchioTree
from tests.reference.pinocchio_closed import PinocchioConstrained
from tests.systems import assert_rel, make_case, random_description

# (seed, joints per arm, base kind, prismatic share, gravity)
RANDOM = [
    (0, [7, 7], "light", 0.0, False),
    (1, [7, 6], "heavy", 0.3, True),
    (2, [3, 5, 4], "light", 0.4, True),
    (3, [6, 6], "fixed", 0.3, True),
    (4, [6], "light", 0.5, False),
    (5, [7, 6, 7], "light", 0.2, True),
]
IDS = ["example"] + [f"seed{s}-{'x'.join(map(str, j))}-{b}" for s, j, b, _, _ in RANDOM]


def _example():
    system = cd.examples.load()
    rng = np.random.default_rng(7)
    state = cd.close_chain(system, cd.State.at_rest(system, base_position=(0.3, -0.2, 0.1),
                                                    base_quaternion=(0.1, -0.2, 0.3, 0.927362)))
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * 0.3,
                                                      base_twist=rng.normal(size=6) * 0.05))
    return system, state


def _random(seed, joints, base, prismatic, gravity):
    rng = np.random.default_rng(5000 + seed)
    case = make_case(rng, random_description(rng, joints, base=base, prismatic=prismatic,
                                             gravity=gravity), speed=0.5)
    return case.system, case.state


@pytest.fixture(params=["example", *RANDOM], ids=IDS, scope="module")
def twin(request):
    system, state = _example() if request.param == "example" else _random(*request.param)
    base_pose = state.base_pose if system.fixed_base else None
    msys = MujocoSystem.build(system, base_pose=base_pose)
    msys.set_state(state)
    return system, state, msys


def _tau(system, seed=3):
    return np.random.default_rng(seed).normal(size=system.n_joints) * 2.0


def _body(msys, name):
    return mujoco.mj_name2id(msys.model, mujoco.mjtObj.mjOBJ_BODY, name)


# -- (a) kinematics ------------------------------------------------------------------------
def test_poses_match_coopdyn(twin):
    system, state, msys = twin
    d = msys.data
    kin = cd.forward_kinematics(system, state)
    assert_rel(msys.ee_poses(), kin.ee_poses, what="EE poses")
    k = 0
    for j, arm in enumerate(system.description.arms):
        for i in range(len(arm.links)):
            b = _body(msys, f"a{j}_l{i}")
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = d.xmat[b].reshape(3, 3), d.xpos[b]
            assert_rel(T, kin.link_poses[k], what=f"link {k}")
            k += 1
    if system.has_payload:
        b = _body(msys, "payload")
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = d.xmat[b].reshape(3, 3), d.xpos[b]
        assert_rel(T, kin.payload_pose, what="payload pose")
        # the state is closed, so every weld residual is zero
        assert np.abs(d.efc_pos).max() < 1e-9
        pos, rot = msys.closure_error()
        assert pos < 1e-9 and rot < 1e-9


def test_velocities_match_coopdyn(twin):
    system, state, msys = twin
    m, d = msys.model, msys.data
    V = cd.ee_twists(system, state)
    for j, s in enumerate(msys.ee_sites):
        res = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s, res, 0)  # [ω; v] world
        assert_rel(res, V[j], what=f"EE twist {j}")
    if system.has_payload:
        res = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, _body(msys, "payload"), res, 0)
        assert_rel(res, cd.payload_twist(system, state), what="payload twist")
        assert np.abs(d.efc_vel).max() < 1e-9 * max(1.0, np.abs(V).max())
    if msys.floating:
        res = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, _body(msys, "base"), res, 1)
        assert_rel(res, state.base_twist, what="base twist (local)")
    back = msys.coopdyn_arrays()
    for name, value in back.items():
        assert_rel(value, getattr(state, name), rtol=1e-12, scale=1.0, what=name)


def test_free_joint_convention():
    """MuJoCo free joint: qvel[0:3] is the world-frame velocity of the body origin,
    qvel[3:6] the angular velocity in the local body frame (derived, not assumed)."""
    system, state = _example()
    msys = MujocoSystem.build(system)
    msys.set_state(state)
    m, d = msys.model, msys.data
    a, v0 = msys.base_qpos, msys.base_dof
    R = wxyz_to_mat(d.qpos[a + 3:a + 7])
    dt = 1e-7
    for axis in range(6):
        qvel = np.zeros(m.nv)
        qvel[v0 + axis] = 1.0
        qpos = d.qpos.copy()
        mujoco.mj_integratePos(m, qpos, qvel, dt)
        dp = (qpos[a:a + 3] - d.qpos[a:a + 3]) / dt
        R1 = wxyz_to_mat(qpos[a + 3:a + 7])
        W = (R.T @ R1 - np.eye(3)) / dt  # ≈ skew(ω_local)
        w_local = np.array([W[2, 1], W[0, 2], W[1, 0]])
        expected_dp = np.eye(3)[axis] if axis < 3 else np.zeros(3)
        expected_w = np.eye(3)[axis - 3] if axis >= 3 else np.zeros(3)
        assert np.allclose(dp, expected_dp, atol=1e-6)        # linear: world frame
        assert np.allclose(w_local, expected_w, atol=1e-6)   # angular: local frame


def test_body_weld_relpose_starts_closed(twin):
    """The alternative body weld: relpose = payload pose in the last link frame (tool · G⁻¹)
    is MuJoCo's "body2 in body1" pose, so the residual vanishes at a closed state too."""
    system, state, _ = twin
    if not system.has_payload:
        pytest.skip("no payload")
    base_pose = state.base_pose if system.fixed_base else None
    msys = MujocoSystem.build(system, base_pose=base_pose, weld="body")
    msys.set_state(state)
    assert msys.model.eq_objtype[0] == mujoco.mjtObj.mjOBJ_BODY
    assert np.abs(msys.data.efc_pos).max() < 1e-9


# -- (b) unconstrained tree dynamics -------------------------------------------------------------
def test_mass_matrix_matches_pinocchio_crba(twin):
    system, state, msys = twin
    tree = PinocchioTree.build(system, state)
    M_pin = pin.crba(tree.ref.model, tree.ref.data, tree.q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    M_mj = full_mass_matrix(msys)
    assert_rel(msys.reorder_tree_matrix(M_mj), M_pin, what="tree mass matrix")
    if system.has_payload:
        p = msys.payload_dof
        others = [i for i in range(msys.model.nv) if not p <= i < p + 6]
        assert np.abs(M_mj[np.ix_(others, range(p, p + 6))]).max() == 0.0
        payload = system.description.payload
        expected = np.zeros((6, 6))
        expected[:3, :3] = payload.mass * np.eye(3)   # linear dofs: world-frame velocity
        expected[3:, 3:] = payload.inertia.matrix     # angular dofs: local body frame
        assert_rel(M_mj[p:p + 6, p:p + 6], expected, what="payload block")


def test_tree_accelerations_match_pinocchio_aba(twin):
    system, state, _ = twin
    tau = _tau(system)
    base_pose = state.base_pose if system.fixed_base else None
    msys = MujocoSystem.build(replace(system.description, payload=None), base_pose=base_pose)
    msys.set_state(state)
    d = msys.data
    d.qfrc_applied[msys.joint_dof] = tau
    mujoco.mj_forward(msys.model, d)
    tree = PinocchioTree.build(system, state, tau=tau)
    a_pin = tree.aba()
    nb = tree.ref.nb
    assert_rel(d.qacc[msys.joint_dof], a_pin[nb:], what="joint accelerations")
    if msys.floating:
        v = msys.base_dof
        R = d.xmat[_body(msys, "base")].reshape(3, 3)
        v_loc, w = tree.v[:3], tree.v[3:6]
        # MuJoCo: qacc[0:3] = p̈ (world). Pinocchio: d/dt(Rᵀ ṗ) = Rᵀ p̈ − ω × v_local
        assert_rel(R.T @ d.qacc[v:v + 3], a_pin[:3] + np.cross(w, v_loc), what="base linear acc")
        assert_rel(d.qacc[v + 3:v + 6], a_pin[3:6], what="base angular acc")


# -- (c) welds -------------------------------------------------------------------------------
@pytest.mark.parametrize("weld", ["stiff", "mujoco-default", "stiff-fused"])
def test_weld_run_keeps_closure_and_follows_pinocchio(twin, weld):
    """``stiff-fused``: the payload fixed in arm 0's last link and one weld per other arm
    (the benchmarks' smaller MuJoCo model)."""
    system, state, msys = twin
    if not system.has_payload:
        pytest.skip("no payload")
    base_pose = state.base_pose if system.fixed_base else None
    kwargs = {"mujoco-default": dict(MUJOCO_DEFAULT_WELD), "stiff-fused": dict(fuse_payload=True),
              "stiff": {}}[weld]
    msys = MujocoSystem.build(system, base_pose=base_pose, **kwargs)
    if weld == "stiff-fused":
        assert msys.model.neq == system.n_arms - 1 and msys.payload_qpos is None
        assert msys.model.nv == (0 if system.fixed_base else 6) + system.n_joints
    tau = _tau(system)
    msys.set_state(state)
    m, d = msys.model, msys.data
    d.qfrc_applied[msys.joint_dof] = tau
    duration = 0.2
    pos = rot = 0.0
    for _ in range(int(round(duration / m.opt.timestep))):
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
        p, r = msys.closure_error()
        pos, rot = max(pos, p), max(rot, r)
    peer = PinocchioConstrained.build(system, state, tau)
    q_pin, _ = peer.rk4(duration, 1e-3, record=False)
    nb = peer.ref.nb + (1 if peer.ref.floating else 0)  # nq of the free flyer is 7
    q_err = float(np.abs(d.qpos[msys.joint_qpos] - q_pin[nb:nb + system.n_joints]).max())
    moved = float(np.abs(q_pin[nb:nb + system.n_joints] - state.q).max())
    label = "x".join(str(len(a.links)) for a in system.description.arms)
    base = "fixed" if system.fixed_base else f"{system.description.base.mass:.4g} kg"
    print(f"\n[{weld} weld] {system.name} ({label} joints, base {base}): closure over "
          f"{duration} s ≤ {pos:.2e} m, {rot:.2e} rad; "
          f"joint positions vs Pinocchio RK4 {q_err:.2e} (joints moved {moved:.2e})")
    if weld.startswith("stiff"):
        assert pos < 1e-6 and rot < 1e-5
        # An arm with fewer than six joints over-constrains the loop: the grasps lock the
        # joints (Pinocchio's exact solve keeps them still) and MuJoCo's soft welds creep
        # along the nearly singular constraint directions. Compare only mobile chains.
        if min(len(arm.links) for arm in system.description.arms) >= 6:
            assert q_err < 1e-4 * max(moved, 1e-3)
