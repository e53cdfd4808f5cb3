"""Reference dynamics from Pinocchio: dense KKT of the closed chain, and wrench conversions.

The closed chain is the Pinocchio tree (free-flyer base, arms, payload as a free body) with
one 6-D constraint per grasp: EE frame and payload grasp frame move together,
``J_c = J_ee − J_grasp`` (LOCAL_WORLD_ALIGNED). Its KKT system

    [[H, J_cᵀ], [J_c, 0]] [a; λ] = [τ − nle; −J̇_c v]

uses only Pinocchio's crba, nonLinearEffects and frame Jacobians/accelerations. The
multiplier of grasp ``j`` is the wrench by EE ``j`` on the payload, LWA ``[f; n]`` at the EE
origin: the arm feels ``−J_eeᵀλ`` and the payload ``+J_graspᵀλ``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def world_wrench_at_origin(f_e_j, point):
    """coopdyn ``[n; f]`` about ``point`` (world) → pin.Force about the world origin."""
    n, f = f_e_j[:3], f_e_j[3:]
    return pin.Force(f, n + np.cross(point, f))


def tip_forces(ref, q, ee_wrenches):
    """Pinocchio ``fext`` (local joint frames) for the reaction ``−f_e`` on each arm tip."""
    pin.framesForwardKinematics(ref.model, ref.data, q)
    fext = pin.StdVec_Force()
    for _ in range(ref.model.njoints):
        fext.append(pin.Force.Zero())
    for j, (jid, fid) in enumerate(zip(ref.last_joints, ref.ee_frames)):
        p = ref.data.oMf[fid].translation
        F = world_wrench_at_origin(-np.asarray(ee_wrenches[j]), p)
        fext[jid] = fext[jid] + ref.data.oMi[jid].actInv(F)
    return fext


def generalized_force(ref, base_wrench, tau):
    """Pinocchio ``τ`` vector: base ``[f; n]`` local, joints, payload zero."""
    parts = []
    if ref.floating:
        parts += [base_wrench[3:], base_wrench[:3]]
    parts.append(tau)
    if ref.payload_joint is not None:
        parts.append(np.zeros(6))
    return np.concatenate(parts)


def payload_world_acceleration(ref, q, v, a):
    """Payload ``[ω̇; a_com]`` world from Pinocchio's local free-flyer ``v`` and ``a``."""
    k = ref.nb + ref.n_joints
    R = pin.XYZQUATToSE3(q[-7:]).rotation
    vl, wl = v[k:k + 3], v[k + 3:k + 6]
    al, wdl = a[k:k + 3], a[k + 3:k + 6]
    return np.concatenate([R @ wdl, R @ (al + np.cross(wl, vl))])


def closed_chain_kkt(ref, q, v, tau_pin):
    """Dense KKT solve: ``(a (nv,), λ (m, 6) as coopdyn [n; f] world at each EE)``.

    Uses a least-squares solve, so redundant grasps give the least-norm multipliers
    (the accelerations are unique either way), refined three times: on stiff systems (a heavy
    base, 4 arms, fast rates) the plain solve is off by 1e-8, which would fail a correct result.
    """
    model, data = ref.model, ref.data
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    nle = pin.nonLinearEffects(model, data, q, v)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows, bias = [], []
    for fe, fg in zip(ref.ee_frames, ref.grasp_frames):
        Je = pin.getFrameJacobian(model, data, fe, pin.LOCAL_WORLD_ALIGNED)
        Jg = pin.getFrameJacobian(model, data, fg, pin.LOCAL_WORLD_ALIGNED)
        ae = pin.getFrameClassicalAcceleration(model, data, fe, pin.LOCAL_WORLD_ALIGNED)
        ag = pin.getFrameClassicalAcceleration(model, data, fg, pin.LOCAL_WORLD_ALIGNED)
        rows.append(Je - Jg)
        bias.append(ae.vector - ag.vector)
    Jc = np.vstack(rows)
    k = Jc.shape[0]
    KKT = np.block([[H, Jc.T], [Jc, np.zeros((k, k))]])
    rhs = np.concatenate([tau_pin - nle, -np.concatenate(bias)])
    sol = np.linalg.lstsq(KKT, rhs, rcond=1e-13)[0]
    for _ in range(3):                   # iterative refinement; corrections stay least-norm
        sol += np.linalg.lstsq(KKT, rhs - KKT @ sol, rcond=1e-13)[0]
    lam = sol[model.nv:].reshape(-1, 6)
    return sol[:model.nv], np.concatenate([lam[:, 3:], lam[:, :3]], axis=1)


def pinocchio_momentum(ref, q, v):
    """Total momentum ``[L about the world origin; p]`` from Pinocchio's centroidal momentum."""
    pin.computeCentroidalMomentum(ref.model, ref.data, q, v)
    c = ref.data.com[0]
    h = ref.data.hg
    return np.concatenate([h.angular + np.cross(c, h.linear), h.linear])


def carried_accelerations(ref, q, v, a):
    """For the model with the payload fixed to arm 0 (``fuse_payload``), at ``(q, v, a)`` with
    any ``a`` (consistent or not): ``(closure residual (m, 6), payload acc (6,))``.

    The residual of arm j is the classical acceleration of its EE frame minus that of the
    payload's grasp frame (carried by arm 0), LOCAL_WORLD_ALIGNED, coopdyn ``[ω̇; a]``; the
    payload acceleration ``[ω̇; a_com]`` world is that of the payload frame (its COM).
    """
    model, data = ref.model, ref.data
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    lwa = pin.LOCAL_WORLD_ALIGNED
    residual = []
    for fe, fg in zip(ref.ee_frames, ref.grasp_frames):
        ae = pin.getFrameClassicalAcceleration(model, data, fe, lwa)
        ag = pin.getFrameClassicalAcceleration(model, data, fg, lwa)
        residual.append(np.concatenate([ae.angular - ag.angular, ae.linear - ag.linear]))
    M = ref.holder_placement
    vl, al = M.actInv(data.v[ref.holder]), M.actInv(data.a[ref.holder])
    R = (data.oMi[ref.holder] * M).rotation
    a_o = np.concatenate([R @ al.angular, R @ (al.linear + np.cross(vl.angular, vl.linear))])
    return np.array(residual), a_o


def centroidal_rows(ref, q, v):
    """``(A_g (6, nv), ḣ₀ (6,), com (3,), mass)``: the centroidal momentum rate
    ``ḣ = A_g a + ḣ₀`` (``[linear; angular about the COM]``, world axes) of any ``a``."""
    model, data = ref.model, ref.data
    Ag = pin.computeCentroidalMap(model, data, q).copy()
    dh0 = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(model.nv)).vector
    return Ag, np.array(dh0), data.com[0].copy(), float(data.mass[0])
