"""Scenario file → the objects a run needs: system, closed initial state, controller, thrust.

:func:`load_scenario` reads a YAML/JSON scenario (see docs/scenarios.md), validates it
(:mod:`coopdyn.cli.schema`), loads its system, checks the scenario against it (arm names,
joint counts, base mode, controller), closes the grasps from the first arm
(:func:`coopdyn.close_chain`) and makes the rates consistent
(:func:`coopdyn.project_velocity`). Every problem is a :class:`ModelError` naming the
scenario file and the field.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

import coopdyn as cd
from coopdyn import scenarios
from coopdyn.cli import schema
from coopdyn.cli.controllers import build_controller, loop_rates
from coopdyn.cli.joints import arm_values
from coopdyn.model.errors import ModelError
from coopdyn.model.schema import parse_description, read_document, resolve_paths, user_path
from coopdyn.simulation.engine import overflowing_rates, run_storage, storage_problem
from coopdyn.spatial import rotation_to_quat, rpy_to_rotation

MODEL_SUFFIXES = (".yaml", ".yml", ".json")


@dataclass(frozen=True, eq=False)
class Closure:
    """How the initial grasps closed: largest error (rad or m) before and after."""

    before: float
    after: float


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario, ready for :func:`coopdyn.simulate`.

    system : the system (with a fixed base if the scenario's mode is ``fixed``).
    state : the initial state, closed and with consistent rates.
    base_mode : ``"free-floating"``, ``"free-flying"`` or ``"fixed"``.
    controller : ``(t, state) -> (tau, base_wrench)`` or None.
    base_wrench : the tabulated thrust (:class:`coopdyn.WrenchProfile`) or None.
    settings : keyword arguments of :func:`coopdyn.simulate` (duration, dt, method, ...).
    """

    name: str
    title: str
    source: str
    spec: schema.ScenarioFile
    system: cd.System
    state: cd.State
    base_mode: str
    controller: Callable | None
    base_wrench: cd.WrenchProfile | None
    closure: Closure
    settings: dict[str, Any]
    warnings: tuple[str, ...] = ()

    @property
    def duration(self) -> float:
        return self.settings["duration"]


# -- finding the file ---------------------------------------------------------------------
def scenario_path(ref: str | Path | None) -> Path:
    """The file of a scenario: a path, an embedded scenario's name, or None for the default."""
    if ref is None:
        return scenarios.path(scenarios.DEFAULT)
    path = shipped_path(ref, "scenario file")
    if path is None:
        raise ModelError(f"no such scenario file or embedded scenario (embedded: "
                         f"{', '.join(scenarios.names())})", source=str(ref))
    return path


def shipped_path(ref: str | Path, what: str, models: bool = False) -> Path | None:
    """``ref`` as a file: a path, else the name of a shipped scenario (or, with
    ``models``, of an example model); None when it is neither, ModelError for a directory."""
    if not str(ref).strip():
        raise ModelError(f"an empty name {str(ref)!r} is not a {what}")
    path, name = user_path(ref, source=str(ref)), str(ref)
    if path.is_file():
        return path
    if not path.suffix and name in scenarios.names():
        return scenarios.path(name)
    if models and not path.suffix and name in cd.examples.names():
        return cd.examples.path(name)
    if path.is_dir():
        raise ModelError(f"is a directory, not a {what}", source=name)
    return path if path.exists() else None


_SCENARIO_KEYS = {"system", "initial", "controller", "simulation", "outputs"}


def is_scenario(document: dict) -> bool:
    """A scenario names its ``system`` (and has blocks no model file has); a model file has
    ``base`` and ``arms`` instead."""
    return bool(_SCENARIO_KEYS & set(document))


def load_scenario(ref: str | Path | None = None, *, duration: float | None = None) -> Scenario:
    """Read, validate and build a scenario; ``duration`` (s) overrides ``simulation.duration``."""
    path = scenario_path(ref)
    return build_scenario(read_document(path), path, duration=duration)


