"""Did the integration stay accurate? The free-floating momentum test, after the run.

With no external wrench (free-floating, no thrust, no gravity) the total momentum is
conserved (Eq. 5–6), so its drift measures the integration error directly. A step too
coarse for the motion — near a singularity, where the joint rates explode, or with gains
too stiff for ``dt`` — shows as a drift that grows by orders of magnitude before the state
turns non-finite or the closure is lost. The run is then cut at the last row within
tolerance, so a trajectory never holds unphysical rows, and the message names the cause.

The scale is the bound on the linear momentum's size, ``Σ m_i |v_i| ≤ √(2 M T)``
(Cauchy–Schwarz over the bodies; ``M`` the total mass, ``T`` the kinetic energy).
"""

from __future__ import annotations

import numpy as np

from coopdyn.kinematics import ee_jacobians
from coopdyn.state import State

DRIFT_TOLERANCE = 1e-3   # relative linear-momentum drift; an accurate run: 1e-12 (RK4, 1 ms)
DRIFT_FLOOR = 1e-9       # N·s: drift below this is rounding, whatever the scale
CONDITION_LIMIT = 1e-2   # σ_min/σ_max of an arm's Jacobian reported as near-singular


def conserves_momentum(system, base_wrench: np.ndarray) -> bool:
    """True when no external wrench acts: a floating base, zero gravity, and ``base_wrench``
    (rows, 6) applied wrenches all zero."""
    m = system.model
    return not m.fixed_base and not np.any(m.system[0]["gravity"]) and not np.any(base_wrench)


def first_drifting_row(system, momentum: np.ndarray, kinetic_energy: np.ndarray,
                       tolerance: float = DRIFT_TOLERANCE) -> int | None:
    """Index of the first row whose linear momentum (rows, 6 ``[L; p]``, N·s) has left row
    0's by more than ``tolerance`` of the running √(2 M T) (``kinetic_energy`` (rows,) J),
    or None."""
    scale = np.maximum.accumulate(np.sqrt(2.0 * system.total_mass * np.maximum(kinetic_energy, 0.0)))
    drift = np.linalg.norm(momentum[:, 3:] - momentum[0, 3:], axis=1)
    bad = np.flatnonzero(~(drift <= tolerance * scale + DRIFT_FLOOR))     # NaN counts as bad
    return int(bad[0]) if bad.size else None


def worst_conditioned_arm(system, state: State) -> tuple[str, float]:
    """``(arm name, σ_min/σ_max)`` of the arm whose own EE Jacobian (6, its joints) is worst
    conditioned at ``state``."""
    _, Jq = ee_jacobians(system, state)
    ratios = []
    for j in range(system.n_arms):
        sv = np.linalg.svd(Jq[6 * j:6 * j + 6, system.joint_slice(j)], compute_uv=False)
        ratios.append(float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0)
    j = int(np.argmin(ratios))
    return system.arm_names[j], ratios[j]


def drift_message(system, t: float, drift: float, state: State,
                  control_period: float | None = None) -> str:
    """The one-line diagnostic of a run cut at ``t`` (s) for a momentum ``drift`` (N·s);
    ``state`` is the last accurate one, ``control_period`` (s) that of a controller in the loop."""
    name, ratio = worst_conditioned_arm(system, state)
    near = ", near a singularity" if ratio < CONDITION_LIMIT else ""
    rate = float(np.abs(state.qd).max(initial=0.0))
    loop = "" if control_period is None else \
        f", or the controller's gains are too high for its period of {control_period:g} s"
    return (f"the integration diverged at t = {t:.6g} s (free-floating momentum drift "
            f"{drift:.3g} N·s; joint rates up to {rate:.3g} rad/s or m/s; arm {name!r} Jacobian "
            f"σ_min/σ_max {ratio:.1e}{near}): the step is too coarse for this motion{loop}, so "
            f"the trajectory ends at the last accurate state")
