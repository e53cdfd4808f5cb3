"""Plots and animation of a run (matplotlib, Agg backend: no display needed).

>>> from coopdyn.viz import save_plots, animate, render_frame
>>> save_plots(system, trajectory, "out/")              # doctest: +SKIP
>>> animate(system, trajectory, "out/run.gif")          # doctest: +SKIP

The top layer: it reads :mod:`coopdyn` (kinematics, model, simulation.Trajectory);
only the command line imports it.
"""

from coopdyn.viz.animation import animate, render_frame
from coopdyn.viz.plots import save_plots

__all__ = ["animate", "render_frame", "save_plots"]
