"""Front end for arms given by URDF: the joint chain from ``root_link`` down to ``tip_link``.

The file is read with ``urdf_parser_py`` (PyPI ``urdfdom-py``, the ROS parser); meshes are
never loaded, so missing mesh files and ``package://`` URIs do not matter.

How the chain is built:

- The joints on the path from ``root_link`` to ``tip_link`` become the arm's joints, base to
  tip. ``revolute`` and ``continuous`` are revolute joints (``continuous`` has no position
  limit), ``prismatic`` is prismatic, ``fixed`` joints are merged away. ``floating``,
  ``planar`` and ``mimic`` joints on the path are rejected, and so are joints off it that
  mimic one on it. Joints off the path (gripper fingers, say) are locked at zero: the links
  they carry are part of the body they hang from (as Pinocchio's ``buildReducedModel`` at
  the neutral configuration has them). ``<visual>``, ``<collision>`` and ``<material>`` are
  dropped before parsing: a slip in geometry does not stop a model whose dynamics are fine.
- A fixed joint's transform is composed into the next moving joint's placement, or, after the
  last moving joint, into the tool: ``Chain.tool`` = (fixed transforms from the last moving
  link to ``tip_link``) · ``arm.tool``.
- Each moving body is the child link of its joint together with every link attached to it
  through fixed joints (on or off the path) and locked joints off the path. Their inertias
  are lumped about the common COM: each ``<inertial>`` origin (xyz and rpy) is honoured, then
  the parallel-axis theorem. The links rigidly attached to ``root_link`` belong to the base:
  give their mass in the model file's ``base``.
- A moving body whose lumped mass is zero is rejected, as a DH link of zero mass is (for
  the last body the joint-space inertia would be singular; a massless body between two
  joints, a universal joint's cross, is a restriction of coopdyn's). Massless links (no
  ``<inertial>``, e.g. ``tool0`` or a TCP frame) are fine when attached by fixed joints. So
  is the last moving body when it has no inertia about its joint's axis (a point mass on a
  revolute axis, say).
- Each ``<inertial>`` must be positive semi-definite and keep the triangle inequality of its
  principal moments (to 1e-6 relative: printed values are rounded).
- Limits: ``lower = upper`` (URDF's default ``0, 0``) means no position limit, and
  ``lower > upper`` is rejected; a missing or non-positive velocity or effort means no such
  limit; a NaN or infinite value is rejected.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from coopdyn.model.chain import Chain, ChainJoint
from coopdyn.model.compiled import PRISMATIC, REVOLUTE
from coopdyn.model.description import UrdfArm, triangle_violation
from coopdyn.model.errors import ModelError
from coopdyn.spatial import homogeneous, rpy_to_rotation

_MOVING = {"revolute": REVOLUTE, "continuous": REVOLUTE, "prismatic": PRISMATIC}
_DEFAULT_AXIS = (1.0, 0.0, 0.0)  # URDF's default <axis>
_TRIANGLE_RTOL = 1e-6  # principal moments printed to a few digits may break it by rounding


def urdf_chain(arm: UrdfArm) -> Chain:
    """The chain of ``arm``: joints from ``arm.root_link`` to ``arm.tip_link`` of ``arm.urdf``.

    Raises :class:`ModelError` (field ``urdf``, ``root_link`` or ``tip_link``) naming the file
    and the offending joint or link.
    """
    robot = read_urdf(arm.urdf)
    parent_of, children_of = _tree(robot, arm.urdf)
    path = _path(robot, parent_of, arm)
    on_path = {joint.name for joint in path}
    _check_mimics(robot, on_path, arm.urdf)
    joints, T = [], np.eye(4)  # T: fixed transforms since the last moving body (or the root)
    for joint in path:
        T = T @ _origin(joint.origin)
        if not np.all(np.isfinite(T)):
            raise ModelError(f"{arm.urdf}: joint {joint.name!r} has a non-finite origin",
                             field="urdf")
        if joint.type == "fixed":
            continue
        mass, com, inertia = _lumped(robot, children_of, joint, on_path, arm.urdf)
        joints.append(ChainJoint(
            name=f"{arm.name}/{joint.name}", joint_type=_MOVING[joint.type], placement=T,
            axis=_axis(joint, arm.urdf), mass=mass, com=com, inertia=inertia,
            limits=_limits(joint, arm.urdf)))
        T = np.eye(4)
    if not joints:
        raise ModelError(f"{arm.urdf}: no movable joint between root_link {arm.root_link!r} and "
                         f"tip_link {arm.tip_link!r}", field="tip_link")
    _check_last_body(joints[-1], path, arm.urdf)
    return Chain(joints=tuple(joints), tool=T @ arm.tool.matrix)


def _check_last_body(last: ChainJoint, path: list, urdf: str) -> None:
    """The last moving body must have inertia about its revolute axis: nothing beyond it can
    give the joint any (its joint-space inertia would be zero at every configuration)."""
    if last.joint_type != REVOLUTE:
        return                               # a prismatic joint moves the mass, which is > 0
    c, a = last.com, last.axis
    about_origin = last.inertia + last.mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    if not float(a @ about_origin @ a) > 1e-9 * float(np.trace(about_origin)):
        joint = next(j for j in reversed(path) if j.type != "fixed")
        raise ModelError(f"{urdf}: joint {joint.name!r}, the last moving joint, turns link "
                         f"{joint.child!r} (and the links fixed to it) about an axis it has no "
                         "inertia about (a point mass on the axis?); the joint-space inertia would "
                         "be singular: give it an <inertia>, or make the joint fixed",
                         field="urdf")


def read_urdf(path: str):
    """Parse the URDF file at ``path`` (meshes are not loaded); parser warnings are dropped."""
    file = Path(path)
    try:
        text = file.read_bytes()
    except OSError as err:
        raise ModelError(f"cannot read the URDF file {path} ({err.strerror or err})",
                         field="urdf") from None
    from urdf_parser_py.urdf import URDF
    from urdf_parser_py.xml_reflection import core
    text = _dynamics_only(text, path)
    saved, core.on_error = core.on_error, lambda message: None  # unknown tags and attributes
    try:
        return URDF.from_xml_string(text)
    except Exception as err:  # lxml, the parser's ParseError, ValueError on bad numbers, ...
        raise ModelError(f"cannot parse the URDF file {path}: {' '.join(str(err).split())}",
                         field="urdf") from None
    finally:
        core.on_error = saved


def _dynamics_only(text: bytes, path: str) -> bytes:
    """The URDF without what the dynamics never reads (``<visual>``, ``<collision>``, and
    ``<material>`` at the top), so that a slip there (a ``<capsule>``, an rgba of three
    numbers) does not stop the model loading; ModelError for text that is no XML or whose
    root is no ``<robot>`` (an MJCF file, say)."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ModelError(f"cannot parse the URDF file {path}: not valid XML ({err})",
                         field="urdf") from None
    tag = root.tag.rsplit("}", 1)[-1]
    if tag != "robot":
        raise ModelError(f"{path}: the root element is <{tag}>, not <robot>: this is no URDF "
                         "file", field="urdf")
    for parent in [root, *root.iter("link")]:
        for child in list(parent):
            if child.tag in ("visual", "collision") or (parent is root and child.tag == "material"):
                parent.remove(child)
    return ET.tostring(root)


