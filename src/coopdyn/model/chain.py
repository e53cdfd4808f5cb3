"""The front-end-neutral form of one arm: a serial chain of one-DoF joints.

The DH front end (:mod:`coopdyn.model.dh`) and the URDF front end
(:mod:`coopdyn.model.urdf`) both produce a :class:`Chain`; :mod:`coopdyn.model.compile`
turns chains into the flat :class:`~coopdyn.model.compiled.Model`.
"""

from __future__ import annotations

from dataclasses import dataclass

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
