"""The base-eliminated arm dynamics of Eq. 12–15, and the analysis matrices built on them.

Eq. 15, ``T − Jᵀ f_e = M q̈ + C``, is the arms' equation of motion after the base has been
eliminated with its own equilibrium (Eq. 12) for a given base wrench ``f_b`` (free-flying;
``f_b = 0`` free-floating). ``f_e`` is the paper's stacked EE wrench (EE frames, by the EE
on the payload); the payload itself is not in ``M``: it acts only through ``f_e``.

With ``H_b = M_b + X_bᵀ M_q X_b`` (the locked-joint composite inertia of base and arms
about the base origin) the matrix-inversion lemma (slip 4) gives

    K = (M_q⁻¹ + X_b M_b⁻¹ X_bᵀ)⁻¹ = M_q − M_q X_b H_b⁻¹ X_bᵀ M_q,
    K M_q⁻¹ = E − M_q X_b H_b⁻¹ X_bᵀ,      K X_b M_b⁻¹ = M_q X_b H_b⁻¹,

so neither ``M_q`` nor ``M_b`` is ever inverted. A fixed base is the limit ``M_b → ∞``,
``H_b⁻¹ → 0``: ``K = M_q`` and ``M = Φᵀ Xᵀ M_q X Φ``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn.paper.composite import CompositeMatrices, argument


@dataclass(frozen=True, eq=False)
class ReducedDynamics:
    """Eq. 15 at one state for a given base wrench.

    M (n, n): reduced joint-space inertia (kg·m², kg, kg·m for mixed joint types).
    C (n,): velocity, gravity and base-wrench terms, N·m or N.
    J (6m, n): the paper's J, EE frames: ``T − Jᵀ f_e = M q̈ + C`` for ``f_e`` in EE frames.
        It is the generalized Jacobian of the arms-and-base tree without the payload.
    J_world (6m, n): ``R_e J``, the same for world-frame EE wrenches (DESIGN's convention).
    K (6N, 6N): ``(M_q⁻¹ + X_b M_b⁻¹ X_bᵀ)⁻¹`` by the lemma (``M_q`` for a fixed base).
    H_b (6, 6): ``M_b + X_bᵀ M_q X_b`` (None for a fixed base).
    f_b (6,): the base wrench used (base frame, at the base origin; zero if fixed).
    """

    M: np.ndarray
    C: np.ndarray
    J: np.ndarray
    J_world: np.ndarray
    K: np.ndarray
    H_b: np.ndarray | None
    f_b: np.ndarray


def base_inertia(cm: CompositeMatrices) -> np.ndarray:
    """``H_b = M_b + X_bᵀ M_q X_b`` (6, 6): base and locked arms, base frame, base origin."""
    return cm.M_b + cm.X_b.T @ cm.M_q @ cm.X_b


def _lemma(cm: CompositeMatrices, f_b):
    """``(H_b, K, K M_q⁻¹, K X_b M_b⁻¹ (f_b − b_b))`` by the inversion lemma (slip 4)."""
    M_q, X_b = cm.M_q, cm.X_b
    if cm.fixed_base:                                    # M_b → ∞: the base does not move
        return None, M_q, np.eye(6 * cm.N), np.zeros(6 * cm.N)
    H_b = base_inertia(cm)
    G = np.linalg.solve(H_b, X_b.T)                      # H_b⁻¹ X_bᵀ
    K = M_q - M_q @ X_b @ G @ M_q                        # lemma after Eq. 15 (slip 4)
    KMq_inv = np.eye(6 * cm.N) - M_q @ X_b @ G           # K M_q⁻¹
    KXbMb_inv_fb = M_q @ X_b @ np.linalg.solve(H_b, f_b - cm.b_b)   # K X_b M_b⁻¹ (f_b − b_b)
    return H_b, K, KMq_inv, KXbMb_inv_fb


def _base_wrench(cm: CompositeMatrices, base_wrench) -> np.ndarray:
    """``f_b`` (6,): zero when None or for a fixed base (which checks it all the same)."""
    if base_wrench is None:
        return np.zeros(6)
    f_b = argument("base_wrench", base_wrench, (6,))
    return np.zeros(6) if cm.fixed_base else f_b


def _inputs(cm: CompositeMatrices, qdd, f_e) -> tuple[np.ndarray, np.ndarray]:
    """``(q̈ (n,), D f_e (6N,))`` checked; ``f_e`` (6m,) or None (zero)."""
    Df = np.zeros(6 * cm.N) if f_e is None else cm.D @ argument("f_e", f_e, (6 * cm.m,))
    return argument("qdd", qdd, (cm.N,)), Df


def reduced_dynamics(cm: CompositeMatrices, base_wrench=None) -> ReducedDynamics:
    """Eq. 12–15 (slips 3 and 4 fixed). base_wrench : (6,) ``f_b`` ``[n; f]``, base frame at
    the base origin, N·m and N; None = 0 (ignored for a fixed base)."""
    f_b = _base_wrench(cm, base_wrench)
    Phi, X = cm.Phi, cm.X
    H_b, K, KMq_inv, KXbMb_inv_fb = _lemma(cm, f_b)
    M = Phi.T @ X.T @ K @ X @ Phi                        # Eq. 15
    JT = Phi.T @ X.T @ KMq_inv @ cm.D                    # Eq. 15
    C = Phi.T @ X.T @ (K @ (cm.Xdot_b @ cm.V_b + cm.zeta)   # Eq. 15
                       + KMq_inv @ cm.b + KXbMb_inv_fb)
    return ReducedDynamics(M=M, C=C, J=JT.T, J_world=cm.R_e @ JT.T, K=K, H_b=H_b, f_b=f_b)


def link_forces(cm: CompositeMatrices, qdd, f_e=None, base_wrench=None) -> np.ndarray:
    """Eq. 14 solved for ``f`` (6N,): the force each link receives through its joint.

    ``f = Xᵀ K {M_q⁻¹ (D f_e + b) + X Φ q̈ + Ẋ_b V_b + X_b M_b⁻¹ (f_b − b_b) + ζ}``, link
    frames, ``[n; f]`` about the link origin, N·m and N; ``T = Φᵀ f``. qdd (n,) rad/s² or
    m/s²; f_e (6m,) EE frames, N·m and N (None = 0); base_wrench (6,) ``f_b``, base frame,
    N·m and N (None = 0).
    """
    f_b = _base_wrench(cm, base_wrench)
    qdd, Df = _inputs(cm, qdd, f_e)
    _, K, KMq_inv, KXbMb_inv_fb = _lemma(cm, f_b)
    alpha = cm.X @ cm.Phi @ qdd + cm.Xdot_b @ cm.V_b + cm.zeta
    return cm.X.T @ (KMq_inv @ (Df + cm.b) + K @ alpha + KXbMb_inv_fb)   # Eq. 14


def base_acceleration(cm: CompositeMatrices, qdd, f_e=None, base_wrench=None) -> np.ndarray:
    """Eq. 12 solved for ``V̇_b`` (6,), base frame (rad/s², m/s²; zero for a fixed base).

    ``H_b V̇_b = f_b − b_b − X_bᵀ (D f_e + b + M_q (X Φ q̈ + Ẋ_b V_b + ζ))``, i.e. Eq. 12 with
    Eq. 8's ``V̇ = X_b V̇_b + X Φ q̈ + Ẋ_b V_b + ζ``. qdd (n,) rad/s² or m/s²; f_e (6m,) EE
    frames, N·m and N (None = 0); base_wrench (6,) ``f_b``, base frame, N·m and N (None = 0).
    """
    f_b = _base_wrench(cm, base_wrench)
    qdd, Df = _inputs(cm, qdd, f_e)
    if cm.fixed_base:
        return np.zeros(6)
    alpha = cm.X @ cm.Phi @ qdd + cm.Xdot_b @ cm.V_b + cm.zeta
    rhs = f_b - cm.b_b - cm.X_b.T @ (Df + cm.b + cm.M_q @ alpha)
    return np.linalg.solve(base_inertia(cm), rhs)        # Eq. 12


def link_accelerations(cm: CompositeMatrices, qdd, f_e=None, base_wrench=None) -> np.ndarray:
    """Eq. 13 as corrected (slip 3): the link accelerations ``V̇`` (6N,), link frames, rad/s²
    and m/s². qdd (n,) rad/s² or m/s²; f_e (6m,) EE frames, N·m and N (None = 0);
    base_wrench (6,) ``f_b``, base frame, N·m and N (None = 0).

    ``V̇ = (E + X_b M_b⁻¹ X_bᵀ M_q)⁻¹ {X Φ q̈ + Ẋ_b V_b − X_b M_b⁻¹ X_bᵀ (D f_e + b)
    + X_b M_b⁻¹ (f_b − b_b) + ζ}``. Literal and slow (it inverts ``M_b``); a fixed base gives
    ``V̇ = X Φ q̈ + ζ``.
    """
    f_b = _base_wrench(cm, base_wrench)
    qdd, Df = _inputs(cm, qdd, f_e)
    braces = cm.X @ cm.Phi @ qdd + cm.Xdot_b @ cm.V_b + cm.zeta
    if cm.fixed_base:
        return braces
    Mb_inv = np.linalg.inv(cm.M_b)
    braces = braces - cm.X_b @ Mb_inv @ cm.X_b.T @ (Df + cm.b) + cm.X_b @ Mb_inv @ (f_b - cm.b_b)
    return np.linalg.solve(np.eye(6 * cm.N) + cm.X_b @ Mb_inv @ cm.X_b.T @ cm.M_q, braces)


# -- analysis matrices -------------------------------------------------------------------

def reduced_inertia(cm: CompositeMatrices) -> np.ndarray:
    """Eq. 15's ``M`` (n, n): the joint-space inertia the arms feel with the base free.

    Joint torques (N·m, N) per unit joint acceleration (rad/s², m/s²) when the base moves
    in reaction (free-floating or free-flying). Equals ``H_qq − H_qb H_bb⁻¹ H_bq`` of the
    tree inertia; for a fixed base it is ``H_qq = Φᵀ Xᵀ M_q X Φ``. Payload excluded.
    """
    return reduced_dynamics(cm).M


def coupling_matrix(cm: CompositeMatrices) -> np.ndarray:
    """Base/arm inertia coupling ``Φᵀ Xᵀ M_q X_b`` (n, 6): the block ``H_qb`` of the tree.

    Row i: joint i's generalized force per unit base acceleration (base frame, [ω̇; v̇]).
    Its transpose is the wrench on the base (base frame, at the base origin) per unit joint
    acceleration with the base held. Payload excluded.
    """
    return cm.Phi.T @ cm.X.T @ cm.M_q @ cm.X_b


def reaction_matrix(cm: CompositeMatrices) -> np.ndarray:
    """Base reaction ``−(M_b + X_bᵀ M_q X_b)⁻¹ X_bᵀ M_q X Φ`` (6, n), from Eq. 12.

    The base acceleration (base frame ``[ω̇; v̇]``, rad/s², m/s²) per unit joint
    acceleration, with no base wrench, no EE wrench and zero velocities. Zero for a fixed
    base. Payload excluded (it acts through ``f_e``).
    """
    if cm.fixed_base:
        return np.zeros((6, cm.n))
    return -np.linalg.solve(base_inertia(cm), cm.X_b.T @ cm.M_q @ cm.X @ cm.Phi)