def _tree(robot, urdf: str):
    """Maps ``child link → joint`` and ``link → [child joints]``; checks names are unique."""
    links = [link.name for link in robot.links]
    for kind, names in (("link", links), ("joint", [j.name for j in robot.joints])):
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ModelError(f"{urdf}: {kind} name {twice[0]!r} is used more than once",
                             field="urdf")
    parent_of, children_of = {}, {}
    for joint in robot.joints:
        for end in (joint.parent, joint.child):
            if end not in robot.link_map:
                raise ModelError(f"{urdf}: joint {joint.name!r} names no link {end!r}",
                                 field="urdf")
        if joint.child in parent_of:
            raise ModelError(f"{urdf}: link {joint.child!r} has two parent joints "
                             f"({parent_of[joint.child].name!r}, {joint.name!r})", field="urdf")
        parent_of[joint.child] = joint
        children_of.setdefault(joint.parent, []).append(joint)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:                  # none: a cycle; several: more than one tree
        raise ModelError(f"{urdf}: the links form no single tree: {len(roots)} links have no "
                         f"parent joint ({_listing(roots)}), where a URDF has exactly one",
                         field="urdf")
    return parent_of, children_of


def _path(robot, parent_of, arm: UrdfArm) -> list:
    """The joints from ``root_link`` down to ``tip_link``, checked for supported types."""
    for field, name in (("root_link", arm.root_link), ("tip_link", arm.tip_link)):
        if name not in robot.link_map:
            raise ModelError(f"{arm.urdf}: no link named {name!r} (links are "
                             f"{_listing(robot.link_map)})", field=field)
    path, link, seen = [], arm.tip_link, {arm.tip_link}
    while link != arm.root_link:
        joint = parent_of.get(link)
        if joint is None or joint.parent in seen:
            raise ModelError(f"{arm.urdf}: tip_link {arm.tip_link!r} is not below root_link "
                             f"{arm.root_link!r}", field="tip_link")
        path.append(joint)
        link = joint.parent
        seen.add(link)
    path.reverse()
    for joint in path:
        if joint.type not in _MOVING and joint.type != "fixed":
            raise ModelError(f"{arm.urdf}: joint {joint.name!r} is {joint.type}; the chain from "
                             "root_link to tip_link may hold revolute, continuous, prismatic and "
                             "fixed joints only", field="urdf")
        if joint.mimic is not None:
            raise ModelError(f"{arm.urdf}: joint {joint.name!r} mimics {joint.mimic.joint!r}; "
                             "mimic joints are not supported", field="urdf")
    return path


