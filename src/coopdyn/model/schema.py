"""Reading model files: YAML or JSON → validated :class:`Description`, errors with field paths.

Validation is strict about types, for model and scenario files alike
(:func:`validate_strictly`): a number field takes an integer or a float but not ``true``
or ``"500"``, a true/false field only ``true`` or ``false``.
"""

from __future__ import annotations

import dataclasses
import decimal
import json
import numbers
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import TypeAdapter, ValidationError

from coopdyn.model.description import Description
from coopdyn.model.errors import ModelError, format_location, join_path

_ADAPTER = TypeAdapter(Description)
_UNION_TAGS = {"dh-arm", "urdf-arm"}  # discriminator tags pydantic inserts into locations
# validator names pydantic puts into locations: 'constrained-float', 'function-after[...]'
INTERNAL_TAG = re.compile(r"^(constrained-\w+|(function|json|lax)-[\w-]+\[.*\])$")


# -- reading ------------------------------------------------------------------------------
class _DuplicateKey(ValueError):
    def __init__(self, key, line: int | None = None):
        super().__init__((f"line {line}: " if line else "") + f"duplicate key {key!r}")


class UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader that rejects a key given twice in one mapping (not last-wins)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":   # `<<:` keys may be overridden
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                if key in seen:
                    raise _DuplicateKey(key, key_node.start_mark.line + 1)
                seen.add(key)
            except TypeError:   # an unhashable key: the base class reports it
                break
        return super().construct_mapping(node, deep=deep)


# Plain scalars by YAML 1.2's core schema, not PyYAML's YAML 1.1: ``yes``, ``no``, ``on`` and
# ``off`` stay text (only true/false are booleans), ``1:00`` is not base 60 nor ``010`` octal
# (it is 10), dates stay text, and ``1e-3`` is a number (YAML 1.1 reads it as text)
UniqueKeyLoader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in (
        ("null", r"~|null|Null|NULL|", ["~", "n", "N", ""]),
        ("bool", r"true|True|TRUE|false|False|FALSE", list("tTfF")),
        ("int", r"[-+]?(?:0|[1-9][0-9]*)", list("-+0123456789")),
        ("float", r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                  r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", list("-+0123456789.")),
        ("merge", r"<<", ["<"])):
    UniqueKeyLoader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}",
                                          re.compile(f"^(?:{_pattern})$"), _first)
# and only values JSON has: an explicit !!binary, !!timestamp, !!set, !!omap or !!pairs is an
# error (PyYAML's "could not determine a constructor"), not bytes or dates that fail later
_NOT_JSON = {f"tag:yaml.org,2002:{t}" for t in ("binary", "timestamp", "set", "omap", "pairs")}
UniqueKeyLoader.yaml_constructors = {tag: f for tag, f in yaml.SafeLoader.yaml_constructors.items()
                                     if tag not in _NOT_JSON}


def _unique_pairs(pairs: list) -> dict:
    """``json.loads`` hook: a key given twice in one object is an error."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def read_document(path: str | Path) -> dict[str, Any]:
    """Parse a YAML (``.yaml``/``.yml``) or JSON (``.json``) file into a mapping."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ModelError(f"cannot read the file ({err.strerror or err})", source=str(path)) from None
    try:
        text = data.decode("utf-8-sig")          # a byte-order mark is not content
    except UnicodeDecodeError as err:
        raise ModelError(f"not valid UTF-8 text (byte 0x{data[err.start]:02x} at offset "
                         f"{err.start})", source=str(path)) from None
    if path.suffix.lower() in (".urdf", ".xml", ".xacro", ".sdf") or text.lstrip().startswith("<"):
        raise ModelError("is an XML file (a URDF?), not a YAML or JSON model or scenario; a model "
                         "file names a URDF in an arm's urdf field (arms[i].urdf)",
                         source=str(path))
    is_json = path.suffix.lower() == ".json"
    try:
        doc = json.loads(text, object_pairs_hook=_unique_pairs) if is_json else \
            yaml.load(text, Loader=UniqueKeyLoader)
    except _DuplicateKey as err:
        raise ModelError(str(err), source=str(path)) from None
    except (yaml.YAMLError, json.JSONDecodeError) as err:
        raise ModelError(f"not valid {'JSON' if is_json else 'YAML'}: {_one_line(err)}",
                         source=str(path)) from None
    except RecursionError:
        raise ModelError(f"nested more than {MAX_DEPTH} levels deep", source=str(path)) from None
    if not isinstance(doc, dict):
        raise ModelError("the document must be a mapping of fields", source=str(path))
    return doc


