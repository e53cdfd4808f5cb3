"""Reading model files: YAML or JSON → validated :class:`Description`, errors with field paths."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import TypeAdapter, ValidationError

from coopdyn.model.description import Description
from coopdyn.model.errors import ModelError, format_location

_ADAPTER = TypeAdapter(Description)
_UNION_TAGS = {"dh-arm", "urdf-arm"}  # discriminator tags pydantic inserts into locations


def read_document(path: str | Path) -> dict[str, Any]:
    """Parse a YAML (``.yaml``/``.yml``) or JSON (``.json``) file into a mapping."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ModelError(f"cannot read the file ({err.strerror or err})", source=str(path)) from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (yaml.YAMLError, json.JSONDecodeError) as err:
        raise ModelError(f"not valid {'JSON' if path.suffix.lower() == '.json' else 'YAML'}: "
                         f"{_one_line(err)}", source=str(path)) from None
    if not isinstance(data, dict):
        raise ModelError("the document must be a mapping of fields", source=str(path))
    return data


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


def resolve_paths(data: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    """Copy of ``data`` with each relative arm ``urdf:`` path made absolute against ``base_dir``."""
    arms = data.get("arms")
    if not isinstance(arms, list):
        return data
    resolved = []
    for arm in arms:
        if isinstance(arm, dict) and isinstance(arm.get("urdf"), str):
            path = Path(arm["urdf"]).expanduser()
            arm = {**arm, "urdf": str(path if path.is_absolute() else (base_dir / path).resolve())}
        resolved.append(arm)
    return {**data, "arms": resolved}


def parse_description(data: Any, *, source: str | None = None, prefix: str = "") -> Description:
    """Validate a mapping into a :class:`Description`; raises :class:`ModelError` naming the field."""
    if isinstance(data, Description):
        return data
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        problems = [model_error(e, source, prefix) for e in err.errors()]
        raise ModelError(problems[0].problem, field=problems[0].field, source=source,
                         more=tuple(problems[1:])) from None


def model_error(error: dict, source: str | None, prefix: str = "") -> ModelError:
    """One pydantic error dict as a :class:`ModelError` naming the file and the field path."""
    loc = tuple(p for p in error["loc"] if p not in _UNION_TAGS)
    inner = (error.get("ctx") or {}).get("error")
    if isinstance(inner, ModelError):
        return inner.located(source=source, prefix=format_location(((prefix,) if prefix else ()) + loc))
    message = error["msg"]
    if error["type"] == "unexpected_keyword_argument":
        message = "unknown key"
    elif error["type"] == "missing":
        message = "required field is missing"
    elif error["type"] == "finite_number":
        message = "must be a finite number (not NaN or infinite)"
    full = format_location(((prefix,) if prefix else ()) + loc)
    return ModelError(message, field=full, source=source)