def build_scenario(document: dict, path: Path, *, duration: float | None = None) -> Scenario:
    """Build a scenario from its parsed ``document`` (read from ``path``)."""
    source = str(path)
    if not is_scenario(document) and {"base", "arms"} <= set(document):
        raise ModelError("is a model file, not a scenario: name it in a scenario's system: "
                         "field (coopdyn check validates it)", source=source)
    spec = schema.parse_scenario(document, source=source)
    warnings = path_warnings(spec)     # a shorter --duration cuts the path on purpose
    try:
        if duration is not None:
            own = spec.simulation.duration
            spec = _override_duration(spec, duration)
            if spec.simulation.duration > own:      # the file's own end is not the run's then
                warnings = path_warnings(spec)
        scenario = _build(spec, path)
        _check_storage(scenario, "simulation.duration" if duration is None else "--duration")
        return dataclasses.replace(scenario, warnings=warnings + scenario.warnings)
    except ModelError as err:
        raise err.located(source=err.source or source) from None


def _check_storage(scenario: Scenario, field: str) -> None:
    """ModelError at ``field`` when the rows the run keeps would not fit in memory (what
    :func:`coopdyn.simulate` refuses), so ``check`` finds it too."""
    settings = scenario.settings
    steps = schema.whole_steps(settings["duration"], settings["dt"], field)
    rows, size = run_storage(scenario.system, steps, settings["save_every"])
    problem = storage_problem(size)
    if problem is not None:
        raise ModelError(f"{settings['duration']:g} s at dt {settings['dt']:g} s keeps {rows} "
                         f"rows, about {size / 1e9:.3g} GB, {problem}: raise "
                         "outputs.sample_period or simulation.dt, or shorten the run",
                         field=field)


def path_warnings(spec: schema.ScenarioFile) -> tuple[str, ...]:
    """A waypoint after the end of the run (the path is cut short), a step at t = 0, an
    attitude change of more than half a turn from the start or the previous waypoint (the
    path turns the short way), a tolerance rk4 ignores: not errors."""
    path, end = getattr(spec.controller, "path", None), spec.simulation.duration
    notes = []
    sim = spec.simulation
    if sim.integrator == "rk4" and {"rtol", "atol"} & sim.model_fields_set:
        notes.append(f"simulation.{'rtol' if 'rtol' in sim.model_fields_set else 'atol'}: "
                     "rk4 takes fixed steps dt and ignores it (it is for rk45 and dop853)")
    if path is None:
        return tuple(notes)
    first = path.waypoints[0]
    if first.t == 0.0 and path.frame != "world" and (any(first.xyz) or any(first.rpy)):
        notes.append("controller.path.waypoints[0]: a pose away from the start at t = 0 s is a "
                     "step, which the controller meets at once; give it a later time to move "
                     "there smoothly")
    late = [k for k, w in enumerate(path.waypoints) if w.t > end]
    if late:
        notes.append(f"controller.path.waypoints[{late[0]}]: t = {path.waypoints[late[0]].t:g} s "
                     f"is after the end of the run ({end:g} s); the path is cut short")
    start = [] if path.frame == "world" else [[0.0, 0.0, 0.0]]   # relative: no offset at t 0
    rpy = np.array(start + [w.rpy for w in path.waypoints])       # (world: the start unknown)
    turn = np.flatnonzero(np.abs(np.diff(rpy, axis=0)).max(axis=1) > np.pi) + (not start)
    if turn.size:
        notes.append(f"controller.path.waypoints[{turn[0]}].rpy: an angle change over 180° "
                     f"from the {'previous waypoint' if turn[0] else 'start'} is reached the "
                     "short way round (the path follows the geodesic); add waypoints for a "
                     "longer turn")
    return tuple(notes)


def loop_warnings(spec: schema.ScenarioFile, system: cd.System, state: cd.State) -> tuple[str, ...]:
    """Feedback loops too fast for the control period (ω·T > 0.5: the held command makes a
    sampled loop lose its damping, and unstable near ω·T ≈ 2), and a period as long as the run."""
    sim = spec.simulation
    period = sim.control_period or sim.dt
    notes = [f"{field}: {omega:g} × control period {period:g} s = {omega * period:.3g} (> 0.5): "
             "the sampled loop may be unstable; shorten simulation.control_period or lower the gain"
             for field, omega in loop_rates(spec.controller, spec.base, system, state)
             if omega * period > 0.5]
    if sim.control_period is not None and sim.control_period >= sim.duration and \
            spec.controller.type != "none":
        notes.append(f"simulation.control_period: {sim.control_period:g} s is as long as the run "
                     f"({sim.duration:g} s): the controller is called only at t = 0")
    return tuple(notes)


