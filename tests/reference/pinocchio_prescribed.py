"""Prescribed joint motion ``ξ`` (the paper's rheonomic term) in Pinocchio.

coopdyn's ``prescribed_motion`` row k is a twist ``[ω; v]`` in link k's frame added to joint
k's ``Φ_k q̇_k``. Pinocchio has no such input, but the same kinematics follow from a model
with a free-flyer joint inserted right after each arm joint, at the identity configuration,
whose velocity is ``ξ_k``: the body behind it then moves with ``v_parent + S_k q̇_k + ξ_k``.
Built from a :class:`~tests.reference.pinocchio_model.PinocchioReference`, so it shares its
independence from coopdyn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tests.reference.pinocchio_model import PinocchioReference


@dataclass
class PrescribedTwin:
    """The ξ model at one state: Pinocchio model and data after forward kinematics."""

    model: pin.Model
    data: pin.Data
    q: np.ndarray
    v: np.ndarray
    link_joints: list[int]        # per arm joint k (coopdyn order): the joint carrying link k
    ee_frames: list[int]
    payload_joint: int | None

    def ee_twists(self) -> np.ndarray:
        """(m, 6) ``[ω; v]`` world-aligned twists of the EE frames."""
        out = []
        for f in self.ee_frames:
            m = pin.getFrameVelocity(self.model, self.data, f, pin.LOCAL_WORLD_ALIGNED)
            out.append(np.concatenate([m.angular, m.linear]))
        return np.array(out)

    def link_velocities(self) -> np.ndarray:
        """(n, 6) ``[ω; v]`` of every link, in its own frame."""
        return np.array([np.concatenate([self.data.v[j].angular, self.data.v[j].linear])
                         for j in self.link_joints])

    def payload_twist(self, payload_pose) -> np.ndarray:
        """``[ω; v_com]`` (6,) of the payload, world frame (its frame origin is the COM)."""
        vp, R = self.data.v[self.payload_joint], payload_pose[:3, :3]
        return np.concatenate([R @ vp.angular, R @ vp.linear])

    def momentum(self) -> np.ndarray:
        """``[L about the world origin; p]`` (6,), payload included."""
        pin.computeCentroidalMomentum(self.model, self.data, self.q, self.v)
        h, c = self.data.hg, self.data.com[0]
        return np.concatenate([h.angular + np.cross(c, h.linear), h.linear])


def prescribed_twin(ref: PinocchioReference, pin_q, pin_v, xi, payload_pose=None) -> PrescribedTwin:
    """The ξ model of ``ref`` at Pinocchio state ``(pin_q, pin_v)`` with ``xi`` (n, 6).

    The payload (a free body in ``ref``) is given the twist that carries it rigidly with arm
    0's end-effector, as coopdyn's payload moves: ``ω`` and ``v_com = v_e + ω × (c − p_e)``.
    """
    m0 = ref.model
    model = pin.Model()
    model.gravity = m0.gravity
    arm_ids = [i for ids in ref.arm_joint_ids for i in ids]
    k_of = {jid: k for k, jid in enumerate(arm_ids)}
    new = {0: 0}                                  # old joint id → joint carrying its body
    q, v = [], []
    for jid in range(1, m0.njoints):
        j = model.addJoint(new[m0.parents[jid]], m0.joints[jid], m0.jointPlacements[jid],
                           m0.names[jid])
        iq, iv = m0.idx_qs[jid], m0.idx_vs[jid]
        q.append(pin_q[iq:iq + m0.nqs[jid]])
        v.append(pin_v[iv:iv + m0.nvs[jid]])
        if jid in k_of:
            j = model.addJoint(j, pin.JointModelFreeFlyer(), pin.SE3.Identity(),
                               m0.names[jid] + "_xi")
            q.append(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
            x = np.asarray(xi[k_of[jid]], float)
            v.append(np.concatenate([x[3:], x[:3]]))
        model.appendBodyToJoint(j, m0.inertias[jid], pin.SE3.Identity())
        new[jid] = j
    ee_frames = [model.addFrame(pin.Frame(f"ee{j}", new[last], tool, pin.FrameType.OP_FRAME))
                 for j, (last, tool) in enumerate(zip(ref.last_joints, ref.tool_placements))]
    twin = PrescribedTwin(model=model, data=model.createData(), q=np.concatenate(q),
                          v=np.concatenate(v), link_joints=[new[i] for i in arm_ids],
                          ee_frames=ee_frames,
                          payload_joint=None if ref.payload_joint is None else new[ref.payload_joint])
    pin.forwardKinematics(model, twin.data, twin.q, twin.v)
    pin.updateFramePlacements(model, twin.data)
    if twin.payload_joint is not None:
        V0 = twin.ee_twists()[0]
        R, c = payload_pose[:3, :3], payload_pose[:3, 3]
        w = V0[:3]
        v_com = V0[3:] + np.cross(w, c - twin.data.oMf[ee_frames[0]].translation)
        iv = model.idx_vs[twin.payload_joint]
        twin.v[iv:iv + 6] = np.concatenate([R.T @ v_com, R.T @ w])
        pin.forwardKinematics(model, twin.data, twin.q, twin.v)
        pin.updateFramePlacements(model, twin.data)
    return twin
