"""Compile a :class:`~coopdyn.model.description.Description` into a flat :class:`Model`."""

from __future__ import annotations

import numpy as np

from coopdyn.model.chain import Chain, z_aligned
from coopdyn.model.compiled import ARM_DTYPE, BODY_DTYPE, SYSTEM_DTYPE, Model
from coopdyn.model.description import Arm, Description, grasp_for
from coopdyn.model.dh import dh_chain
from coopdyn.model.errors import ModelError
from coopdyn.spatial import spatial_inertia, spatial_inertia_parameters

_parameters = spatial_inertia_parameters.py_func   # plain Python: compiling a model compiles
_inertia6 = spatial_inertia.py_func                # no kernel


def arm_chain(arm, index: int) -> Chain:
    """The chain of ``arm`` from its front end; errors name ``arms[index]``."""
    if isinstance(arm, Arm):
        return dh_chain(arm)
    from coopdyn.model.urdf import urdf_chain  # the URDF parser loads only when needed
    try:
        return urdf_chain(arm)
    except ModelError as err:
        raise err.located(prefix=f"arms[{index}]") from None


def compile_model(description: Description) -> Model:
    """Flatten the description into the kernel arrays of :class:`Model`.

    Joint axes are aligned with the body z axes (:func:`coopdyn.model.chain.z_aligned`), so
    every kernel's motion subspace is ``e_z`` (revolute) or ``e_{v,z}`` (prismatic); each
    body keeps ``link_R``, its frame's orientation in the front end's link frame.
    """
    aligned = [z_aligned(arm_chain(arm, i)) for i, arm in enumerate(description.arms)]
    chains = [c for c, _ in aligned]
    n = sum(len(c.joints) for c in chains)
    bodies = np.zeros(n, dtype=BODY_DTYPE)
    arms = np.zeros(len(chains), dtype=ARM_DTYPE)
    joint_names: list[str] = []
    i = 0
    for j, (arm, chain) in enumerate(zip(description.arms, chains)):
        arms[j]["first"] = i
        for k, (joint, link_R) in enumerate(zip(chain.joints, aligned[j][1])):
            placement = arm.mount.matrix @ joint.placement if k == 0 else joint.placement
            b = bodies[i]
            b["parent"] = -1 if k == 0 else i - 1
            b["joint_type"] = joint.joint_type
            b["arm"] = j
            b["placement_R"] = placement[:3, :3]
            b["placement_p"] = placement[:3, 3]
            b["link_R"] = link_R
            b["mass"] = joint.mass
            b["h"], b["Ibar"] = _parameters(joint.mass, joint.com, joint.inertia)
            b["I6"] = _inertia6(joint.mass, joint.com, joint.inertia)
            b["lower"], b["upper"], b["velocity_limit"], b["effort_limit"] = joint.limits
            joint_names.append(joint.name)
            i += 1
        arms[j]["last"] = i - 1
        arms[j]["tool_R"] = chain.tool[:3, :3]
        arms[j]["tool_p"] = chain.tool[:3, 3]
        if description.payload is not None:
            grasp = grasp_for(description.payload, arm.name).pose.matrix
            arms[j]["grasp_R"] = grasp[:3, :3]
            arms[j]["grasp_p"] = grasp[:3, 3]
    return Model(bodies=bodies, arms=arms, system=_system_record(description),
                 arm_names=tuple(a.name for a in description.arms),
                 joint_names=tuple(joint_names), home=_home(description, chains))


def _home(description: Description, chains: list[Chain]) -> np.ndarray:
    """Home joint positions (n,): the file's ``home`` per arm, zeros elsewhere."""
    q = []
    for arm, chain in zip(description.arms, chains):
        values = (description.home or {}).get(arm.name)
        if values is None:
            values = (0.0,) * len(chain.joints)
        if len(values) != len(chain.joints):
            raise ModelError(f"has {len(values)} values but arm {arm.name!r} has "
                             f"{len(chain.joints)} joints", field=f"home.{arm.name}")
        q.extend(values)
    return np.array(q, dtype=np.float64)


GRASP_LENGTH_FLOOR = 0.01
"""The least length ``ℓ`` (m) that weighs moments against forces in the load-distribution
metric (:mod:`coopdyn.algorithms.distribution`). Grasps closer to the payload COM than
this (nearer than a gripper's size) are weighed as if this far: by their own tiny spread,
a moment was shared as a force couple growing as 1/spread (2.5e5 N for 1 N·m at 1 µm),
and the constraint solves, scaled by ``ℓ``, lost the moment rows (wrong accelerations for
grasps within 1e-7 m of the COM)."""


def _system_record(description: Description) -> np.ndarray:
    s = np.zeros(1, dtype=SYSTEM_DTYPE)
    base = description.base
    s["fixed_base"] = base.fixed
    if not base.fixed:
        s["base_mass"] = base.mass
        h, Ibar = _parameters(float(base.mass), np.array(base.com, float),
                                             base.inertia.matrix)
        s["base_h"] = h
        s["base_Ibar"] = Ibar
        s["base_I6"] = _inertia6(float(base.mass), np.array(base.com, float), base.inertia.matrix)
    payload = description.payload
    s["has_payload"] = payload is not None
    if payload is not None:
        s["payload_mass"] = payload.mass
        s["payload_inertia"] = payload.inertia.matrix
        l2 = float(np.mean([np.dot(g.xyz, g.xyz) for g in payload.grasps]))
        s["grasp_length_sq"] = max(l2, GRASP_LENGTH_FLOOR ** 2)   # the load-distribution metric
    s["gravity"] = description.gravity
    return s
