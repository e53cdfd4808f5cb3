"""Kinematic checks of a case against Pinocchio, shared by the DH and the URDF tests.

A case (``tests.systems.Case``) carries the coopdyn system and state and the Pinocchio
reference built from the same description (``case.ref``, ``case.pin_q``, ``case.pin_v``).
"""

import numpy as np
import pinocchio as pin

import coopdyn as cd
from tests.reference.pinocchio_dynamics import pinocchio_momentum, world_wrench_at_origin
from tests.reference.pinocchio_model import build_reference
from tests.reference.pinocchio_prescribed import prescribed_twin
from tests.systems import assert_rel


def pin_forward(case):
    """Run Pinocchio's forward kinematics (placements, velocities, frames) on the case."""
    ref = case.ref
    pin.forwardKinematics(ref.model, ref.data, case.pin_q, case.pin_v)
    pin.updateFramePlacements(ref.model, ref.data)
    return ref


def pin_momentum(case) -> np.ndarray:
    """``[L about the world origin; p]`` (6,) of the case, from Pinocchio."""
    return pinocchio_momentum(case.ref, case.pin_q, case.pin_v)


def pin_ee_twist(ref, frame) -> np.ndarray:
    """``[ω; v]`` (6,) of an end-effector frame, world-aligned, from Pinocchio."""
    m = pin.getFrameVelocity(ref.model, ref.data, frame, pin.LOCAL_WORLD_ALIGNED)
    return np.concatenate([m.angular, m.linear])


