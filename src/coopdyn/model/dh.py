"""Front end for arms given by modified Denavit-Hartenberg parameters (Craig)."""

from __future__ import annotations

import numpy as np

from coopdyn.model.chain import Chain, ChainJoint
from coopdyn.model.compiled import PRISMATIC, REVOLUTE
from coopdyn.model.description import Arm, Limits, link_name

_Z = np.array([0.0, 0.0, 1.0])


def dh_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """``ⁱ⁻¹Tᵢ = RotX(alpha) · TransX(a) · RotZ(theta) · TransZ(d)`` as a 4×4 matrix."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    ct, st = np.cos(theta), np.sin(theta)
    return np.array([
        [ct, -st, 0.0, a],
        [st * ca, ct * ca, -sa, -sa * d],
        [st * sa, ct * sa, ca, ca * d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def limits_tuple(limits: Limits | None) -> tuple[float, float, float, float]:
    """``(lower, upper, velocity, effort)`` with ``±inf`` where a limit is absent."""
    if limits is None:
        return (-np.inf, np.inf, np.inf, np.inf)
    pick = lambda v, default: default if v is None else float(v)  # noqa: E731
    return (pick(limits.lower, -np.inf), pick(limits.upper, np.inf),
            pick(limits.velocity, np.inf), pick(limits.effort, np.inf))


def dh_chain(arm: Arm) -> Chain:
    """The chain of a DH arm.

    Rotation about z and translation along z commute, so the joint motion can follow the
    whole DH transform: ``RotX(α)TransX(a)RotZ(θ+q)TransZ(d) = [RotX(α)TransX(a)RotZ(θ)TransZ(d)]·RotZ(q)``,
    and likewise for ``d + q``. The placement is the DH transform at ``q = 0`` and the axis is z.
    """
    joints = []
    for k, link in enumerate(arm.links):
        dh = link.dh
        joints.append(ChainJoint(
            name=f"{arm.name}/{link_name(link, k)}",
            joint_type=REVOLUTE if link.joint == "revolute" else PRISMATIC,
            placement=dh_transform(dh.alpha, dh.a, dh.d, dh.theta),
            axis=_Z,
            mass=float(link.mass),
            com=np.array(link.com, float),
            inertia=link.inertia.matrix,
            limits=limits_tuple(link.limits),
        ))
    return Chain(joints=tuple(joints), tool=arm.tool.matrix)