def _check_mimics(robot, on_path: set, urdf: str) -> None:
    """An off-chain joint that mimics a chain joint moves with it, and cannot be locked at
    zero as the other off-chain joints are (a parallelogram bar, say): rejected."""
    for joint in robot.joints:
        if joint.mimic is not None and joint.name not in on_path and joint.mimic.joint in on_path:
            raise ModelError(f"{urdf}: joint {joint.name!r}, off the chain, mimics "
                             f"{joint.mimic.joint!r} on it, so it moves with it; mimic joints "
                             "are not supported (make it fixed, or leave its link out)",
                             field="urdf")


def _listing(names, limit: int = 12) -> str:
    names = sorted(names)
    more = f", ... ({len(names)} in all)" if len(names) > limit else ""
    return ", ".join(repr(n) for n in names[:limit]) + more


def _origin(origin) -> np.ndarray:
    """4×4 transform of a URDF ``<origin>`` (identity when absent)."""
    if origin is None:
        return np.eye(4)
    xyz = np.array(origin.xyz if origin.xyz is not None else (0.0, 0.0, 0.0), float)
    rpy = np.array(origin.rpy if origin.rpy is not None else (0.0, 0.0, 0.0), float)
    return homogeneous.py_func(rpy_to_rotation.py_func(rpy), xyz)   # no kernel compile


def _axis(joint, urdf: str) -> np.ndarray:
    """(3,) unit joint axis in the joint (= child link) frame."""
    axis = np.array(joint.axis if joint.axis is not None else _DEFAULT_AXIS, float)
    norm = float(np.linalg.norm(axis))
    if not (math.isfinite(norm) and norm > 0.0):
        raise ModelError(f"{urdf}: joint {joint.name!r} has axis {axis.tolist()}; it must be a "
                         "non-zero vector", field="urdf")
    return axis / norm


def _rigid_links(link: str, children_of, on_path: set) -> list[tuple[str, np.ndarray]]:
    """``(name, 4×4 pose in link's frame)`` of ``link`` and every link fixed to it: through
    fixed joints, and joints off the path ``on_path`` (names), locked at zero."""
    found, stack = [], [(link, np.eye(4))]
    while stack:
        name, T = stack.pop()
        found.append((name, T))
        stack.extend((j.child, T @ _origin(j.origin)) for j in children_of.get(name, ())
                     if j.type == "fixed" or j.name not in on_path)
    return found


