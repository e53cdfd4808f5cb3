"""The scenario file schema: pydantic models, one per YAML block (see docs/scenarios.md).

This module only checks the file on its own (types, signs, unknown keys, NaN, increasing
times); whether the scenario fits its system (arm names, joint counts, base mode) is
checked when it is built (:mod:`coopdyn.cli.scenario`). Errors are :class:`ModelError`
lines ``file: field.path: problem``, the same as for model files.

Units are SI (m, rad, s, N, N·m); spatial vectors are angular first (``[ω; v]``,
``[n; f]``); quaternions ``[x, y, z, w]``; roll-pitch-yaw as in URDF.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from coopdyn.model.errors import ModelError, format_location
from coopdyn.model.schema import (
    INTERNAL_TAG, given, merge_missing, model_error, validate_strictly,
)
from coopdyn.simulation.arguments import step_count

Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]
Vec6 = tuple[float, float, float, float, float, float]
Positive = Annotated[float, Field(gt=0.0)]
NonNegative = Annotated[float, Field(ge=0.0)]
ArmValues = dict[str, tuple[float, ...]]
_ZERO6: Vec6 = (0.0,) * 6
_CONTROLLER_TAGS = {"payload_tracking", "resolved_rate", "joint_pd", "none"}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
OUTPUT_FILES = ("npz", "csv", "summary", "plots", "gif")


class _Block(BaseModel):
    """Every block: unknown keys rejected, no NaN or infinity, immutable."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


def _increasing(times, field: str) -> None:
    for k in range(1, len(times)):
        if not times[k] > times[k - 1]:
            a, b = f"{times[k - 1]:g}", f"{times[k]:g}"
            if a == b:                     # 1.0000001 then 1: shown as they were given
                a, b = repr(times[k - 1]), repr(times[k])
            raise ModelError(f"must be strictly increasing in time ({a} s then {b} s)",
                             field=field)


# -- initial state ------------------------------------------------------------------------
class InitialBase(_Block):
    """Initial base pose (world) and twist (base frame)."""

    position: Vec3 = (0.0, 0.0, 0.0)      # m, base-frame origin in the world frame
    rpy: Vec3 | None = None                 # rad, URDF roll-pitch-yaw (default identity)
    quaternion: Vec4 | None = None          # [x, y, z, w], instead of rpy
    twist: Vec6 = _ZERO6                    # [ω; v] rad/s, m/s, base frame

    @model_validator(mode="after")
    def _one_attitude(self):
        if self.rpy is not None and self.quaternion is not None:
            raise ModelError("give the attitude as rpy or as quaternion, not both")
        if self.quaternion is not None:
            norm = math.sqrt(sum(c * c for c in self.quaternion))
            if abs(norm - 1.0) > 1e-6:
                raise ModelError(f"must have unit norm [x, y, z, w], got norm {norm:.9g}",
                                 field="quaternion")
        return self


class Initial(_Block):
    """Initial state; joints default to the model's ``home``, rates to zero."""

    base: InitialBase = InitialBase()
    joints: Literal["home"] | ArmValues = "home"   # per arm: rad or m, base to tip
    joint_rates: ArmValues | None = None          # per arm: rad/s or m/s
    momentum: Vec6 | None = None                  # [L; p] N·m·s, N·s, world, L about origin

    @model_validator(mode="after")
    def _twist_or_momentum(self):
        if self.momentum is not None and "twist" in self.base.model_fields_set:
            raise ModelError("give base.twist or momentum, not both", field="momentum")
        return self


# -- base mode ----------------------------------------------------------------------------
class WrenchTable(_Block):
    """Base wrench ``[n; f]`` (N·m, N; base frame) tabulated in time."""

    times: tuple[NonNegative, ...] = Field(min_length=1)      # s, strictly increasing
    values: tuple[Vec6, ...] = Field(min_length=1)           # [n; f] per time, N·m and N
    interpolation: Literal["hold", "linear"] = "hold"

    @model_validator(mode="after")
    def _table(self):
        _increasing(self.times, "times")
        if len(self.values) != len(self.times):
            raise ModelError(f"needs one 6-vector per time: {len(self.times)} times, "
                             f"{len(self.values)} values", field="values")
        return self


