"""Inverse dynamics in the paper's composite form (Eq. 8–18), for given EE wrenches.

Choosing the EE wrenches (load distribution, internal forces) is not part of the paper and
is left to the API layer: here ``f_e`` is an input. The three base cases:

- free-floating (``base_acc`` None): ``f_b = 0``; ``V̇_b`` from Eq. 12, ``T`` from Eq. 15;
- free-flying (``base_acc`` given): ``V̇`` from Eq. 8's line, ``f_b`` from Eq. 12, then ``T``
  from Eq. 15 with that ``f_b``;
- fixed base: ``V̇_b = 0``, ``T`` from Eq. 15 (``M_b → ∞``), and ``f_b`` is the support
  wrench that holds the base, Eq. 12 without the base's own inertia.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn.paper.composite import CompositeMatrices, argument, ee_wrenches_to_paper
from coopdyn.paper.reduced import base_acceleration, reduced_dynamics


@dataclass(frozen=True, eq=False)
class InverseDynamics:
    """Result of :func:`inverse_dynamics`.

    tau (n,): joint torques/forces ``T``, N·m or N.
    base_acc (6,): base-twist derivative, base frame ``[ω̇; v̇]``, rad/s² and m/s² (given or
        solved; zero if fixed).
    base_wrench (6,): ``f_b`` ``[n; f]`` on the base, base frame at its origin, N·m and N
        (zero free-floating; the support wrench for a fixed base).
    payload_acc (6,): ``[ω̇; a_com]``, world, rad/s² and m/s², that the EE wrenches produce
        (Eq. 18); zero without a payload.
    link_forces (6N,): ``f`` of Eq. 10, the force each link receives through its joint,
        link frames, ``[n; f]`` about the link origin, N·m and N.
    """

    tau: np.ndarray
    base_acc: np.ndarray
    base_wrench: np.ndarray
    payload_acc: np.ndarray
    link_forces: np.ndarray


def inverse_dynamics(cm: CompositeMatrices, qdd, ee_wrenches=None,
                     base_acc=None) -> InverseDynamics:
    """Joint torques and the base wrench or acceleration for ``q̈`` and given EE wrenches.

    qdd (n,): joint accelerations, rad/s² or m/s². ee_wrenches (m, 6) or None: DESIGN's EE
    wrenches, by each EE on the payload, world ``[n; f]`` about the EE origin, N·m and N
    (None: zero). base_acc (6,) or None: base-twist derivative ``[ω̇; v̇]``, base frame,
    rad/s² and m/s²; None means free-floating.
    Ignored for a fixed base.
    """
    qdd = argument("qdd", qdd, (cm.N,))
    f_e = np.zeros(6 * cm.m) if ee_wrenches is None else ee_wrenches_to_paper(cm, ee_wrenches)
    if cm.fixed_base:
        Vb_dot = np.zeros(6)
        f_b = None
    elif base_acc is None:                                          # free-floating
        Vb_dot = base_acceleration(cm, qdd, f_e, np.zeros(6))       # Eq. 12, f_b = 0
        f_b = np.zeros(6)
    else:                                                           # free-flying
        Vb_dot = argument("base_acc", base_acc, (6,))
        f_b = None
    Vdot = cm.X_b @ Vb_dot + cm.Xdot_b @ cm.V_b + cm.X @ cm.Phi @ qdd + cm.zeta   # after Eq. 8
    link_side = cm.D @ f_e + cm.M_q @ Vdot + cm.b
    f = cm.X.T @ link_side                                          # Eq. 10
    if f_b is None:
        f_b = cm.M_b @ Vb_dot + cm.b_b + cm.X_b.T @ link_side       # Eq. 12 (M_b = 0 if fixed)
    red = reduced_dynamics(cm, f_b)
    tau = red.M @ qdd + red.C + red.J.T @ f_e                       # Eq. 15
    payload_acc = np.zeros(6)
    if cm.has_payload:
        f_w = cm.R_e @ f_e
        payload_acc = np.linalg.solve(cm.M_o, cm.W.T @ f_w - cm.b_o)   # Eq. 18
    return InverseDynamics(tau=tau, base_acc=Vb_dot, base_wrench=f_b, payload_acc=payload_acc,
                           link_forces=f)
