"""Typed, layered, validated configuration.

A service declares its settings as a dataclass whose fields are made with :func:`param`, which
records unit, range and help beside the default (the documentation lives where the value is
declared). :func:`load` merges, lowest first: defaults, a TOML file section, environment
variables ``<PREFIX>_<FIELD>`` and explicit overrides (``--set key=value``), then checks every
value once. A bad value raises :class:`ConfigError` naming the key and the allowed range.
:func:`updated` applies a runtime change (an RPC) all-or-nothing.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, TypeVar

from rovnav.errors import ConfigError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

C = TypeVar("C", bound="DataclassInstance")


def param(default: Any, *, unit: str = "", min: float | None = None, max: float | None = None,
          choices: tuple | None = None, help: str = "") -> Any:
    """A config field with its unit, range and description. A float defaulting to NaN is an
    optional setting: NaN (also ``nan`` from text) means unset."""
    unset_nan = isinstance(default, float) and math.isnan(default)
    meta = {"unit": unit, "min": min, "max": max, "choices": choices, "help": help,
            "unset_nan": unset_nan}
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _parse_text(name: str, text: str, hint: Any) -> Any:
    """Turn an env/CLI string into the field's type."""
    try:
        if hint is bool:
            low = text.strip().lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError(text)
        if hint is int:
            return int(text, 0)
        if hint is float:
            return float(text)
        if typing.get_origin(hint) is list:
            (item,) = typing.get_args(hint)
            return [_parse_text(name, p, item) for p in text.split(",") if p.strip()]
    except ValueError as err:
        raise ConfigError(f"{name}: cannot read {text!r} as {getattr(hint, '__name__', hint)}") from err
    return text


def _check(name: str, value: Any, hint: Any, meta: Mapping[str, Any]) -> Any:
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be a number, got {value!r}")
        value = float(value)
        if math.isnan(value) and meta.get("unset_nan"):
            return value  # unset
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be finite, got {value!r}")
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} must be an integer, got {value!r}")
    elif hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false, got {value!r}")
    elif hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} must be a string, got {value!r}")
    elif typing.get_origin(hint) is list:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name} must be a list, got {value!r}")
        (item,) = typing.get_args(hint)
        return [_check(f"{name}[{i}]", v, item, meta) for i, v in enumerate(value)]
    lo, hi, choices = meta.get("min"), meta.get("max"), meta.get("choices")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if choices is not None and value not in choices:
        raise ConfigError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        rng = f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]{unit}"
        raise ConfigError(f"{name} must be in {rng}, got {value!r}")
    return value


def build(cls: type[C], values: Mapping[str, Any]) -> C:
    """Check ``values`` against ``cls`` (unknown keys refused) and build it."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ConfigError(f"unknown setting(s) {', '.join(unknown)}; known: {', '.join(fields)}")
    checked = {k: _check(k, v, hints[k], fields[k].metadata) for k, v in values.items()}
    obj = cls(**checked)
    post = getattr(obj, "check", None)
    if callable(post):
        post()  # cross-field rules; raises ConfigError
    return obj


def load(cls: type[C], *, file: str | Path | None = None, section: str | None = None,
         env_prefix: str | None = None, env: Mapping[str, str] | None = None,
         overrides: Mapping[str, Any] | None = None) -> C:
    """Defaults < TOML file [section] < environment < overrides, checked once."""
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    if file is not None:
        try:
            with open(file, "rb") as fh:
                data = tomllib.load(fh)
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise ConfigError(f"cannot read config file {file}: {err}") from err
        if section:
            data = data.get(section, {})
        if not isinstance(data, dict):
            raise ConfigError(f"config section [{section}] must be a table")
        values.update(data)
    if env_prefix:
        env = os.environ if env is None else env
        for f in dataclasses.fields(cls):
            text = env.get(f"{env_prefix}_{f.name}".upper())
            if text is not None:
                values[f.name] = _parse_text(f.name, text, hints[f.name])
    for key, value in (overrides or {}).items():
        if isinstance(value, str) and key in hints and hints[key] is not str:
            value = _parse_text(key, value, hints[key])
        values[key] = value
    return build(cls, values)


def parse_set_args(items: list[str] | None) -> dict[str, str]:
    """``["a=1", "b=x"]`` from repeated ``--set`` flags into a map of strings."""
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set takes KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def updated(obj: C, changes: Mapping[str, Any]) -> C:
    """A copy of ``obj`` with ``changes`` applied, all checked; ``obj`` is left untouched."""
    values = dataclasses.asdict(obj)
    values.update(changes)
    return build(type(obj), values)


def as_dict(obj: Any) -> dict:
    return dataclasses.asdict(obj)
