"""A MuJoCo twin of a coopdyn system: MJCF from the *description*, and state conversion.

Nothing here uses coopdyn's compiled model or kernels. The poses are built from the
description's DH parameters, mounts, tools and grasps with NumPy, so an agreement between
MuJoCo and coopdyn is evidence, not echo (``tests/test_mjcf.py`` checks it).

The MJCF model
--------------
- the base is a body with a ``<freejoint>`` (a fixed base is a static body at
  ``base_pose``); its inertial is ``pos=com``, ``fullinertia`` about the COM in base axes;
- each arm is a chain of nested bodies, one per DH link. The body pose in its parent is the
  modified-DH transform at ``q = 0``, ``RotX(α)·TransX(a)·RotZ(θ)·TransZ(d)`` (the first
  link is pre-multiplied by the mount); the joint sits at the body origin about body ``z`` — a
  ``hinge`` for a revolute joint, a ``slide`` for a prismatic one. ``RotZ(q)`` and
  ``TransZ(q)`` commute with the DH tail ``RotZ(θ)·TransZ(d)``, so this is exactly DH with
  ``θ + q`` (or ``d + q``), i.e. coopdyn's ``placement · RotZ(q)`` / ``placement · TransZ(q)``;
- the end-effector is a ``<site>`` on the last link at the tool pose;
- the payload is a separate body with its own ``<freejoint>`` (frame origin = COM);
  each grasp is a ``<site>`` on it at the grasp pose (EE frame in the payload frame);
- one ``<weld site1=EE site2=grasp>`` per grasp. With sites MuJoCo does not accept a
  ``relpose``: a site weld drives the two site *frames* to coincide, which is exactly the
  grasp (EE frame = grasp frame), so the system starts closed whenever the coopdyn state
  is closed (checked: the weld residual ``efc_pos`` is zero at a closed state). MuJoCo
  4.0.1 stores the weld in ``eq_data`` as anchor (3) | relpose position (3) | relpose
  quaternion w-x-y-z (4) | torquescale (1) | a flag (1); for a site weld the relpose
  fields are unused. The alternative ``weld="body"`` welds the last link to the payload
  with ``relpose`` = the payload pose in the last link frame, ``tool · grasp⁻¹`` (MuJoCo's
  relpose is body2's pose in body1's frame; verified: zero residual at a closed state);
- contacts disabled, gravity from the description, RK4, ``timestep`` 1e-3 s, no damping,
  armature or friction loss, no joint limits.

MuJoCo's free-joint convention (found by introspection, see ``tests/test_mjcf.py``):
``qpos = [p (3, world); quat (4, w x y z, body → world)]`` and
``qvel = [v (3): velocity of the body-frame origin in WORLD coordinates;
ω (3): angular velocity in the LOCAL body frame]``. So from coopdyn's body-frame base
twist ``[ω_b; v_b]``: ``qvel_base = [R_b v_b; ω_b]``. (Pinocchio's free flyer uses
``[R_bᵀ ṗ; ω_b] = [v_b; ω_b]``, both local.)

Welds are soft in MuJoCo (a regularised, Baumgarte-stabilised constraint), so closure is
only approximate. :data:`STIFF_WELD` is the stiffest setting MuJoCo accepts at a 1 ms step:
``solref`` time constant 0.002 s = 2 × timestep (the ``refsafe`` floor; a smaller one is
raised to it) and impedance 0.9999 (MuJoCo clamps impedance to ``mjMAXIMP`` = 0.9999). On
the servicer it keeps the grasps within ~1e-9–1e-7 m and ~1e-8–1e-6 rad over 1 s and the
joint positions within ~1e-9 (zero torque) to ~4e-6 rad (random 5 N·m torques) of Pinocchio's
constrained RK4 (``tests/reference/pinocchio_closed.py``: classical 4th-order RK4 over
``constraintDynamics`` in embedded coordinates, exact constraints, no stabilisation, at the
same 1 ms step); its *instantaneous*
accelerations still differ from the exact ones by ~1 % (the regularisation), which the
stabilisation then absorbs as a tiny closure error. :data:`MUJOCO_DEFAULT_WELD` (MuJoCo's
default) is much softer: ~1e-4 m and ~1e-2 rad of grasp slip within 0.2 s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from coopdyn.model.description import Arm, Description

#: solref (time constant s, damping ratio) and solimp (d0, d_width, width, midpoint, power)
STIFF_WELD = {"solref": (0.002, 1.0), "solimp": (0.9999, 0.9999, 0.001, 0.5, 2.0)}
MUJOCO_DEFAULT_WELD = {"solref": (0.02, 1.0), "solimp": (0.9, 0.95, 0.001, 0.5, 2.0)}


# -- small NumPy pose algebra (independent of coopdyn's kernels) ---------------------------
def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _T(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def pose_matrix(xyz, rpy) -> np.ndarray:
    """URDF pose: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, 4×4."""
    r, p, y = rpy
    return _T(_rot_z(y) @ _rot_y(p) @ _rot_x(r), np.asarray(xyz, float))


def dh_matrix(dh) -> np.ndarray:
    """Modified DH (Craig): ``RotX(alpha) · TransX(a) · RotZ(theta) · TransZ(d)``, 4×4."""
    return (_T(_rot_x(dh.alpha)) @ _T(p=(dh.a, 0.0, 0.0)) @ _T(_rot_z(dh.theta))
            @ _T(p=(0.0, 0.0, dh.d)))


def mat_to_wxyz(R: np.ndarray) -> np.ndarray:
    """Rotation matrix → MuJoCo quaternion ``[w, x, y, z]``."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def wxyz_to_mat(q: np.ndarray) -> np.ndarray:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


