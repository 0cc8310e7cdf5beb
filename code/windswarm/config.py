"""Configuration profiles (:mod:`windswarm.config`)
===================================================

A profile is a YAML file (``config/smoke.yaml``, ``config/default.yaml``,
``config/paper.yaml``) with one mapping per stage (``wind``, ``swarm``, ``train``,
``evaluation``) plus a few top-level keys. Each stage's keys are described by a
JSON-Schema fragment ``config/schema/<section>.yaml`` that gives every key a type,
a description with units and a default. :func:`load_config` validates a profile
against the assembled schema, so an unknown or mistyped key is an error naming it,
and fills in the defaults.

Each stage reads its section into its own typed dataclass with :func:`section`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any, TypeVar

import jsonschema
import yaml

PROJECT_ROOT = Path(__file__).resolve().parents[2]
CONFIG_DIR = PROJECT_ROOT / "config"
SCHEMA_DIR = CONFIG_DIR / "schema"

T = TypeVar("T")


class ConfigError(ValueError):
    """A profile that does not match the schema; the message names the key at fault."""


def load_schema(schema_dir: Path = SCHEMA_DIR) -> dict[str, Any]:
    """Assemble the profile schema from ``top.yaml`` and one fragment per section."""
    top = yaml.safe_load((schema_dir / "top.yaml").read_text())
    for fragment in sorted(schema_dir.glob("*.yaml")):
        if fragment.stem == "top":
            continue
        top["properties"][fragment.stem] = yaml.safe_load(fragment.read_text())
    return top


def _fill_defaults(schema: dict[str, Any], value: dict[str, Any]) -> dict[str, Any]:
    out = dict(value)
    for key, sub in schema.get("properties", {}).items():
        if sub.get("type") == "object" and "properties" in sub:
            out[key] = _fill_defaults(sub, out.get(key) or {})
        elif key not in out and "default" in sub:
            out[key] = sub["default"]
    return out


def _is_integer(checker, instance) -> bool:
    # JSON Schema counts 9.0 as an integer; the code then fails on range(9.0) naming no
    # key, so here an integer key takes an int only (a bool is no integer either)
    return isinstance(instance, int) and not isinstance(instance, bool)


_Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("integer", _is_integer),
)


def _float_for_integer(err: jsonschema.ValidationError) -> bool:
    """Whether ``err`` is an integer key given a whole float (``n: 9.0``)."""
    types = err.validator_value if err.validator == "type" else ()
    types = [types] if isinstance(types, str) else list(types)
    return (
        "integer" in types
        and isinstance(err.instance, float)
        and err.instance == err.instance  # not NaN
        and abs(err.instance) != float("inf")
        and err.instance.is_integer()
    )


def validate_config(config: dict[str, Any], source: str = "<config>") -> dict[str, Any]:
    """Validate ``config`` against the schema and return it with defaults filled in.

    Raises
    ------
    ConfigError
        Naming the file and the dotted key at fault, e.g. ``swarm.k: -1 is less than 1``.
    """
    schema = load_schema()
    validator = _Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        lines = []
        for err in errors:
            key = ".".join(str(p) for p in err.absolute_path) or "<top level>"
            if err.validator == "additionalProperties":
                extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
                where = f"{key}." if err.absolute_path else ""
                lines.append(f"unknown key(s) {', '.join(where + e for e in extra)}")
            elif _float_for_integer(err):
                lines.append(
                    f"{key}: {err.instance!r} is a float where an integer is needed; "
                    f"write {int(err.instance)}"
                )
            else:
                lines.append(f"{key}: {err.message}")
        raise ConfigError(f"{source}: invalid configuration:\n  " + "\n  ".join(lines))
    return _fill_defaults(schema, config)


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML profile, validate it and fill in the defaults."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: configuration file not found")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if raw is None or raw == {}:
        # an empty file would otherwise run as the schema's defaults, unannounced
        raise ConfigError(
            f"{path}: the profile is empty (no key, or comments only); write its sections, "
            "e.g. starting from a copy of config/smoke.yaml"
        )
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: a profile must be a mapping of sections")
    return validate_config(raw, source=str(path))


def section(config: dict[str, Any], name: str, cls: type[T]) -> T:
    """Build the typed dataclass ``cls`` from section ``name`` of a validated config.

    Top-level keys that the dataclass also declares (``seed``, ``device``) are passed
    down unless the section sets them itself.
    """
    values = dict(config.get(name, {}))
    fields = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in ("seed", "device"):
        if key in fields and key not in values and key in config:
            values[key] = config[key]
    unknown = set(values) - fields
    if unknown:
        raise ConfigError(f"section {name!r}: keys {sorted(unknown)} are not fields of {cls}")
    return cls(**values)


def config_digest(config: dict[str, Any]) -> str:
    """sha256 of a config's canonical JSON form (for sidecars and cache keys)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