def check_poses(case):
    ref = pin_forward(case)
    kin = cd.forward_kinematics(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        assert_rel(kin.ee_poses[j], ref.data.oMf[f].homogeneous, what=f"ee pose {j}")
    for k, jid in enumerate(i for ids in ref.arm_joint_ids for i in ids):
        assert_rel(kin.link_poses[k], ref.data.oMi[jid].homogeneous, what=f"link {k}")
    if case.payload_pose is not None:
        assert_rel(kin.payload_pose, ref.data.oMi[ref.payload_joint].homogeneous, what="payload")
        assert_rel(kin.closure_error, np.zeros_like(kin.closure_error), scale=1.0, rtol=1e-12)


def check_velocities(case):
    """Link velocities (Eq. 1–2), EE twists and Jacobians (Eq. 3–4), and ``J ν = V``."""
    ref = pin_forward(case)
    ids = [i for ids in ref.arm_joint_ids for i in ids]
    expected = np.array([np.concatenate([ref.data.v[i].angular, ref.data.v[i].linear])
                         for i in ids])
    assert_rel(cd.link_velocities(case.system, case.state), expected, what="link velocities")
    V = cd.ee_twists(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        assert_rel(V[j], pin_ee_twist(ref, f), what=f"ee twist {j}")
    Jb, Jq = cd.ee_jacobians(case.system, case.state)
    for j, f in enumerate(ref.ee_frames):
        J = ref.coopdyn_columns(ref.motion_rows(pin.computeFrameJacobian(
            ref.model, ref.data, case.pin_q, f, pin.LOCAL_WORLD_ALIGNED)))
        if ref.floating:
            assert_rel(Jb[6 * j:6 * j + 6], J[:, :6], what=f"Jb {j}")
        assert_rel(Jq[6 * j:6 * j + 6], J[:, ref.nb:], what=f"Jq {j}")
    assert_rel(Jb @ case.state.base_twist + Jq @ case.state.qd, V.ravel(), what="J ν")


def check_momentum(case):
    """Momentum (Eq. 5), its matrix, and the kinetic energy."""
    P = cd.momentum(case.system, case.state)
    assert_rel(P, pin_momentum(case), what="momentum")
    A_b, A_q = cd.momentum_matrix(case.system, case.state)
    assert_rel(A_b @ case.state.base_twist + A_q @ case.state.qd, P, what="momentum matrix")
    ref = case.ref
    T = pin.computeKineticEnergy(ref.model, ref.data, case.pin_q, case.pin_v)
    assert_rel(cd.kinetic_energy(case.system, case.state), T, what="kinetic energy")


def check_generalized_jacobian(zero):
    """``J* q̇`` (Eq. 6–7) equals the EE twists of a zero-momentum case."""
    ref = pin_forward(zero)
    Jstar = cd.generalized_jacobian(zero.system, zero.state)
    for j, f in enumerate(ref.ee_frames):
        assert_rel((Jstar @ zero.state.qd)[6 * j:6 * j + 6], pin_ee_twist(ref, f),
                   what=f"J* q̇, arm {j}")


# -- grasps, closure, momentum matrices, ξ, projection --------------------------------------

def fused_reference(case):
    """``(ref, q)``: the Pinocchio model with the payload fixed to arm 0's last link (coopdyn
    carries it so), at the case's configuration; its columns are coopdyn's ``[V_b; q̇]``."""
    s, st = case.system, case.state
    ref = build_reference(s.description, base_pose=st.base_pose if s.fixed_base else None,
                          fuse_payload=True)
    return ref, ref.configuration(st.base_position, st.base_quaternion, st.q)


def pin_resultant(case, ee_wrenches) -> np.ndarray:
    """``Wᵀ f_e`` from Pinocchio: the EE wrenches (m, 6), ``[n; f]`` about each EE origin, summed
    as ``pin.Force`` about the payload COM (world), with the EE and payload placements of the
    case's Pinocchio model."""
    ref = pin_forward(case)
    F = pin.Force.Zero()
    for fid, f in zip(ref.ee_frames, np.asarray(ee_wrenches, float)):
        F += world_wrench_at_origin(f, ref.data.oMf[fid].translation)   # about the world origin
    com = ref.data.oMi[ref.payload_joint].translation
    return np.concatenate([F.angular - np.cross(com, F.linear), F.linear])


def pin_payload_twist(case) -> np.ndarray:
    """``[ω; v_com]`` (6,) of the payload, world frame, from its Pinocchio free flyer."""
    ref = pin_forward(case)
    v, R = ref.data.v[ref.payload_joint], case.payload_pose[:3, :3]
    return np.concatenate([R @ v.angular, R @ v.linear])


def check_grasp_map(case, rng):
    """``W v_o`` equals Pinocchio's EE twists (the state is closure-consistent), and ``Wᵀ f``
    the resultant summed from Pinocchio's placements (Eq. 16)."""
    W = cd.grasp_map(case.system, case.state)
    ref = pin_forward(case)
    twists = np.concatenate([pin_ee_twist(ref, f) for f in ref.ee_frames])
    assert_rel(W @ pin_payload_twist(case), twists, what="W v_o = EE twists")
    f_e = rng.normal(size=(case.system.n_arms, 6)) * 10.0
    assert_rel(W.T @ f_e.ravel(), pin_resultant(case, f_e), what="Wᵀ f_e = resultant at the COM")


def _world_momentum_rows(Ag: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Pinocchio's centroidal rows ``[p; L about the COM]`` → coopdyn's ``[L about the origin; p]``."""
    return np.vstack([Ag[3:] + np.cross(com, Ag[:3].T).T, Ag[:3]])


def _ee_jacobians(ref, q) -> np.ndarray:
    """(6m, nv) world-aligned EE Jacobians, rows ``[ω; v]``, coopdyn columns."""
    pin.computeJointJacobians(ref.model, ref.data, q)
    pin.updateFramePlacements(ref.model, ref.data)
    return np.vstack([ref.coopdyn_columns(ref.motion_rows(pin.getFrameJacobian(
        ref.model, ref.data, f, pin.LOCAL_WORLD_ALIGNED))) for f in ref.ee_frames])


def _closure_rows(ref, q) -> np.ndarray:
    """(6(m−1), nv): Pinocchio's ``J_ee_j − J_grasp_j`` of arms 1…m−1 (grasp frames on arm 0),
    world-aligned, rows ``[ω; v]``, coopdyn columns."""
    pin.computeJointJacobians(ref.model, ref.data, q)
    pin.updateFramePlacements(ref.model, ref.data)
    nb = ref.nb
    rows = [ref.coopdyn_columns(ref.motion_rows(
        pin.getFrameJacobian(ref.model, ref.data, fe, pin.LOCAL_WORLD_ALIGNED)
        - pin.getFrameJacobian(ref.model, ref.data, fg, pin.LOCAL_WORLD_ALIGNED)))
        for fe, fg in zip(ref.ee_frames[1:], ref.grasp_frames[1:])]
    return np.vstack(rows) if rows else np.zeros((0, nb + ref.n_joints))


def check_momentum_matrix(case):
    """``A_b``, ``A_q`` (Eq. 5) and the whole ``J*`` (Eq. 6–7) against Pinocchio's centroidal map
    and EE Jacobians of the model with the payload on arm 0 (``A_q`` books it there)."""
    s, st = case.system, case.state
    ref, q = fused_reference(case)
    Ag = pin.computeCentroidalMap(ref.model, ref.data, q)
    A = ref.coopdyn_columns(_world_momentum_rows(Ag, ref.data.com[0]))
    nb = ref.nb
    A_b, A_q = cd.momentum_matrix(s, st)
    if nb:
        assert_rel(A_b, A[:, :6], what="A_b")
    assert_rel(A_q, A[:, nb:], what="A_q")
    J = _ee_jacobians(ref, q)
    expected = J[:, nb:] - J[:, :6] @ np.linalg.solve(A[:, :6], A[:, 6:]) if nb else J
    assert_rel(cd.generalized_jacobian(s, st), expected, what="J* = J_q + J_b J_r")


def check_constraint_jacobian(case):
    """``G`` (6(m−1), nv) against Pinocchio's relative Jacobians of EE j and the payload point."""
    ref, q = fused_reference(case)
    G = cd.constraint_jacobian(case.system, case.state)
    expected = _closure_rows(ref, q)
    assert G.shape == expected.shape
    if G.size:
        assert_rel(G, expected, what="constraint Jacobian")


def check_closure_error(case, rng, scale: float = 0.05):
    """``closure_error`` and ``payload_pose`` at a state that is *not* closed: every arm but the
    first perturbed; the error of arm j is ``[log(R_g R_eᵀ); p_g − p_e]`` with ``(R_g, p_g)``
    the pose its grasp implies on the payload carried by arm 0 (Pinocchio placements)."""
    s, st = case.system, case.state
    q = st.q.copy()
    q[s.joint_slice(0).stop:] += rng.normal(scale=scale, size=q.size - s.joint_slice(0).stop)
    bad = st.replace(q=q)
    kin = cd.forward_kinematics(s, bad)
    ref = case.ref
    pin.framesForwardKinematics(ref.model, ref.data, ref.configuration(
        bad.base_position, bad.base_quaternion, q, np.eye(4)))
    T_o = ref.data.oMf[ref.ee_frames[0]] * ref.grasp_placements[0].inverse()
    expected = []
    for fe, G in zip(ref.ee_frames, ref.grasp_placements):
        T_e, T_g = ref.data.oMf[fe], T_o * G
        expected.append(np.concatenate([pin.log3(T_g.rotation @ T_e.rotation.T),
                                        T_g.translation - T_e.translation]))
    expected = np.array(expected)
    scale = 1.0                                     # one arm: zero, up to rounding (rad, m)
    if s.n_arms > 1:
        scale = np.abs(expected).max()
        assert scale > 1e-3                         # the state is really open
    assert_rel(kin.closure_error, expected, scale=scale, what="closure error of an open state")
    assert_rel(kin.payload_pose, T_o.homogeneous, what="payload pose of an open state")


def check_prescribed_motion(case, rng):
    """The ``ξ`` variants (paper slip 8): link velocities, EE and payload twists, momentum, and
    the base twist a momentum implies, against Pinocchio's model with a free flyer after
    every arm joint carrying ``ξ_k``."""
    s, st = case.system, case.state
    xi = rng.normal(size=(s.n_joints, 6))
    twin = prescribed_twin(case.ref, case.pin_q, case.pin_v, xi, case.payload_pose)
    assert_rel(cd.link_velocities(s, st, prescribed_motion=xi), twin.link_velocities(),
               what="link velocities with ξ")
    assert_rel(cd.ee_twists(s, st, prescribed_motion=xi), twin.ee_twists(), what="EE twists with ξ")
    if s.has_payload:
        assert_rel(cd.payload_twist(s, st, prescribed_motion=xi),
                   twin.payload_twist(case.payload_pose), what="payload twist with ξ")
    P = twin.momentum()
    assert_rel(cd.momentum(s, st, prescribed_motion=xi), P, what="momentum with ξ")
    if not s.fixed_base:
        assert_rel(cd.base_twist_from_momentum(s, st, P, prescribed_motion=xi), st.base_twist,
                   scale=max(1.0, np.abs(st.base_twist).max()), what="base twist from P and ξ")


def check_kinetic_projection(case, rng):
    """``project_velocity(metric="kinetic")`` is the optimum of ``min ½ Δνᵀ H Δν`` subject to
    ``G (ν + Δν) = 0``, ``Δν = −H⁻¹Gᵀ (G H⁻¹ Gᵀ)⁺ G ν``, with Pinocchio's ``H`` and ``G`` of the
    model with the payload on arm 0; and so it keeps the momentum."""
    s, st = case.system, case.state
    nb = 0 if s.fixed_base else 6
    raw = st.replace(qd=rng.normal(size=s.n_joints),
                     base_twist=rng.normal(size=6) if nb else np.zeros(6))
    proj = cd.project_velocity(s, raw, metric="kinetic")
    ref, q = fused_reference(case)
    v = ref.velocity(raw.base_twist, raw.qd)
    G = _closure_rows(ref, q)
    if G.shape[0]:
        H = pin.crba(ref.model, ref.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        P = np.eye(nb + s.n_joints)               # coopdyn [ω; v] ↔ Pinocchio [v; ω] columns
        if nb:
            P[:6, :6] = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
        Gp = G @ P                                # G in Pinocchio's columns
        HiGt = np.linalg.solve(H, Gp.T)
        v = v - HiGt @ np.linalg.lstsq(Gp @ HiGt, Gp @ v, rcond=1e-12)[0]
    base, qd, _ = ref.split_velocity(v)
    scale = max(np.abs(raw.qd).max(), np.abs(raw.base_twist).max())
    assert_rel(proj.qd, qd, scale=scale, what="kinetic projection q̇")
    if nb:
        assert_rel(proj.base_twist, base, scale=scale, what="kinetic projection V_b")
        assert_rel(cd.momentum(s, proj), pinocchio_momentum(ref, q, ref.velocity(
            raw.base_twist, raw.qd)), what="momentum kept")
