"""Kinematic checks of a case against Pinocchio, shared by the DH and the URDF tests.

A case (``tests.systems.Case``) carries the coopdyn system and state and the Pinocchio
reference built from the same description (``case.ref``, ``case.pin_q``, ``case.pin_v``).
"""

import numpy as np
import pinocchio as pin

import coopdyn as cd
from tests.reference.pinocchio_dynamics import pinocchio_momentum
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
