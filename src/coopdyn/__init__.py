"""coopdyn: kinematics, dynamics and simulation of co-operating arms on a mobile base.

Implements the unified model of Swain, Morris and Zalzal, "Kinematics and dynamics of
co-operating manipulators on a mobile base": several arms on a free-floating,
free-flying or fixed base, rigidly holding one common payload.

>>> import coopdyn as cd
>>> system = cd.examples.load("dual_arm_servicer")
"""

from coopdyn import control, examples
from coopdyn.kinematics import (
    ClosureError,
    Kinematics,
    base_twist_from_momentum,
    close_chain,
    constraint_jacobian,
    ee_jacobians,
    ee_twists,
    forward_kinematics,
    generalized_jacobian,
    kinetic_energy,
    link_velocities,
    momentum,
    momentum_matrix,
    payload_twist,
    project_velocity,
)
from coopdyn.batch import ForwardDynamicsBatch, forward_dynamics_batch
from coopdyn.dynamics import (
    ForwardDynamics,
    InverseDynamics,
    aba,
    consistent_accelerations,
    forward_dynamics,
    grasp_map,
    internal_wrenches,
    inverse_dynamics,
    load_distribution,
    mass_matrix,
    nonlinear_effects,
    rnea,
)
from coopdyn.model import ModelError, System, load_system
from coopdyn.simulation import Trajectory, WrenchProfile, simulate
from coopdyn.state import State

__version__ = "0.1.0"

__all__ = [
    "ClosureError", "ForwardDynamics", "ForwardDynamicsBatch", "InverseDynamics", "Kinematics",
    "ModelError", "State",
    "System", "__version__", "aba", "consistent_accelerations", "forward_dynamics",
    "forward_dynamics_batch", "grasp_map",
    "internal_wrenches", "inverse_dynamics", "load_distribution", "mass_matrix",
    "nonlinear_effects", "rnea", "simulate", "Trajectory", "WrenchProfile",
    "base_twist_from_momentum", "control", "close_chain", "constraint_jacobian", "ee_jacobians",
    "ee_twists", "examples", "forward_kinematics", "generalized_jacobian", "kinetic_energy",
    "link_velocities", "load_system", "momentum", "momentum_matrix", "payload_twist",
    "project_velocity",
]
