"""Pinocchio's closed chain for a coopdyn system: state conversion, ``constraintDynamics``
and a Python RK4 loop over it (4th order, in embedded coordinates: quaternions integrated
as vectors and renormalised after each step, as coopdyn's own integrator does).

Shared by the simulation tests (an independent integration to compare against) and the
benchmarks (the peer coopdyn is timed against).
"""

from __future__ import annotations

import functools
import math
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
        """Classical 4th-order Runge–Kutta over ``constraintDynamics`` in embedded coordinates.

        The configuration is integrated as a vector, as coopdyn's own integrator does
        (:mod:`coopdyn.simulation.integrators`): each free flyer's position with
        ``ṗ = R(quat) v`` and its quaternion ``[x, y, z, w]`` with ``q̇uat = ½ quat ⊗ (ω, 0)``
        (``v, ω`` its local twist, ``R`` from the normalised quaternion), one-coordinate joints
        with ``q̇ = v``; the velocity with Pinocchio's accelerations. The quaternions are
        renormalised after each step, and every stage configuration reaches Pinocchio with unit
        quaternions (their derivatives use the stage values, as coopdyn's do). Four
        ``constraintDynamics`` calls per step, no stabilisation, no projection; the rest is a few
        NumPy operations per stage (measured ~1.2× the time of the former Lie-group loop over
        ``pin.integrate``, which was only second order on SE(3)).
        Returns the final ``(q, v)`` (and fills ``self.last_q/v`` arrays with every step if
        ``record``).
        """
        model, data = self.ref.model, self.ref.data
        cm, cd_, prox, tau = self.cmodels, self.cdatas, self.prox, self.tau
        f = pin.constraintDynamics
        flyers, coordinates = embedded_layout(model)
        nq = model.nq
        steps = int(round(duration / dt))
        x = np.concatenate([self.q, self.v])      # [q (nq); v (nv)]
        Q = np.empty((steps + 1, nq)) if record else None
        V = np.empty((steps + 1, model.nv)) if record else None
        h2, h6 = 0.5 * dt, dt / 6.0
        flyers = [(p, nq + w) for p, w in flyers]            # indices into x
        coordinates = [(qs, slice(nq + vs.start, nq + vs.stop)) for qs, vs in coordinates]
        K = np.empty((4, x.size))                 # the stage derivatives k1…k4
        weights = h6 * np.array([1.0, 2.0, 2.0, 1.0])

        def stage(y, yd):
            """``yd = ẋ`` at the stage state ``y`` (quaternions of any norm; normalised in ``y``
            once their derivative is taken, for Pinocchio); returns ``yd``."""
            for qs, vs in coordinates:
                yd[qs] = y[vs]
            for p, w in flyers:
                qx, qy, qz, qw = y[p + 3:p + 7].tolist()
                u1, u2, u3, a, b, e = y[w:w + 6].tolist()
                n2 = qx * qx + qy * qy + qz * qz + qw * qw
                c, k = 2.0 / n2, 1.0 / math.sqrt(n2)
                xx, yy, zz = c * qx * qx, c * qy * qy, c * qz * qz
                xy, xz, yz = c * qx * qy, c * qx * qz, c * qy * qz
                sx, sy, sz = c * qw * qx, c * qw * qy, c * qw * qz
                yd[p:p + 7] = (                          # R(quat/|quat|) v and ½ quat ⊗ (ω, 0)
                    (1.0 - yy - zz) * u1 + (xy - sz) * u2 + (xz + sy) * u3,
                    (xy + sz) * u1 + (1.0 - xx - zz) * u2 + (yz - sx) * u3,
                    (xz - sy) * u1 + (yz + sx) * u2 + (1.0 - xx - yy) * u3,
                    0.5 * (qw * a + qy * e - qz * b), 0.5 * (qw * b + qz * a - qx * e),
                    0.5 * (qw * e + qx * b - qy * a), -0.5 * (qx * a + qy * b + qz * e))
                y[p + 3:p + 7] = (qx * k, qy * k, qz * k, qw * k)
            yd[nq:] = f(model, data, y[:nq], y[nq:], tau, cm, cd_, prox)
            return yd

        k1, k2, k3, k4 = K
        for k in range(steps):
            stage(x, k1)                           # also renormalises the last step's quaternions
            if record:
                Q[k], V[k] = x[:nq], x[nq:]
            stage(x + h2 * k1, k2)
            stage(x + h2 * k2, k3)
            stage(x + dt * k3, k4)
            x += weights @ K                       # h/6 (k1 + 2 k2 + 2 k3 + k4)
        for p, _ in flyers:
            x[p + 3:p + 7] /= math.sqrt(x[p + 3:p + 7] @ x[p + 3:p + 7])
        if record:
            Q[steps], V[steps] = x[:nq], x[nq:]
            self.last_q, self.last_v = Q, V
        return x[:nq].copy(), x[nq:].copy()


def embedded_layout(model: pin.Model):
    """``(free flyers [(idx_q, idx_v)], coordinates [(q slice, v slice)])``: the free-flyer
    joints of ``model``, and the runs of one-coordinate (``nq == nv``) joints, merged where
    consecutive."""
    flyers, runs = [], []
    for j in range(1, model.njoints):
        nq, nv, q0, v0 = model.nqs[j], model.nvs[j], model.idx_qs[j], model.idx_vs[j]
        if model.joints[j].shortname() == "JointModelFreeFlyer":
            flyers.append((q0, v0))
        elif nq == nv:
            if runs and runs[-1][1] == q0 and runs[-1][3] == v0:
                runs[-1][1] += nq
                runs[-1][3] += nv
            else:
                runs.append([q0, q0 + nq, v0, v0 + nv])
        else:  # pragma: no cover - the reference builds no other joint
            raise ValueError(f"joint {model.names[j]!r}: nq {nq} != nv {nv}")
    return flyers, [(slice(a, b), slice(c, d)) for a, b, c, d in runs]
