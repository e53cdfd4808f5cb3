"""Boundary checks of :func:`~coopdyn.simulation.simulate`'s arguments, and of what its
callables (controller, base-wrench function) return: one error naming the input."""

from __future__ import annotations

import numpy as np

from coopdyn.state import check_returned, check_vector, described, float_array


def constant_wrench(value) -> np.ndarray:
    """A constant base_wrench argument checked: (6,) finite numbers."""
    w = float_array(value)
    if w is None or w.shape != (6,):
        raise ValueError("base_wrench must be None, a (6,) wrench [n; f] (N·m, N, base frame), a "
                         f"WrenchProfile or a callable t -> (6,), got {described(value)}")
    return check_vector("base_wrench", w, 6)


def controller_output(controller, t, state, n):
    """``controller(t, state)`` checked: ``(tau (n,), base_wrench (6,))`` as fresh arrays."""
    out = controller(t, state)
    if not (isinstance(out, (tuple, list)) and len(out) == 2):
        size = f" of length {len(out)}" if isinstance(out, (tuple, list)) else ""
        raise TypeError(f"a controller must return (tau, base_wrench), a tuple or list of two; "
                        f"at t = {t:.6g} s it returned a {type(out).__name__}{size}")
    tau = float_array(out[0])
    fb = np.zeros(6) if out[1] is None else float_array(out[1])
    if tau is None or fb is None or tau.shape != (n,) or fb.shape != (6,):
        raise ValueError(f"the controller returned tau of {described(out[0])} and base_wrench of "
                         f"{'None' if out[1] is None else described(out[1])} at t = {t:.6g} s; "
                         f"expected ({n},) and (6,) or None")
    return tau, fb


def profile_output(wfun, t):
    """The base_wrench callable's value at ``t``, checked: (6,)."""
    return check_returned("base_wrench(t)", wfun(t), 6, t, " wrench [n; f] (N·m, N), base frame")


def step_count(span: float, dt: float) -> tuple[int, str | None]:
    """``(round(span / dt), problem)``: ``problem`` says what is wrong (None when ``span`` is a
    whole number ≥ 1 of steps ``dt``), as the end of a sentence about ``span``."""
    k = int(round(span / dt))
    if k < 1:
        return k, f"must be at least one step dt ({dt:g} s)"
    if abs(k * dt - span) > 1e-9 * span:
        return k, f"must be a whole number of steps dt ({dt:g} s)"
    return k, None


def whole_steps(span, dt, name) -> int:
    """``span / dt`` (s / s) as a whole number ≥ 1, or a ValueError naming ``name``."""
    k, problem = step_count(span, dt)
    if problem is not None:
        raise ValueError(f"{name} ({span} s) {problem}")
    return k
