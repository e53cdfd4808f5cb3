"""Seeded random systems and closed, consistent states for the verification tests.

Closure is by construction: the joints are sampled first, the end-effector poses come
from the *Pinocchio* model, and the grasps are then chosen so that every loop closes.
Consistent rates are sampled in the null space of Pinocchio's closure Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
from scipy.linalg import null_space
from scipy.spatial.transform import Rotation

import coopdyn as cd
from coopdyn.model.compiled import PRISMATIC
from coopdyn.model.description import (
    DH, Arm, Base, Description, Grasp, Inertia, Link, Payload, Pose,
)
from tests.reference.pinocchio_model import PinocchioReference, build_reference


def random_inertia(rng, scale: float) -> Inertia:
    """A valid rotational inertia (kg·m²): positive, triangle inequality, random axes."""
    a, b = rng.uniform(0.4, 1.0, 2) * scale
    c = rng.uniform(abs(a - b) + 0.05 * scale, a + b - 0.05 * scale)
    R = Rotation.random(random_state=rng).as_matrix()
    return Inertia.from_matrix(R @ np.diag([a, b, c]) @ R.T)


def random_pose(rng, spread: float) -> Pose:
    return Pose(xyz=tuple(rng.uniform(-spread, spread, 3)), rpy=tuple(rng.uniform(-np.pi, np.pi, 3)))


def random_link(rng, prismatic: bool) -> Link:
    mass = rng.uniform(0.5, 8.0)
    return Link(
        joint="prismatic" if prismatic else "revolute",
        dh=DH(alpha=rng.uniform(-np.pi, np.pi), a=rng.uniform(-0.4, 0.4),
              d=rng.uniform(-0.4, 0.4), theta=rng.uniform(-np.pi, np.pi)),
        mass=mass, com=tuple(rng.uniform(-0.2, 0.2, 3)), inertia=random_inertia(rng, 0.05 * mass))


def random_description(rng, joints: list[int], *, base: str = "light", gravity: bool = False,
                       payload: bool = True, prismatic: float = 0.3) -> Description:
    """Random system with ``len(joints)`` arms; ``base`` is ``light``, ``heavy`` or ``fixed``."""
    arms = tuple(
        Arm(name=f"arm{j}", mount=random_pose(rng, 0.6), tool=random_pose(rng, 0.2),
            links=tuple(random_link(rng, rng.random() < prismatic) for _ in range(n)))
        for j, n in enumerate(joints))
    arm_mass = sum(link.mass for arm in arms for link in arm.links)
    if base == "fixed":
        base_spec = Base(fixed=True)
    else:
        mass = arm_mass * (rng.uniform(0.5, 2.0) if base == "light" else 1e3)
        base_spec = Base(mass=mass, com=tuple(rng.uniform(-0.1, 0.1, 3)),
                         inertia=random_inertia(rng, 0.1 * mass))
    g = tuple(rng.normal(size=3) * 4.0) if gravity else (0.0, 0.0, 0.0)
    pay = None
    if payload:
        mass = rng.uniform(2.0, 50.0)
        pay = Payload(mass=mass, inertia=random_inertia(rng, 0.05 * mass),
                      grasps=tuple(Grasp(arm=a.name) for a in arms))
    return Description(name=f"random{len(joints)}", base=base_spec, arms=arms, gravity=g,
                       payload=pay)


@dataclass
class Case:
    """A closed random system, a consistent state, and its Pinocchio twin."""

    system: cd.System
    state: cd.State
    ref: PinocchioReference
    pin_q: np.ndarray
    pin_v: np.ndarray
    payload_pose: np.ndarray | None


def sample_joints(rng, description: Description) -> np.ndarray:
    """(n,) random joints, base to tip and arm by arm: ±0.3 m prismatic, ±2 rad revolute."""
    types = cd.System(replace(description, payload=None)).model.bodies["joint_type"]
    return np.array([rng.uniform(-0.3, 0.3) if t == PRISMATIC else rng.uniform(-2.0, 2.0)
                     for t in types])


def close_by_construction(rng, description: Description, q, base_position, base_quaternion):
    """Choose grasps so that every arm holds the payload at configuration ``q``."""
    base_pose = pin.XYZQUATToSE3(np.concatenate([base_position, base_quaternion])).homogeneous
    ref = build_reference(replace(description, payload=None), base_pose=base_pose)
    pq = ref.configuration(base_position, base_quaternion, q)
    pin.framesForwardKinematics(ref.model, ref.data, pq)
    ee = [ref.data.oMf[f] for f in ref.ee_frames]
    centre = np.mean([T.translation for T in ee], axis=0) + rng.uniform(-0.1, 0.1, 3)
    T_o = pin.SE3(Rotation.random(random_state=rng).as_matrix(), centre)
    grasps = []
    for arm, T_e in zip(description.arms, ee):
        G = T_o.inverse() * T_e
        grasps.append(Grasp(arm=arm.name, xyz=tuple(G.translation),
                            rpy=tuple(pin.rpy.matrixToRpy(G.rotation))))
    return replace(description, payload=replace(description.payload, grasps=tuple(grasps))), base_pose


def case_at(rng, description: Description, state: cd.State, *, zero_momentum: bool = False,
            speed: float = 1.0) -> Case:
    """The Pinocchio twin at ``state``'s (closed) configuration, with fresh random rates
    in the null space of Pinocchio's closure Jacobian (and of its centroidal map, if asked)."""
    fixed = description.base.fixed
    ref = build_reference(description, base_pose=state.base_pose if fixed else None)
    T_o = None
    if description.payload is not None:
        pin.framesForwardKinematics(ref.model, ref.data, ref.configuration(
            state.base_position, state.base_quaternion, state.q, np.eye(4)))
        T_o = (ref.data.oMf[ref.ee_frames[0]] * ref.grasp_placements[0].inverse()).homogeneous
    pin_q = ref.configuration(state.base_position, state.base_quaternion, state.q, T_o)
    constraints = []
    if description.payload is not None:
        constraints.append(ref.closure_constraint_jacobian(pin_q))
    if zero_momentum and not fixed:
        constraints.append(pin.computeCentroidalMap(ref.model, ref.data, pin_q))
    if constraints:
        basis = null_space(np.vstack(constraints), rcond=1e-10)
        pin_v = basis @ rng.normal(size=basis.shape[1]) * speed
    else:
        pin_v = rng.normal(size=ref.nv) * speed
    base_twist, qd, _ = ref.split_velocity(pin_v)
    state = state.replace(base_twist=base_twist if not fixed else np.zeros(6), qd=qd)
    return Case(system=cd.System(description), state=state, ref=ref, pin_q=pin_q, pin_v=pin_v,
                payload_pose=T_o)


