"""Simulation: time integration, closure projection, trajectories."""

from coopdyn.simulation.profile import WrenchProfile
from coopdyn.simulation.engine import baumgarte_gains, pack_state, simulate, unpack_state
from coopdyn.simulation.trajectory import Trajectory

__all__ = ["Trajectory", "WrenchProfile", "baumgarte_gains", "pack_state", "simulate", "unpack_state"]
