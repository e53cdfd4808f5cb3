"""URDF arms in the Pinocchio reference, read by Pinocchio's *own* URDF parser.

``pin.buildModelFromUrdf`` reads the file (merging fixed joints, lumping inertias and adding
a frame per link), and ``pin.buildReducedModel`` locks every joint off the chain at the
neutral configuration (lumping what it carries: a gripper's fingers, say); the joints from
``root_link`` to ``tip_link`` are then copied, with their placements, joint models and lumped
inertias, into the reference model. Nothing here uses
coopdyn's URDF front end, so an agreement between the two is evidence, not echo.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coopdyn.model.description import UrdfArm


def _urdf_model(arm: UrdfArm) -> pin.Model:
    """The URDF's model with every joint off the chain from root_link to tip_link locked."""
    full = pin.buildModelFromUrdf(arm.urdf)
    chain = set(urdf_chain_ids(full, arm.root_link, arm.tip_link))
    locked = [j for j in range(1, full.njoints) if j not in chain]
    return pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full


def _body_frame(model: pin.Model, link: str) -> pin.Frame:
    if not model.existFrame(link, pin.FrameType.BODY):
        raise KeyError(f"no link {link!r} in the Pinocchio model")
    return model.frames[model.getFrameId(link, pin.FrameType.BODY)]


def _one_coordinate(joint: pin.JointModel) -> pin.JointModel:
    """The same joint with ``nq == nv``: Pinocchio reads ``continuous`` as an unbounded revolute
    joint (``q = (cos θ, sin θ)``); the reference uses the angle, as coopdyn does."""
    if joint.nq == joint.nv:
        return joint
    data = joint.createData()
    joint.calc(data, np.array([1.0, 0.0]))
    S = np.asarray(data.S).ravel()  # Pinocchio order [v; ω]
    return pin.JointModel(pin.JointModelRevoluteUnaligned(S[3:6]))


def urdf_chain_ids(model: pin.Model, root_link: str, tip_link: str) -> list[int]:
    """Pinocchio joint ids from below ``root_link`` down to ``tip_link``'s joint."""
    root = _body_frame(model, root_link).parentJoint
    ids, j = [], _body_frame(model, tip_link).parentJoint
    while j != root:
        if j == 0:
            raise ValueError(f"{tip_link!r} is not below {root_link!r}")
        ids.append(j)
        j = model.parents[j]
    return ids[::-1]


def pinocchio_urdf_loader(model: pin.Model, root_joint: int, mount: pin.SE3, arm: UrdfArm):
    """Add ``arm`` under joint ``root_joint`` with ``root_link`` at ``mount`` (in that joint).

    Returns ``(joint_ids, last_joint_id, tool)``: the new joint ids base to tip, the last one,
    and the EE frame in the last joint frame (``tip_link``'s frame · ``arm.tool``).
    """
    src = _urdf_model(arm)
    root_frame = _body_frame(src, arm.root_link)
    tip_frame = _body_frame(src, arm.tip_link)
    parent, ids = root_joint, []
    for k, j in enumerate(urdf_chain_ids(src, arm.root_link, arm.tip_link)):
        placement = src.jointPlacements[j]
        if k == 0:
            placement = mount * root_frame.placement.inverse() * placement
        parent = model.addJoint(parent, _one_coordinate(src.joints[j]), placement,
                                f"{arm.name}/{src.names[j]}")
        model.appendBodyToJoint(parent, src.inertias[j], pin.SE3.Identity())
        ids.append(parent)
    tool = pin.SE3(pin.rpy.rpyToMatrix(*arm.tool.rpy), np.array(arm.tool.xyz, float))
    return ids, parent, tip_frame.placement * tool