MAX_DEPTH = 32
"""Lists and mappings nested deeper than this are refused (model and scenario files need
fewer than ten levels; the validator's own limit would fail without naming the field)."""
MAX_VALUES = 1_000_000
"""Values a document may hold once its YAML aliases are expanded (a file of a few hundred
bytes can expand to billions; 2000 links are some 40 000)."""
_REAL = (numbers.Real, decimal.Decimal)   # Decimal is no numbers.Real
_PLAIN = (str, int, float, bool, type(None), np.generic, np.ndarray, *_REAL)  # _json_value


def _scan(data) -> bool:
    """Check ``data`` before validation: ModelError naming the field for nesting deeper than
    :data:`MAX_DEPTH`, more than :data:`MAX_VALUES` values, or a value that is no number,
    text, list, mapping or model object (a dataclass instance: a :class:`Description`'s part)."""
    stack, count = [(data, "", 0)], 0
    while stack:
        value, path, depth = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise ModelError(f"holds more than {MAX_VALUES} values once its aliases are "
                             "expanded")
        if depth > MAX_DEPTH:
            raise ModelError(f"nested more than {MAX_DEPTH} levels deep", field=path)
        if isinstance(value, dict):
            items = value.items()
        elif isinstance(value, (list, tuple)):
            items = enumerate(value)
        elif isinstance(value, _PLAIN):
            continue
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            continue
        else:
            raise ModelError(f"must be a number, text, list or mapping (got a "
                             f"{type(value).__name__})", field=path)
        for key, item in items:
            stack.append((item, join_path(path, f"[{key}]" if isinstance(key, int) else str(key)),
                          depth + 1))


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


def user_path(text: str | Path, base_dir: Path | None = None, *, field: str = "",
              source: str | None = None) -> Path:
    """``text`` as a path: ``~`` expanded, and a relative path made absolute against
    ``base_dir`` (None: left relative). ModelError (at ``field``) for a path the system
    cannot take: a NUL character, an unknown ``~user``."""
    if "\0" in str(text):
        raise ModelError(f"the path {str(text)!r} contains a NUL character", field=field,
                         source=source)
    try:
        path = Path(text).expanduser()
        return path if base_dir is None or path.is_absolute() else (base_dir / path).resolve()
    except (RuntimeError, OSError, ValueError) as err:
        raise ModelError(f"cannot resolve the path {str(text)!r} ({err})", field=field,
                         source=source) from None


def resolve_paths(data: dict[str, Any], base_dir: Path, *, source: str | None = None,
                  prefix: str = "") -> dict[str, Any]:
    """Copy of ``data`` with each relative arm ``urdf:`` path made absolute against ``base_dir``
    (errors name ``source`` and the field under ``prefix``)."""
    arms = data.get("arms")
    if not isinstance(arms, list):
        return data
    resolved = []
    for i, arm in enumerate(arms):
        if isinstance(arm, dict) and isinstance(arm.get("urdf"), str):
            path = user_path(arm["urdf"], base_dir, field=join_path(prefix, f"arms[{i}].urdf"),
                             source=source)
            arm = {**arm, "urdf": str(path)}
        resolved.append(arm)
    return {**data, "arms": resolved}


