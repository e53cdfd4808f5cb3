"""Did the integration stay accurate? The momentum and energy-balance tests.

The engine applies them to the rows so far every ``CHUNK`` steps, so a run that has broken
down stops there, and to the whole trajectory at the end, where it is cut.

With no external wrench (free-floating, no thrust, no gravity) the total momentum is
conserved (Eq. 5–6), so its drift measures the integration error directly. A step too
coarse for the motion — near a singularity, where the joint rates explode, or with gains
too stiff for ``dt`` — shows as a drift that grows by orders of magnitude before the state
turns non-finite or the closure is lost. The run is then cut at the last row within
tolerance, so a trajectory never holds unphysical rows, and the message names the cause.

The scale is the bound on the linear momentum's size, ``Σ m_i |v_i| ≤ √(2 M T)``
(Cauchy–Schwarz over the bodies; ``M`` the total mass, ``T`` the kinetic energy).

In every base mode the energy balances: ``E = T + V − W`` is constant, with ``V`` the
potential energy of gravity and ``W = ∫ (τ·q̇ + V_bᵀ f_b) dt`` the work of the joint torques
and of the base wrench (the constraint forces of the closed chain do none). The engine
integrates ``W`` with the step's own stages and weights, so the balance holds to the
integrator's error (1e-13 to 4e-6 of the energy in play on the shipped scenarios and
examples, RK4 at 1 ms), and a step too coarse for the motion — which creates energy from
nothing — breaks it by orders of magnitude within a few steps. Its scale is the energy in
play up to the row: the largest of the kinetic energy, the range of the potential energy,
and ``∫ |τ·q̇ + V_bᵀ f_b| dt`` (the energy that went through the actuators). The tolerance
matches the momentum test's: a relative velocity error ε is a relative energy error of about
2ε, so 1e-3 of momentum is 2e-3 of energy; 3e-3 leaves uncut a coarse run still converging at
fourth order (1.5e-3 at dt = 20 ms, the RK4 order test), and a breakdown grows past it in a
few steps.
"""

from __future__ import annotations

import numpy as np

from coopdyn.kinematics import ee_jacobians
from coopdyn.state import State

DRIFT_TOLERANCE = 1e-3   # relative linear-momentum drift; an accurate run: 1e-12 (RK4, 1 ms)
DRIFT_FLOOR = 1e-9       # N·s: drift below this is rounding, whatever the scale
ENERGY_TOLERANCE = 3e-3  # relative energy-balance error; accurate runs: 1e-13–4e-6 (RK4, 1 ms)
ENERGY_FLOOR = 1e-9      # J: error below this is rounding, whatever the scale
ENERGY_ROUNDING = 1e-12  # of |V|: the potential's own rounding (it has an arbitrary offset)
CONDITION_LIMIT = 1e-2   # σ_min/σ_max of an arm's Jacobian reported as near-singular


def conserves_momentum(system, thrust: bool) -> bool:
    """True when no external wrench acts: a floating base, zero gravity, and no base wrench
    (``thrust`` False: none was applied at any stage of any step)."""
    m = system.model
    return not m.fixed_base and not np.any(m.system[0]["gravity"]) and not thrust


def first_drifting_row(system, momentum: np.ndarray, kinetic_energy: np.ndarray,
                       tolerance: float = DRIFT_TOLERANCE) -> int | None:
    """Index of the first row whose linear momentum (rows, 6 ``[L; p]``, N·s) has left row
    0's by more than ``tolerance`` of the running √(2 M T) (``kinetic_energy`` (rows,) J),
    or None."""
    scale = np.maximum.accumulate(np.sqrt(2.0 * system.total_mass * np.maximum(kinetic_energy, 0.0)))
    drift = np.linalg.norm(momentum[:, 3:] - momentum[0, 3:], axis=1)
    bad = np.flatnonzero(~(drift <= tolerance * scale + DRIFT_FLOOR))     # NaN counts as bad
    return int(bad[0]) if bad.size else None


def energy_balance(kinetic_energy: np.ndarray, potential_energy: np.ndarray, work: np.ndarray,
                   work_abs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(error, scale)`` (rows,) J: ``|E − E₀|`` of ``E = T + V − W`` per row, and the energy in
    play up to each row (see the module docstring). kinetic_energy T, potential_energy V, work
    W done on the system, work_abs ``∫ |power| dt``, all (rows,) J."""
    E = kinetic_energy + potential_energy - work
    error = np.abs(E - E[0])
    scale = np.maximum.accumulate(np.maximum.reduce([
        np.maximum(kinetic_energy, 0.0), np.abs(potential_energy - potential_energy[0]),
        np.abs(work_abs)]))
    return error, scale


def first_unbalanced_row(kinetic_energy, potential_energy, work, work_abs,
                         tolerance: float = ENERGY_TOLERANCE) -> int | None:
    """Index of the first row whose energy balance ``T + V − W`` (J) has left row 0's by more
    than ``tolerance`` of the energy in play (:func:`energy_balance`), or None. kinetic_energy,
    potential_energy, work, work_abs : (rows,) J."""
    error, scale = energy_balance(kinetic_energy, potential_energy, work, work_abs)
    rounding = ENERGY_FLOOR + ENERGY_ROUNDING * np.maximum.accumulate(np.abs(potential_energy))
    bad = np.flatnonzero(~(error <= tolerance * scale + rounding))      # NaN counts as bad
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
    return divergence_message(system, t, f"free-floating momentum drift {drift:.3g} N·s", state,
                              control_period)


def energy_message(system, t: float, error: float, scale: float, state: State,
                   control_period: float | None = None) -> str:
    """The one-line diagnostic of a run cut at ``t`` (s) for an energy-balance ``error`` (J) out
    of ``scale`` (J) in play; ``state`` the last accurate one (see :func:`drift_message`)."""
    return divergence_message(system, t, f"energy balance error {error:.3g} J of {scale:.3g} J "
                              "in play (kinetic + potential − work done)", state, control_period)


def divergence_message(system, t: float, what: str, state: State,
                       control_period: float | None = None) -> str:
    """The one-line diagnostic of a run cut at ``t`` (s) for ``what`` broke; ``state`` is the
    last accurate one, ``control_period`` (s) that of a controller in the loop."""
    name, ratio = worst_conditioned_arm(system, state)
    near = ", near a singularity" if ratio < CONDITION_LIMIT else ""
    rate = float(np.abs(state.qd).max(initial=0.0))
    loop = "" if control_period is None else \
        f", or the controller's gains are too high for its period of {control_period:g} s"
    return (f"the integration diverged at t = {t:.6g} s ({what}; joint rates up to {rate:.3g} "
            f"rad/s or m/s; arm {name!r} Jacobian σ_min/σ_max {ratio:.1e}{near}): the step is too "
            f"coarse for this motion{loop}, so the trajectory ends at the last accurate state")
