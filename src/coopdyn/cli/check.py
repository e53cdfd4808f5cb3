"""``coopdyn check``: validate a model or scenario file and describe what it holds.

The report lists the arms (front end, joints, mass, conditioning at the initial
configuration), the masses and the ratio of the base mass to the rest, and whether the
grasps close at the initial configuration (the model's ``home``, or the scenario's
``initial.joints``). A scenario also shows its base mode, controller, path and run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

import coopdyn as cd
from coopdyn.cli import schema
from coopdyn.cli.joints import arm_values
from coopdyn.cli.run import arm_masses
from coopdyn.cli.scenario import (
    Closure, Scenario, build_scenario, close_grasps, closure_blame, closure_error, home_field,
    is_scenario, load_system_field, shipped_path,
)
from coopdyn.cli.summary import system_line
from coopdyn.model import PRISMATIC
from coopdyn.model.description import UrdfArm
from coopdyn.model.errors import ModelError
from coopdyn.model.schema import read_document


@dataclass(frozen=True, eq=False)
class Report:
    """What ``check`` found: the system, its initial state, the closure, a scenario if the
    file is one, and the first problem (None when there is none)."""

    path: Path
    kind: str                       # "model" or "scenario"
    system: cd.System
    state: cd.State
    closure: Closure | None
    scenario: Scenario | None = None
    problem: ModelError | None = None
    start: str = ""                 # the configuration checked; "" for the kind's own


def check_file(ref: str | Path) -> Report:
    """Check a model or scenario file (or a shipped scenario or model, by name). A file
    that cannot be read or validated at all raises :class:`ModelError`; later problems
    (grasps that do not close, a scenario that does not fit its system) are returned in
    :attr:`Report.problem`."""
    path = shipped_path(ref, "model or scenario file", models=True) or Path(ref)
    document = read_document(path)
    if is_scenario(document) or not _looks_like_model(document):
        return _check_scenario(document, path)
    system = cd.System.from_dict(document, source=str(path), base_dir=path.parent)
    return _closed_report(path, "model", system, cd.State.at_rest(system),
                          (None, home_field(system)))


_MODEL_KEYS = {f.name for f in dataclasses.fields(cd.model.Description)}


def _looks_like_model(document: dict) -> bool:
    """A model file has arms, or at least only a model's keys: a scenario with its
    ``system:`` key misspelled is checked as the scenario it is (as ``run`` reads it)."""
    return "arms" in document or set(document) <= _MODEL_KEYS


def _closed_report(path, kind, system, state, blame) -> Report:
    """The report with the grasps closed; ``blame``: the ``(file, field)`` a failure names."""
    if not _has_loop(system):
        return Report(path, kind, system, state, None)
    try:
        closed, closure = close_grasps(system, state, blame[1])
    except ModelError as err:
        closure = Closure(before=closure_error(system, state), after=float("nan"))
        problem = err.located(source=blame[0] or str(path))
        return Report(path, kind, system, state, closure, None, problem)
    return Report(path, kind, system, closed, closure)


def _check_scenario(document: dict, path: Path) -> Report:
    try:
        scenario = build_scenario(document, path)
    except ModelError as err:
        spec = schema.parse_scenario(document, source=str(path))   # raises if the file is bad
        try:
            system = load_system_field(spec.system, path)
        except ModelError:
            raise err from None
        state, fits = _start(system, spec)
        report = _closed_report(path, "scenario", system, state, closure_blame(spec, system))
        return Report(path, "scenario", system, report.state, report.closure, None, err,
                      "" if fits else "home configuration (initial.joints does not fit)")
    return Report(path, "scenario", scenario.system, scenario.state,
                  scenario.closure if _has_loop(scenario.system) else None, scenario)


def _start(system: cd.System, spec: schema.ScenarioFile) -> tuple[cd.State, bool]:
    """The scenario's initial joints at rest, and whether they fit the system (if not: home)."""
    q = system.model.home
    if spec.initial.joints != "home":
        try:
            q = arm_values(system, spec.initial.joints, q, "initial.joints")
        except ModelError:
            return cd.State.at_rest(system, q=q), False
    return cd.State.at_rest(system, q=q), True


def _has_loop(system: cd.System) -> bool:
    return system.has_payload and system.n_arms > 1


# -- rendering ----------------------------------------------------------------------------
def _front_end(arm) -> str:
    if isinstance(arm, UrdfArm):
        return f"URDF {Path(arm.urdf).name}: {arm.root_link} → {arm.tip_link}"
    return f"DH, {len(arm.links)} links"


def _sigma_min(system: cd.System, state: cd.State) -> list[float]:
    """Smallest singular value of each arm's own Jacobian (6 × n_j) at ``state``."""
    _, Jq = cd.ee_jacobians(system, state)
    out = []
    for j, arm in enumerate(system.arm_names):
        block = Jq[6 * j:6 * j + 6, system.joint_slice(arm)]
        out.append(float(np.linalg.svd(block, compute_uv=False).min()))
    return out


def arms_table(system: cd.System, state: cd.State) -> Table:
    """One row per arm: front end, number of joints, mass, conditioning at ``state``."""
    t = _table("arms")
    for name, justify in (("arm", "left"), ("from", "left"), ("joints", "right"),
                          ("mass (kg)", "right"), ("σ_min(J)", "right")):
        t.add_column(name, justify=justify)
    masses = arm_masses(system)
    for arm, sigma in zip(system.description.arms, _sigma_min(system, state)):
        s = system.joint_slice(arm.name)
        t.add_row(*map(Text, (arm.name, _front_end(arm), str(s.stop - s.start),
                              f"{masses[arm.name]:.4g}", f"{sigma:.3g}")))     # no markup
    return t