def _override_duration(spec, duration: float):
    if not (np.isfinite(duration) and duration > 0):
        raise ModelError(f"must be a positive number of seconds, got {duration:g}",
                         field="--duration")
    schema.whole_steps(duration, spec.simulation.dt, "--duration")
    simulation = spec.simulation.model_copy(update={"duration": float(duration)})
    return spec.model_copy(update={"simulation": simulation})


def _build(spec: schema.ScenarioFile, path: Path) -> Scenario:
    system = load_system_field(spec.system, path)
    mode = _base_mode(spec.base.mode, system)
    if mode == "fixed" and not system.fixed_base:
        system = _held_base(system)
    state, closure = initial_state(spec.initial, system, closure_blame(spec, system))
    controller = build_controller(spec.controller, spec.base, system, state, mode)
    wrench = _wrench_profile(spec.base.wrench)
    return Scenario(name=spec.name or path.stem, title=spec.title or spec.name or path.stem,
                    source=str(path), spec=spec, system=system, state=state, base_mode=mode,
                    controller=controller, base_wrench=wrench, closure=closure,
                    settings=_settings(spec), warnings=loop_warnings(spec, system, state))


# -- the system ---------------------------------------------------------------------------
def load_system_field(value: str | dict, scenario_file: Path) -> cd.System:
    """The scenario's ``system``: a model file (relative to the scenario file), an
    example name (:func:`coopdyn.examples.names`), or an inline model mapping."""
    if isinstance(value, dict):
        source = str(scenario_file)
        data = resolve_paths(value, scenario_file.parent, source=source, prefix="system")
        description = parse_description(data, source=source, prefix="system")
        try:
            return cd.System(description, source=source)
        except ModelError as err:
            raise err.located(source=source, prefix="system") from None
    if Path(value).suffix.lower() in MODEL_SUFFIXES:
        model = user_path(value, scenario_file.parent, field="system")
        if not model.is_file():
            kind = "is a directory, not a model file" if model.is_dir() else "no such model file"
            raise ModelError(f"{kind}: {model}", field="system")
        return cd.load_system(model)
    if value not in cd.examples.names():
        raise ModelError(f"no example system {value!r} (examples: "
                         f"{', '.join(cd.examples.names())}; a model file must end in "
                         f".yaml, .yml or .json)", field="system")
    return cd.examples.load(value)


def _base_mode(mode: str | None, system: cd.System) -> str:
    if system.fixed_base:
        if mode not in (None, "fixed"):
            raise ModelError(f"{system.name!r} has a fixed base: the mode can only be fixed, "
                             f"not {mode}", field="base.mode")
        return "fixed"
    return mode or "free-floating"


def _held_base(system: cd.System) -> cd.System:
    """The same system with its base held fixed (a floating model run in mode ``fixed``)."""
    base = dataclasses.replace(system.description.base, fixed=True)
    return system.replace(base=base, name=f"{system.name} (base held fixed)")


# -- the initial state --------------------------------------------------------------------
def _base_pose(base: schema.InitialBase) -> tuple[np.ndarray, np.ndarray]:
    if base.quaternion is not None:
        quat = np.array(base.quaternion) / np.linalg.norm(base.quaternion)
    else:
        quat = rotation_to_quat(rpy_to_rotation(np.array(base.rpy or (0.0, 0.0, 0.0))))
    return np.array(base.position, float), quat


def closure_blame(spec: schema.ScenarioFile, system: cd.System) -> tuple[str | None, str]:
    """``(file, field)`` to name when the grasps do not close at the start: the scenario's
    ``initial.joints`` if it gives them (not as ``home``), else the model's ``home``
    (``payload.grasps`` when the model has no home); file None: the scenario file."""
    if "joints" in spec.initial.model_fields_set and spec.initial.joints != "home":
        return None, "initial.joints"
    if isinstance(spec.system, dict):
        return None, f"system.{home_field(system)}"
    return system.source, home_field(system)


def home_field(system: cd.System) -> str:
    """The model field that sets the start when grasps do not close there: ``home``, or
    ``payload.grasps`` for a model without one."""
    return "home" if system.description.home else "payload.grasps"


