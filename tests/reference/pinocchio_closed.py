"""Pinocchio's closed chain for a coopdyn system: state conversion, ``constraintDynamics``
and a Python RK4 loop over it (positions on the Lie group with ``pin.integrate``).

Shared by the simulation tests (an independent integration to compare against) and the
benchmarks (the peer coopdyn is timed against).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from tests.reference.pinocchio_model import PinocchioReference, build_reference


# -- state conversion into Pinocchio --------------------------------------------------------
def pin_state(ref: PinocchioReference, state) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio ``(q, v)`` of a closed, consistent coopdyn state, payload included.

    The payload pose follows from arm 0's EE frame and grasp (``T_o = T_e0 · G0⁻¹``), its
    twist from arm 0's EE velocity; both computed with Pinocchio on the model itself.
    """
    bp = np.asarray(state.base_position, float)
    bq = np.asarray(state.base_quaternion, float)
    if ref.payload_joint is None:
        return (ref.configuration(bp, bq, state.q),
                ref.velocity(np.asarray(state.base_twist, float), state.qd))
    q0 = ref.configuration(bp, bq, state.q, np.eye(4))
    v0 = ref.velocity(np.asarray(state.base_twist, float), state.qd, np.zeros(6), np.eye(4))
    pin.forwardKinematics(ref.model, ref.data, q0, v0)
    pin.updateFramePlacements(ref.model, ref.data)
    f0 = ref.ee_frames[0]
    T_e = ref.data.oMf[f0]
    T_o = (T_e * ref.grasp_placements[0].inverse()).homogeneous
    V_e = pin.getFrameVelocity(ref.model, ref.data, f0, pin.LOCAL_WORLD_ALIGNED)
    w = V_e.angular
    v_com = V_e.linear + np.cross(w, T_o[:3, 3] - T_e.translation)
    q = ref.configuration(bp, bq, state.q, T_o)
    v = ref.velocity(np.asarray(state.base_twist, float), state.qd, np.concatenate([w, v_com]), T_o)
    return q, v


def pin_closure_error(ref: PinocchioReference, q: np.ndarray) -> tuple[float, float]:
    """Largest grasp error (position m, angle rad) at Pinocchio configuration ``q``."""
    pin.framesForwardKinematics(ref.model, ref.data, q)
    pos = rot = 0.0
    for fe, fg in zip(ref.ee_frames, ref.grasp_frames):
        Te, Tg = ref.data.oMf[fe], ref.data.oMf[fg]
        pos = max(pos, float(np.linalg.norm(Te.translation - Tg.translation)))
        rot = max(rot, float(np.linalg.norm(pin.log3(Te.rotation.T @ Tg.rotation))))
    return pos, rot


# -- Pinocchio: the closed chain ------------------------------------------------------------
@dataclass(eq=False)
class PinocchioConstrained:
    """Pinocchio's closed chain of a coopdyn system at one state and joint torque."""

    ref: PinocchioReference
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray          # (nv,) zero on the base and payload dofs
    cmodels: object = field(init=False)
    cdatas: object = field(init=False)
    prox: object = field(init=False)

    def __post_init__(self):
        self.cmodels = self.ref.constraint_models()
        self.cdatas = pin.StdVec_RigidConstraintData()
        for cm in self.cmodels:
            self.cdatas.append(cm.createData())
        self.prox = pin.ProximalSettings()
        pin.initConstraintDynamics(self.ref.model, self.ref.data, self.cmodels, self.cdatas)

    @classmethod
    def build(cls, system, state, tau, *, fuse_payload: bool = False) -> "PinocchioConstrained":
        """``fuse_payload``: the payload fixed to arm 0 (see :func:`build_reference`)."""
        base_pose = state.base_pose if system.fixed_base else None
        ref = build_reference(system.description, base_pose=base_pose, fuse_payload=fuse_payload)
        q, v = pin_state(ref, state)
        return cls(ref=ref, q=q, v=v, tau=cls.full_tau(ref, tau))

    @staticmethod
    def full_tau(ref: PinocchioReference, tau) -> np.ndarray:
        t = np.zeros(ref.nv)
        t[ref.nb:ref.nb + ref.n_joints] = tau
        return t

    def bound(self):
        """``constraintDynamics`` at the prepared state with every argument bound
        (``functools.partial``): the per-call work of a user who prepared it all once."""
        return functools.partial(pin.constraintDynamics, self.ref.model, self.ref.data, self.q,
                                 self.v, self.tau, self.cmodels, self.cdatas, self.prox)

    def forward(self, q=None, v=None, tau=None) -> np.ndarray:
        """``constraintDynamics``: (nv,) accelerations ``[base, joints, payload]``."""
        return pin.constraintDynamics(self.ref.model, self.ref.data,
                                      self.q if q is None else q, self.v if v is None else v,
                                      self.tau if tau is None else tau,
                                      self.cmodels, self.cdatas, self.prox)

    def split(self, a: np.ndarray):
        """(base_acc [ω̇; v̇] body, qdd) from Pinocchio's acceleration vector."""
        base, joints, _ = self.ref.split_velocity(a)
        return base, joints

    def rk4(self, duration: float = 1.0, dt: float = 1e-3, record: bool = True):
        """A Python RK4 loop over ``constraintDynamics``; positions on the Lie group with
        ``pin.integrate``. Returns the final ``(q, v)`` (and fills ``self.last_q/v`` arrays
        with every step if ``record``)."""
        model, data = self.ref.model, self.ref.data
        cm, cd_, prox, tau = self.cmodels, self.cdatas, self.prox, self.tau
        f = pin.constraintDynamics
        integrate = pin.integrate
        steps = int(round(duration / dt))
        q, v = self.q.copy(), self.v.copy()
        Q = np.empty((steps + 1, q.size)) if record else None
        V = np.empty((steps + 1, v.size)) if record else None
        if record:
            Q[0], V[0] = q, v
        h2, h6 = 0.5 * dt, dt / 6.0
        for k in range(steps):
            a1 = f(model, data, q, v, tau, cm, cd_, prox).copy()
            v2 = v + h2 * a1
            a2 = f(model, data, integrate(model, q, h2 * v), v2, tau, cm, cd_, prox).copy()
            v3 = v + h2 * a2
            a3 = f(model, data, integrate(model, q, h2 * v2), v3, tau, cm, cd_, prox).copy()
            v4 = v + dt * a3
            a4 = f(model, data, integrate(model, q, dt * v3), v4, tau, cm, cd_, prox)
            q = integrate(model, q, h6 * (v + 2.0 * (v2 + v3) + v4))
            v = v + h6 * (a1 + 2.0 * (a2 + a3) + a4)
            if record:
                Q[k + 1], V[k + 1] = q, v
        if record:
            self.last_q, self.last_v = Q, V
        return q, v


