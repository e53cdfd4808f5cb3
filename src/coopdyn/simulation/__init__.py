"""Simulation: trajectories, integrators, closure projection."""

from coopdyn.simulation.trajectory import Trajectory

__all__ = ["Trajectory"]
