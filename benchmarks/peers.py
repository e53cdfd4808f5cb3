"""The peers coopdyn is timed against: Pinocchio and MuJoCo, on the same system and state.

Every peer is prepared once (models, data, constraint models, state vectors); the
callables returned here do only the per-call work a user of that library would repeat:

- :class:`PinocchioConstrained`: the closed chain in Pinocchio, built by
  ``tests/reference/pinocchio_model.py`` from the description: free-flyer base, the arms,
  and the payload either fixed to arm 0's last link with one 6-D ``RigidConstraintModel``
  per other grasp (``fuse_payload=True``: the smaller model, the one timed against), or as
  a second free body with one constraint per grasp (reported beside it).
  ``constraintDynamics(model, data, q, v, tau, cmodels, cdatas, prox)`` per call, every
  argument bound once (``PinocchioConstrained.bound``), after one
  ``initConstraintDynamics``. ``prox`` is ``ProximalSettings()``'s default: ``mu = 0``,
  one iteration — a single exact solve of the KKT system, no proximal iterations.
  Also a Python RK4 loop over it (classical 4th order in embedded coordinates: free-flyer
  positions and quaternions integrated as vectors, quaternions renormalised after each step,
  as coopdyn's own integrator does; four ``constraintDynamics`` calls per step) and a Python
  loop over many states (the batch peer).
- :class:`PinocchioTree`: the tree *without* the payload and constraints, for ``rnea``
  and ``aba``.
- :class:`MujocoPeer`: the MJCF twin of :mod:`benchmarks.mjcf` (RK4, 1 ms): the payload a
  free body with one weld per grasp (as the target sets it), or fixed in arm 0's last link
  with one weld per other arm (``fuse_payload``, the smaller model); ``mj_forward`` per call
  and ``mj_step`` for 1 s. MuJoCo's welds are soft, so its closure error is reported
  alongside.
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.mjcf import STIFF_WELD, MujocoSystem  # noqa: E402
from tests.reference.pinocchio_closed import (  # noqa: E402
    PinocchioConstrained, pin_closure_error, pin_state,
)
from tests.reference.pinocchio_model import PinocchioReference, build_reference  # noqa: E402


def batch_inputs(ref: PinocchioReference, states, taus):
    """Pinocchio ``(Q (N, nq), V (N, nv), T (N, nv))`` of many coopdyn states and torques."""
    qs, vs = zip(*(pin_state(ref, s) for s in states))
    T = np.zeros((len(states), ref.nv))
    T[:, ref.nb:ref.nb + ref.n_joints] = taus
    return np.array(qs), np.array(vs), T


def batch_loop(peer: PinocchioConstrained, Q, V, T) -> np.ndarray:
    """The batch peer: a Python loop of ``constraintDynamics`` over N prepared states."""
    model, data, cm, cd_, prox = peer.ref.model, peer.ref.data, peer.cmodels, peer.cdatas, peer.prox
    f = pin.constraintDynamics
    out = np.empty_like(V)
    for i in range(Q.shape[0]):
        out[i] = f(model, data, Q[i], V[i], T[i], cm, cd_, prox)
    return out


# -- Pinocchio: the tree without payload --------------------------------------------------------
@dataclass(eq=False)
class PinocchioTree:
    """Base and arms only (payload and constraints removed): ``rnea`` and ``aba``."""

    ref: PinocchioReference
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray

    @classmethod
    def build(cls, system, state, qdd=None, base_acc=None, tau=None) -> "PinocchioTree":
        base_pose = state.base_pose if system.fixed_base else None
        ref = build_reference(replace(system.description, payload=None), base_pose=base_pose)
        q, v = pin_state(ref, state)
        n = system.n_joints
        a = ref.velocity(np.zeros(6) if base_acc is None else np.asarray(base_acc, float),
                         np.zeros(n) if qdd is None else np.asarray(qdd, float))
        t = np.zeros(ref.nv)
        if tau is not None:
            t[ref.nb:] = tau
        return cls(ref=ref, q=q, v=v, a=a, tau=t)

    def rnea(self):
        return pin.rnea(self.ref.model, self.ref.data, self.q, self.v, self.a)

    def aba(self):
        return pin.aba(self.ref.model, self.ref.data, self.q, self.v, self.tau)

    def bound(self, name: str):
        """``pin.rnea`` / ``pin.aba`` / ``pin.crba`` with every argument bound (the timed form)."""
        model, data = self.ref.model, self.ref.data
        args = {"rnea": (self.q, self.v, self.a), "aba": (self.q, self.v, self.tau),
                "crba": (self.q,)}[name]
        return functools.partial(getattr(pin, name), model, data, *args)


# -- MuJoCo ----------------------------------------------------------------------------
@dataclass(eq=False)
class MujocoPeer:
    """The MJCF twin with welds; ``qpos0/qvel0`` are the benchmark state."""

    msys: MujocoSystem
    tau: np.ndarray
    qpos0: np.ndarray = field(init=False)
    qvel0: np.ndarray = field(init=False)

    @classmethod
    def build(cls, system, state, tau, weld=STIFF_WELD, *,
              fuse_payload: bool = False) -> "MujocoPeer":
        """``fuse_payload``: the payload fixed in arm 0's last link, one weld per other arm."""
        msys = MujocoSystem.build(system, **weld, fuse_payload=fuse_payload)
        peer = cls(msys=msys, tau=np.asarray(tau, float))
        msys.set_state(state)
        peer.qpos0 = msys.data.qpos.copy()
        peer.qvel0 = msys.data.qvel.copy()
        peer.reset()
        return peer

    def reset(self) -> None:
        m, d = self.msys.model, self.msys.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.qpos0
        d.qvel[:] = self.qvel0
        d.qfrc_applied[self.msys.joint_dof] = self.tau

    def forward(self) -> None:
        mujoco.mj_forward(self.msys.model, self.msys.data)

    def simulate(self, duration: float = 1.0) -> None:
        """Reset to the benchmark state and ``mj_step(m, d, nstep)`` for ``duration``."""
        self.reset()
        m = self.msys.model
        mujoco.mj_step(m, self.msys.data, int(round(duration / m.opt.timestep)))

    def simulate_recorded(self, duration: float = 1.0):
        """Reset, then a Python loop of ``mj_step`` that records ``qpos``/``qvel`` every step."""
        self.reset()
        m, d = self.msys.model, self.msys.data
        steps = int(round(duration / m.opt.timestep))
        Q = np.empty((steps + 1, m.nq))
        V = np.empty((steps + 1, m.nv))
        Q[0], V[0] = d.qpos, d.qvel
        step = mujoco.mj_step
        for k in range(steps):
            step(m, d)
            Q[k + 1], V[k + 1] = d.qpos, d.qvel
        return Q, V

    def closure_error_run(self, duration: float = 1.0) -> tuple[float, float]:
        """Largest grasp error (m, rad) over every step of a ``duration`` run."""
        self.reset()
        m, d = self.msys.model, self.msys.data
        pos = rot = 0.0
        for _ in range(int(round(duration / m.opt.timestep))):
            mujoco.mj_step(m, d)
            mujoco.mj_kinematics(m, d)
            p, r = self.msys.closure_error(d)
            pos, rot = max(pos, p), max(rot, r)
        return pos, rot


