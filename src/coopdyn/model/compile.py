"""Compile a :class:`~coopdyn.model.description.Description` into a flat :class:`Model`."""

from __future__ import annotations

import numpy as np

from coopdyn.model.chain import Chain
from coopdyn.model.compiled import ARM_DTYPE, BODY_DTYPE, SYSTEM_DTYPE, Model
from coopdyn.model.description import Arm, Description, grasp_for
from coopdyn.model.dh import dh_chain
from coopdyn.model.errors import ModelError
from coopdyn.spatial import spatial_inertia_parameters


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
    """Flatten the description into the kernel arrays of :class:`Model`."""
    chains = [arm_chain(arm, i) for i, arm in enumerate(description.arms)]
    n = sum(len(c.joints) for c in chains)
    bodies = np.zeros(n, dtype=BODY_DTYPE)
    arms = np.zeros(len(chains), dtype=ARM_DTYPE)
    joint_names: list[str] = []
    i = 0
    for j, (arm, chain) in enumerate(zip(description.arms, chains)):
        arms[j]["first"] = i
        for k, joint in enumerate(chain.joints):
            placement = arm.mount.matrix @ joint.placement if k == 0 else joint.placement
            b = bodies[i]
            b["parent"] = -1 if k == 0 else i - 1
            b["joint_type"] = joint.joint_type
            b["arm"] = j
            b["placement_R"] = placement[:3, :3]
            b["placement_p"] = placement[:3, 3]
            b["axis"] = joint.axis / np.linalg.norm(joint.axis)
            b["mass"] = joint.mass
            b["h"], b["Ibar"] = spatial_inertia_parameters(joint.mass, joint.com, joint.inertia)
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


def _system_record(description: Description) -> np.ndarray:
    s = np.zeros(1, dtype=SYSTEM_DTYPE)
    base = description.base
    s["fixed_base"] = base.fixed
    if not base.fixed:
        s["base_mass"] = base.mass
        h, Ibar = spatial_inertia_parameters(float(base.mass), np.array(base.com, float),
                                             base.inertia.matrix)
        s["base_h"] = h
        s["base_Ibar"] = Ibar
    payload = description.payload
    s["has_payload"] = payload is not None
    if payload is not None:
        s["payload_mass"] = payload.mass
        s["payload_inertia"] = payload.inertia.matrix
    s["gravity"] = description.gravity
    return s
