"""Pinocchio references for the paper-form dynamics, with every frame and sign conversion.

Conversions (found numerically and checked by tests/test_paper.py):

- Pinocchio's free-flyer velocity and acceleration are local ``[v; ω]`` / ``[a_lin; a_ang]``,
  the time derivative of the local twist coordinates. The base twist and base acceleration
  of coopdyn are the same quantities reordered ``[ω; v]`` (``ref.split_velocity``).
- The payload (a free flyer at its COM) has local ``v = [v_l; ω_l]``, ``a = [a_l; α_l]``.
  coopdyn's payload acceleration is world ``[ω̇; a_com]``, the derivative of the world twist
  ``[R ω_l; R v_l]``: ``ω̇ = R α_l`` and ``a_com = R (a_l + ω_l × v_l)`` — the spatial
  acceleration ``a_l`` misses the ``ω × v`` term of the classical one.
- ``data.lambda_c`` of ``constraintDynamics`` for the 6-D LOCAL constraints of
  ``constraint_models()`` holds, per grasp, ``[f; n]`` in the constraint frame (the EE frame,
  which coincides with the grasp frame when the chain is closed), about the EE origin,
  exerted ON joint1 (the arm's last link) BY the constraint, i.e. by the payload on the EE.
  DESIGN's EE wrench (by the EE on the payload, world) is therefore
  ``f_e = −[R_e n; R_e f]``.
- In the dense KKT reference ``H ν̇ + nle = τ − Gᵀ λ`` with
  ``G = J_ee − J_grasp`` (LOCAL_WORLD_ALIGNED, ``closure_constraint_jacobian``), ``λ`` acts
  as ``−λ`` on the EE and ``+λ`` on the payload: ``λ = [f; n]`` IS the EE wrench on the payload,
  world, about the EE origin; ``f_e = [n; f]`` after the reorder.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_SWAP = [3, 4, 5, 0, 1, 2]


def pin_force(f6) -> pin.Force:
    """coopdyn ``[n; f]`` → ``pin.Force(linear=f, angular=n)``."""
    f6 = np.asarray(f6, float)
    return pin.Force(f6[3:].copy(), f6[:3].copy())


def full_inertia(ref, q) -> np.ndarray:
    """Symmetric ``pin.crba`` (nv, nv)."""
    H = pin.crba(ref.model, ref.data, q)
    return np.triu(H) + np.triu(H, 1).T


def tree_inertia(ref, q) -> np.ndarray:
    """The base-and-arms block of ``pin.crba`` in coopdyn's order ``[V_b [ω; v]; q̇]``."""
    n = ref.n_joints
    perm = (_SWAP if ref.floating else []) + [ref.nb + i for i in range(n)]
    return full_inertia(ref, q)[np.ix_(perm, perm)]


def pin_tau(ref, tau, base_wrench=None) -> np.ndarray:
    """Pinocchio generalized force (nv,): joint torques and a base wrench ``[n; f]``, base frame."""
    t = np.zeros(ref.nv)
    t[ref.nb:ref.nb + ref.n_joints] = tau
    if ref.floating and base_wrench is not None:
        t[:6] = np.asarray(base_wrench, float)[_SWAP]
    return t


def payload_acceleration(q, v, a) -> np.ndarray:
    """World ``[ω̇; a_com]`` (6,) from Pinocchio's payload configuration, velocity, acceleration."""
    R = pin.XYZQUATToSE3(np.asarray(q[-7:], float)).rotation
    vl, wl = v[-6:-3], v[-3:]
    al, alpha = a[-6:-3], a[-3:]
    return np.concatenate([R @ alpha, R @ (al + np.cross(wl, vl))])


def constrained_dynamics(ref, q, v, tau, mu: float = 0.0, accuracy: float = 1e-14,
                         max_iter: int = 100):
    """``pin.constraintDynamics`` → (base_acc (6,), qdd (n,), payload_acc (6,), f_e (m, 6))."""
    cms = ref.constraint_models()
    cds = pin.StdVec_RigidConstraintData()
    for c in cms:
        cds.append(c.createData())
    pin.initConstraintDynamics(ref.model, ref.data, cms, cds)
    prox = pin.ProximalSettings(accuracy, mu, max_iter)
    a = pin.constraintDynamics(ref.model, ref.data, q, v, tau, cms, cds, prox)
    pin.updateFramePlacements(ref.model, ref.data)
    lam = np.asarray(ref.data.lambda_c).reshape(-1, 6)
    f_e = []
    for j, frame in enumerate(ref.ee_frames):
        R = ref.data.oMf[frame].rotation
        f_e.append(-np.concatenate([R @ lam[j, 3:], R @ lam[j, :3]]))  # by the EE on the payload
    base, qdd, _ = ref.split_velocity(a)
    return base, qdd, payload_acceleration(q, v, a), np.array(f_e)


def kkt_dynamics(ref, q, v, tau, rcond: float = 1e-10):
    """Dense closed-chain dynamics from Pinocchio's H, nle and closure Jacobian.

    ``G ν̇ = −γ`` with ``γ`` the relative classical acceleration of EE and grasp frames at
    ``ν̇ = 0``; ``λ`` is the minimum-norm solution of ``G H⁻¹ Gᵀ λ = G H⁻¹ (τ − nle) + γ``.
    Returns the same four arrays as :func:`constrained_dynamics`.
    """
    H = full_inertia(ref, q)
    nle = pin.nonLinearEffects(ref.model, ref.data, q, v)
    G = ref.closure_constraint_jacobian(q)
    pin.forwardKinematics(ref.model, ref.data, q, v, np.zeros(ref.nv))
    pin.updateFramePlacements(ref.model, ref.data)
    def classical(frame):
        return pin.getFrameClassicalAcceleration(ref.model, ref.data, frame,
                                                 pin.LOCAL_WORLD_ALIGNED).vector
    gamma = np.concatenate([classical(fe) - classical(fg)
                            for fe, fg in zip(ref.ee_frames, ref.grasp_frames)])
    Hinv_GT = np.linalg.solve(H, G.T)
    a_free = np.linalg.solve(H, tau - nle)
    lam = np.linalg.pinv(G @ Hinv_GT, rcond=rcond, hermitian=True) @ (G @ a_free + gamma)
    a = a_free - Hinv_GT @ lam
    base, qdd, _ = ref.split_velocity(a)
    f_e = lam.reshape(-1, 6)[:, _SWAP]
    return base, qdd, payload_acceleration(q, v, a), f_e


def link_motion(ref, motions) -> np.ndarray:
    """Stack Pinocchio per-joint motions (data.v or data.a) of the arm links as ``[ω; v]`` (6N,)."""
    ids = [i for arm in ref.arm_joint_ids for i in arm]
    return np.concatenate([np.concatenate([motions[i].angular, motions[i].linear]) for i in ids])