def _lumped(robot, children_of, joint, on_path: set, urdf: str):
    """Mass (kg), COM (3,) m and inertia (3, 3) kg·m² about the COM of the body ``joint`` moves.

    The body is ``joint.child`` and every link fixed (or locked) to it; each link's
    ``<inertial>`` frame (xyz, rpy) is placed in the body frame and the parts are summed
    (parallel-axis theorem).
    """
    parts = []  # (m, c, I_c in body axes)
    for name, T in _rigid_links(joint.child, children_of, on_path):
        inertial = robot.link_map[name].inertial
        if inertial is None:
            continue
        m = float(inertial.mass or 0.0)
        I = _inertia_matrix(inertial.inertia)
        F = T @ _origin(inertial.origin)  # inertial frame in the body frame
        if not (math.isfinite(m) and m >= 0.0 and np.all(np.isfinite(I))
                and np.all(np.isfinite(F))):
            raise ModelError(f"{urdf}: link {name!r} has a negative or non-finite mass or "
                             "inertia", field="urdf")
        moments = np.linalg.eigvalsh(I)
        if moments[0] < -1e-9 * max(float(np.trace(I)), 1e-300):
            raise ModelError(f"{urdf}: the inertia of link {name!r} is not positive "
                             "semi-definite", field="urdf")
        problem = triangle_violation(moments, _TRIANGLE_RTOL)
        if problem:
            raise ModelError(f"{urdf}: the inertia of link {name!r} {problem}", field="urdf")
        parts.append((m, F[:3, 3], F[:3, :3] @ I @ F[:3, :3].T))
    mass = sum(m for m, _, _ in parts)
    if not mass > 0.0:
        raise ModelError(f"{urdf}: joint {joint.name!r} moves link {joint.child!r}, which has no "
                         "mass (nor has any link fixed to it); coopdyn needs every moving body "
                         "to have mass (a massless last one would make the dynamics singular): "
                         "give it an <inertial> or make the joint fixed", field="urdf")
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - com
        inertia += I + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return mass, com, 0.5 * (inertia + inertia.T)


def _inertia_matrix(inertia) -> np.ndarray:
    """3×3 matrix of a URDF ``<inertia>`` (zero when absent), kg·m²."""
    if inertia is None:
        return np.zeros((3, 3))
    return np.array([[inertia.ixx, inertia.ixy, inertia.ixz],
                     [inertia.ixy, inertia.iyy, inertia.iyz],
                     [inertia.ixz, inertia.iyz, inertia.izz]], float)


def _limits(joint, urdf: str) -> tuple[float, float, float, float]:
    """``(lower, upper, velocity, effort)``, ``±inf`` where URDF gives none (see module doc)."""
    limit = joint.limit
    lower, upper, velocity, effort = -np.inf, np.inf, np.inf, np.inf
    if limit is None:
        return lower, upper, velocity, effort
    given = [v for v in (limit.lower, limit.upper, limit.velocity, limit.effort) if v is not None]
    if not all(math.isfinite(v) for v in given):
        raise ModelError(f"{urdf}: joint {joint.name!r} has a non-finite <limit> value",
                         field="urdf")
    if joint.type != "continuous" and limit.lower is not None and limit.upper is not None:
        if limit.lower > limit.upper:
            raise ModelError(f"{urdf}: joint {joint.name!r} has <limit> lower {limit.lower:g} > "
                             f"upper {limit.upper:g}", field="urdf")
        if limit.lower < limit.upper:
            lower, upper = float(limit.lower), float(limit.upper)
    if limit.velocity is not None and limit.velocity > 0:
        velocity = float(limit.velocity)
    if limit.effort is not None and limit.effort > 0:
        effort = float(limit.effort)
    return lower, upper, velocity, effort