def rotation_angle(R: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix, accurate near zero (atan2 of sin and cos parts)."""
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return float(np.arctan2(s, 0.5 * (np.trace(R) - 1.0)))


# -- MJCF text ------------------------------------------------------------------------------
def _num(x) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.ravel(v))


def _pose_attrs(T: np.ndarray) -> str:
    return f'pos="{_vec(T[:3, 3])}" quat="{_vec(mat_to_wxyz(T[:3, :3]))}"'


def _inertial(mass, com, inertia) -> str:
    I = inertia.matrix
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return f'<inertial pos="{_vec(com)}" mass="{_num(mass)}" fullinertia="{_vec(full)}"/>'


def body_name(arm: int, link: int) -> str:
    """MJCF name of arm ``arm``'s link ``link`` (0-based), also its joint's name."""
    return f"a{arm}_l{link}"


def ee_site_name(arm: int) -> str:
    return f"a{arm}_ee"


def grasp_site_name(arm: int) -> str:
    return f"a{arm}_grasp"


def mjcf_from_description(description: Description, *, timestep: float = 1e-3,
                          integrator: str = "RK4", solref=STIFF_WELD["solref"],
                          solimp=STIFF_WELD["solimp"], base_pose: np.ndarray | None = None,
                          weld: str = "site", fuse_payload: bool = False) -> str:
    """MJCF (XML text) of a coopdyn description; see the module docstring for the mapping.

    base_pose : (4, 4), only for a fixed base: where the base sits in the world (default
        identity). A floating base is placed at run time by :meth:`MujocoSystem.set_state`.
    solref, solimp : the weld constraints' softness (MuJoCo's solver parameters).
    weld : ``"site"`` (default): ``<weld site1=EE site2=grasp>``, the residual is taken at the
        EE frame, as in Pinocchio's 6-D constraint. ``"body"``: ``<weld body1=last link
        body2=payload relpose=…>`` with ``relpose`` = the payload pose in the last link frame,
        ``tool · grasp⁻¹`` (MuJoCo's relpose is body2's pose in body1's frame; with the default
        zero ``anchor`` the position residual is taken at the payload origin).
    fuse_payload : the payload a body fixed in arm 0's last link (at ``tool · G_0⁻¹``), as
        coopdyn models it, with welds for the other arms only: MuJoCo's smallest model.
    """
    lines = [f'<mujoco model="{_xml_name(description.name)}">',
             '  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>',
             f'  <option timestep="{_num(timestep)}" integrator="{integrator}" '
             f'gravity="{_vec(description.gravity)}">',
             '    <flag contact="disable"/>',
             '  </option>',
             '  <worldbody>']
    base = description.base
    if base.fixed:
        T_b = np.eye(4) if base_pose is None else np.asarray(base_pose, float)
        lines.append(f'    <body name="base" {_pose_attrs(T_b)}>')
    else:
        lines.append('    <body name="base" pos="0 0 0" quat="1 0 0 0">')
        lines.append('      <freejoint name="base"/>')
        lines.append('      ' + _inertial(base.mass, base.com, base.inertia))
    for j, arm in enumerate(description.arms):
        if not isinstance(arm, Arm):
            raise ValueError(f"mjcf: arm {arm.name!r} is not a DH arm; only DH arms are supported")
        mount = pose_matrix(arm.mount.xyz, arm.mount.rpy)
        indent = "      "
        for k, link in enumerate(arm.links):
            T = dh_matrix(link.dh)
            if k == 0:
                T = mount @ T
            kind = "hinge" if link.joint == "revolute" else "slide"
            name = body_name(j, k)
            lines.append(f'{indent}<body name="{name}" {_pose_attrs(T)}>')
            lines.append(f'{indent}  <joint name="{name}" type="{kind}" pos="0 0 0" '
                         'axis="0 0 1" damping="0" armature="0" frictionloss="0" stiffness="0" '
                         'limited="false"/>')
            lines.append(f'{indent}  ' + _inertial(link.mass, link.com, link.inertia))
            indent += "  "
        tool = pose_matrix(arm.tool.xyz, arm.tool.rpy)
        lines.append(f'{indent}<site name="{ee_site_name(j)}" {_pose_attrs(tool)}/>')
        if fuse_payload and j == 0 and description.payload is not None:
            g0 = next(g for g in description.payload.grasps if g.arm == arm.name)
            lines += _payload_body(description, tool @ np.linalg.inv(pose_matrix(g0.xyz, g0.rpy)),
                                   indent, free=False)
        for _ in arm.links:
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
    lines.append("    </body>")
    payload = description.payload
    if payload is not None and not fuse_payload:
        lines += _payload_body(description, np.eye(4), "    ", free=True)
    lines.append("  </worldbody>")
    if payload is not None and len(description.arms) > int(fuse_payload):
        lines.append("  <equality>")
        soft = f'solref="{_vec(solref)}" solimp="{_vec(solimp)}"'
        for j, arm in enumerate(description.arms):
            if fuse_payload and j == 0:
                continue
            if weld == "site":
                lines.append(f'    <weld name="a{j}_weld" site1="{ee_site_name(j)}" '
                             f'site2="{grasp_site_name(j)}" {soft}/>')
            elif weld == "body":
                g = next(g for g in payload.grasps if g.arm == arm.name)
                rel = (pose_matrix(arm.tool.xyz, arm.tool.rpy)
                       @ np.linalg.inv(pose_matrix(g.xyz, g.rpy)))
                relpose = np.concatenate([rel[:3, 3], mat_to_wxyz(rel[:3, :3])])
                last = body_name(j, len(arm.links) - 1)
                lines.append(f'    <weld name="a{j}_weld" body1="{last}" body2="payload" '
                             f'relpose="{_vec(relpose)}" {soft}/>')
            else:
                raise ValueError(f"weld must be 'site' or 'body', got {weld!r}")
        lines.append("  </equality>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _payload_body(description: Description, T: np.ndarray, indent: str, *,
                  free: bool) -> list[str]:
    """The payload body at ``T`` in its parent (a free body in the world, or fixed in arm 0's
    last link), frame at its COM, with one grasp site per arm."""
    payload = description.payload
    lines = [f'{indent}<body name="payload" {_pose_attrs(T)}>']
    if free:
        lines.append(f'{indent}  <freejoint name="payload"/>')
    lines.append(f'{indent}  ' + _inertial(payload.mass, (0.0, 0.0, 0.0), payload.inertia))
    for j, arm in enumerate(description.arms):
        g = next(g for g in payload.grasps if g.arm == arm.name)
        lines.append(f'{indent}  <site name="{grasp_site_name(j)}" '
                     f'{_pose_attrs(pose_matrix(g.xyz, g.rpy))}/>')
    lines.append(f"{indent}</body>")
    return lines


def _xml_name(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_ " else "_" for c in name)


def mjcf_from_system(system, **kwargs) -> str:
    """MJCF (XML text) of a :class:`coopdyn.System`; keywords as :func:`mjcf_from_description`."""
    return mjcf_from_description(system.description, **kwargs)


# -- the compiled twin and its state --------------------------------------------------------
@dataclass(eq=False)
class MujocoSystem:
    """A compiled MuJoCo model of a coopdyn system and the index bookkeeping.

    Build with :meth:`build`; put a coopdyn state into ``data`` with :meth:`set_state`.
    """

    xml: str
    model: mujoco.MjModel
    description: Description
    floating: bool
    base_qpos: int
    base_dof: int
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    payload_qpos: int | None
    payload_dof: int | None
    ee_sites: list[int]
    grasp_sites: list[int]
    data: mujoco.MjData = field(init=False)

    def __post_init__(self):
        self.data = mujoco.MjData(self.model)

    @classmethod
    def build(cls, system_or_description, **kwargs) -> "MujocoSystem":
        """Compile the MJCF of a :class:`coopdyn.System` (or a description)."""
        desc = getattr(system_or_description, "description", system_or_description)
        xml = mjcf_from_description(desc, **kwargs)
        m = mujoco.MjModel.from_xml_string(xml)
        jid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        sid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)  # noqa: E731
        floating = not desc.base.fixed
        names = [body_name(j, k) for j, arm in enumerate(desc.arms) for k in range(len(arm.links))]
        joints = [jid(n) for n in names]
        payload = desc.payload is not None
        free = payload and not kwargs.get("fuse_payload", False)     # a payload free joint
        return cls(
            xml=xml, model=m, description=desc, floating=floating,
            base_qpos=int(m.jnt_qposadr[jid("base")]) if floating else -1,
            base_dof=int(m.jnt_dofadr[jid("base")]) if floating else -1,
            joint_qpos=np.array([m.jnt_qposadr[i] for i in joints], dtype=int),
            joint_dof=np.array([m.jnt_dofadr[i] for i in joints], dtype=int),
            payload_qpos=int(m.jnt_qposadr[jid("payload")]) if free else None,
            payload_dof=int(m.jnt_dofadr[jid("payload")]) if free else None,
            ee_sites=[sid(ee_site_name(j)) for j in range(len(desc.arms))],
            grasp_sites=[sid(grasp_site_name(j)) for j in range(len(desc.arms))] if payload else [],
        )

    # -- state ----------------------------------------------------------------------------
    def set_state(self, state, data: mujoco.MjData | None = None) -> mujoco.MjData:
        """Write a coopdyn :class:`~coopdyn.State` (closed, consistent) into ``data``.

        Base: ``qpos = [p; w x y z]``, ``qvel = [R_b v_b; ω_b]``. Joints: ``q``, ``q̇``.
        Payload: its pose follows from arm 0's EE site and grasp site
        (``T_o = T_e0 · G0⁻¹``); its twist from arm 0's EE site velocity (``mj_jacSite``):
        ``ω_o = ω_e``, ``v_com = v_e + ω × (p_o − p_e)``, stored as
        ``[v_com (world); R_oᵀ ω]``.
        Ends with ``mj_forward``. A fixed base must sit where the MJCF put it.
        """
        m = self.model
        d = self.data if data is None else data
        mujoco.mj_resetData(m, d)
        if self.floating:
            a, v = self.base_qpos, self.base_dof
            quat = np.asarray(state.base_quaternion, float)
            d.qpos[a:a + 3] = state.base_position
            d.qpos[a + 3:a + 7] = [quat[3], quat[0], quat[1], quat[2]]
            R_b = wxyz_to_mat(d.qpos[a + 3:a + 7])
            twist = np.asarray(state.base_twist, float)
            d.qvel[v:v + 3] = R_b @ twist[3:]
            d.qvel[v + 3:v + 6] = twist[:3]
        d.qpos[self.joint_qpos] = state.q
        d.qvel[self.joint_dof] = state.qd
        if self.payload_qpos is not None:
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            e0, g0 = self.ee_sites[0], self.grasp_sites[0]
            T_e = _T(d.site_xmat[e0].reshape(3, 3), d.site_xpos[e0])
            G = _T(wxyz_to_mat(m.site_quat[g0]), m.site_pos[g0])
            T_o = T_e @ np.linalg.inv(G)
            a, v = self.payload_qpos, self.payload_dof
            d.qpos[a:a + 3] = T_o[:3, 3]
            d.qpos[a + 3:a + 7] = mat_to_wxyz(T_o[:3, :3])
            jacp = np.zeros((3, m.nv))
            jacr = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jacp, jacr, e0)
            v_e, w = jacp @ d.qvel, jacr @ d.qvel
            d.qvel[v:v + 3] = v_e + np.cross(w, T_o[:3, 3] - T_e[:3, 3])
            d.qvel[v + 3:v + 6] = T_o[:3, :3].T @ w
        mujoco.mj_forward(m, d)
        return d

    def coopdyn_arrays(self, data: mujoco.MjData | None = None) -> dict:
        """The data's state in coopdyn's conventions: base_position, base_quaternion
        ``[x, y, z, w]``, base_twist ``[ω; v]`` (body frame), q, qd."""
        d = self.data if data is None else data
        out = {"q": d.qpos[self.joint_qpos].copy(), "qd": d.qvel[self.joint_dof].copy()}
        if self.floating:
            a, v = self.base_qpos, self.base_dof
            w, x, y, z = d.qpos[a + 3:a + 7] / np.linalg.norm(d.qpos[a + 3:a + 7])
            R_b = wxyz_to_mat(d.qpos[a + 3:a + 7])
            out["base_position"] = d.qpos[a:a + 3].copy()
            out["base_quaternion"] = np.array([x, y, z, w])
            out["base_twist"] = np.concatenate([d.qvel[v + 3:v + 6], R_b.T @ d.qvel[v:v + 3]])
        return out

    def ee_poses(self, data: mujoco.MjData | None = None) -> np.ndarray:
        """(m, 4, 4) EE site poses in the world (after ``mj_kinematics``/``mj_forward``)."""
        d = self.data if data is None else data
        return np.array([_T(d.site_xmat[s].reshape(3, 3), d.site_xpos[s]) for s in self.ee_sites])

    def closure_error(self, data: mujoco.MjData | None = None) -> tuple[float, float]:
        """Largest grasp error over the arms: (position m, rotation angle rad), EE site vs
        grasp site, from the data's current kinematics."""
        d = self.data if data is None else data
        pos = rot = 0.0
        for e, g in zip(self.ee_sites, self.grasp_sites):
            pos = max(pos, float(np.linalg.norm(d.site_xpos[e] - d.site_xpos[g])))
            R = d.site_xmat[e].reshape(3, 3).T @ d.site_xmat[g].reshape(3, 3)
            rot = max(rot, rotation_angle(R))
        return pos, rot

    def reorder_tree_matrix(self, M_mj: np.ndarray) -> np.ndarray:
        """MuJoCo tree-DoF matrix block → Pinocchio's velocity basis (base, joints).

        ``v_pin = T v_mj`` with ``T = diag(R_bᵀ, I₃, I_n)`` (linear part), so a quadratic
        form ``M_pin`` satisfies ``M_mj = Tᵀ M_pin T``; returns ``T⁻ᵀ M_mj T⁻¹`` over the
        base and arm dofs (the payload's dofs dropped), in Pinocchio's ``[v; ω; q̇]`` order.
        """
        d = self.data
        base = list(range(self.base_dof, self.base_dof + 6)) if self.floating else []
        idx = base + list(self.joint_dof)
        M = M_mj[np.ix_(idx, idx)]
        if not self.floating:
            return M
        R_b = d.xmat[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "base")].reshape(3, 3)
        Tinv = np.eye(len(idx))
        Tinv[:3, :3] = R_b  # v_mj_lin = R_b v_pin_lin
        return Tinv.T @ M @ Tinv


def full_mass_matrix(msys: MujocoSystem, data: mujoco.MjData | None = None) -> np.ndarray:
    """Dense (nv, nv) joint-space inertia of MuJoCo (``mj_fullM``, after ``mj_forward``)."""
    d = msys.data if data is None else data
    M = np.zeros((msys.model.nv, msys.model.nv))
    mujoco.mj_fullM(msys.model, d, M)
    return M


__all__ = ["MUJOCO_DEFAULT_WELD", "MujocoSystem", "STIFF_WELD", "dh_matrix", "full_mass_matrix",
           "mjcf_from_description", "mjcf_from_system", "pose_matrix"]
