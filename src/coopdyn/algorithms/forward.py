"""Closed-chain forward dynamics at a state vector: the kernels' entry to Eq. 19–22.

With a payload and no Baumgarte terms, the step with the payload fused to arm 0
(:mod:`coopdyn.algorithms.fused`: ``6(m−1)`` multipliers); where its constraint matrix is
singular (over-constrained grasps), or with Baumgarte terms, the per-grasp step
(:mod:`coopdyn.algorithms.constrained`: ``6m`` wrenches, least-norm when redundant). Where
both apply they agree to rounding, times the conditioning of the grasps; the fast path hands
over before a near-singularity (:data:`~coopdyn.algorithms.fused.HANDOVER_TOLERANCE`), so the
per-grasp step alone decides whether grasps over-constrain the arms.
"""

from __future__ import annotations

from coopdyn._jit import jit
from coopdyn.algorithms.cframe import base_input_finite, tree_state
from coopdyn.algorithms.constrained import STATUS_NONFINITE, forward_into
from coopdyn.algorithms.fused import fused_into
from coopdyn.algorithms.kinematics import base_rotation
from coopdyn.spatial.linalg3 import all_finite, zero_fill


@jit
def forward_state_into(bodies, arms, system, x, tau, base_wrench, rhs_extra, out):
    """Forward dynamics of the state vector ``x`` (13 + 2n,) ``[p_b, quat_b, V_b, q, q̇]``.

    Writes the packed result of :func:`~coopdyn.algorithms.constrained.forward_layout` into
    ``out``; its last entry is the status (``STATUS_NONFINITE`` when ``x``, ``tau`` or
    ``base_wrench`` hold NaN or inf; a fixed base ignores ``base_wrench``). ``rhs_extra``
    (6m,) or (0,): Baumgarte terms (:mod:`coopdyn.algorithms.baumgarte`).
    """
    n = bodies.shape[0]
    if not (all_finite(x) and all_finite(tau) and base_input_finite(system, base_wrench)):
        zero_fill(out)
        out[-1] = STATUS_NONFINITE
        return
    q, qd, pb, Vb = x[13:13 + n], x[13 + n:13 + 2 * n], x[0:3], x[7:13]
    Rb = base_rotation(x[3:7])
    Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v = tree_state(bodies, arms, system, q, qd, Rb, pb, Vb)
    if system[0].has_payload and rhs_extra.shape[0] == 0 and fused_into(
            bodies, arms, system, Rw, pw, ee_R, ee_p, S, mass, h, Ib, v0, v, Rb, pb, qd, tau,
            base_wrench, out):
        return
    forward_into(bodies, arms, system, ee_R, ee_p, S, mass, h, Ib, v0, v, Rb, pb, qd, tau,
                 base_wrench, rhs_extra, out)
