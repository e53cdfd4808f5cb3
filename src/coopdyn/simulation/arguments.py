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


def real_numbers(what: str, value, t: float) -> None:
    """TypeError unless ``value`` (what a user callable returned at ``t``, s, as ``what``) holds
    real numbers: complex numbers would lose their imaginary part, booleans are no torques."""
    kind = getattr(value, "dtype", None)
    if kind is None and isinstance(value, (list, tuple, complex, bool, np.generic)):
        try:
            kind = np.asarray(value).dtype
        except (TypeError, ValueError):          # ragged: the shape check names it
            return
    if getattr(kind, "kind", "") in ("c", "b"):
        name = "complex" if kind.kind == "c" else "boolean"
        raise TypeError(f"{what} must hold real numbers (float or int); at t = {t:.6g} s it held "
                        f"{name} values ({kind})")


class WrongSize(ValueError):
    """A controller returned arrays of the wrong size (internal: in the compiled loop's mode the
    run stops with status ``"controller"``, as inside the loop)."""


def controller_output(controller, t, state, n):
    """``controller(t, state)`` checked: ``(tau (n,), base_wrench (6,))`` as fresh arrays."""
    out = controller(t, state)
    if not (isinstance(out, (tuple, list)) and len(out) == 2):
        size = f" of length {len(out)}" if isinstance(out, (tuple, list)) else ""
        raise TypeError(f"a controller must return (tau, base_wrench), a tuple or list of two; "
                        f"at t = {t:.6g} s it returned a {type(out).__name__}{size}")
    real_numbers("the controller's tau", out[0], t)
    real_numbers("the controller's base_wrench", out[1], t)
    tau = float_array(out[0])
    fb = np.zeros(6) if out[1] is None else float_array(out[1])
    if tau is None or fb is None or tau.shape != (n,) or fb.shape != (6,):
        raise WrongSize(f"the controller returned tau of {described(out[0])} and base_wrench of "
                         f"{'None' if out[1] is None else described(out[1])} at t = {t:.6g} s; "
                         f"expected ({n},) and (6,) or None")
    return tau, fb


def profile_output(wfun, t):
    """The base_wrench callable's value at ``t``, checked: (6,)."""
    value = wfun(t)
    real_numbers("base_wrench(t)", value, t)
    return check_returned("base_wrench(t)", value, 6, t, " wrench [n; f] (N·m, N), base frame")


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