def joints_table(system: cd.System, state: cd.State) -> Table:
    """One row per joint: arm, name, type (revolute or prismatic), position at ``state``,
    limits (rad or m, rad/s or m/s, N·m or N)."""
    t = _table("joints")
    for name in ("arm", "joint", "type"):
        t.add_column(name, no_wrap=True)
    for name in ("q₀", "lower", "upper", "speed", "effort"):
        t.add_column(name, justify="right", no_wrap=True)
    b = system.model.bodies
    for i, full in enumerate(system.joint_names):
        arm, joint = full.split("/", 1)
        kind = "prism." if b["joint_type"][i] == PRISMATIC else "rev."
        t.add_row(*map(Text, (arm, joint, kind, f"{state.q[i]:.4g}", *(
            _limit(b[k][i]) for k in ("lower", "upper", "velocity_limit", "effort_limit")))))
    return t


def _table(title: str) -> Table:
    return Table(box=box.SIMPLE_HEAD, pad_edge=False, title=title, title_justify="left",
                 title_style="bold")


def _limit(value: float) -> str:
    return f"{value:.4g}" if np.isfinite(value) else "—"


def masses_lines(system: cd.System) -> list[str]:
    """Base, arms, payload and total mass, and the ratio of base mass to the rest."""
    arms = sum(arm_masses(system).values())
    payload = system.description.payload
    rest = arms + (payload.mass if payload else 0.0)
    lines = [f"arms {arms:.4g} kg" + (f", payload {payload.mass:.4g} kg" if payload else
                                         ", no payload")]
    if system.fixed_base:
        lines.append("base fixed (mass not used)")
    else:
        base = system.description.base.mass
        lines.append(f"base {base:.4g} kg: base / (arms + payload) = {base / rest:.3g}; "
                     f"total {system.total_mass:.4g} kg")
    return lines


def closure_line(report: Report) -> Text:
    """Whether the grasps close at the initial configuration."""
    where = report.start or ("initial configuration" if report.kind == "scenario"
                             else "home configuration")
    system, c = report.system, report.closure
    if not system.has_payload:
        return Text("grasps: no payload, the arms move independently")
    if system.n_arms == 1:
        return Text("grasps: one arm holds the payload; no loop to close")
    if not np.isfinite(c.after):
        return Text(f"grasps at the {where}: DO NOT CLOSE (error {c.before:.3g})",
                    style="bold red")
    return Text(f"grasps at the {where}: close (largest error {c.before:.2g} → {c.after:.2g} "
                "after close_chain)", style="green")


def scenario_lines(s: Scenario) -> list[str]:
    """Base mode, controller, path, run settings and outputs of a scenario."""
    spec = s.spec
    c = spec.controller
    lines = [f"scenario {s.name!r}: {s.title}", f"base mode {s.base_mode}"
             + (", thrust profile" if s.base_wrench is not None else "")
             + (", station keeping" if spec.base.station_keeping else ""),
             f"controller {c.type}"]
    path = getattr(c, "path", None)
    if path is not None:
        lines[-1] += f": {len(path.waypoints)} waypoint(s) ({path.frame}), last at " \
                     f"t = {path.waypoints[-1].t:g} s"
    st = s.settings
    lines.append(f"run {st['duration']:g} s, {st['method']} dt {st['dt']:g} s, control period "
                 f"{st['control_period'] or st['dt']:g} s; outputs "
                 + ", ".join(spec.outputs.files))
    return lines


def warnings(system: cd.System, state: cd.State) -> list[str]:
    """Things that do not stop a run but deserve a look: DH angles of more than a turn
    (degrees given for radians?), joints outside their position limits, arms at a singular
    configuration (σ_min of their Jacobian below 1e-6)."""
    out = _dh_angle_warnings(system)
    b = system.model.bodies
    for i in np.flatnonzero((state.q < b["lower"]) | (state.q > b["upper"])):
        out.append(f"{system.joint_names[i]} starts outside its limits "
                   f"[{b['lower'][i]:g}, {b['upper'][i]:g}] at {state.q[i]:.4g}")
    for arm, sigma in zip(system.arm_names, _sigma_min(system, state)):
        if sigma < 1e-6:
            out.append(f"arm {arm!r} starts at a singular configuration (σ_min {sigma:.2g})")
    return out


def _dh_angle_warnings(system: cd.System) -> list[str]:
    """A DH ``alpha`` or ``theta`` beyond ±2π: legal, but far likelier degrees than radians."""
    out = []
    for a, arm in enumerate(system.description.arms):
        for k, link in enumerate(getattr(arm, "links", ())):
            for name in ("alpha", "theta"):
                value = getattr(link.dh, name)
                if abs(value) > 2 * np.pi:
                    out.append(f"arms[{a}].links[{k}].dh.{name}: {value:g} rad is more than a "
                               "turn: DH angles are in radians (degrees given?)")
    return out


def render(report: Report) -> Group:
    """The check report as Rich renderables."""
    system = report.system
    head = Text(f"{report.path}: {system_line(system)}", style="bold")
    g = np.asarray(system.model.gravity)
    parts = [head, Text(f"gravity {g.tolist()} m/s²" if np.any(g) else "no gravity"),
             arms_table(system, report.state), joints_table(system, report.state)]
    parts += [Text(line) for line in masses_lines(system)]
    parts.append(closure_line(report))
    notes = warnings(system, report.state) + list(getattr(report.scenario, "warnings", ()))
    parts += [Text(f"warning: {w}", style="yellow") for w in notes]
    if report.scenario is not None:
        parts += [Text(line) for line in scenario_lines(report.scenario)]
    return Group(*parts)


__all__ = ["Report", "arms_table", "check_file", "closure_line", "joints_table", "masses_lines",
           "render",
           "scenario_lines", "warnings"]
