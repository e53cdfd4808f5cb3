"""The paper's composite-matrix form (Swain, Morris & Zalzal), equation by equation.

Dense NumPy, readable and slow: a reference for the tests and a source of analysis
matrices. Each line cites the equation it implements; the printed slips (DESIGN.md) are
corrected where they occur. Layering: this package imports :mod:`coopdyn.spatial`,
:mod:`coopdyn.model` and :mod:`coopdyn.algorithms`; nothing in coopdyn imports it.

    cm = composite_matrices(system, state)          # X, Φ, M_q, X_b, D, W, … (Eq. 1–4, 9–16)
    red = reduced_dynamics(cm, base_wrench)         # M, C, J of Eq. 15
    fd = forward_dynamics(cm, tau, base_wrench)     # Eq. 19–22
    id_ = inverse_dynamics(cm, qdd, ee_wrenches)    # Eq. 8–18
"""

from coopdyn.paper.composite import (
    CompositeMatrices,
    composite_matrices,
    ee_wrenches_from_paper,
    ee_wrenches_to_paper,
)
from coopdyn.paper.forward import ForwardDynamics, ee_accelerations, forward_dynamics
from coopdyn.paper.inverse import InverseDynamics, inverse_dynamics
from coopdyn.paper.momentum import (
    GeneralizedJacobian,
    MomentumMatrices,
    generalized_jacobian,
    momentum_bias,
    momentum_matrices,
)
from coopdyn.paper.reduced import (
    ReducedDynamics,
    base_acceleration,
    base_inertia,
    coupling_matrix,
    link_accelerations,
    link_forces,
    reaction_matrix,
    reduced_dynamics,
    reduced_inertia,
)

__all__ = [
    "CompositeMatrices", "ForwardDynamics", "GeneralizedJacobian", "InverseDynamics",
    "MomentumMatrices", "ReducedDynamics", "base_acceleration", "base_inertia",
    "composite_matrices", "coupling_matrix", "ee_accelerations", "ee_wrenches_from_paper",
    "ee_wrenches_to_paper", "forward_dynamics", "generalized_jacobian", "inverse_dynamics",
    "link_accelerations", "link_forces", "momentum_bias", "momentum_matrices", "reaction_matrix",
    "reduced_dynamics", "reduced_inertia",
]
