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


class Watch:
    """The momentum-drift and energy-balance tests of one run, fed its rows in order.

    Each row is judged against row 0's momentum and energy and the running scales of the rows
    up to it, so a run fed in pieces (the engine feeds each chunk's new rows as it goes, O(rows)
    in all) finds the rows a whole history finds (:func:`first_drifting_row`,
    :func:`first_unbalanced_row`). Row indices count every row fed.
    """

    def __init__(self, total_mass: float):
        self.total_mass = total_mass
        self.fed = {"drift": 0, "balance": 0}
        self.p0 = self.E0 = self.V0 = None
        self.momentum_scale = self.energy_scale = self.potential_peak = 0.0

    def _first(self, test: str, bad: np.ndarray) -> int | None:
        start = self.fed[test]
        self.fed[test] += bad.shape[0]
        k = np.flatnonzero(bad)
        return start + int(k[0]) if k.size else None

    def drift(self, momentum: np.ndarray, kinetic_energy: np.ndarray,
              tolerance: float = DRIFT_TOLERANCE) -> int | None:
        """The first of these rows whose linear momentum (rows, 6 ``[L; p]``, N·s) has left row
        0's by more than ``tolerance`` of the running √(2 M T) (``kinetic_energy`` (rows,) J)."""
        if not momentum.shape[0]:
            return None
        if self.p0 is None:
            self.p0 = momentum[0, 3:].copy()
        scale = np.maximum(self.momentum_scale, np.maximum.accumulate(
            np.sqrt(2.0 * self.total_mass * np.maximum(kinetic_energy, 0.0))))
        self.momentum_scale = scale[-1]
        drift = np.linalg.norm(momentum[:, 3:] - self.p0, axis=1)
        return self._first("drift", ~(drift <= tolerance * scale + DRIFT_FLOOR))  # NaN: bad

    def balance(self, kinetic_energy, potential_energy, work, work_abs,
                tolerance: float = ENERGY_TOLERANCE) -> int | None:
        """The first of these rows whose energy balance ``T + V − W`` has left row 0's by more
        than ``tolerance`` of the energy in play (:func:`energy_balance`; all (rows,) J)."""
        if not kinetic_energy.shape[0]:
            return None
        if self.E0 is None:
            self.E0 = kinetic_energy[0] + potential_energy[0] - work[0]
            self.V0 = potential_energy[0]
        error, scale = energy_balance(kinetic_energy, potential_energy, work, work_abs,
                                      E0=self.E0, V0=self.V0, scale0=self.energy_scale)
        peak = np.maximum(self.potential_peak, np.maximum.accumulate(np.abs(potential_energy)))
        self.energy_scale, self.potential_peak = scale[-1], peak[-1]
        rounding = ENERGY_FLOOR + ENERGY_ROUNDING * peak
        return self._first("balance", ~(error <= tolerance * scale + rounding))  # NaN: bad


def first_drifting_row(system, momentum: np.ndarray, kinetic_energy: np.ndarray,
                       tolerance: float = DRIFT_TOLERANCE) -> int | None:
    """Index of the first row whose linear momentum (rows, 6 ``[L; p]``, N·s) has left row
    0's by more than ``tolerance`` of the running √(2 M T) (``kinetic_energy`` (rows,) J),
    or None."""
    return Watch(system.total_mass).drift(momentum, kinetic_energy, tolerance)


def balance_error(kinetic_energy: np.ndarray, potential_energy: np.ndarray, work: np.ndarray,
                  E0: float | None = None) -> np.ndarray:
    """``|E − E₀|`` (rows,) J of ``E = T + V − W`` (kinetic, potential, work done, all (rows,)
    J); ``E0`` defaults to the first row's."""
    E = kinetic_energy + potential_energy - work
    return np.abs(E - (E[0] if E0 is None else E0))


def energy_balance(kinetic_energy: np.ndarray, potential_energy: np.ndarray, work: np.ndarray,
                   work_abs: np.ndarray, *, E0: float | None = None, V0: float | None = None,
                   scale0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(error, scale)`` (rows,) J: ``|E − E₀|`` of ``E = T + V − W`` per row, and the energy in
    play up to each row (see the module docstring). kinetic_energy T, potential_energy V, work
    W done on the system, work_abs ``∫ |power| dt``, all (rows,) J. ``E0``, ``V0`` (default:
    the first row's) and ``scale0`` carry a run's earlier rows (:class:`Watch`)."""
    error = balance_error(kinetic_energy, potential_energy, work, E0)
    V0 = potential_energy[0] if V0 is None else V0
    scale = np.maximum(scale0, np.maximum.accumulate(np.maximum.reduce([
        np.maximum(kinetic_energy, 0.0), np.abs(potential_energy - V0), np.abs(work_abs)])))
    return error, scale


def first_unbalanced_row(kinetic_energy, potential_energy, work, work_abs,
                         tolerance: float = ENERGY_TOLERANCE) -> int | None:
    """Index of the first row whose energy balance ``T + V − W`` (J) has left row 0's by more
    than ``tolerance`` of the energy in play (:func:`energy_balance`), or None. kinetic_energy,
    potential_energy, work, work_abs : (rows,) J."""
    return Watch(0.0).balance(kinetic_energy, potential_energy, work, work_abs, tolerance)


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