def make_case(rng, description: Description, *, q=None, zero_momentum: bool = False,
              speed: float = 1.0, origin=(0.0, 0.0, 0.0)) -> Case:
    """Random joints (or ``q``) and base pose (within 1 m of ``origin``, m, world), grasps
    chosen so every loop closes, and random closure-consistent rates. Works for DH and URDF
    arms alike."""
    q = sample_joints(rng, description) if q is None else np.asarray(q, float)
    base_position = np.asarray(origin, float) + rng.uniform(-1, 1, 3)
    base_quaternion = Rotation.random(random_state=rng).as_quat()
    if description.payload is not None:
        description, _ = close_by_construction(rng, description, q, base_position,
                                               base_quaternion)
    state = cd.State(base_position=base_position, base_quaternion=base_quaternion,
                     base_twist=np.zeros(6), q=q, qd=np.zeros(len(q)))
    return case_at(rng, description, state, zero_momentum=zero_momentum, speed=speed)


def assert_rel(actual, expected, rtol: float = 1e-9, scale: float | None = None, what: str = ""):
    """``max|actual − expected| ≤ rtol · scale``, scale defaulting to ``max|expected|`` (≥ 1e-12)."""
    actual = np.asarray(actual, float)
    expected = np.asarray(expected, float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    if scale is None:
        scale = max(float(np.max(np.abs(expected), initial=0.0)), 1e-12)
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:.1e} × {scale:.3e}"


CONFIGS = [
    # (joints per arm, base kind, prismatic share)
    ([6], "light", 0.0),
    ([7, 7], "light", 0.0),
    ([7, 6], "heavy", 0.3),
    ([3, 5, 4], "light", 0.4),
    ([1, 2, 7, 4], "light", 0.5),
    ([6, 6], "fixed", 0.3),
    ([7, 2, 5], "fixed", 0.3),
    ([4, 4], "heavy", 1.0),
]


def planar_pair_case() -> Case:
    """Two planar 3R arms on a fixed base hold a payload: the grasps over-constrain them
    (out-of-plane internal moments are not unique)."""
    def arm(name, sign):
        link = lambda a: Link(joint="revolute", dh=DH(a=a), mass=2.0,  # noqa: E731
                              com=(a / 2, 0, 0), inertia=Inertia(0.01, 0.05, 0.05))
        return Arm(name=name, links=(link(0.0), link(0.5), link(0.4)),
                   mount=Pose(xyz=(0.0, sign * 0.3, 0.0)), tool=Pose(xyz=(0.3, 0, 0)))

    desc = Description(base=Base(fixed=True), arms=(arm("a", 1.0), arm("b", -1.0)),
                       payload=Payload(mass=3.0, inertia=Inertia(0.1, 0.1, 0.1),
                                       grasps=(Grasp(arm="a"), Grasp(arm="b"))))
    return make_case(np.random.default_rng(9), desc)


def perturb_and_close(case, rng, scale: float):
    """Perturb every arm but the first, close the chain again, and check the closure.

    Returns ``(closed, perturbed_q)``; arm 0's joints are the Newton iteration's anchor.
    """
    s0 = case.system.joint_slice(0)
    q = case.state.q.copy()
    q[s0.stop:] += rng.normal(scale=scale, size=q.size - s0.stop)
    perturbed = case.state.replace(q=q)
    assert np.abs(cd.forward_kinematics(case.system, perturbed).closure_error).max() > 1e-3
    closed = cd.close_chain(case.system, perturbed)
    assert np.abs(cd.forward_kinematics(case.system, closed).closure_error).max() <= 1e-12
    np.testing.assert_array_equal(closed.q[s0], case.state.q[s0])
    return closed, q
