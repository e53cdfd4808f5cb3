"""The numbers of a run, as a table (Rich) and as ``summary.json``.

:func:`summarize` reduces a trajectory to rows ``(final, peak, unit, note)``: payload
tracking error, base drift and attitude change, momentum drift, closure error, peak joint
torques, end-effector forces and the internal (squeeze) force. "final" is the value at the
last saved row, "peak" the largest magnitude over the saved rows. The table and the JSON
file show the same numbers in the same units.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from rich import box
from rich.table import Table
from rich.text import Text
from scipy.spatial.transform import Rotation

import coopdyn as cd
from coopdyn.control import radial_squeeze
from coopdyn.model import PRISMATIC

_DEG = 180.0 / np.pi


@dataclass(frozen=True)
class Row:
    """One line of the summary: ``final`` and ``peak`` (largest magnitude) in ``unit``."""

    key: str
    label: str
    final: float
    peak: float
    unit: str
    note: str = ""

    def as_dict(self) -> dict:
        return {"final": _number(self.final), "peak": _number(self.peak), "unit": self.unit,
                "note": self.note}


@dataclass(frozen=True)
class Summary:
    """The rows of a run and the run's own facts (status, steps, wall time, ...)."""

    title: str
    rows: tuple[Row, ...]
    run: dict = field(default_factory=dict)

    def row(self, key: str) -> Row:
        return next(r for r in self.rows if r.key == key)

    def as_dict(self) -> dict:
        return {"run": self.run, "metrics": {r.key: r.as_dict() for r in self.rows}}


