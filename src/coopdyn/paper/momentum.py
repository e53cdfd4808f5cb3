"""Momentum and the generalized Jacobian in the paper's composite form (Eq. 5–8).

Momentum is the world-frame spatial momentum about the world origin, ``[L; p]``
(N·m·s, N·s); the payload moves with arm 0's end-effector (DESIGN.md).

Reading of Eq. 5. ``T = [¹X_wᵀ … ᴺX_wᵀ]`` (6, 6N) carries link momenta from link frames to
the world origin, so the links' term ``M_w T X_b`` is read ``T M_q X_b`` (likewise for
``X Φ`` and ``X``). With the base twist in base coordinates, ``ʷM_b V_b`` is read
``ᵇX_wᵀ M_b V_b``. ``ʷM_o = ᵒX_wᵀ M_o ᵒX_w`` is the payload inertia about the world origin
and ``J_b', J_q', k'`` map ``V_b, q̇, ξ`` to the payload's spatial velocity in world
coordinates (about the world origin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn.paper.composite import CompositeMatrices, blk
from coopdyn.spatial import crf


@dataclass(frozen=True, eq=False)
class MomentumMatrices:
    """Eq. 5: ``P = A_b V_b + A_q q̇ + A_xi ξ`` (6,), world frame about the world origin.

    A_b (6, 6) maps the base twist (base frame); A_q (6, n) maps q̇; A_xi (6, 6N) maps ξ.
    T (6, 6N), wM_o (6, 6), Jb_o (6, 6), Jq_o (6, n), k_o_payload (6, 6N): the paper's
    ``T``, ``ʷM_o``, ``J_b'``, ``J_q'``, ``k'`` (zero without a payload). P (6,) at the state.
    """

    A_b: np.ndarray
    A_q: np.ndarray
    A_xi: np.ndarray
    T: np.ndarray
    wM_o: np.ndarray
    Jb_o: np.ndarray
    Jq_o: np.ndarray
    k_o_payload: np.ndarray
    P: np.ndarray


def _payload_map(cm: CompositeMatrices) -> np.ndarray:
    """(6, 6N): link velocities V → the payload's spatial velocity, world coords, world origin."""
    L = np.zeros((6, 6 * cm.N))
    if cm.has_payload:
        L[:, blk(cm.last0)] = np.linalg.solve(cm.X_ow, cm.X_o_last)   # ʷX_o ᵒX_last
    return L


def momentum_matrices(cm: CompositeMatrices) -> MomentumMatrices:
    """Eq. 5, with the payload moving rigidly with arm 0's end-effector."""
    T = cm.X_w.T                                                    # [ⁱX_wᵀ], 6 × 6N
    wM_o = np.zeros((6, 6))
    if cm.has_payload:
        wM_o = cm.X_ow.T @ cm.M_o_body @ cm.X_ow                    # ᵒX_wᵀ M_o ᵒX_w
    L = _payload_map(cm)
    Jb_o, Jq_o, k_o = L @ cm.X_b, L @ cm.X @ cm.Phi, L @ cm.X       # J_b', J_q', k'
    A_b = cm.X_bw.T @ cm.M_b + wM_o @ Jb_o + T @ cm.M_q @ cm.X_b    # Eq. 5
    A_q = T @ cm.M_q @ cm.X @ cm.Phi + wM_o @ Jq_o                  # Eq. 5
    A_xi = T @ cm.M_q @ cm.X + wM_o @ k_o                           # Eq. 5
    P = A_b @ cm.V_b + A_q @ cm.qd + A_xi @ cm.xi                   # Eq. 5
    return MomentumMatrices(A_b=A_b, A_q=A_q, A_xi=A_xi, T=T, wM_o=wM_o, Jb_o=Jb_o, Jq_o=Jq_o,
                            k_o_payload=k_o, P=P)


