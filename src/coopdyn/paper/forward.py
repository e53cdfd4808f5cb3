"""Forward dynamics as the paper's superposition of an open chain and a constraint (Eq. 19–22).

1. Open chain (``f_e = 0``): ``q̈_open = M⁻¹ (T − C)`` (Eq. 22), the base from Eq. 12, and
   the EE accelerations ``v̇_open`` (Eq. 19).
2. The EE wrenches from the payload (Eq. 18, 20–21), in the well-conditioned form

       (Λ⁻¹ + W M_o⁻¹ Wᵀ) f_e = v̇_open − Ẇ v_o + W M_o⁻¹ b_o,

   with the mobility ``Λ⁻¹ = J M⁻¹ Jᵀ + J_b H_b⁻¹ J_bᵀ`` (slip 6): the arms' response
   through ``q̈`` (Eq. 22) plus the base's response with the joints locked. The paper keeps
   only a base term, and with ``M_b`` in place of ``H_b``.
3. ``q̈ = q̈_open − M⁻¹ Jᵀ f_e`` (Eq. 22 with slip 5), the base from Eq. 12 and the payload
   from Eq. 18.

Derivation of step 2. Each EE's world acceleration is affine in ``f_e``:
``v̇_e = v̇_open − Λ⁻¹ f_e``, because the payload pushes on EE j with ``−f_e,j``. The grasps
are rigid, so ``v̇_e = W v̇_o + Ẇ v_o`` (the derivative of ``v_e = W v_o``), and the payload
obeys ``M_o v̇_o + b_o = Wᵀ f_e`` (Eq. 18). Eliminating ``v̇_o`` gives the system above.
It is the Schur complement of the closed chain's KKT system, so it needs no ``Λ``.

Accelerations here are time derivatives of the twist coordinates (DESIGN.md): the world
EE twist ``[ω; v_e]`` gives ``[ω̇; a_e]`` with ``a_e`` the classical acceleration of the EE
origin; ``v̇_open`` is ``R_e Dᵀ V̇ + [0; ω_e × v_e]`` per EE.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn.paper.composite import CompositeMatrices, argument, ee_wrenches_from_paper
from coopdyn.paper.reduced import base_acceleration, base_inertia, reduced_dynamics

DEFAULT_RCOND = 1e-10


@dataclass(frozen=True, eq=False)
class ForwardDynamics:
    """Result of :func:`forward_dynamics`.

    qdd (n,): joint accelerations, rad/s² or m/s².
    base_acc (6,): time derivative of the base twist, base frame ``[ω̇; v̇]``, rad/s² and
        m/s² (zero if fixed).
    payload_acc (6,): ``[ω̇; a_com]``, world, rad/s² and m/s² (zero without a payload).
    ee_wrenches (m, 6): ``[n; f]`` exerted BY each EE ON the payload, world, about the EE
        origin, N·m and N (zero without a payload).
    qdd_open (n,) rad/s² or m/s², ee_acc_open (6m,) world ``[ω̇; a_e]`` rad/s² and m/s²: the
        open-chain part (f_e = 0).
    mobility (6m, 6m): ``Λ⁻¹`` in world coordinates (m/s² per N, rad/s² per N·m …).
    constraint_rank (int): rank of ``Λ⁻¹ + W M_o⁻¹ Wᵀ`` (< 6m: over-constrained grasps; the
        EE wrenches are then the minimum-norm solution).
    """

    qdd: np.ndarray
    base_acc: np.ndarray
    payload_acc: np.ndarray
    ee_wrenches: np.ndarray
    qdd_open: np.ndarray
    ee_acc_open: np.ndarray
    mobility: np.ndarray | None
    constraint_rank: int


def ee_accelerations(cm: CompositeMatrices, base_acc, qdd) -> np.ndarray:
    """Eq. 19's ``v̇_e`` (6m,): world ``[ω̇; a_e]`` per EE, rad/s² and m/s², for base and joint
    accelerations: base_acc (6,) base-twist derivative ``[ω̇; v̇]``, base frame, rad/s² and m/s²
    (zero for a fixed base); qdd (n,) rad/s² or m/s².

    ``R_e Dᵀ V̇ + [0; ω_e × v_e]`` with ``V̇ = X_b V̇_b + Ẋ_b V_b + X Φ q̈ + ζ``.
    """
    Vdot = cm.X_b @ base_acc + cm.Xdot_b @ cm.V_b + cm.X @ cm.Phi @ qdd + cm.zeta
    return cm.R_e @ cm.D.T @ Vdot + cm.ee_velocity_product


def solve_psd(A, rhs, rcond=DEFAULT_RCOND):
    """Minimum-norm least-squares ``x`` of ``A x = rhs`` for symmetric PSD ``A``, and its rank.

    Eigenvalues below ``rcond · max eigenvalue`` are treated as zero (``pinv``).
    """
    w, U = np.linalg.eigh(0.5 * (A + A.T))
    keep = w > rcond * max(float(w.max()), 0.0)
    x = U[:, keep] @ ((U[:, keep].T @ rhs) / w[keep])
    return x, int(keep.sum())


def forward_dynamics(cm: CompositeMatrices, tau, base_wrench=None, *,
                     rcond: float = DEFAULT_RCOND) -> ForwardDynamics:
    """The paper's forward dynamics (Eq. 19–22 with slips 5 and 6 fixed).

    cm : :func:`~coopdyn.paper.composite.composite_matrices` at the state; its rates must
        satisfy the closure constraint. tau (n,): joint torques/forces ``T``, N·m or N.
    base_wrench (6,) or None: ``f_b`` on the base, base frame, at the base origin
        (None: free-floating; ignored for a fixed base).
    rcond : relative eigenvalue cut-off of the EE-wrench solve. Over-constrained grasps
        (e.g. arms with fewer than six joints) make ``Λ⁻¹ + W M_o⁻¹ Wᵀ`` singular; the EE
        wrenches are then the minimum-norm (world ``[n; f]`` Euclidean) solution, and the
        accelerations are unique all the same.
    """
    tau = argument("tau", tau, (cm.N,))
    if not 0.0 <= rcond < 1.0:
        raise ValueError(f"rcond must be in [0, 1), got {rcond!r}")
    red = reduced_dynamics(cm, base_wrench)
    M, C, J, Jw = red.M, red.C, red.J, red.J_world
    qdd_open = np.linalg.solve(M, tau - C)                            # Eq. 22, f_e = 0
    Vb_open = base_acceleration(cm, qdd_open, None, red.f_b)          # Eq. 12, f_e = 0
    a_open = ee_accelerations(cm, Vb_open, qdd_open)                  # Eq. 19: v̇_open
    f_w = np.zeros(6 * cm.m)
    Lam_inv, rank = None, 0
    if cm.has_payload:
        Lam_inv = Jw @ np.linalg.solve(M, Jw.T)                       # Eq. 20 (slip 6): arms
        if not cm.fixed_base:
            Lam_inv += cm.J_b @ np.linalg.solve(base_inertia(cm), cm.J_b.T)   # … and base
        Mo_inv_WT = np.linalg.solve(cm.M_o, cm.W.T)
        A = Lam_inv + cm.W @ Mo_inv_WT                                # Eq. 20–21 combined
        rhs = a_open - cm.Wdot @ cm.v_o + cm.W @ np.linalg.solve(cm.M_o, cm.b_o)
        f_w, rank = solve_psd(A, rhs, rcond)
    f_e = cm.R_e.T @ f_w                                              # paper's f_e, EE frames
    qdd = qdd_open - np.linalg.solve(M, J.T @ f_e)                    # Eq. 22 (slip 5)
    base_acc = base_acceleration(cm, qdd, f_e, red.f_b)               # Eq. 12
    payload_acc = np.zeros(6)
    if cm.has_payload:
        payload_acc = np.linalg.solve(cm.M_o, cm.W.T @ f_w - cm.b_o)  # Eq. 18
    return ForwardDynamics(qdd=qdd, base_acc=base_acc, payload_acc=payload_acc,
                           ee_wrenches=ee_wrenches_from_paper(cm, f_e), qdd_open=qdd_open,
                           ee_acc_open=a_open, mobility=Lam_inv, constraint_rank=rank)
