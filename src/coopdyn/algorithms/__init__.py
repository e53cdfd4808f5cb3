"""Compiled kernels, one algorithm per module, working on the flat :class:`~coopdyn.model.Model`.

Kernels take the model's three structured arrays (``bodies``, ``arms``, ``system``) and
plain arrays, and use the short names of RBDA and the paper inside (``X``, ``S``, ``v``,
``a``, ``f``, ``IA``, ``pA``). They check nothing: the public functions in
:mod:`coopdyn.kinematics` and :mod:`coopdyn.dynamics` check inputs once at the boundary.
"""