# -- validating ----------------------------------------------------------------------------
def _json_value(value):
    """numpy arrays and scalars, other real numbers (``Decimal``) and model objects, as plain
    lists, numbers and mappings (``json.dumps`` default)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, _REAL) and not isinstance(value, bool):
        return float(value)
    raise TypeError(type(value).__name__)


def validate_strictly(adapter: TypeAdapter, data: Any):
    """``adapter`` applied with pydantic's strict JSON rules (an int is a float, a bool is
    no number, a list is a tuple), after :func:`_scan`. Model objects among the data (a
    :class:`Description`'s parts) are read as the mappings of their fields, so the plain
    data beside them is held to the same rules (before, one object made them all lax)."""
    _scan(data)
    return adapter.validate_json(json.dumps(data, default=_json_value), strict=True)


def parse_description(data: Any, *, source: str | None = None, prefix: str = "") -> Description:
    """Validate a mapping into a :class:`Description`; raises :class:`ModelError` naming the field."""
    if isinstance(data, Description):
        return data
    try:
        return validate_strictly(_ADAPTER, data)
    except ModelError as err:
        raise err.located(source=source, prefix=prefix) from None
    except ValidationError as err:
        problems = [model_error(e, source, prefix) for e in merge_missing(err.errors())]
        raise ModelError(problems[0].problem, field=problems[0].field, source=source,
                         more=tuple(problems[1:])) from None


def merge_missing(errors: list[dict]) -> list[dict]:
    """Tidy pydantic's errors: the 'missing' items of a short fixed-length list
    (``com: [0, 0]``) become one ``has 2 values, needs 3`` on the list; a list that is
    'too short' only because one of its items failed is not reported twice."""
    short: dict[tuple, list[int]] = {}
    for e in errors:
        if e["type"] == "missing" and e["loc"] and isinstance(e["loc"][-1], int):
            short.setdefault(e["loc"][:-1], []).append(e["loc"][-1])
    out = []
    for e in errors:
        loc = e["loc"]
        if loc[:-1] in short and isinstance(loc[-1], int) and e["type"] == "missing":
            if loc[-1] == short[loc[:-1]][0]:     # the first one stands for them all
                need, missing = max(short[loc[:-1]]) + 1, len(short[loc[:-1]])
                out.append({"type": "too_few", "loc": loc[:-1],
                            "msg": f"has {_values(need - missing)}, needs {need}"})
        elif not (e["type"] == "too_short" and _inside(loc, errors)):
            out.append(e)
    return out


def _inside(loc: tuple, errors: list[dict]) -> bool:
    return any(len(e["loc"]) > len(loc) and e["loc"][:len(loc)] == loc for e in errors)


def _values(n: int) -> str:
    return f"{n} value" + ("" if n == 1 else "s")


_KIND = {"float": "a number", "int": "a whole number", "bool": "true or false",
         "string": "a text string", "tuple": "a list", "list": "a list",
         "dict": "a mapping (key: value)", "dataclass": "a mapping (key: value)",
         "model": "a mapping (key: value)", "model_attributes": "a mapping (key: value)"}


def given(value) -> str:
    """What the file gave, in its own words: ``true``, ``the string '500'``, ``a list``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return repr(value)


def plain_message(error: dict) -> str:
    """A pydantic error's message in plain words ("must be a number (got true)")."""
    kind, ctx = error["type"], error.get("ctx") or {}
    base = kind.removesuffix("_type").removesuffix("_exact")
    if kind.endswith("_type") and base in _KIND:
        return f"must be {_KIND[base]} (got {given(error.get('input'))})"
    if kind == "too_short":
        n = ctx.get("min_length", 1)
        return f"needs at least {n} item{'s' if n != 1 else ''}"
    if kind == "too_long":
        return f"has {_values(ctx.get('actual_length'))}, needs {ctx.get('max_length')}"
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        return "unknown key"
    if kind == "missing":
        return "required field is missing"
    if kind == "finite_number":
        return "must be a finite number (not NaN or infinite)"
    return re.sub(r"^(Input|Value) should (be|have)", r"must \2", error["msg"])


def model_error(error: dict, source: str | None, prefix: str = "") -> ModelError:
    """One pydantic error dict as a :class:`ModelError` naming the file and the field path."""
    loc = tuple(p for p in error["loc"] if p not in _UNION_TAGS
                and not (isinstance(p, str) and INTERNAL_TAG.match(p)))
    full = format_location(((prefix,) if prefix else ()) + loc)
    inner = (error.get("ctx") or {}).get("error")
    if isinstance(inner, ModelError):
        return inner.located(source=source, prefix=full)
    return ModelError(plain_message(error), field=full, source=source)