class StationKeeping(_Block):
    """Saturated PD on the base pose (:class:`coopdyn.control.BaseStationKeeping`)."""

    bandwidth: Positive = 0.5                  # rad/s
    attitude_bandwidth: Positive | None = None  # rad/s (default: bandwidth)
    max_force: Positive = 50.0                 # N per base axis
    max_torque: Positive = 20.0                # N·m per base axis
    position: Vec3 | None = None               # m, world (default: the initial base position)
    rpy: Vec3 | None = None                    # rad (default: the initial base attitude)


class BaseBlock(_Block):
    """The base mode and, for free-flying, the thrust acting on the base."""

    mode: Literal["free-floating", "free-flying", "fixed"] | None = None
    wrench: WrenchTable | None = None
    station_keeping: StationKeeping | None = None

    @model_validator(mode="after")
    def _thrust_only_when_flying(self):
        mode = self.mode
        for name in ("wrench", "station_keeping"):
            if getattr(self, name) is not None and mode != "free-flying":
                raise ModelError(f"only for mode free-flying (the mode is "
                                 f"{mode or 'not set'}; set base.mode: free-flying)", field=name)
        if mode == "free-flying" and self.wrench is None and self.station_keeping is None:
            raise ModelError("free-flying needs base.wrench or base.station_keeping "
                             "(without thrust the base is free-floating)", field="mode")
        return self


# -- payload path -------------------------------------------------------------------------
class Waypoint(_Block):
    """A pose at time ``t`` (s): COM position ``xyz`` (m), attitude ``rpy`` (rad)."""

    t: NonNegative
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