def _number(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _final_peak(values: np.ndarray) -> tuple[float, float]:
    v = np.abs(np.asarray(values, float))
    return float(v[-1]), float(np.nanmax(v, initial=0.0))


def _angles(R: np.ndarray) -> np.ndarray:
    """(T,) rotation angles (deg) of (T, 3, 3) rotation matrices."""
    return Rotation.from_matrix(R).magnitude() * _DEG


# -- the rows ---------------------------------------------------------------------------
def _payload_rows(traj) -> list[Row]:
    pose, ref = traj.payload_pose, traj.payload_reference
    has_ref = np.isfinite(ref.reshape(len(traj), -1)).all(axis=1)
    if not has_ref.any():
        moved = np.linalg.norm(pose[:, :3, 3] - pose[0, :3, 3], axis=1) * 1e3
        turned = _angles(np.einsum("ji,tjk->tik", pose[0, :3, :3], pose[:, :3, :3]))
        return [Row("payload_displacement", "payload displacement", *_final_peak(moved), "mm",
                    "no reference path"),
                Row("payload_rotation", "payload rotation", *_final_peak(turned), "deg")]
    pose, ref = pose[has_ref], ref[has_ref]
    e_p = np.linalg.norm(pose[:, :3, 3] - ref[:, :3, 3], axis=1) * 1e3
    e_r = _angles(np.einsum("tij,tkj->tik", pose[:, :3, :3], ref[:, :3, :3]))
    rms = float(np.sqrt(np.mean(e_p ** 2)))
    return [Row("payload_position_error", "payload position error", *_final_peak(e_p), "mm",
                f"RMS {rms:.3g} mm"),
            Row("payload_attitude_error", "payload attitude error", *_final_peak(e_r), "deg")]


def _base_rows(traj) -> list[Row]:
    drift = np.linalg.norm(traj.base_position - traj.base_position[0], axis=1) * 1e3
    r = Rotation.from_quat(traj.base_quaternion)
    turned = (r[0].inv() * r).magnitude() * _DEG
    return [Row("base_position_drift", "base position drift", *_final_peak(drift), "mm",
                "|r_b(t) − r_b(0)|"),
            Row("base_attitude_change", "base attitude change", *_final_peak(turned), "deg",
                "angle of R(0)ᵀR(t)")]


def _momentum_note(system, mode: str, traj, drift: np.ndarray) -> str:
    """Why the momentum may change, or how well it was kept: the drift over its bound
    √(2 M T) (:mod:`coopdyn.simulation.divergence`)."""
    if mode != "free-floating":
        return f"not conserved: {mode}" + (" base" if mode == "fixed" else "")
    if np.any(system.model.gravity != 0.0):
        return "not conserved: gravity"
    bound = np.sqrt(2.0 * system.total_mass * np.nanmax(traj.kinetic_energy, initial=0.0))
    peak = float(np.nanmax(drift, initial=0.0))
    return "conserved (zero drift)" if peak == 0.0 else \
        f"conserved to {peak / bound:.1g} of √(2MT)" if bound > 0.0 else "conserved"


def _momentum_rows(system, traj, mode: str) -> list[Row]:
    dP = traj.momentum - traj.momentum[0]
    linear = np.linalg.norm(dP[:, 3:], axis=1)
    note = _momentum_note(system, mode, traj, linear)
    return [Row("linear_momentum_drift", "linear momentum drift",
                *_final_peak(linear), "N·s", note),
            Row("angular_momentum_drift", "angular momentum drift",
                *_final_peak(np.linalg.norm(dP[:, :3], axis=1)), "N·m·s", "about world origin")]


def _torque_rows(system, traj) -> list[Row]:
    limits = np.asarray(system.model.bodies["effort_limit"], float)
    prismatic = np.asarray(system.model.bodies["joint_type"]) == PRISMATIC
    rows = []
    for arm in system.arm_names:
        s = system.joint_slice(arm)
        tau = np.abs(traj.tau[:, s])
        k = int(np.nanargmax(np.nanmax(tau, axis=0)))
        joint = system.joint_names[s.start + k].split("/", 1)[-1]
        limit = limits[s.start + k]
        peak = float(np.nanmax(tau[:, k]))
        note = f"{joint}" + (f", {100 * peak / limit:.2g}% of {limit:g}" if np.isfinite(limit)
                             and limit > 0 else "")
        rows.append(Row(f"joint_torque.{arm}", f"joint torque, {arm}", float(tau[-1].max()),
                        peak, _effort_unit(prismatic[s]), note))
    return rows


def _effort_unit(prismatic: np.ndarray) -> str:
    """N·m for revolute joints, N for prismatic ones, both for an arm that has both."""
    return "N" if prismatic.all() else "N·m or N" if prismatic.any() else "N·m"


def _wrench_rows(system, traj) -> list[Row]:
    rows = []
    for j, arm in enumerate(system.arm_names):
        f = np.linalg.norm(traj.ee_wrenches[:, j, 3:], axis=1)
        n = np.linalg.norm(traj.ee_wrenches[:, j, :3], axis=1)
        rows.append(Row(f"ee_force.{arm}", f"EE force, {arm}", *_final_peak(f), "N",
                        f"peak moment {np.nanmax(n, initial=0.0):.3g} N·m"))
    return rows


def squeeze_forces(system, traj) -> np.ndarray:
    """(T, m) internal force of each grasp along the line to the payload COM, N (+ squeezes)."""
    toward = radial_squeeze(system, 1.0)[:, 3:]                        # payload frame
    u = np.einsum("tij,mj->tmi", traj.payload_pose[:, :3, :3], toward)  # world
    return np.einsum("tmi,tmi->tm", traj.internal_wrenches[:, :, 3:], u)


def _squeeze_rows(system, traj) -> list[Row]:
    s = squeeze_forces(system, traj)
    return [Row(f"squeeze.{arm}", f"squeeze force, {arm}", float(s[-1, j]),
                float(np.nanmax(np.abs(s[:, j]), initial=0.0)), "N",
                f"mean {np.nanmean(s[:, j]):.3g} N")
            for j, arm in enumerate(system.arm_names)]


def _energy_row(traj) -> Row:
    """The energy balance: ``|E − E₀|`` of kinetic + potential − work, the accuracy check of
    every base mode (:mod:`coopdyn.simulation.divergence`)."""
    error = traj.energy_balance_error()
    in_play = max(float(np.nanmax(np.abs(traj.kinetic_energy), initial=0.0)),
                  float(np.nanmax(np.abs(traj.work), initial=0.0)),
                  float(np.ptp(traj.potential_energy)) if len(traj) else 0.0)
    peak = float(np.nanmax(error, initial=0.0))
    note = "kinetic + potential − work"
    if in_play > 0.0:
        note += f"; {peak / in_play:.1g} of the energy in play"
    return Row("energy_balance_error", "energy balance error", *_final_peak(error), "J", note)


def _closure_row(traj) -> Row:
    return Row("closure_error", "closure error", *_final_peak(traj.closure_error_norm()),
               "m, rad", "largest over arms")


def summarize(scenario, traj: cd.Trajectory) -> Summary:
    """The summary rows of ``traj``, a run of ``scenario`` (:class:`~coopdyn.cli.scenario.Scenario`)."""
    system = scenario.system
    rows: list[Row] = []
    if len(traj) == 0:           # a run that faulted before its first row: the run facts only
        return Summary(title=scenario.title, rows=(), run=run_facts(scenario, traj))
    if system.has_payload:
        rows += _payload_rows(traj)
    if not system.fixed_base:
        rows += _base_rows(traj)
    rows += _momentum_rows(system, traj, scenario.base_mode)
    rows.append(_energy_row(traj))
    if system.has_payload and system.n_arms > 1:
        rows.append(_closure_row(traj))
    rows += _torque_rows(system, traj)
    if system.has_payload:
        rows += _wrench_rows(system, traj)
    if system.has_payload and system.n_arms > 1:
        rows += _squeeze_rows(system, traj)
    return Summary(title=scenario.title, rows=tuple(rows), run=run_facts(scenario, traj))


def run_facts(scenario, traj: cd.Trajectory) -> dict:
    """Status, times and settings of the run."""
    meta = traj.meta
    simulated = float(traj.t[-1]) if len(traj) else 0.0
    wall = float(meta.get("wall_time", float("nan")))
    return {"status": traj.status, "message": traj.message, "simulated_time": simulated,
            "duration": scenario.duration, "dt": meta.get("dt"), "steps": meta.get("steps"),
            "rows": len(traj), "integrator": meta.get("method"),
            "control_period": meta.get("control_period"), "controller": meta.get("controller"),
            "base_mode": scenario.base_mode, "wall_time": wall}


# -- display ----------------------------------------------------------------------------
def plural(n: int, word: str) -> str:
    """``1 arm``, ``2 arms``."""
    return f"{n} {word}" + ("" if n == 1 else "s")


def system_line(system) -> str:
    """One line: name, base, arms, joints, payload."""
    base = "fixed base" if system.fixed_base else f"base {system.description.base.mass:g} kg"
    payload = f", payload {system.description.payload.mass:g} kg" if system.has_payload else ""
    return (f"{system.name}: {base}, {plural(system.n_arms, 'arm')}, "
            f"{plural(system.n_joints, 'joint')}{payload}")


def _fmt(x: float) -> str:
    if not np.isfinite(x):
        return "—"
    if x == 0.0:
        return "0"
    if 1e-2 <= abs(x) < 1e5:
        return f"{x:.4g}" if abs(x) < 1e3 else f"{x:,.0f}"
    return f"{x:.2e}"


def table(summary: Summary) -> Table:
    """The summary as a Rich table: quantity, final, peak, unit, note (plain text: a title
    or an arm name with brackets is no Rich markup)."""
    t = Table(title=Text(summary.title), box=box.SIMPLE_HEAD, title_style="bold", pad_edge=False)
    t.add_column("quantity", style="bold")
    t.add_column("final", justify="right")
    t.add_column("peak", justify="right")
    t.add_column("unit")
    t.add_column("note", style="dim")
    for r in summary.rows:
        t.add_row(*map(Text, (r.label, _fmt(r.final), _fmt(r.peak), r.unit, r.note)))
    return t


def status_line(summary: Summary) -> str:
    """One line: status, simulated and wall time."""
    run = summary.run
    speed = run["simulated_time"] / run["wall_time"] if run["wall_time"] > 0 else float("nan")
    line = (f"{run['status']}: {run['simulated_time']:.4g} of {run['duration']:g} s simulated "
            f"({run['base_mode']}, {run['integrator']}, dt {run['dt']:g} s) in "
            f"{run['wall_time']:.2f} s wall time ({speed:.2g}× real time)")
    return line + (f" — {run['message']}" if run["message"] else "")


__all__ = ["Row", "Summary", "plural", "squeeze_forces", "status_line", "summarize",
           "system_line", "table"]
