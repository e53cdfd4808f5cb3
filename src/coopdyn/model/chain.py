"""The front-end-neutral form of one arm: a serial chain of one-DoF joints.

The DH front end (:mod:`coopdyn.model.dh`) and the URDF front end
(:mod:`coopdyn.model.urdf`) both produce a :class:`Chain`; :mod:`coopdyn.model.compile`
turns chains into the flat :class:`~coopdyn.model.compiled.Model`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True, eq=False)
class ChainJoint:
    """One joint and the body it moves.

    placement : (4, 4) joint frame in the previous body frame at ``q = 0`` (the first joint:
        in the arm's root frame). The body frame is the joint frame moved by the joint.
    axis : (3,) unit joint axis in the body frame.
    mass : kg. com : (3,) m, body frame. inertia : (3, 3) kg·m² about the COM, body axes.
    limits : (lower, upper, velocity, effort), ``±inf`` where absent.
    """

    name: str
    joint_type: int
    placement: np.ndarray
    axis: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    limits: tuple[float, float, float, float] = (-np.inf, np.inf, np.inf, np.inf)


@dataclass(frozen=True, eq=False)
class Chain:
    """An arm's joints base to tip, and the EE frame (4, 4) in the last body frame."""

    joints: tuple[ChainJoint, ...]
    tool: np.ndarray


def rotation_onto_z(axis: np.ndarray) -> np.ndarray:
    """A rotation ``R`` (3, 3) with ``R e_z = axis`` (unit): the least rotation that does it.

    Rodrigues about ``k = e_z × a`` (``|k| = sin``): ``R = 1 + K + K² (1 − cos)/sin²``, with
    ``(1 − cos)/sin² = 1/(1 + cos)`` written as ``(1 − cos)/|k|²`` when ``cos < 0``, so that an
    axis near −z keeps its digits (``1 + cos`` would be all rounding there).
    """
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    c = float(a[2])
    k = np.array([-a[1], a[0], 0.0])                # e_z × a
    s2 = float(k @ k)
    if s2 == 0.0:
        return np.eye(3) if c > 0.0 else np.diag([1.0, -1.0, -1.0])  # half a turn about x
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + K + K @ K * ((1.0 / (1.0 + c)) if c >= 0.0 else (1.0 - c) / s2)


def _rotation4(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def z_aligned(chain: Chain) -> tuple[Chain, list[np.ndarray]]:
    """The same chain with every joint axis along its body's z (RBDA's joint-frame convention).

    Body frame ``k`` is replaced by ``B'_k = B_k R_k`` with ``R_k e_z = axis_k``. Since
    ``R⁻¹ Rot(axis, q) R = Rot(z, q)``, placements become ``R_{k−1}ᵀ P_k R_k``, COMs and
    inertias are rotated into ``B'_k`` and the tool becomes ``R_lastᵀ T_tool``. Returns the
    new chain and the rotations ``R_k`` (3, 3) that map ``B'_k`` back to the front end's
    link frames (``T_link = T_body · R_kᵀ``).
    """
    joints = []
    rotations = []
    previous = np.eye(3)
    for joint in chain.joints:
        R = rotation_onto_z(joint.axis)
        joints.append(replace(
            joint, placement=_rotation4(previous.T) @ joint.placement @ _rotation4(R),
            axis=np.array([0.0, 0.0, 1.0]), com=R.T @ joint.com, inertia=R.T @ joint.inertia @ R))
        rotations.append(R)
        previous = R
    return Chain(joints=tuple(joints), tool=_rotation4(previous.T) @ chain.tool), rotations