class Path(_Block):
    """Waypoints of the payload (or end-effector) pose, minimum-jerk between them.

    frame ``relative`` (default): offsets from the initial pose in world axes;
    ``payload``: offsets in the initial payload (or end-effector) axes; ``world``: absolute.
    """

    frame: Literal["relative", "payload", "world"] = "relative"
    waypoints: tuple[Waypoint, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _times(self):
        _increasing([w.t for w in self.waypoints], "waypoints")
        return self


# -- controllers --------------------------------------------------------------------------
Squeeze = NonNegative | tuple[Vec6, ...]


class PayloadTrackingBlock(_Block):
    """Computed-torque payload tracking with load distribution and squeeze."""

    type: Literal["payload_tracking"]
    path: Path
    bandwidth: Positive = 2.0                  # rad/s, position loop
    attitude_bandwidth: Positive | None = None  # rad/s (default: bandwidth)
    null_bandwidth: Positive = 1.0             # rad/s, posture of redundant arms
    squeeze: Squeeze = 0.0                     # N toward the COM, or (m, 6) [n; f] payload frame


class ResolvedRateBlock(_Block):
    """Resolved-rate control through the generalized Jacobian (free-floating)."""

    type: Literal["resolved_rate"]
    path: Path
    target: str = "payload"                    # or an arm name (systems without payload)
    gain: Positive = 1.0                       # 1/s, pose feedback
    velocity_gain: Positive = 20.0             # 1/s, inner velocity loop
    damping: NonNegative = 0.05                # damped least squares
    threshold: NonNegative = 0.05              # σ_min below which damping starts


class JointPDBlock(_Block):
    """Joint-space PD with bias compensation; targets per arm (default: hold the start).

    Gains per joint from a bandwidth: ``k_p = ω² H_ii``, ``k_d = 2 ζ ω H_ii`` with ``H_ii``
    the joint's inertia at the start, so light wrist joints get light gains; ``kp``/``kd``
    set one value for every joint instead."""

    type: Literal["joint_pd"]
    targets: Literal["home", "initial"] | ArmValues = "initial"   # per arm: rad or m
    bandwidth: Positive = 10.0                 # rad/s
    damping: Positive = 1.0                    # ζ
    kp: Positive | None = None                 # N·m/rad (N/m), every joint
    kd: Positive | None = None                 # N·m·s/rad (N·s/m), every joint
    bias_compensation: bool = True

    @model_validator(mode="after")
    def _gains_used(self):
        unused = {"bandwidth", "damping"} & self.model_fields_set
        if self.kp is not None and self.kd is not None and unused:
            raise ModelError("is unused when kp and kd are both given: give one or the other",
                             field=sorted(unused)[0])
        return self


class NoController(_Block):
    """Zero joint torques."""

    type: Literal["none"]


Controller = Annotated[Union[PayloadTrackingBlock, ResolvedRateBlock, JointPDBlock, NoController],
                       Field(discriminator="type")]


# -- simulation and outputs -------------------------------------------------------------
class Simulation(_Block):
    """Time span, step, integrator and the controller's period."""

    duration: Positive = 10.0                  # s, a whole number of steps
    dt: Positive = 1e-3                        # s: RK4 step, or output interval (rk45, dop853)
    integrator: Literal["rk4", "rk45", "dop853"] = "rk4"
    control_period: Positive | None = None     # s, a whole number of steps (default: dt)
    projection: bool = True                    # restore the closure after each step
    baumgarte: bool = False                    # Baumgarte stabilisation, gains from dt
    rtol: Positive = 1e-9                      # rk45, dop853
    atol: Positive = 1e-12

    @model_validator(mode="after")
    def _whole_steps(self):
        whole_steps(self.duration, self.dt, "duration")
        if self.control_period is not None:
            whole_steps(self.control_period, self.dt, "control_period")
        return self


def whole_steps(span: float, dt: float, field: str) -> int:
    """``span / dt`` when it is a whole number ≥ 1 of steps; else :class:`ModelError` on ``field``."""
    k, problem = step_count(span, dt)
    if problem is not None:
        raise ModelError(f"{span:g} s {problem}", field=field)
    return k


class Gif(_Block):
    """The animation: at most ``frames`` frames shown at ``fps``, ``800 × 600 × dpi/100`` px,
    seen from ``view`` = (elevation, azimuth) in deg (default: :mod:`coopdyn.viz`'s)."""

    frames: Annotated[int, Field(ge=2, le=1000)] = 100
    fps: Annotated[int, Field(ge=1, le=60)] = 10
    dpi: Annotated[int, Field(ge=40, le=300)] = 100
    view: tuple[Annotated[float, Field(ge=-90.0, le=90.0)], float] | None = None

    def view_kwargs(self) -> dict:
        """``{"view": (elevation, azimuth)}`` when a view is set, else ``{}``."""
        return {} if self.view is None else {"view": self.view}


class Outputs(_Block):
    """Which files the run writes, and how densely rows are kept."""

    files: tuple[Literal["npz", "csv", "summary", "plots", "gif"], ...] = OUTPUT_FILES
    sample_period: Positive | None = None      # s between saved rows (default: every step)
    gif: Gif = Gif()

    @model_validator(mode="after")
    def _each_once(self):
        twice = sorted({f for f in self.files if self.files.count(f) > 1})
        if twice:
            raise ModelError(f"{twice[0]!r} is listed twice", field="files")
        return self


# -- the whole file -----------------------------------------------------------------------
class ScenarioFile(_Block):
    """A scenario: a system, its initial state, base mode, controller, run and outputs."""

    system: str | dict[str, Any]
    name: str | None = None
    title: str | None = None
    description: str | None = None
    initial: Initial = Initial()
    base: BaseBlock = BaseBlock()
    controller: Controller = NoController(type="none")
    simulation: Simulation = Simulation()
    outputs: Outputs = Outputs()

    @model_validator(mode="after")
    def _name_and_sampling(self):
        if self.name is not None and not _NAME.match(self.name):
            raise ModelError("must be ASCII letters, digits, '_', '-' or '.' (it names the "
                             "results folder)", field="name")
        if self.outputs.sample_period is not None:
            whole_steps(self.outputs.sample_period, self.simulation.dt, "outputs.sample_period")
        return self


_ADAPTER = TypeAdapter(ScenarioFile)


def parse_scenario(data: Any, *, source: str | None = None) -> ScenarioFile:
    """Validate a mapping into a :class:`ScenarioFile`; raises :class:`ModelError` (file, field)."""
    try:
        return validate_strictly(_ADAPTER, data)
    except ModelError as err:
        raise err.located(source=source) from None
    except ValidationError as err:
        errors = merge_missing(_one_per_union(err.errors()))
        problems = list({(p.field, p.problem): p for p in
                         (_problem(e, source) for e in errors)}.values())
        raise ModelError(problems[0].problem, field=problems[0].field, source=source,
                         more=tuple(problems[1:])) from None


# pydantic names the union member it tried in the location: ``('joints', 'dict[str,...]', ...)``
_MEMBER = re.compile(r"^(str|int|float|bool|none|(literal|dict|tuple|list)\[.*\])$")
_WORDS = {"str": "a name or path", "float": "a number", "int": "a whole number",
          "bool": "true or false", "dict": "a mapping", "tuple": "a list", "list": "a list",
          "constrained-float": "a number"}
_MISMATCH = ("literal_error", "model_attributes_type", "float_parsing", "int_parsing",
             "bool_parsing")


def _member_at(loc: tuple) -> int | None:
    """Index of the first union-member tag in ``loc`` (controller tags excluded)."""
    for i, part in enumerate(loc):
        if isinstance(part, str) and (_MEMBER.match(part) or INTERNAL_TAG.match(part)):
            return i
    return None


def _one_per_union(errors: list[dict]) -> list[dict]:
    """One error per value that matched no union member: the most specific one, or a
    single 'must be X or Y' when every member rejected the value's type."""
    out, unions = [], {}
    for e in errors:
        cut = _member_at(e["loc"])
        if cut is None:
            out.append(e)
        else:
            unions.setdefault(e["loc"][:cut], []).append((e, e["loc"][cut]))
    for base, group in unions.items():
        specific = [(e, tag) for e, tag in group
                    if len(e["loc"]) > len(base) + 1 or not _type_mismatch(e)]
        if specific:     # all of the first specific member's (a short list: one per item)
            first = specific[0][1]
            out += [{**e, "loc": base + e["loc"][len(base) + 1:]} for e, tag in specific
                    if tag == first]
        else:
            kinds = " or ".join(dict.fromkeys(_describe(tag) for _, tag in group))
            got = given(group[0][0].get("input"))
            out.append({"type": "union", "loc": base, "msg": f"must be {kinds} (got {got})"})
    return out


def _type_mismatch(error: dict) -> bool:
    return error["type"].endswith("_type") or error["type"] in _MISMATCH


def _describe(tag: str) -> str:
    if tag.startswith("literal["):
        return tag[len("literal["):-1]
    return _WORDS.get(tag.split("[", 1)[0], tag)


def _problem(error: dict, source: str | None) -> ModelError:
    """One pydantic error as a :class:`ModelError`, in the words of the model files."""
    loc = tuple(p for p in error["loc"] if p not in _CONTROLLER_TAGS)
    kind = error["type"]
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = ", ".join(sorted(_CONTROLLER_TAGS))
        got = (error.get("ctx") or {}).get("tag")
        problem = (f"unknown controller type {got!r} (expected one of {tags})" if got
                   else f"required field is missing (one of {tags})")
        return ModelError(problem, field=format_location(loc + ("type",)), source=source)
    return model_error({**error, "loc": loc}, source)


__all__ = ["OUTPUT_FILES", "ScenarioFile", "parse_scenario", "whole_steps"]