# -- kinematics equivalents ------------------------------------------------------------------
def kinematics_peers(peer: PinocchioConstrained) -> dict:
    """Nearest Pinocchio equivalents of coopdyn's kinematics functions on ``peer``'s model
    (the payload fixed to arm 0, as coopdyn books it), keyed by the coopdyn function name."""
    model, data, ref = peer.ref.model, peer.ref.data, peer.ref
    q, v = peer.q, peer.v
    LWA = pin.LOCAL_WORLD_ALIGNED

    def fk():
        pin.framesForwardKinematics(model, data, q)

    def twists():
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        return [pin.getFrameVelocity(model, data, f, LWA) for f in ref.ee_frames]

    def jacobians():
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        return [pin.getFrameJacobian(model, data, f, LWA) for f in ref.ee_frames]

    def momentum():
        return pin.computeCentroidalMomentum(model, data, q, v)

    def generalized_jacobian():
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = np.vstack([pin.getFrameJacobian(model, data, f, LWA) for f in ref.ee_frames])
        A = pin.computeCentroidalMap(model, data, q)
        nb = ref.nb
        return J[:, nb:] - J[:, :nb] @ np.linalg.solve(A[:, :nb], A[:, nb:])

    return {
        "forward_kinematics": ("framesForwardKinematics", fk),
        "ee_twists": ("forwardKinematics(q, v) + updateFramePlacements + getFrameVelocity × m",
                      twists),
        "ee_jacobians": ("computeJointJacobians + updateFramePlacements + getFrameJacobian × m",
                         jacobians),
        "momentum": ("computeCentroidalMomentum", momentum),
        "generalized_jacobian": ("ee_jacobians' calls + computeCentroidalMap + NumPy solve",
                                 generalized_jacobian),
    }


__all__ = ["MujocoPeer", "PinocchioConstrained", "PinocchioTree", "batch_inputs", "batch_loop",
           "kinematics_peers", "pin_closure_error", "pin_state"]
