"""A JSON Schema of each rovnav payload type in its JSON form (:mod:`rovnav_recorder.jsonform`),
for MCAP readers such as Foxglove (which key carries which type is :mod:`rovnav.registry`'s).

Floats may be ``null`` (a non-finite value, named in ``_restore``); bytes are base64 strings.
"""

from __future__ import annotations

import dataclasses
import json
import typing

from rovnav_recorder.jsonform import RESTORE

SCHEMA_ENCODING = "jsonschema"
_NUMBER = {"type": ["number", "null"]}  # null: inf, -inf or nan, named in _restore

RESTORE_SCHEMA = {
    "type": "object",
    "description": "where the JSON form differs from the msgpack payload: bytes as base64 "
                   "and non-finite floats as null, named by JSON Pointer",
    "properties": {
        "bytes": {"type": "array", "items": {"type": "string"}},
        "nonfinite": {"type": "object",
                      "additionalProperties": {"enum": ["inf", "-inf", "nan"]}},
    },
}


def schema_name(cls: type) -> str:
    return f"rovnav.messages.{cls.__name__}"


def _json_type(hint: typing.Any) -> dict:
    origin = typing.get_origin(hint)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        args = typing.get_args(hint)
        options = [_json_type(a) for a in args if a is not type(None)]
        if type(None) in args:
            options.append({"type": "null"})
        return options[0] if len(options) == 1 else {"anyOf": options}
    if origin in (list, tuple):
        args = typing.get_args(hint)
        return {"type": "array", **({"items": _json_type(args[0])} if args else {})}
    if origin is dict or hint is dict:
        return {"type": "object"}
    scalars: dict[typing.Any, dict] = {
        bool: {"type": "boolean"}, int: {"type": "integer"}, float: dict(_NUMBER),
        str: {"type": "string"}, bytes: {"type": "string", "contentEncoding": "base64"}}
    return scalars.get(hint, {})


def schema_doc(cls: type) -> dict:
    """The JSON Schema (as a dict) of the JSON form of ``cls``'s msgpack map."""
    hints = typing.get_type_hints(cls)
    props = {f.name: _json_type(hints[f.name]) for f in dataclasses.fields(cls)
             if f.name != "extra"}
    props[RESTORE] = RESTORE_SCHEMA
    required = [f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    return {"title": schema_name(cls), "description": (cls.__doc__ or "").strip(),
            "type": "object", "properties": props, "required": required}


def json_schema(cls: type) -> bytes:
    return json.dumps(schema_doc(cls), sort_keys=True).encode("utf-8")
