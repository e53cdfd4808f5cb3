"""Tabulated base-wrench profiles for free-flying runs (thruster commands as data, never code)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coopdyn._jit import jit
from coopdyn.state import float_array

HOLD = 0
LINEAR = 1


@dataclass(frozen=True, eq=False)
class WrenchProfile:
    """A base wrench ``[n; f]`` (base frame, N·m and N) tabulated in time.

    times : (K,) increasing instants, s. values : (K, 6) wrench at each instant.
    interpolation : ``"hold"`` (piecewise constant: value k from times[k] until times[k+1])
        or ``"linear"``. Before ``times[0]`` and after ``times[-1]`` the end values hold.

    :func:`~coopdyn.simulate` splits a step at any instant inside it, and integrates a hold
    value up to its switch (none of the next value leaks into a step ending there).
    """

    times: np.ndarray
    values: np.ndarray
    interpolation: str = "hold"

    def __post_init__(self):
        t, v = _numbers("times", self.times), _numbers("values", self.values)
        if t.ndim != 1 or t.shape[0] == 0:
            raise ValueError(f"WrenchProfile.times must have shape (K,) with K ≥ 1, got {t.shape}")
        if v.shape != (t.shape[0], 6):
            raise ValueError(f"WrenchProfile.values must have shape ({t.shape[0]}, 6), one "
                             f"[n; f] per time, got {v.shape}")
        if np.any(np.diff(t) <= 0.0):
            raise ValueError("WrenchProfile.times must be strictly increasing")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("WrenchProfile contains NaN or infinite values")
        if self.interpolation not in ("hold", "linear"):
            raise ValueError(f"interpolation must be 'hold' or 'linear', got {self.interpolation!r}")
        for name, a in (("times", t), ("values", v)):
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @classmethod
    def constant(cls, wrench) -> "WrenchProfile":
        """A base wrench (6,) ``[n; f]``, base frame at the base origin, N·m and N, held for
        all time."""
        return cls(times=[0.0], values=[np.asarray(wrench, float)])

    @property
    def mode(self) -> int:
        return HOLD if self.interpolation == "hold" else LINEAR

    def __call__(self, t: float) -> np.ndarray:
        """The wrench (6,) at time ``t`` (s)."""
        return profile_value(self.times, self.values, self.mode, float(t))


def _numbers(name: str, value) -> np.ndarray:
    a = float_array(value)
    if a is None:
        raise TypeError(f"WrenchProfile.{name} must be an array of real numbers, got "
                        f"{value!r:.80}")
    return a


@jit
def profile_add_into(times, values, mode, t, out):
    """``out += `` the wrench (6,) of a tabulated profile at ``t``: zero-order hold or linear
    interpolation (nothing for a zero-row table)."""
    K = times.shape[0]
    if K == 0:
        return
    k = np.searchsorted(times, t, side="right") - 1
    if k < 0 or k >= K - 1 or mode == HOLD:
        k = max(k, 0)
        for i in range(6):
            out[i] += values[k, i]
        return
    s = (t - times[k]) / (times[k + 1] - times[k])
    for i in range(6):
        out[i] += (1.0 - s) * values[k, i] + s * values[k + 1, i]


@jit
def profile_value(times, values, mode, t):
    """Wrench (6,) of a tabulated profile at ``t`` (zeros for a zero-row table)."""
    out = np.zeros(6)
    profile_add_into(times, values, mode, t, out)
    return out