@dataclass(frozen=True, eq=False)
class GeneralizedJacobian:
    """Eq. 6–7 (free-floating, total momentum ``P₀``; slip 7).

    J_r (6, n), k_1 (6, 6N): ``V_b = A_b⁻¹ P₀ + J_r q̇ + k_1 ξ``, base frame.
    J (6m, n), k_o (6m, 6N): ``v_e = J q̇ + k_o ξ`` at ``P₀ = 0``, world frame at each EE
    origin (the generalized Jacobian ``J*``). For a fixed base ``J_r = 0``, ``J = J_q``, and
    the base twist is zero whatever the momentum.
    """

    J_r: np.ndarray
    k_1: np.ndarray
    J: np.ndarray
    k_o: np.ndarray
    fixed_base: bool = False

    def base_twist(self, A_b, qd, xi=None, P0=None) -> np.ndarray:
        """Eq. 6 with slip 7: the base twist (6,) ``[ω; v]``, base frame, rad/s and m/s.

        A_b (6, 6): :class:`MomentumMatrices`' ``A_b`` (world, about the world origin; kg,
        kg·m, kg·m²). qd (n,) rad/s or m/s. xi (6N,) or None: the paper's ξ, link frames,
        rad/s and m/s (None: zero). P0 (6,) or None: total momentum ``[L; p]``, world, about
        the world origin, N·m·s and N·s (None: zero).
        """
        if self.fixed_base:
            return np.zeros(6)
        Vb = self.J_r @ qd + (0.0 if xi is None else self.k_1 @ xi)
        return Vb if P0 is None else Vb + np.linalg.solve(A_b, P0)


def generalized_jacobian(cm: CompositeMatrices, mm: MomentumMatrices | None = None):
    """Eq. 6–7: ``J_r``, ``k_1``, ``J = J_b J_r + J_q``, ``k_o = J_b k_1 + k``.

    mm : :func:`momentum_matrices` of ``cm``, or None to compute it. Returns a
    :class:`GeneralizedJacobian`: J_r (6, n), k_1 (6, 6N) to the base twist, base frame;
    J (6m, n) = ``J*``, k_o (6m, 6N) to the EE twists, world at each EE origin. Entries:
    rad/s and m/s per unit rate (rad/s or m/s). ``J_r``, ``k_1`` are zero for a fixed base.
    """
    if cm.fixed_base:                                # V_b ≡ 0
        return GeneralizedJacobian(J_r=np.zeros((6, cm.n)), k_1=np.zeros((6, 6 * cm.N)),
                                   J=cm.J_q.copy(), k_o=cm.k.copy(), fixed_base=True)
    mm = momentum_matrices(cm) if mm is None else mm
    J_r = -np.linalg.solve(mm.A_b, mm.A_q)           # Eq. 6
    k_1 = -np.linalg.solve(mm.A_b, mm.A_xi)          # Eq. 6
    return GeneralizedJacobian(J_r=J_r, k_1=k_1, J=cm.J_b @ J_r + cm.J_q,   # Eq. 7
                               k_o=cm.J_b @ k_1 + cm.k)                     # Eq. 7


def momentum_bias(cm: CompositeMatrices) -> np.ndarray:
    """Eq. 8's ``b_r`` (6,): ``Ṗ`` at zero accelerations, minus the gravity wrench.

    World frame about the world origin, N·m and N. With it, Eq. 8 reads
    ``ᵇX_wᵀ f_b = A_b V̇_b + A_q q̈ + b_r`` for the base wrench ``f_b`` (base frame); for a
    fixed base ``f_b`` is the support wrench. Each body contributes
    ``ⁱX_wᵀ (M_i a_i + b_i)`` with its acceleration at ``V̇_b = 0, q̈ = 0``,
    ``a = Ẋ_b V_b + ζ`` (Eq. 8's line below), and ``b_i`` its velocity-product and
    gravity force; the payload rides on arm 0's last link.
    """
    a0 = cm.Xdot_b @ cm.V_b + cm.zeta                     # link accelerations at ν̇ = 0
    b_r = cm.X_w.T @ (cm.M_q @ a0 + cm.b)
    if not cm.fixed_base:
        b_r += cm.X_bw.T @ cm.b_b
    if cm.has_payload:
        V_o = cm.X_o_last @ cm.V[blk(cm.last0)]           # payload twist, payload frame
        a_o = cm.X_o_last @ a0[blk(cm.last0)]
        g_o = np.concatenate([np.zeros(3), cm.R_o.T @ cm.gravity])
        b_r += cm.X_ow.T @ (cm.M_o_body @ (a_o - g_o) + crf(V_o) @ cm.M_o_body @ V_o)
    return b_r