def initial_state(initial: schema.Initial, system: cd.System,
                  blame: tuple[str | None, str] = (None, "initial.joints")
                  ) -> tuple[cd.State, Closure]:
    """The closed initial state with consistent rates, and how the closure went;
    ``blame`` is the ``(file, field)`` a closure failure names (:func:`closure_blame`)."""
    q = system.model.home if initial.joints == "home" else \
        arm_values(system, initial.joints, system.model.home, "initial.joints")
    qd = arm_values(system, initial.joint_rates or {}, np.zeros(system.n_joints),
                    "initial.joint_rates")
    if system.fixed_base and (any(initial.base.twist) or initial.momentum is not None):
        field = "initial.momentum" if initial.momentum is not None else "initial.base.twist"
        raise ModelError("a fixed base does not move: leave it out", field=field)
    position, quat = _base_pose(initial.base)
    state = cd.State(base_position=position, base_quaternion=quat,
                     base_twist=np.array(initial.base.twist, float), q=q, qd=qd)
    try:
        state, closure = close_grasps(system, state, blame[1])
    except ModelError as err:
        raise err.located(source=blame[0]) from None
    if initial.momentum is not None:
        twist = cd.base_twist_from_momentum(system, state, np.array(initial.momentum, float))
        state = state.replace(base_twist=twist)
    state = cd.project_velocity(system, state)
    problem = overflowing_rates(system, state)
    if problem is not None:
        raise ModelError(problem, field="initial.momentum" if initial.momentum is not None
                         else "initial")
    return state, closure


def close_grasps(system: cd.System, state: cd.State, field: str) -> tuple[cd.State, Closure]:
    """Close the grasps from the first arm (:func:`coopdyn.close_chain`); a
    :class:`ModelError` on ``field`` when they cannot close."""
    before = closure_error(system, state)
    try:
        state = cd.close_chain(system, state)
    except cd.ClosureError as err:
        raise ModelError(f"the grasps do not close from this configuration ({_reason(err)}); "
                         "give joint positions nearer a closed one", field=field) from None
    return state, Closure(before=before, after=closure_error(system, state))


def closure_error(system: cd.System, state: cd.State) -> float:
    """Largest grasp closure error over arms and components (rad or m)."""
    return float(np.abs(cd.forward_kinematics(system, state).closure_error).max(initial=0.0))


def _reason(err: Exception) -> str:
    found = re.search(r"\((largest closure error[^)]*)\)", str(err))
    return found.group(1) if found else str(err)


# -- thrust and run settings ---------------------------------------------------------------
def _wrench_profile(table: schema.WrenchTable | None) -> cd.WrenchProfile | None:
    if table is None:
        return None
    return cd.WrenchProfile(times=table.times, values=table.values,
                            interpolation=table.interpolation)


def scenario_settings(s: Scenario) -> dict[str, Any]:
    """The validated scenario as plain data (lists, numbers, strings), defaults filled in,
    the base mode resolved and a model file's path (or an inline model's URDF paths) made
    absolute: a scenario file that reproduces the run from anywhere (``summary.json``)."""
    doc = s.spec.model_dump(mode="json", exclude_none=True,
                            exclude={"name", "title", "description"})
    if isinstance(s.spec.system, str) and Path(s.spec.system).suffix.lower() in MODEL_SUFFIXES:
        doc["system"] = s.system.source
    elif isinstance(doc["system"], dict):
        doc["system"] = resolve_paths(doc["system"], Path(s.source).parent, source=s.source,
                                      prefix="system")
    doc["base"]["mode"] = s.base_mode
    if s.spec.initial.momentum is not None:          # the twist follows from the momentum
        doc["initial"]["base"].pop("twist")
    if s.spec.simulation.integrator == "rk4":        # tolerances it ignores (path_warnings)
        for key in ("rtol", "atol"):
            doc["simulation"].pop(key)
    return doc


def _settings(spec: schema.ScenarioFile) -> dict[str, Any]:
    """Keyword arguments of :func:`coopdyn.simulate`."""
    sim, out = spec.simulation, spec.outputs
    every = 1 if out.sample_period is None else schema.whole_steps(out.sample_period, sim.dt,
                                                                  "outputs.sample_period")
    return dict(duration=sim.duration, dt=sim.dt, method=sim.integrator,
                control_period=sim.control_period, projection=sim.projection,
                baumgarte=True if sim.baumgarte else None, save_every=every,
                rtol=sim.rtol, atol=sim.atol)


__all__ = ["Closure", "Scenario", "build_scenario", "close_grasps", "closure_blame",
           "closure_error", "home_field", "initial_state", "is_scenario", "load_scenario",
           "load_system_field", "path_warnings", "scenario_path", "scenario_settings",
           "shipped_path"]
