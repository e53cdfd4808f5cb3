"""An independent Pinocchio model of a coopdyn system, built from its *description*.

Nothing here uses coopdyn's compiled model or kernels: DH and mount transforms are built
with Pinocchio's own SE3 algebra, so an agreement between the two is evidence, not echo.

The Pinocchio model is a free-flyer base (or the universe for a fixed base), the arms,
and the payload as a second free body; the grasps become one 6-D rigid constraint each.
With ``fuse_payload`` the payload is instead a body fixed to arm 0's last link (as coopdyn
models it) and only the other arms' grasps are constraints: the smaller model a Pinocchio
user would write for speed (the benchmarks' peer).
Velocities in Pinocchio are ``[v; ω]`` in local frames; coopdyn's are ``[ω; v]``. The
conversions live here and only here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from coopdyn.model.description import Arm, Description, UrdfArm
from tests.reference.pinocchio_urdf import pinocchio_urdf_loader


def _se3_pose(pose) -> pin.SE3:
    return pin.SE3(pin.rpy.rpyToMatrix(*pose.rpy), np.array(pose.xyz, float))


def _dh_se3(dh) -> pin.SE3:
    rx = pin.SE3(pin.rpy.rpyToMatrix(dh.alpha, 0.0, 0.0), np.zeros(3))
    tx = pin.SE3(np.eye(3), np.array([dh.a, 0.0, 0.0]))
    rz = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, dh.theta), np.zeros(3))
    tz = pin.SE3(np.eye(3), np.array([0.0, 0.0, dh.d]))
    return rx * tx * rz * tz


def _inertia(mass, com, inertia) -> pin.Inertia:
    return pin.Inertia(float(mass), np.array(com, float), inertia.matrix)


@dataclass
class PinocchioReference:
    """Pinocchio model, data and the index bookkeeping for one coopdyn description."""

    model: pin.Model
    floating: bool
    ee_frames: list[int]
    last_joints: list[int]
    arm_joint_ids: list[list[int]]
    payload_joint: int | None            # the payload's free-flyer (None when fused or absent)
    grasp_frames: list[int]
    tool_placements: list[pin.SE3]
    grasp_placements: list[pin.SE3]      # each grasp in the payload frame
    holder: int = 0                      # the joint carrying the payload (and its grasp frames)
    holder_placement: pin.SE3 = field(default_factory=pin.SE3.Identity)  # payload frame in it
    data: pin.Data = field(init=False)

    def __post_init__(self):
        self.data = self.model.createData()

    # -- sizes ------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def nb(self) -> int:
        return 6 if self.floating else 0

    @property
    def n_joints(self) -> int:
        return sum(len(ids) for ids in self.arm_joint_ids)

    # -- state conversion ------------------------------------------------------------
    def configuration(self, base_position, base_quaternion, q, payload_pose=None) -> np.ndarray:
        """Pinocchio ``q``: [base (7)], arm joints, [payload (7)]."""
        parts = []
        if self.floating:
            parts += [base_position, base_quaternion]
        parts.append(q)
        if self.payload_joint is not None:
            parts += [payload_pose[:3, 3], pin.Quaternion(payload_pose[:3, :3]).coeffs()]
        return np.concatenate([np.asarray(p, float).ravel() for p in parts])

    def velocity(self, base_twist, qd, payload_twist=None, payload_pose=None) -> np.ndarray:
        """Pinocchio ``v`` from coopdyn's ``[ω; v]`` base twist and payload ``[ω; v_com]`` world twist."""
        parts = []
        if self.floating:
            parts += [base_twist[3:], base_twist[:3]]
        parts.append(qd)
        if self.payload_joint is not None:
            R = payload_pose[:3, :3]
            parts += [R.T @ payload_twist[3:], R.T @ payload_twist[:3]]
        return np.concatenate([np.asarray(p, float).ravel() for p in parts])

    def split_velocity(self, v):
        """Pinocchio ``v`` (or ``a``) → (coopdyn base [ω; v] body, joints, payload local [ω; v])."""
        v = np.asarray(v)
        base = np.concatenate([v[3:6], v[0:3]]) if self.floating else np.zeros(6)
        joints = v[self.nb:self.nb + self.n_joints]
        payload = None
        if self.payload_joint is not None:
            w = v[self.nb + self.n_joints:]
            payload = np.concatenate([w[3:], w[:3]])
        return base, joints, payload

    def motion_rows(self, M: np.ndarray) -> np.ndarray:
        """Reorder Pinocchio ``[v; ω]`` rows (..., 6, k) into ``[ω; v]``."""
        return np.concatenate([M[..., 3:6, :], M[..., 0:3, :]], axis=-2)

    def coopdyn_columns(self, J: np.ndarray) -> np.ndarray:
        """Reorder Pinocchio velocity columns into coopdyn's ``[V_b [ω; v]; q̇]`` (payload dropped)."""
        cols = []
        if self.floating:
            cols += [J[:, 3:6], J[:, 0:3]]
        cols.append(J[:, self.nb:self.nb + self.n_joints])
        return np.concatenate(cols, axis=1)

    # -- constraints -------------------------------------------------------------------
    @property
    def fused(self) -> bool:
        """The payload rides on arm 0's last link (no free body, no constraint for arm 0)."""
        return self.payload_joint is None and bool(self.grasp_frames)

    def constraint_models(self):
        """One 6-D rigid constraint per grasp, between EE frame and payload grasp frame (arm 0's
        is built in when the payload is fused to it)."""
        cms = pin.StdVec_RigidConstraintModel()
        for j, jid in enumerate(self.last_joints):
            if self.fused and j == 0:
                continue
            cms.append(pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D, self.model, jid, self.tool_placements[j],
                self.holder, self.holder_placement * self.grasp_placements[j],
                pin.ReferenceFrame.LOCAL))
        return cms

    def closure_constraint_jacobian(self, q) -> np.ndarray:
        """(6m, nv): ``J_ee_j − J_grasp_j`` in LOCAL_WORLD_ALIGNED; zero on consistent velocities."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        rows = []
        for fe, fg in zip(self.ee_frames, self.grasp_frames):
            Je = pin.getFrameJacobian(self.model, self.data, fe, pin.LOCAL_WORLD_ALIGNED)
            Jg = pin.getFrameJacobian(self.model, self.data, fg, pin.LOCAL_WORLD_ALIGNED)
            rows.append(Je - Jg)
        return np.vstack(rows)


def build_reference(description: Description, base_pose: np.ndarray | None = None,
                    urdf_loader=pinocchio_urdf_loader, *,
                    fuse_payload: bool = False) -> PinocchioReference:
    """Pinocchio model of ``description``; ``base_pose`` (4, 4) places a fixed base in the world;
    ``fuse_payload`` fixes the payload to arm 0's last link (``T_o = T_e0 G_0⁻¹``)."""
    model = pin.Model()
    model.gravity = pin.Motion(np.array(description.gravity, float), np.zeros(3))
    base = description.base
    floating = not base.fixed
    if floating:
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
        model.appendBodyToJoint(root, _inertia(base.mass, base.com, base.inertia), pin.SE3.Identity())
        root_placement = pin.SE3.Identity()
    else:
        root = 0
        root_placement = pin.SE3(base_pose) if base_pose is not None else pin.SE3.Identity()
    ee_frames, last_joints, arm_ids, tools = [], [], [], []
    for arm in description.arms:
        mount = root_placement * _se3_pose(arm.mount)
        if isinstance(arm, Arm):
            ids, last, tool = _add_dh_arm(model, root, mount, arm)
        elif isinstance(arm, UrdfArm):
            ids, last, tool = urdf_loader(model, root, mount, arm)
        else:  # pragma: no cover
            raise TypeError(arm)
        arm_ids.append(ids)
        last_joints.append(last)
        tools.append(tool)
        ee_frames.append(model.addFrame(pin.Frame(f"{arm.name}_ee", last, tool, pin.FrameType.OP_FRAME)))
    payload_joint, grasp_frames, grasps = None, [], []
    holder, at = 0, pin.SE3.Identity()
    if description.payload is not None:
        p = description.payload
        grasps = [_se3_pose(next(g for g in p.grasps if g.arm == arm.name).pose)
                  for arm in description.arms]
        if fuse_payload:
            holder, at = last_joints[0], tools[0] * grasps[0].inverse()
        else:
            holder = payload_joint = model.addJoint(0, pin.JointModelFreeFlyer(),
                                                    pin.SE3.Identity(), "payload")
        model.appendBodyToJoint(holder, _inertia(p.mass, (0, 0, 0), p.inertia), at)
        for arm, placement in zip(description.arms, grasps):
            grasp_frames.append(model.addFrame(pin.Frame(f"grasp_{arm.name}", holder,
                                                         at * placement, pin.FrameType.OP_FRAME)))
    return PinocchioReference(model=model, floating=floating, ee_frames=ee_frames,
                              last_joints=last_joints, arm_joint_ids=arm_ids,
                              payload_joint=payload_joint, grasp_frames=grasp_frames,
                              tool_placements=tools, grasp_placements=grasps, holder=holder,
                              holder_placement=at)


def _add_dh_arm(model, root, mount, arm: Arm):
    parent = root
    ids = []
    for k, link in enumerate(arm.links):
        placement = _dh_se3(link.dh)
        if k == 0:
            placement = mount * placement
        joint = pin.JointModelRZ() if link.joint == "revolute" else pin.JointModelPZ()
        parent = model.addJoint(parent, joint, placement, f"{arm.name}_j{k + 1}")
        model.appendBodyToJoint(parent, _inertia(link.mass, link.com, link.inertia), pin.SE3.Identity())
        ids.append(parent)
    return ids, parent, _se3_pose(arm.tool)
