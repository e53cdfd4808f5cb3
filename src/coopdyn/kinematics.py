"""Public kinematics: poses, twists, Jacobians, momentum, generalized Jacobian, closure.

Paper Eq. 1–7. Every function checks its inputs once, calls the compiled kernels of
:mod:`coopdyn.algorithms`, and returns plain arrays or frozen results. Frames and units
follow DESIGN.md: EE twists are world-frame ``[ω; v_e]``, the base twist is body-frame,
momentum is ``[L about the world origin; p]`` in the world frame.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from coopdyn._jit import Entry
from coopdyn._packed import Packed, slot
from coopdyn.algorithms import closure as _closure
from coopdyn.algorithms import momentum as _mom
from coopdyn.algorithms import observables as _obs
from coopdyn.algorithms import payload as _pay
from coopdyn.model.compiled import REVOLUTE
from coopdyn.state import (
    State, check_count, check_positive, check_state, check_vector, real_array,
    require_payload,
)

_NO_XI = np.zeros((0, 6))
# the hot kernels, called past Numba's per-call typing: every argument is checked or built here
_FRAMES = Entry(_obs.frames_state)
_POSES = Entry(_obs.poses_state_into)
_LINK_VELOCITIES = Entry(_obs.link_velocities_state)
_GENERALIZED_JACOBIAN = Entry(_obs.generalized_jacobian_state)
_EE_TWISTS = Entry(_obs.ee_twists_state)
_EE_JACOBIANS = Entry(_obs.ee_jacobians_state)
_MOMENTUM = Entry(_obs.momentum_state_into)


class ClosureError(RuntimeError):
    """The grasp loops could not be closed (or held closed).

    From :func:`close_chain`: ``state`` the configuration reached, ``closure_errors`` (m,)
    the largest error of each arm there (rad or m), ``arm`` the name of the worst,
    ``iterations`` the Newton iterations taken (None elsewhere).
    """

    def __init__(self, message: str, *, state=None, closure_errors=None, arm=None,
                 iterations=None):
        super().__init__(message)
        self.state, self.closure_errors, self.arm, self.iterations = \
            state, closure_errors, arm, iterations


_Frames = namedtuple("_Frames", "Rb pb E r Rw pw ee_R ee_p")
"""Kernel frames at one state (internal): base pose, parent transforms, body and EE poses."""


def _frames(system, state: State) -> _Frames:
    check_state(system, state)
    m = system.model
    return _Frames(*_FRAMES.call(m.bodies, m.arms, state._buffer))


def _prescribed(system, prescribed_motion) -> np.ndarray:
    if prescribed_motion is None:
        return _NO_XI
    xi = np.ascontiguousarray(real_array("prescribed_motion", prescribed_motion))
    if xi.shape != (system.n_joints, 6):
        raise ValueError(f"prescribed_motion must have shape ({system.n_joints}, 6), got {xi.shape}")
    if not np.all(np.isfinite(xi)):
        raise ValueError("prescribed_motion contains NaN or infinite values")
    return _rotate_motions(system.model.bodies["link_R"], xi, transpose=True)


def _rotate_motions(R, v, transpose=False) -> np.ndarray:
    """Per-body 6-vectors (n, 6) rotated by ``R`` (n, 3, 3) (or ``Rᵀ``): link ↔ kernel body frames."""
    spec = "nji,nj->ni" if transpose else "nij,nj->ni"
    return np.ascontiguousarray(np.concatenate([np.einsum(spec, R, v[:, :3]),
                                                np.einsum(spec, R, v[:, 3:])], axis=1))


class Kinematics(Packed):
    """Poses at one state, all in the world frame (m); immutable, arrays are read-only views.

    base_pose : (4, 4). link_poses : (n, 4, 4) link frames. ee_poses : (m, 4, 4)
    end-effector frames. payload_pose : (4, 4) payload frame (origin at its COM), from
    arm 0's end-effector and grasp; None without a payload. closure_error : (m, 6) per arm
    ``[log(R_g R_eᵀ); p_g − p_e]`` (rad, m, world), where ``(R_g, p_g)`` is the pose its grasp
    implies; zero for arm 0 and without a payload.
    """

    __slots__ = ()
    _fields = ("base_pose", "link_poses", "ee_poses", "payload_pose", "closure_error")

    @property
    def base_pose(self) -> np.ndarray:
        return slot(self, 0)[0]

    @property
    def link_poses(self) -> np.ndarray:
        return slot(self, 0)[1:slot(self, 1) + 1]

    @property
    def ee_poses(self) -> np.ndarray:
        n, m = slot(self, 1), slot(self, 2)
        return slot(self, 0)[n + 1:n + 1 + m]

    @property
    def payload_pose(self) -> np.ndarray | None:
        return slot(self, 0)[-1] if slot(self, 4) else None

    @property
    def closure_error(self) -> np.ndarray:
        return slot(self, 3)


def forward_kinematics(system, state: State) -> Kinematics:
    """Poses of the base, every link, every end-effector and the payload (the link transforms
    of Eq. 1).

    Returns :class:`Kinematics`: (4, 4) homogeneous world-frame poses, positions in m.
    """
    check_state(system, state)
    m = system.model
    n, n_arms = m.n_joints, m.n_arms
    poses = np.empty((n + n_arms + 2, 4, 4))
    closure = np.empty((n_arms, 6))
    _POSES.call(m.bodies, m.arms, m.system, state._buffer, poses, closure)
    poses.setflags(False)
    closure.setflags(False)
    return Kinematics((poses, n, n_arms, closure, m.has_payload))


def link_velocities(system, state: State, *, prescribed_motion=None) -> np.ndarray:
    """Spatial velocity of every link (Eq. 1–2): (n, 6) ``[ω; v_o]``, rad/s and m/s, in
    link-frame coordinates (``v_o`` the velocity of the link-frame origin).

    prescribed_motion : (n, 6), optional. The paper's ``ξ``: joint motion not described by
        ``Φ q̇`` (a prescribed or rheonomic joint): row k, ``[ω; v]`` added to joint k's
        ``Φ_k q̇_k``, in link k's frame, rad/s and m/s.
    """
    f = _frames(system, state)
    return _LINK_VELOCITIES.call(system.model.bodies, state._buffer,
                                 _prescribed(system, prescribed_motion), f.E, f.r)


def ee_twists(system, state: State, *, prescribed_motion=None) -> np.ndarray:
    """End-effector twists (Eq. 3–4): (m, 6) ``[ω; v_e]``, world frame, rad/s and m/s.

    ``v_e`` is the velocity of the EE-frame origin. ``prescribed_motion`` as in
    :func:`link_velocities`.
    """
    check_state(system, state)
    m = system.model
    return _EE_TWISTS.call(m.bodies, m.arms, m.system, state._buffer,
                           _prescribed(system, prescribed_motion))


def ee_jacobians(system, state: State) -> tuple[np.ndarray, np.ndarray]:
    """End-effector Jacobians (Eq. 3–4), world frame, at each EE origin.

    Returns ``(Jb, Jq)``: Jb (6m, 6) for the base twist (body frame) and Jq (6m, n) for
    ``q̇``, so that ``ee_twists(...).ravel() == Jb @ base_twist + Jq @ qd``. Rows
    ``[ω; v]``; entries dimensionless or in m (a moment arm: ``v`` per rad/s).
    """
    check_state(system, state)
    m = system.model
    return _EE_JACOBIANS.call(m.bodies, m.arms, state._buffer)


def payload_twist(system, state: State, *, prescribed_motion=None) -> np.ndarray:
    """Payload twist (6,) ``[ω; v_com]``, world frame, rad/s and m/s, from arm 0's end-effector.

    prescribed_motion : (n, 6), optional: the paper's ``ξ`` as in :func:`link_velocities`
        (row k ``[ω; v]`` in link k's frame, rad/s and m/s).
    """
    require_payload(system, "payload_twist")
    return _momentum_terms(system, state, prescribed_motion)[7:]


def _momentum_matrix(system, f: _Frames):
    m = system.model
    R_o, p_o = _pay.carried_pose(m.system, m.arms, f.ee_R, f.ee_p)
    return _mom.momentum_matrix(m.bodies, m.arms, m.system, f.Rb, f.pb, f.Rw, f.pw, R_o, p_o)


def momentum_matrix(system, state: State) -> tuple[np.ndarray, np.ndarray]:
    """Momentum matrices (Eq. 5): ``momentum == A_b @ base_twist + A_q @ qd``.

    Returns ``(A_b (6, 6), A_q (6, n))``, world frame about the world origin, in momentum
    per unit rate (kg, kg·m, kg·m²); the payload moves with arm 0's end-effector, so its
    momentum is booked to arm 0's columns: ``A_q`` depends on the order of the arms, its
    product with closure-consistent rates does not.
    """
    A = _momentum_matrix(system, _frames(system, state))[0]
    return A[:, :6].copy(), A[:, 6:].copy()


def momentum(system, state: State, *, prescribed_motion=None) -> np.ndarray:
    """Total momentum (Eq. 5): (6,) ``[L; p]``, world frame, ``L`` about the world origin.

    Base, links and payload (moving with arm 0). Units N·m·s and N·s.
    prescribed_motion : (n, 6), optional: the paper's ``ξ`` as in :func:`link_velocities`
        (row k ``[ω; v]`` in link k's frame, rad/s and m/s).
    """
    return _momentum_terms(system, state, prescribed_motion)[:6]


def kinetic_energy(system, state: State) -> float:
    """Kinetic energy (J) of base, links and payload (moving with arm 0)."""
    return float(_momentum_terms(system, state, None)[6])


def _momentum_terms(system, state: State, prescribed_motion) -> np.ndarray:
    """``[P (6), T, V_o (6)]`` (13,) of :func:`~coopdyn.algorithms.observables.momentum_state_into`."""
    check_state(system, state)
    m = system.model
    out = np.empty(13)
    _MOMENTUM.call(m.bodies, m.arms, m.system, state._buffer, _prescribed(system, prescribed_motion),
                   out)
    return out


def base_twist_from_momentum(system, state: State, momentum=None, *,
                             prescribed_motion=None) -> np.ndarray:
    """The base twist (6,), body frame, that a total momentum implies (Eq. 6, slip 7).

    ``V_b = A_b⁻¹ (P₀ − A_q q̇ − P_ξ)``. momentum : (6,) ``P₀ = [L; p]``, world frame about
    the origin, N·m·s and N·s (default zero, the free-floating case of Eq. 6).
    ``state.base_twist`` is ignored. Returns ``[ω; v]``, rad/s and m/s.
    prescribed_motion : (n, 6), optional: the paper's ``ξ`` as in :func:`link_velocities`
        (row k ``[ω; v]`` in link k's frame, rad/s and m/s).
    """
    f = _frames(system, state)
    if system.fixed_base:
        raise ValueError("a fixed base has no momentum-determined twist")
    m = system.model
    A, mc, hc, Ic = _mom.momentum_matrix_about_base(m.bodies, m.arms, m.system, f.Rb, f.pb,
                                                    f.Rw, f.pw, f.ee_R, f.ee_p)
    rhs = np.zeros(6) if momentum is None else check_vector("momentum", momentum, 6).copy()
    rhs[:3] -= np.cross(f.pb, rhs[3:])               # P₀ about the base origin, as A is
    rhs -= A[:, 6:] @ state.qd
    xi = _prescribed(system, prescribed_motion)
    if xi.shape[0]:
        rhs -= _mom.prescribed_momentum(m.bodies, f.Rw, f.pw - f.pb, mc, hc, Ic, xi)
    return np.linalg.solve(A[:, :6], rhs)


def generalized_jacobian(system, state: State) -> np.ndarray:
    """Generalized Jacobian ``J*`` (6m, n) of Eq. 6–7, world frame (units as :func:`ee_jacobians`).

    At zero total momentum, ``ee_twists == (J* @ qd).reshape(m, 6)``:
    ``J* = J_q + J_b J_r`` with ``J_r = −A_b⁻¹ A_q`` (payload included). For a fixed base,
    ``J* = J_q``. Through ``A_q`` (:func:`momentum_matrix`) ``J*`` depends on which arm is
    first; ``J* @ qd`` for closure-consistent rates does not.
    """
    check_state(system, state)
    m = system.model
    J, regular = _GENERALIZED_JACOBIAN.call(m.bodies, m.arms, m.system, state._buffer)
    if not regular:
        raise np.linalg.LinAlgError("generalized_jacobian: the system's inertia is not "
                                    "positive definite")
    return J


def constraint_jacobian(system, state: State) -> np.ndarray:
    """Loop-closure Jacobian ``G`` (6(m−1), nv): ``G [V_b; q̇] = 0`` for closure-consistent rates.

    Row block ``j−1`` is the twist of EE ``j`` relative to the payload material point at
    its origin, world frame ``[ω; v]``, rad/s and m/s per unit rate. Columns: base twist
    (floating base only), then ``q̇``.
    """
    require_payload(system, "constraint_jacobian")
    f = _frames(system, state)
    m = system.model
    return _closure.constraint_jacobian(m.bodies, m.arms, m.system, f.Rb, f.pb, f.Rw, f.pw, f.ee_p)


def _closes_trivially(system) -> bool:
    return not system.has_payload or system.n_arms == 1


def close_chain(system, state: State, *, move_first_arm: bool = False, tol: float = 1e-12,
                max_iterations: int = 100) -> State:
    """Close every grasp loop by damped Newton iteration on the joints.

    Arm 0 fixes the payload pose; the other arms' joints move, each Newton step the least
    change (to first order) that closes their grasps and no coordinate more than
    :data:`~coopdyn.algorithms.closure.MAX_STEP` per step; revolute joints end within half a
    turn of where they started. With ``move_first_arm`` arm 0 moves too (needed when arms have
    fewer than six joints). The base pose and all rates are kept. Joint limits are not
    enforced: compare the result with ``system.model.bodies["lower"]`` / ``["upper"]``.

    Raises :class:`ClosureError` (with the configuration reached, see there) if the largest
    closure error stays above ``tol`` (rad or m): the guess is too far, a grasp is out of reach,
    ``max_iterations`` ran out, or ``tol`` is below rounding.
    """
    check_state(system, state)
    tol = check_positive("close_chain: tol", tol, " (rad, m)")
    max_iterations = check_count("close_chain: max_iterations", max_iterations)
    if _closes_trivially(system):
        return state
    m = system.model
    nb = 0 if m.fixed_base else 6
    Winv = np.eye(nb + m.n_joints)
    Winv[:nb, :nb] = 0.0
    if not move_first_arm:
        s = m.arm_slice(0)
        Winv[nb + s.start:nb + s.stop, nb + s.start:nb + s.stop] = 0.0
    q, Rb, pb, err, it = _closure.close_chain_newton(
        m.bodies, m.arms, m.system, state._arrays[3], state.base_rotation, state._arrays[0], Winv,
        tol, max_iterations, _closure.MAX_STEP)
    reached = state.replace(q=_near(m, q, state.q))
    if not err <= tol:
        raise _closure_failure(system, reached, err, tol, it, max_iterations, move_first_arm)
    return reached


def _near(model, q: np.ndarray, start: np.ndarray) -> np.ndarray:
    """``q`` with each revolute joint more than half a turn from ``start`` moved by whole turns
    to within half a turn of it (the same closure: the kinematics repeat every turn)."""
    d = q - start
    far = (model.bodies["joint_type"] == REVOLUTE) & (np.abs(d) > np.pi)
    q = q.copy()
    q[far] = start[far] + (d[far] + np.pi) % (2.0 * np.pi) - np.pi
    return q


_FAR_FROM_CLOSED = 1e-2
"""A closure error (rad or m) that a Newton iteration which ran out of iterations has not even
brought near: the likelier cause is then a grasp out of reach, not too few iterations."""


def _closure_failure(system, reached: State, err: float, tol: float, iterations: int,
                     max_iterations: int, move_first_arm: bool) -> ClosureError:
    """The :class:`ClosureError` of a :func:`close_chain` that stopped at ``reached``: it names
    the worst arm and gives the advice that fits why it stopped."""
    errors = np.abs(forward_kinematics(system, reached).closure_error).max(axis=1)
    arm = system.arm_names[int(np.argmax(errors))]
    if iterations >= max_iterations:
        advice = (f"the iteration limit ({max_iterations}) was reached: raise max_iterations or "
                  "start nearer a closed configuration")
        if err > _FAR_FROM_CLOSED:
            advice += ", and check that every grasp is within its arm's reach"
    elif err < 1e-12:
        advice = f"the tolerance is below the rounding level reached here ({err:.1e})"
    else:
        advice = "start nearer a closed configuration" + \
            ("" if move_first_arm else " or pass move_first_arm=True")
    return ClosureError(f"close_chain: the grasps did not close (largest closure error {err:.3g} "
                        f"at arm {arm!r} after {iterations} iterations, tolerance {tol:.3g}); "
                        f"{advice}", state=reached, closure_errors=errors, arm=arm,
                        iterations=iterations)


def project_velocity(system, state: State, *, metric: str = "kinetic") -> State:
    """The nearest closure-consistent rates: ``G [V_b; q̇] = 0``.

    metric : ``"kinetic"`` (default) minimises the kinetic energy of the change, which
        keeps the total momentum unchanged; ``"euclidean"`` minimises ``‖Δ[V_b; q̇]‖``.
    Returns a state with projected ``base_twist`` and ``qd``.
    """
    check_state(system, state)
    if metric not in ("kinetic", "euclidean"):
        raise ValueError(f"metric must be 'kinetic' or 'euclidean', got {metric!r}")
    if _closes_trivially(system):
        return state
    f = _frames(system, state)
    m = system.model
    nb = 0 if m.fixed_base else 6
    G = _closure.constraint_jacobian(m.bodies, m.arms, m.system, f.Rb, f.pb, f.Rw, f.pw, f.ee_p)
    if metric == "kinetic":
        Winv = np.linalg.inv(_closure.kinetic_metric(m.bodies, m.arms, m.system, f.E, f.r, f.Rb,
                                                     f.pb, f.Rw, f.pw, f.ee_R, f.ee_p))
    else:
        Winv = np.eye(nb + m.n_joints)
    nu = np.concatenate([state.base_twist[:nb], state.qd])
    nu = _closure.project_velocity_kernel(G, Winv, nu)
    return state.replace(base_twist=nu[:6] if nb else state.base_twist, qd=nu[nb:])


__all__ = ["ClosureError", "Kinematics", "base_twist_from_momentum", "close_chain",
           "constraint_jacobian", "ee_jacobians", "ee_twists", "forward_kinematics",
           "generalized_jacobian", "kinetic_energy", "link_velocities", "momentum",
           "momentum_matrix", "payload_twist", "project_velocity"]
