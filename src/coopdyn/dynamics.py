"""Public dynamics: closed-chain forward and inverse dynamics, load distribution, tree algorithms.

Paper Eq. 8–22. Base modes, one model:

- **free-floating**: ``base_wrench=None`` (forward) or ``base_acc=None`` (inverse) — no
  external wrench on the base; its acceleration follows from the dynamics;
- **free-flying**: a base wrench (forward) or a base acceleration (inverse) is given;
- **fixed base**: the base never moves; base wrench and base acceleration are ignored.

Frames (DESIGN.md): ``base_wrench`` ``[n; f]`` acts at the base origin in base coordinates;
``base_acc`` is the time derivative of the body-frame base twist; ``payload_acc`` is
``[ω̇; a_com]`` in the world frame; ``ee_wrenches[j]`` ``[n; f]`` is exerted **by** EE ``j``
**on** the payload, world frame, about the EE origin.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import Entry
from coopdyn._packed import Packed, slot
from coopdyn.algorithms import aba as _aba
from coopdyn.algorithms import consistent as _cons
from coopdyn.algorithms import constrained as _fd
from coopdyn.algorithms import crba as _crba
from coopdyn.algorithms import distribution as _dist
from coopdyn.algorithms import forward as _forward
from coopdyn.algorithms import inverse as _id
from coopdyn.algorithms import observables as _obs
from coopdyn.algorithms import rnea as _rnea
from coopdyn.algorithms.payload import grasp_map_into
from coopdyn.state import (
    State, check_state, check_vector, is_number, real_array, require_payload,
)

_NONE6 = np.zeros((0, 6))


class ForwardDynamics(Packed):
    """Result of :func:`forward_dynamics` (immutable; arrays are read-only views).

    qdd : (n,) joint accelerations, rad/s² or m/s².
    base_acc : (6,) time derivative of the base twist ``[ω̇; v̇]``, base frame, rad/s² and
        m/s² (zeros if fixed).
    payload_acc : (6,) ``[ω̇; a_com]``, world frame, rad/s² and m/s² (zeros without a payload).
    ee_wrenches : (m, 6) ``[n; f]`` by each EE on the payload, world frame, about the EE
        origin, N·m and N (zeros without a payload).
    regular : False when the grasps over-constrain the arms; ``ee_wrenches`` is then the
        least-norm choice among the wrenches that produce the same (unique) motion. Also
        False within about 1e-6 (in the grasp Jacobian's singular values) of such a
        configuration: the directions below the pivot test are dropped there too, a
        regularisation whose motion can differ from the exact, ill-conditioned one (whose
        wrenches grow without bound as the singularity nears).
    """

    __slots__ = ()
    _fields = ("qdd", "base_acc", "payload_acc", "ee_wrenches")
    _shown = ("regular",)

    @property
    def base_acc(self) -> np.ndarray:
        return slot(self, 0)[:6]

    @property
    def qdd(self) -> np.ndarray:
        return slot(self, 0)[6:6 + slot(self, 1)]

    @property
    def payload_acc(self) -> np.ndarray:
        n = slot(self, 1)
        return slot(self, 0)[6 + n:12 + n]

    @property
    def ee_wrenches(self) -> np.ndarray:
        n, m = slot(self, 1), slot(self, 2)
        return slot(self, 0)[12 + n:12 + n + 6 * m].reshape(m, 6)

    @property
    def regular(self) -> bool:
        return bool(slot(self, 0)[-1] == _fd.STATUS_OK)


class InverseDynamics(Packed):
    """Result of :func:`inverse_dynamics` (immutable; arrays are read-only views).

    tau : (n,) joint torques (N·m) or forces (N).
    ee_wrenches : (m, 6) ``[n; f]`` by each EE on the payload, world, about the EE origin,
        N·m and N.
    base_acc : (6,) base-twist derivative, base frame, rad/s² and m/s²: solved
        (free-floating) or as given.
    base_wrench : (6,) ``[n; f]`` on the base at its origin, base frame, N·m and N: solved
        (free-flying), ≈ 0 (free-floating), the mount's reaction (fixed).
    payload_acc : (6,) ``[ω̇; a_com]``, world, rad/s² and m/s².
    closure_residual : (m, 6) acceleration-level closure error of each arm, world
        ``[rad/s²; m/s²]``; non-zero when ``qdd`` does not respect the closed chain.
    """

    __slots__ = ()
    _fields = ("tau", "ee_wrenches", "base_acc", "base_wrench", "payload_acc", "closure_residual")

    @property
    def tau(self) -> np.ndarray:
        return slot(self, 0)[:slot(self, 1)]

    @property
    def ee_wrenches(self) -> np.ndarray:
        n, m = slot(self, 1), slot(self, 2)
        return slot(self, 0)[n:n + 6 * m].reshape(m, 6)

    def _after_wrenches(self, k: int) -> np.ndarray:
        o = slot(self, 1) + 6 * slot(self, 2) + 6 * k
        return slot(self, 0)[o:o + 6]

    @property
    def base_acc(self) -> np.ndarray:
        return self._after_wrenches(0)

    @property
    def base_wrench(self) -> np.ndarray:
        return self._after_wrenches(1)

    @property
    def payload_acc(self) -> np.ndarray:
        return self._after_wrenches(2)

    @property
    def closure_residual(self) -> np.ndarray:
        n, m = slot(self, 1), slot(self, 2)
        return slot(self, 0)[n + 6 * m + 18:n + 12 * m + 18].reshape(m, 6)


def _ee(system, value, *, name: str = "ee_wrenches", read_only: bool = False) -> np.ndarray:
    """Per-EE wrenches (m, 6) checked, as argument ``name``; ``read_only`` as in
    :func:`~coopdyn.state.check_vector`."""
    if value is None:
        return _NONE6
    f = real_array(name, value)
    if f.shape != (system.n_arms, 6):
        raise ValueError(f"{name} must have shape ({system.n_arms}, 6), got {f.shape}")
    flags = f.flags
    if not (flags.c_contiguous and (read_only or flags.writeable)):
        f = np.array(f, order="C")
    if not np.all(np.isfinite(f)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return f


def check_baumgarte(gains) -> tuple[float, float]:
    """Boundary check of Baumgarte gains ``(k_p, k_d)``: two finite numbers ≥ 0 (1/s², 1/s)."""
    try:
        pair = tuple(gains)
    except TypeError:
        pair = ()
    if len(pair) != 2 or not all(is_number(g) for g in pair):
        raise ValueError(f"baumgarte must be a pair (k_p, k_d) of numbers, got {gains!r}")
    kp, kd = float(pair[0]), float(pair[1])
    if not (np.isfinite(kp) and np.isfinite(kd) and kp >= 0.0 and kd >= 0.0):
        raise ValueError(f"baumgarte gains must be finite and ≥ 0, got ({kp:g}, {kd:g})")
    return kp, kd


_ZERO6 = np.zeros(6)                     # never written: kernels take it as input only
_NO_EXTRA = np.zeros(0)
# the kernels, called past Numba's per-call typing: every argument is checked or built below
_FORWARD = Entry(_forward.forward_state_into)
# inputs: arrays these kernels only read, so read-only results pass without a copy (not FD's:
# the simulation loop calls its kernel with writeable arrays, and it would compile twice)
_INVERSE = Entry(_id.inverse_state_into, inputs=(4, 5, 7, 8))
_CONSISTENT = Entry(_cons.accelerations_for_payload_state_into, inputs=(4, 5, 6, 8))
_CRBA = Entry(_crba.crba_state)
_RNEA = Entry(_rnea.rnea_state, inputs=(4, 5, 6))
_ABA = Entry(_aba.aba_state, inputs=(4, 5, 6))


def _one_base_argument(what: str, base_acc, base_wrench) -> None:
    """Free-flying takes ``base_acc`` (the base wrench follows), free-floating under thrust
    ``base_wrench`` (the base acceleration follows): never both."""
    if base_acc is not None and base_wrench is not None:
        raise ValueError(f"{what}: give base_acc (the base's motion is then given) or "
                         "base_wrench (its motion is then solved under that thrust), not both")


def _base_input(name: str, value, fixed_base: bool, *, finite: bool = False) -> np.ndarray:
    """A base vector (6,) given (the callers take None as zero inline, the hot case), checked
    as :func:`forward_dynamics` checks its ``base_wrench`` (shape and type; NaN is the
    kernel's unless ``finite``, and never a fixed base's); zero for a fixed base, which
    ignores it."""
    value = check_vector(name, value, 6, finite=finite and not fixed_base, read_only=True)
    return _ZERO6 if fixed_base else value


def _nonfinite(what: str, **inputs):
    """The error for a kernel's ``STATUS_NONFINITE``, naming the first non-finite of ``inputs``
    (only ever built on that path: the hot path pays nothing for the name)."""
    bad = next((k for k, a in inputs.items() if not np.all(np.isfinite(a))), None)
    return ValueError(f"{what}: " + ("an input contains" if bad is None else f"{bad} contains")
                      + " NaN or infinite values")


def forward_dynamics(system, state: State, tau, base_wrench=None, *,
                     baumgarte: tuple[float, float] | None = None) -> ForwardDynamics:
    """Closed-chain forward dynamics (Eq. 19–22): accelerations and end-effector wrenches.

    tau : (n,) joint torques (N·m) or forces (N). base_wrench : (6,) thruster wrench
    ``[n; f]`` on the base at its origin, base frame, N·m and N (None or zero:
    free-floating; ignored for a fixed base).
    baumgarte : optional ``(k_p, k_d)`` (1/s², 1/s) closure stabilisation; default none.
    ``state`` should be closed (:func:`coopdyn.close_chain`) with consistent rates
    (:func:`coopdyn.project_velocity`).
    """
    check_state(system, state)
    m = system.model
    tau = check_vector("tau", tau, m.n_joints, finite=False)
    fb = _ZERO6 if base_wrench is None else check_vector("base_wrench", base_wrench, 6, finite=False)
    extra = _NO_EXTRA
    if baumgarte is not None:
        gains = check_baumgarte(baumgarte)   # checked even where no closure needs them
        if m.has_payload:
            from coopdyn.algorithms.baumgarte import baumgarte_rhs  # compiled only when asked for
            extra = baumgarte_rhs(m.bodies, m.arms, m.system, state._buffer, *gains)
    n_arms = m.n_arms
    out = np.empty(m.n_joints + 12 + 6 * n_arms + 1)
    _FORWARD.call(m.bodies, m.arms, m.system, state._buffer, tau, fb, extra, out)
    status = out.item(-1)                # a Python float: compared faster than a NumPy scalar
    if status == _fd.STATUS_NONFINITE:
        raise _nonfinite("forward_dynamics", tau=tau, base_wrench=fb)
    if status == _fd.STATUS_SINGULAR_MASS:
        raise np.linalg.LinAlgError("forward_dynamics: the joint-space inertia is not positive definite")
    out.setflags(False)                  # read-only; positional is twice as fast as write=False
    return ForwardDynamics((out, m.n_joints, n_arms))


def inverse_dynamics(system, state: State, qdd, base_acc=None, internal_wrenches=None, *,
                     base_wrench=None) -> InverseDynamics:
    """Closed-chain inverse dynamics with load distribution (Eq. 8–18).

    qdd : (n,) closure-consistent joint accelerations, rad/s² or m/s² (see
        :func:`consistent_accelerations`).
    base_acc : (6,) base-twist derivative, base frame, rad/s² and m/s². None: free-floating
        (base wrench zero, base acceleration solved); given: free-flying (base wrench
        solved). Ignored for a fixed base.
    internal_wrenches : (m, 6) the squeeze the arms should exert (world, about each EE
        origin, N·m and N); its null-space part (``Wᵀ f = 0``) is added to the least-norm distribution
        of the payload wrench (:mod:`coopdyn.algorithms.distribution`). It changes ``tau``
        and ``ee_wrenches``, never the motion.
    base_wrench : (6,) a known thruster wrench (base frame, N·m and N) when ``base_acc`` is
        None: the base acceleration is then solved under it (default zero, free-floating).
    """
    check_state(system, state)
    m = system.model
    qdd = check_vector("qdd", qdd, m.n_joints, finite=False, read_only=True)
    solve_base = base_acc is None
    _one_base_argument("inverse_dynamics", base_acc, base_wrench)
    if internal_wrenches is not None:
        require_payload(system, "inverse_dynamics: internal_wrenches")
    ab = _ZERO6 if base_acc is None else _base_input("base_acc", base_acc, m.fixed_base)
    known = _ZERO6 if base_wrench is None else _base_input("base_wrench", base_wrench,
                                                            m.fixed_base)
    f_int = _ee(system, internal_wrenches, name="internal_wrenches", read_only=True)
    out = np.empty(m.n_joints + 12 * m.n_arms + 19)
    _INVERSE.call(m.bodies, m.arms, m.system, state._buffer, qdd, ab, solve_base, known, f_int, out)
    if out.item(-1) == _fd.STATUS_NONFINITE:
        raise _nonfinite("inverse_dynamics", qdd=qdd, base_acc=ab, base_wrench=known)
    out.setflags(False)
    return InverseDynamics((out, m.n_joints, m.n_arms))


def consistent_accelerations(system, state: State, payload_acc, base_acc=None, *,
                             qdd_preferred=None, base_wrench=None) -> tuple[np.ndarray, np.ndarray]:
    """Joint and base accelerations that give the payload the acceleration ``payload_acc``.

    payload_acc : (6,) ``[ω̇; a_com]``, world, rad/s² and m/s². base_acc : (6,) for a
    free-flying base (body-frame twist derivative, rad/s² and m/s²); None: free-floating
    (the base reacts, zero base wrench).
    qdd_preferred : (n,) for redundant arms, the solution nearest to it, rad/s² or m/s²
        (default zeros).
    base_wrench : (6,) a known thruster wrench (base frame, N·m and N) under which the base
        reacts when ``base_acc`` is None (default zero).
    Returns ``(qdd (n,) rad/s² or m/s², base_acc (6,) base frame, rad/s² and m/s²)``. Raises
    ValueError if the arms cannot follow (least-squares residual above 1e-8 of the largest
    term of the demand: the payload, velocity and base accelerations the grasps need; the
    grasp Jacobian's singular values below 1e-5 of its largest count as zero: near such a
    singularity a feasible demand may be refused, and at a worse-conditioned configuration
    one is met only to that residual), or for ``base_acc`` together with
    ``base_wrench`` (in every base mode). A fixed base ignores either (after checking its
    shape).
    """
    check_state(system, state)
    require_payload(system, "consistent_accelerations")
    _one_base_argument("consistent_accelerations", base_acc, base_wrench)
    m = system.model
    a_o = check_vector("payload_acc", payload_acc, 6, read_only=True)
    ab = None if base_acc is None else _base_input("base_acc", base_acc, m.fixed_base,
                                                   finite=True)
    known = _ZERO6 if base_wrench is None else _base_input("base_wrench", base_wrench,
                                                            m.fixed_base, finite=True)
    if m.fixed_base:
        mode, ab = _cons.FIXED, _ZERO6
    elif ab is None:
        mode, ab = _cons.FREE_FLOATING, _ZERO6
    else:
        mode = _cons.FREE_FLYING
    pref = np.zeros(m.n_joints) if qdd_preferred is None else check_vector(
        "qdd_preferred", qdd_preferred, m.n_joints, read_only=True)
    n = m.n_joints
    out = np.empty(n + 8)
    _CONSISTENT.call(m.bodies, m.arms, m.system, state._buffer, a_o, ab, known, mode, pref, out)
    residual, demand = out.item(n + 6), out.item(n + 7)
    if residual > 1e-8 * demand:
        raise ValueError(f"consistent_accelerations: the arms cannot give the payload this "
                         f"acceleration (residual {residual:.3g} of a demand of {demand:.3g}; "
                         "the grasp Jacobian's singular values below 1e-5 of its largest count "
                         "as zero, so a badly conditioned system is refused too)")
    return out[:n], out[n:n + 6]


# -- the open tree ---------------------------------------------------------------------------

def mass_matrix(system, state: State) -> np.ndarray:
    """Joint-space inertia ``H`` (nv, nv) of the tree (CRBA), order ``[V_b; q̇]`` (``q̇`` if fixed).

    Units follow the coordinates: kg, kg·m and kg·m² for the base rows (body frame), kg·m²
    (revolute) or kg (prismatic) for the joints.

    The payload is not included (it is a separate body closed by the grasps).
    """
    check_state(system, state)
    m = system.model
    return _CRBA.call(m.bodies, m.system, state._buffer)


def rnea(system, state: State, qdd, base_acc=None, ee_wrenches=None) -> tuple[np.ndarray, np.ndarray]:
    """Inverse dynamics of the open tree (RNEA): ``[f_b; τ] = H ν̇ + C + Jᵀ f_e``.

    qdd : (n,) rad/s² or m/s². base_acc : (6,) base-twist derivative, base frame, rad/s² and
    m/s² (default zeros; ignored if fixed).
    ee_wrenches : (m, 6) by each EE on its environment, world, about the EE origin, N·m and N.
    Returns ``(base_wrench (6,) base frame, N·m and N; tau (n,) N·m or N)``.
    """
    check_state(system, state)
    m = system.model
    qdd = check_vector("qdd", qdd, m.n_joints, finite=False, read_only=True)
    ab = _ZERO6 if base_acc is None else _base_input("base_acc", base_acc, m.fixed_base)
    fb, tau, finite = _RNEA.call(m.bodies, m.arms, m.system, state._buffer, qdd, ab,
                                 _ee(system, ee_wrenches, read_only=True))
    if not finite:
        raise _nonfinite("rnea", qdd=qdd, base_acc=ab)
    return fb, tau


def nonlinear_effects(system, state: State) -> np.ndarray:
    """Bias forces ``C`` (nv,) of the tree: velocity products and gravity, order ``[base; joints]``.

    The base part is a wrench at the base origin, base frame (N·m, N); the joints' N·m or N.
    """
    check_state(system, state)
    fb, tau = rnea(system, state, np.zeros(system.n_joints))
    return tau if system.fixed_base else np.concatenate([fb, tau])


def aba(system, state: State, tau, base_wrench=None, ee_wrenches=None) -> tuple[np.ndarray, np.ndarray]:
    """Forward dynamics of the open tree (ABA), O(n).

    tau : (n,) N·m or N. base_wrench : (6,) at the base origin, base frame, N·m and N
    (default zero; ignored if fixed).
    ee_wrenches : (m, 6) by each EE on its environment, world, about the EE origin, N·m and N.
    Returns ``(base_acc (6,) base frame, rad/s² and m/s²; qdd (n,) rad/s² or m/s²)``.
    """
    check_state(system, state)
    m = system.model
    tau = check_vector("tau", tau, m.n_joints, finite=False, read_only=True)
    fb = _ZERO6 if base_wrench is None else check_vector("base_wrench", base_wrench, 6,
                                                         finite=False, read_only=True)
    ab, qdd, finite = _ABA.call(m.bodies, m.arms, m.system, state._buffer, tau, fb,
                                _ee(system, ee_wrenches, read_only=True))
    if not finite:
        raise _nonfinite("aba", tau=tau, base_wrench=fb)
    return ab, qdd


# -- grasps and load distribution ----------------------------------------------------------

def _offsets(system, state, what: str):
    check_state(system, state)
    require_payload(system, what)
    m = system.model
    return _obs.grasp_offsets_state(m.bodies, m.arms, state._buffer)


def grasp_map(system, state: State) -> np.ndarray:
    """Grasp map ``W`` (6m, 6) of Eq. 16, world frame: EE twists ``= W v_o``, ``f_o = Wᵀ f_e``.

    Blocks ``[[1, 0], [−r̃_j, 1]]``: dimensionless, and m in ``r̃_j`` (grasp offsets from the
    payload COM)."""
    offsets = _offsets(system, state, "grasp_map")
    W = np.empty((6 * offsets.shape[0], 6))
    grasp_map_into(offsets, W)
    return W


def load_distribution(system, state: State, payload_wrench, internal_wrenches=None) -> np.ndarray:
    """Share the wrench ``f_o`` (6,) the payload needs (world, at its COM, N·m and N) among the grasps.

    internal_wrenches : (m, 6) optional squeeze, world, about each EE origin, N·m and N.
    Returns ``ee_wrenches`` (m, 6), world, about each EE origin, N·m and N: the least-norm
    solution of ``Wᵀ f_e = f_o`` in the metric of :mod:`coopdyn.algorithms.distribution`,
    plus the null-space part of ``internal_wrenches``.
    """
    offsets = _offsets(system, state, "load_distribution")
    return _dist.distribute(offsets, _grasp_length_sq(system),
                            check_vector("payload_wrench", payload_wrench, 6),
                            _ee(system, internal_wrenches, name="internal_wrenches"))


def internal_wrenches(system, state: State, ee_wrenches) -> np.ndarray:
    """The internal (squeeze) part (m, 6) of ``ee_wrenches``: its component with ``Wᵀ f = 0``.

    ee_wrenches : (m, 6) by each EE on the payload, world, about the EE origin, N·m and N;
    the result in the same frame and units."""
    if ee_wrenches is None:              # required here: _ee reads None as "none given"
        raise TypeError("internal_wrenches: ee_wrenches must be an (m, 6) array, got None")
    return _dist.internal_part(_offsets(system, state, "internal_wrenches"), _grasp_length_sq(system),
                               _ee(system, ee_wrenches))


def _grasp_length_sq(system) -> float:
    return float(system.model.system[0]["grasp_length_sq"])


__all__ = ["ForwardDynamics", "InverseDynamics", "aba", "consistent_accelerations",
           "forward_dynamics", "grasp_map", "internal_wrenches", "inverse_dynamics",
           "load_distribution", "mass_matrix", "nonlinear_effects", "rnea"]
