"""The compiled model: a flat, immutable array form of a system that the kernels read.

Modelled on Pinocchio's ``Model`` and MuJoCo's ``mjModel``. The system is a tree: a base
(index −1) and ``n`` moving bodies, each moved by one joint. Every joint has a placement in
its parent body frame and an axis, so DH and URDF arms compile into the same form. The
bodies are numbered arm by arm in file order, base to tip, and body ``i`` is moved by joint
variable ``q[i]``.

Three NumPy structured arrays hold everything a kernel needs, so a kernel takes three
arguments for the whole model:

``bodies`` (n,) of :data:`BODY_DTYPE`
    per body: parent index, joint type, joint placement in the parent at ``q = 0``,
    inertia about the body origin ``(m, h, Ī)``, limits. The joint axis is the body frame's
    z axis (revolute: ``S = [e_z; 0]``, prismatic: ``S = [0; e_z]``); ``link_R`` orients the
    body frame in the link frame of the DH or URDF description.
``arms`` (m,) of :data:`ARM_DTYPE`
    per arm: first and last body, tool (EE) frame in the last body, grasp (EE frame in
    the payload frame).
``system`` (1,) of :data:`SYSTEM_DTYPE`
    base (fixed flag, inertia about the base origin), payload inertia, gravity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

REVOLUTE = 0
PRISMATIC = 1

BODY_DTYPE = np.dtype([
    ("parent", np.int64),               # parent body index; −1 is the base
    ("joint_type", np.int64),           # REVOLUTE or PRISMATIC
    ("arm", np.int64),                  # index of the arm the body belongs to
    ("placement_R", np.float64, (3, 3)),  # joint frame in the parent frame at q = 0
    ("placement_p", np.float64, (3,)),    # m, parent frame
    ("link_R", np.float64, (3, 3)),     # body frame in the front end's link frame
                                        # (the joint axis is the body z axis)
    ("mass", np.float64),               # kg
    ("h", np.float64, (3,)),            # first moment m·c, kg·m, body frame
    ("Ibar", np.float64, (3, 3)),       # rotational inertia about the body origin, kg·m²
    ("I6", np.float64, (6, 6)),         # the same inertia as a 6×6 spatial matrix
    ("lower", np.float64),              # position limits, rad or m (±inf if none)
    ("upper", np.float64),
    ("velocity_limit", np.float64),     # rad/s or m/s (inf if none)
    ("effort_limit", np.float64),       # N·m or N (inf if none)
], align=True)

ARM_DTYPE = np.dtype([
    ("first", np.int64),                # first body of the arm
    ("last", np.int64),                 # last body: carries the end-effector
    ("tool_R", np.float64, (3, 3)),     # EE frame in the last body frame
    ("tool_p", np.float64, (3,)),
    ("grasp_R", np.float64, (3, 3)),    # EE frame in the payload frame
    ("grasp_p", np.float64, (3,)),
], align=True)

SYSTEM_DTYPE = np.dtype([
    ("fixed_base", np.bool_),
    ("base_mass", np.float64),          # kg (0 for a fixed base)
    ("base_h", np.float64, (3,)),       # kg·m, base frame
    ("base_Ibar", np.float64, (3, 3)),  # about the base origin, kg·m², base axes
    ("base_I6", np.float64, (6, 6)),    # the same as a 6×6 spatial matrix
    ("has_payload", np.bool_),
    ("payload_mass", np.float64),       # kg
    ("payload_inertia", np.float64, (3, 3)),  # about its COM, payload axes, kg·m²
    ("grasp_length_sq", np.float64),    # ℓ² = max(mean |grasp offset|², (1 cm)²), m²
    ("gravity", np.float64, (3,)),      # world frame, m/s²
], align=True)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Model:
    """Compiled, immutable arrays of a system; built by :func:`coopdyn.model.compile_model`.

    bodies : (n,) record array of :data:`BODY_DTYPE`, one per moving body (= joint).
    arms : (m,) record array of :data:`ARM_DTYPE`, one per arm.
    system : (1,) record array of :data:`SYSTEM_DTYPE`: base, payload, gravity.
    home : (n,) home joint positions, rad or m.
    Frames and units of the record fields: the dtype comments and the module docstring.
    """

    bodies: np.ndarray
    arms: np.ndarray
    system: np.ndarray
    arm_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    home: np.ndarray  # (n,) home joint positions, rad or m
    n_joints: int = field(init=False)       # joint variables n (= moving bodies)
    n_arms: int = field(init=False)         # arms m
    fixed_base: bool = field(init=False)    # the base cannot move
    has_payload: bool = field(init=False)   # the arms hold a common payload
    n_velocities: int = field(init=False)   # size of [V_b; q̇]: n + 6, or n for a fixed base
    state_size: int = field(init=False)     # size of a state vector: 13 + 2n

    def __post_init__(self):
        for a in (self.bodies, self.arms, self.system, self.home):
            _frozen(a)
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("n_joints", int(self.bodies.shape[0]))
        set_("n_arms", int(self.arms.shape[0]))
        set_("fixed_base", bool(self.system[0]["fixed_base"]))
        set_("has_payload", bool(self.system[0]["has_payload"]))
        set_("n_velocities", self.n_joints + (0 if self.fixed_base else 6))
        set_("state_size", 13 + 2 * self.n_joints)

    @property
    def gravity(self) -> np.ndarray:
        """(3,) gravity in the world frame, m/s²."""
        return self.system[0]["gravity"]

    def arm_slice(self, arm: int) -> slice:
        """Slice of arm ``arm``'s joints in ``q``."""
        a = self.arms[arm]
        return slice(int(a["first"]), int(a["last"]) + 1)

    @property
    def total_mass(self) -> float:
        """Mass of base (0 if fixed), arms and payload, kg."""
        s = self.system[0]
        return float(s["base_mass"] + self.bodies["mass"].sum() + s["payload_mass"])
