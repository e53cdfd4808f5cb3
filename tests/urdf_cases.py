"""Reusable systems with URDF arms, each with a consistent state and its Pinocchio twin.

The URDF arms of the Pinocchio twin come from Pinocchio's own URDF parser
(:mod:`tests.reference.pinocchio_urdf`). Builders:

- :func:`panda_arm`, :func:`ur5_arm`: the URDFs shipped in ``coopdyn/model/examples``.
- :func:`random_urdf_arm`: a seeded random URDF written to a folder, made to exercise the
  front end: general axes, ``continuous``/``prismatic`` joints, fixed joints before, between
  and after the moving ones, inertial frames with rpy, links lumped through fixed joints,
  side branches (rigid ones lumped, moving ones ignored), mass above ``root_link`` (ignored);
  with ``near_z``, joint axes within 1e-9…1e-3 rad of ±z.
- :func:`make_urdf_case`: like :func:`tests.systems.make_case` (closure by construction,
  rates in the null space of Pinocchio's closure Jacobian) for any description.
- :func:`build_case`: a named case (see :data:`CASE_NAMES`) → :class:`tests.systems.Case`
  with ``.system``, ``.state``, ``.ref``, ``.pin_q``, ``.pin_v``, ``.payload_pose``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import coopdyn as cd
from coopdyn.model.description import Base, Description, Grasp, Payload, Pose, UrdfArm
from tests.systems import Case, make_case, random_inertia, random_link, random_pose

EXAMPLES = cd.examples.directory()
PANDA_URDF = str(EXAMPLES / "panda.urdf")
UR5_URDF = str(EXAMPLES / "ur5_robot.urdf")


def panda_arm(name: str, mount: Pose = Pose(), tool: Pose = Pose(),
              tip_link: str = "panda_hand_tcp") -> UrdfArm:
    """A Franka Panda, ``panda_link0`` → ``tip_link`` (fingers are off the chain)."""
    return UrdfArm(name=name, urdf=PANDA_URDF, root_link="panda_link0", tip_link=tip_link,
                   mount=mount, tool=tool)


def ur5_arm(name: str, mount: Pose = Pose(), tool: Pose = Pose(),
            root_link: str = "base_link", tip_link: str = "tool0") -> UrdfArm:
    """A UR5, ``root_link`` → ``tip_link``."""
    return UrdfArm(name=name, urdf=UR5_URDF, root_link=root_link, tip_link=tip_link,
                   mount=mount, tool=tool)


# -- random URDF arms -------------------------------------------------------------------

def _f(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _origin(rng, spread: float = 0.3) -> str:
    xyz, rpy = rng.uniform(-spread, spread, 3), rng.uniform(-3, 3, 3)
    return f'<origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>'


def _inertial(rng, mass: float | None = None) -> str:
    mass = rng.uniform(0.3, 5.0) if mass is None else mass
    I = random_inertia(rng, 0.05 * mass).matrix
    entries = " ".join(f'i{"xyz"[a]}{"xyz"[b]}="{float(I[a, b])!r}"'
                       for a, b in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))
    return (f'<inertial>{_origin(rng, 0.2)}<mass value="{float(mass)!r}"/>'
            f'<inertia {entries}/></inertial>')


def _link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def _joint(rng, name: str, kind: str, parent: str, child: str, near_z: bool = False) -> str:
    extra = ""
    if kind != "fixed":
        axis = rng.normal(size=3) * rng.uniform(0.5, 3.0)  # not unit: the parsers normalize
        if rng.random() < 0.4:
            axis = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
        if near_z:  # within 1e-9…1e-3 rad of ±z, as CAD exports write them
            tilt = rng.normal(size=2) * 10.0 ** rng.uniform(-9, -3)
            axis = np.array([tilt[0], tilt[1], rng.choice([-1.0, 1.0])])
        if rng.random() < 0.15:  # URDF's default axis, (1, 0, 0)
            extra = ""
        else:
            extra = f'<axis xyz="{_f(axis)}"/>'
        extra += '<limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>'
    origin = _origin(rng) if rng.random() > 0.1 else ""  # no <origin>: identity
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{origin}{extra}</joint>')


def random_urdf(rng, n_moving: int, near_z: bool = False) -> str:
    """A random URDF robot; the arm is ``root`` → ``tip`` with ``n_moving`` moving joints
    (``near_z``: their axes all nearly ±z)."""
    parts = [_link("world", _inertial(rng)), _link("root", _inertial(rng)),
             _joint(rng, "world_to_root", "fixed", "world", "root"),
             _link("root_side", _inertial(rng)),
             _joint(rng, "root_side", "fixed", "root", "root_side")]
    parent = "root"
    for i in range(1, n_moving + 1):
        if rng.random() < 0.5:  # a virtual link before the joint: its origin composes in
            parts += [_link(f"v{i}"), _joint(rng, f"to_v{i}", "fixed", parent, f"v{i}")]
            parent = f"v{i}"
        kind = rng.choice(["revolute", "continuous", "prismatic"], p=[0.5, 0.25, 0.25])
        parts += [_link(f"l{i}", _inertial(rng)),
                  _joint(rng, f"j{i}", kind, parent, f"l{i}", near_z)]
        parent = f"l{i}"
        if rng.random() < 0.5:  # a rigid side link: lumped into l{i}
            parts += [_link(f"s{i}", _inertial(rng)),
                      _joint(rng, f"to_s{i}", "fixed", parent, f"s{i}")]
        if rng.random() < 0.3:  # a moving side branch: not part of the arm
            parts += [_link(f"b{i}", _inertial(rng)),
                      _joint(rng, f"to_b{i}", "revolute", parent, f"b{i}")]
    parts += [_link("flange", _inertial(rng)), _joint(rng, "to_flange", "fixed", parent, "flange"),
              _link("tip"), _joint(rng, "to_tip", "fixed", "flange", "tip"),
              _link("beyond", _inertial(rng)), _joint(rng, "to_beyond", "fixed", "tip", "beyond")]
    return '<?xml version="1.0"?>\n<robot name="random">\n' + "\n".join(parts) + "\n</robot>\n"


def random_urdf_arm(rng, name: str, n_moving: int, directory: str | Path,
                    near_z: bool = False) -> UrdfArm:
    """Write :func:`random_urdf` into ``directory`` and return an arm using it."""
    path = Path(directory) / f"{name}_{rng.integers(1 << 62)}.urdf"
    path.write_text(random_urdf(rng, n_moving, near_z))
    return UrdfArm(name=name, urdf=str(path), root_link="root", tip_link="tip",
                   mount=random_pose(rng, 0.6), tool=random_pose(rng, 0.2))


# -- systems and cases -----------------------------------------------------------------

def arm_mass(arms) -> float:
    """Total mass (kg) of the moving bodies of ``arms``."""
    probe = Description(base=Base(fixed=True), arms=tuple(arms))
    return float(cd.System(probe).model.bodies["mass"].sum())


def describe(rng, arms, *, base: str = "light", gravity: bool = False,
             payload: bool = True) -> Description:
    """A system around ``arms``: ``base`` is ``light``, ``heavy`` or ``fixed``."""
    arms = tuple(arms)
    if base == "fixed":
        base_spec = Base(fixed=True)
    else:
        mass = arm_mass(arms) * (rng.uniform(0.5, 2.0) if base == "light" else 1e3)
        base_spec = Base(mass=mass, com=tuple(rng.uniform(-0.1, 0.1, 3)),
                         inertia=random_inertia(rng, 0.1 * mass))
    pay = None
    if payload:
        mass = rng.uniform(2.0, 30.0)
        pay = Payload(mass=mass, inertia=random_inertia(rng, 0.05 * mass),
                      grasps=tuple(Grasp(arm=a.name) for a in arms))
    g = tuple(rng.normal(size=3) * 4.0) if gravity else (0.0, 0.0, 0.0)
    return Description(name="urdf-case", base=base_spec, arms=arms, gravity=g, payload=pay)


make_urdf_case = make_case  # random joints, closure by construction, consistent rates


def _dh_arm(rng, name: str, n: int):
    return cd.model.Arm(name=name, mount=random_pose(rng, 0.6), tool=random_pose(rng, 0.2),
                        links=tuple(random_link(rng, rng.random() < 0.3) for _ in range(n)))


def case_description(name: str, rng, directory: str | Path, *,
                     gravity: bool = False) -> Description:
    """The description of named case ``name`` (see :data:`CASE_NAMES`); random URDFs go to
    ``directory``; ``gravity`` draws a random gravity vector."""
    mount = lambda: random_pose(rng, 0.6)  # noqa: E731
    arms = {
        "panda": lambda: [panda_arm("left", mount()), panda_arm("right", mount())],
        "panda-hand": lambda: [panda_arm("left", mount(), random_pose(rng, 0.2), "panda_hand")],
        "ur5": lambda: [ur5_arm("ur5", mount(), random_pose(rng, 0.2))],
        "ur5-world": lambda: [ur5_arm("a", mount(), root_link="world"),
                              ur5_arm("b", mount(), tip_link="wrist_3_link")],
        "mixed": lambda: [_dh_arm(rng, "dh", 6), ur5_arm("ur5", mount())],
        "mixed3": lambda: [panda_arm("panda", mount()), _dh_arm(rng, "dh", 4),
                           random_urdf_arm(rng, "rand", 5, directory)],
        "random": lambda: [random_urdf_arm(rng, "r0", 6, directory),
                           random_urdf_arm(rng, "r1", 7, directory)],
        "near-z": lambda: [random_urdf_arm(rng, "z0", 6, directory, near_z=True),
                           random_urdf_arm(rng, "z1", 5, directory, near_z=True)],
    }[name.split(":")[0]]()
    base = name.split(":")[1] if ":" in name else "light"
    return describe(rng, arms, base=base, gravity=gravity, payload=not name.endswith("free"))


CASE_NAMES = ("panda", "panda-hand", "ur5", "ur5-world:fixed", "mixed", "mixed:heavy", "mixed3",
              "random", "random:fixed", "near-z", "panda:light:free")


def build_case(name: str, seed: int = 0, directory: str | Path | None = None, *,
               gravity: bool = False, **kwargs) -> Case:
    """Named case (``kind[:base][:free]``, see :data:`CASE_NAMES`); random URDFs go to
    ``directory`` (default a new temporary folder). ``kwargs`` (``q``, ``zero_momentum``,
    ``speed``) go to :func:`make_urdf_case`."""
    rng = np.random.default_rng(5000 + seed)
    directory = directory if directory is not None else tempfile.mkdtemp(prefix="coopdyn-urdf-")
    description = case_description(name, rng, directory, gravity=gravity)
    return make_urdf_case(rng, description, **kwargs)
