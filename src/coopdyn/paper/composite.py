"""The paper's composite matrices (Swain, Morris & Zalzal §1–2, Eq. 1–4, 9–10, 16), dense.

Every link's quantities are in its own link frame, as the paper's ``ⁱV_j``: motion
``[ω; v_o]`` (v_o the velocity of the link-frame origin), force ``[n; f]`` about the
link-frame origin. The link frames are the paper's, whose z axis is the joint axis (the compiled
model's body frames): for a DH arm, its DH frames, the link frames of the public API
(:func:`coopdyn.link_velocities`, ``prescribed_motion``); for a URDF arm whose joint axis is
not its link's z axis, the URDF link frame turned by ``model.bodies["link_R"]`` (a vector
``v`` here is ``link_R @ v`` in the URDF link frame). ``N`` is the number of links of all
arms (= joints ``n``), ``m`` the number of arms; block ``i`` of a stacked vector is link
``i`` in the compiled model's order (arm by arm, base to tip). Everything is plain NumPy,
one equation per line, readable and slow (dense, O(N³)): a reference, not a kernel.

Corrections to the printed paper (DESIGN.md, "slips"): the spatial inertia is
``[[Ī_o, m c̃], [m c̃ᵀ, m 1]]`` (slip 1); the transform in Eq. 1's sums is ``ⁱₖX``,
from link k to link i (slip 2).

End-effector forces. The paper's ``f_e = [ⁿ⁺¹f_1; …; ⁿ⁺¹f_m]`` (Eq. 10) stacks the
wrench exerted BY end-effector j ON the object, in EE frame j, about the EE origin.
DESIGN.md's ``ee_wrenches`` (m, 6) are the same wrenches in world coordinates;
:func:`ee_wrenches_to_paper` and :func:`ee_wrenches_from_paper` convert. The object
pushes back on the arm with ``−f_e``, which is why ``D f_e`` appears with a plus sign on
the force side of Eq. 10: the link must supply the force it exerts on the object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn.algorithms.kinematics import forward_kinematics
from coopdyn.model.compiled import REVOLUTE
from coopdyn.spatial import crf, crm, skew, xmat

_I6 = np.eye(6)


def blk(i: int) -> slice:
    """Rows (or columns) ``6i : 6i+6`` of block ``i`` of a stacked 6-vector."""
    return slice(6 * i, 6 * i + 6)


def inertia_matrix(mass, h, Ibar) -> np.ndarray:
    """6×6 spatial inertia ``[[Ī_o, h̃], [h̃ᵀ, m 1]]`` (slip 1) from ``(m, h = m c, Ī_o)``."""
    Mi = np.zeros((6, 6))
    Mi[:3, :3] = Ibar
    Mi[:3, 3:] = skew(np.asarray(h, float))
    Mi[3:, :3] = Mi[:3, 3:].T
    Mi[3:, 3:] = mass * np.eye(3)
    return Mi


def rot6(R) -> np.ndarray:
    """``diag(R, R)`` (6, 6): rotates both halves of a motion or force vector."""
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    return out


@dataclass(frozen=True, eq=False)
class CompositeMatrices:
    """The paper's composite matrices at one state. Units SI; frames as listed.

    Sizes: ``N`` links (= joints ``n``), ``m`` arms.

    Kinematics (Eq. 1–2):
      X (6N, 6N): block (i, k) = ⁱₖX, link k → link i, for k an ancestor of i or i itself;
        zero otherwise (block diagonal over arms, lower triangular in each arm).
      X_b (6N, 6): block i = ⁱX_b, base frame → link i.
      Phi (6N, n): block diagonal, column i = joint i's axis in link i coordinates,
        ``[s; 0]`` revolute, ``[0; s]`` prismatic.
      V_b (6,): base twist, base frame (zero for a fixed base). qd (n,). xi (6N,): the
        paper's ξ (zero by default). V (6N,): ``X_b V_b + X (Φ q̇ + ξ)``, link frames.
      Xdot, Xdot_b: time derivatives of X and X_b: ``d/dt ⁱₖX = −(V_i − ⁱₖX V_k)× ⁱₖX``.
      zeta (6N,): ``ζ = Ẋ (Φ q̇ + ξ) + X (Φ̇ q̇ + ξ̇)``, ``Φ̇ = 0`` (axes fixed in the links).
    Inertia and bias (Eq. 9–12), about each frame origin in its own frame:
      M_q (6N, 6N): block diagonal link inertias. M_b (6, 6): base inertia (zero if fixed).
      b (6N,): ``V_i ×* M_i V_i − M_i [0; g_i]`` (velocity product and gravity, g_i the
        world gravity in link i coordinates). b_b (6,): the same for the base.
    End-effectors (Eq. 3–4, 9–10):
      D (6N, 6m): block (last link of arm j, j) = ᴱʲX_lastᵀ, EE-frame force → last link.
        ``Dᵀ V`` stacks the EE twists in EE coordinates.
      R_e (6m, 6m): block diagonal ``diag(R_ej, R_ej)``, EE frame → world.
      J_b (6m, 6), J_q (6m, n), k (6m, 6N): Eq. 3–4 in WORLD coordinates at each EE
        origin, ``v_e = J_b V_b + J_q q̇ + k ξ`` with ``J_b = R_e Dᵀ X_b``,
        ``J_q = R_e Dᵀ X Φ``, ``k = R_e Dᵀ X`` (the paper's ᵇR rotates to the base instead).
      ee_R (m, 3, 3), ee_p (m, 3): EE poses, world.
    World transforms (Eq. 5): X_w (6N, 6): block i = ⁱX_w, world → link i; X_bw (6, 6) = ᵇX_w.
      last0 (int): index of arm 0's last link, which carries the payload.
    Payload (Eq. 16–18), only with a payload (else None): the payload frame's origin is its
      COM; its pose follows arm 0 (``T_w_o = T_w_e0 G_0⁻¹``).
      R_o (3, 3), p_o (3,): pose, world. v_o (6,): twist ``[ω; v_com]``, world.
      W (6m, 6): grasp map, ``v_e = W v_o``, ``f_o = Wᵀ f_e`` (world f_e), block j
        ``[[1, 0], [−r̃_j, 1]]``, r_j from the COM to EE j (world). Wdot (6m, 6): Ẇ.
      M_o (6, 6): ``diag(I_o, m 1)`` world axes about the COM. b_o (6,): ``[ω × I_o ω; −m g]``.
      M_o_body (6, 6): the same inertia in payload axes. X_ow (6, 6) = ᵒX_w.
      X_o_last (6, 6): ᵒX_last of arm 0's last link (the payload rides on it).
    """

    N: int
    m: int
    fixed_base: bool
    has_payload: bool
    gravity: np.ndarray
    X: np.ndarray
    X_b: np.ndarray
    Phi: np.ndarray
    V_b: np.ndarray
    qd: np.ndarray
    xi: np.ndarray
    V: np.ndarray
    Xdot: np.ndarray
    Xdot_b: np.ndarray
    zeta: np.ndarray
    M_q: np.ndarray
    M_b: np.ndarray
    b: np.ndarray
    b_b: np.ndarray
    D: np.ndarray
    R_e: np.ndarray
    J_b: np.ndarray
    J_q: np.ndarray
    k: np.ndarray
    ee_R: np.ndarray
    ee_p: np.ndarray
    X_w: np.ndarray
    X_bw: np.ndarray
    last0: int
    R_o: np.ndarray | None = None
    p_o: np.ndarray | None = None
    v_o: np.ndarray | None = None
    W: np.ndarray | None = None
    Wdot: np.ndarray | None = None
    M_o: np.ndarray | None = None
    b_o: np.ndarray | None = None
    M_o_body: np.ndarray | None = None
    X_ow: np.ndarray | None = None
    X_o_last: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of joints (= N)."""
        return self.Phi.shape[1]

    @property
    def ee_twists(self) -> np.ndarray:
        """(6m,) Eq. 4: ``v_e = J_b V_b + J_q q̇ + k ξ``, world, at each EE origin."""
        return self.J_b @ self.V_b + self.J_q @ self.qd + self.k @ self.xi

    @property
    def ee_velocity_product(self) -> np.ndarray:
        """(6m,) ``[0; ω_e × v_e]`` per EE: world classical EE acceleration minus ``R_e Dᵀ V̇``.

        The world EE twist is ``R_e Dᵀ V``; differentiating the rotation ``R_e`` gives this term.
        """
        c = np.zeros(6 * self.m)
        for j, vj in enumerate(self.ee_twists.reshape(self.m, 6)):
            c[6 * j + 3:6 * j + 6] = np.cross(vj[:3], vj[3:])
        return c


def argument(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a finite float array of exactly ``shape``, or ValueError naming ``name``
    (nothing is broadcast or reshaped: a reference must not guess)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers of shape {shape}, got "
                         f"{type(value).__name__}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def _stacked(name: str, value, N: int) -> np.ndarray:
    """Per-link 6-vectors given as (N, 6) or stacked as the paper writes them (6N,) → (6N,)."""
    if value is None:
        return np.zeros(6 * N)
    shape = (6 * N,) if np.ndim(value) == 1 else (N, 6)
    return argument(name, value, shape).reshape(6 * N)


def ee_wrenches_to_paper(cm: CompositeMatrices, ee_wrenches) -> np.ndarray:
    """DESIGN's ``ee_wrenches`` (m, 6) world ``[n; f]`` → the paper's ``f_e`` (6m,), EE frames;
    N·m and N.

    Both are exerted BY each end-effector ON the payload, about the EE origin.
    """
    return cm.R_e.T @ argument("ee_wrenches", ee_wrenches, (cm.m, 6)).reshape(6 * cm.m)


def ee_wrenches_from_paper(cm: CompositeMatrices, f_e) -> np.ndarray:
    """The paper's ``f_e`` (6m,), EE frames → DESIGN's ``ee_wrenches`` (m, 6), world; ``[n; f]``
    by each EE on the payload, about the EE origin, N·m and N."""
    return (cm.R_e @ argument("f_e", f_e, (6 * cm.m,))).reshape(cm.m, 6)


def composite_matrices(system, state, xi=None, xi_dot=None) -> CompositeMatrices:
    """Build the composite matrices of the paper at ``state``.

    system : coopdyn.System. state : coopdyn.State.
    xi, xi_dot : (n, 6) or stacked (6n,), optional. The paper's ξ and its rate: joint
        motion not described by ``Φ q̇`` (slip 8), ``[ω; v]`` of link k relative to its
        parent in link k's (paper) frame; rad/s, m/s (and per second for ``xi_dot``). Zero
        by default.
    """
    model = system.model
    bodies, arms, s = model.bodies, model.arms, model.system[0]
    N, m = model.n_joints, model.n_arms
    fixed = bool(s["fixed_base"])
    parent = bodies["parent"]
    if state.q.shape != (N,):
        raise ValueError(f"state.q has {state.q.shape[0]} entries but {system.name!r} has {N} "
                         "joints")
    q = np.ascontiguousarray(state.q, dtype=float)
    qd = np.array(state.qd, dtype=float)
    V_b = np.zeros(6) if fixed else np.array(state.base_twist, dtype=float)
    xi, xi_dot = (_stacked(name, v, N) for name, v in (("xi", xi), ("xi_dot", xi_dot)))
    g = np.array(s["gravity"], dtype=float)
    Rb = np.ascontiguousarray(state.base_rotation)
    pb = np.ascontiguousarray(state.base_position, dtype=float)
    E, r, Rw, pw, ee_R, ee_p = forward_kinematics(bodies, arms, q, Rb, pb)
    X_b, X, ancestors = _chain_transforms(E, r, parent)

    # Eq. 1: Φ, block diagonal joint motion subspaces in link coordinates
    Phi = np.zeros((6 * N, N))
    for i in range(N):
        o = 0 if bodies[i]["joint_type"] == REVOLUTE else 3
        Phi[6 * i + o + 2, i] = 1.0     # joint axes are the link z axes in the compiled model

    # Eq. 2: link velocities
    V = X_b @ V_b + X @ (Phi @ qd + xi)
    Xdot, Xdot_b = _transform_rates(X, X_b, V, V_b, ancestors)

    # after Eq. 8: ζ = Ẋ (Φ q̇ + ξ) + X (Φ̇ q̇ + ξ̇), Φ̇ = 0
    zeta = Xdot @ (Phi @ qd + xi) + X @ xi_dot
    M_q, M_b, b, b_b = _inertias_and_bias(bodies, s, V, V_b, Rw, Rb, g)
    D, R_e = _ee_selection(arms, ee_R, N)

    # Eq. 3–4, world coordinates at each EE origin
    J_b = R_e @ D.T @ X_b
    J_q = R_e @ D.T @ X @ Phi
    k = R_e @ D.T @ X

    # Eq. 5: world → link, world → base
    X_w = np.zeros((6 * N, 6))
    for i in range(N):
        X_w[blk(i)] = xmat(np.ascontiguousarray(Rw[i].T), pw[i])
    X_bw = xmat(np.ascontiguousarray(Rb.T), pb)

    cm = dict(N=N, m=m, fixed_base=fixed, has_payload=bool(s["has_payload"]), gravity=g, X=X,
              X_b=X_b, Phi=Phi, V_b=V_b, qd=qd, xi=xi, V=V, Xdot=Xdot, Xdot_b=Xdot_b, zeta=zeta,
              M_q=M_q, M_b=M_b, b=b, b_b=b_b, D=D, R_e=R_e, J_b=J_b, J_q=J_q, k=k, ee_R=ee_R,
              ee_p=ee_p, X_w=X_w, X_bw=X_bw, last0=int(arms[0]["last"]))
    if s["has_payload"]:
        cm.update(_payload(s, arms, ee_R, ee_p, J_b @ V_b + J_q @ qd + k @ xi, g))
    return CompositeMatrices(**cm)


def _chain_transforms(E, r, parent):
    """Eq. 1–2: ``X_b`` (6N, 6) base → each link, ``X`` (6N, 6N) with ``X[i, k] = ⁱₖX`` (slip 2),
    and each link's proper ancestors (nearest first)."""
    N = parent.shape[0]
    X_up = [xmat(E[i], r[i]) for i in range(N)]      # §1: ⁱX_{p(i)}, parent frame → link i
    X_b = np.zeros((6 * N, 6))
    for i in range(N):                               # parents come before children
        p = parent[i]
        X_b[blk(i)] = X_up[i] if p < 0 else X_up[i] @ X_b[blk(p)]
    X = np.zeros((6 * N, 6 * N))
    ancestors = [[] for _ in range(N)]
    for i in range(N):
        X[blk(i), blk(i)] = _I6
        T = _I6
        k = i
        while parent[k] >= 0:
            T = T @ X_up[k]              # ⁱ_{p(k)}X = ⁱₖX · ᵏX_{p(k)}
            k = parent[k]
            X[blk(i), blk(k)] = T
            ancestors[i].append(k)
    return X_b, X, ancestors


def _transform_rates(X, X_b, V, V_b, ancestors):
    """``Ẋ`` and ``Ẋ_b``: d/dt ⁱₖX = −(V_i − ⁱₖX V_k)× ⁱₖX, the velocity of frame i relative to k."""
    Xdot = np.zeros_like(X)
    Xdot_b = np.zeros_like(X_b)
    for i, above in enumerate(ancestors):
        for k in above:                  # ⁱᵢX = 1 is constant
            Xik = X[blk(i), blk(k)]
            Xdot[blk(i), blk(k)] = -crm(V[blk(i)] - Xik @ V[blk(k)]) @ Xik
        Xdot_b[blk(i)] = -crm(V[blk(i)] - X_b[blk(i)] @ V_b) @ X_b[blk(i)]
    return Xdot, Xdot_b


def _inertias_and_bias(bodies, s, V, V_b, Rw, Rb, g):
    """§1 (slip 1) ``M_q = diag(ⁱM)``, ``M_b``; Eq. 9–12 the bias forces
    ``b = V ×* M V − M [0; g]`` (gravity in each frame) and ``b_b`` likewise."""
    N = bodies.shape[0]
    fixed = bool(s["fixed_base"])
    M_q = np.zeros((6 * N, 6 * N))
    b = np.zeros(6 * N)
    for i in range(N):
        Mi = inertia_matrix(bodies[i]["mass"], bodies[i]["h"], bodies[i]["Ibar"])
        M_q[blk(i), blk(i)] = Mi
        Vi = V[blk(i)]
        b[blk(i)] = crf(Vi) @ Mi @ Vi - Mi @ np.concatenate([np.zeros(3), Rw[i].T @ g])
    M_b = np.zeros((6, 6)) if fixed else inertia_matrix(s["base_mass"], s["base_h"], s["base_Ibar"])
    b_b = np.zeros(6)
    if not fixed:
        b_b = crf(V_b) @ M_b @ V_b - M_b @ np.concatenate([np.zeros(3), Rb.T @ g])
    return M_q, M_b, b, b_b


def _ee_selection(arms, ee_R, N):
    """Eq. 9–10: ``D = diag(D_j)`` (6N, 6m), ``D_j = [0 … 0 ᴱX_lastᵀ]ᵀ``, and ``R_e`` (6m, 6m),
    each EE frame's rotation to the world."""
    m = arms.shape[0]
    D = np.zeros((6 * N, 6 * m))
    R_e = np.zeros((6 * m, 6 * m))
    for j in range(m):
        a = arms[j]
        X_e_last = xmat(np.ascontiguousarray(a["tool_R"].T), a["tool_p"])   # last link → EE
        D[blk(int(a["last"])), blk(j)] = X_e_last.T
        R_e[blk(j), blk(j)] = rot6(ee_R[j])
    return D, R_e


def _payload(s, arms, ee_R, ee_p, v_e, g) -> dict:
    """Eq. 16–18: the payload's pose, twist, grasp map W, Ẇ, M_o and b_o (world)."""
    m = arms.shape[0]
    a0 = arms[0]
    R_o = ee_R[0] @ a0["grasp_R"].T                      # T_w_o = T_w_e0 G_0⁻¹
    p_o = ee_p[0] - R_o @ a0["grasp_p"]
    w = v_e[:3]
    v_o = np.concatenate([w, v_e[3:6] + np.cross(w, p_o - ee_p[0])])   # [ω; v_com]
    W = np.zeros((6 * m, 6))
    Wdot = np.zeros((6 * m, 6))
    for j in range(m):
        r_j = R_o @ arms[j]["grasp_p"]                   # COM → EE j, world
        W[blk(j)] = np.block([[np.eye(3), np.zeros((3, 3))], [-skew(r_j), np.eye(3)]])  # Eq. 16
        Wdot[6 * j + 3:6 * j + 6, :3] = -skew(np.cross(w, r_j))       # ṙ_j = ω × r_j
    mass = float(s["payload_mass"])
    I_w = R_o @ s["payload_inertia"] @ R_o.T
    M_o = np.zeros((6, 6))
    M_o[:3, :3] = I_w
    M_o[3:, 3:] = mass * np.eye(3)                                    # Eq. 17
    b_o = np.concatenate([np.cross(w, I_w @ w), -mass * g])          # Eq. 17
    M_o_body = inertia_matrix(mass, np.zeros(3), s["payload_inertia"])
    X_ow = xmat(np.ascontiguousarray(R_o.T), p_o)
    X_o_e0 = xmat(np.ascontiguousarray(a0["grasp_R"]), -a0["grasp_R"].T @ a0["grasp_p"])
    X_e0_last = xmat(np.ascontiguousarray(a0["tool_R"].T), a0["tool_p"])
    return dict(R_o=R_o, p_o=p_o, v_o=v_o, W=W, Wdot=Wdot, M_o=M_o, b_o=b_o, M_o_body=M_o_body,
                X_ow=X_ow, X_o_last=X_o_e0 @ X_e0_last)
