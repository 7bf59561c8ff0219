"""A JSON Schema of each rovnav payload type, for MCAP readers (which key carries which type is
:mod:`rovnav.registry`'s)."""

from __future__ import annotations

import dataclasses
import json
import typing


def schema_name(cls: type) -> str:
    return f"rovnav.messages.{cls.__name__}"


def _json_type(hint: typing.Any) -> dict:
    origin = typing.get_origin(hint)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        options = [_json_type(a) for a in typing.get_args(hint) if a is not type(None)]
        return options[0] if len(options) == 1 else {"anyOf": options}
    if origin in (list, tuple):
        return {"type": "array"}
    if origin is dict or hint is dict:
        return {"type": "object"}
    return {bool: {"type": "boolean"}, int: {"type": "integer"}, float: {"type": "number"},
            str: {"type": "string"}, bytes: {"type": "string", "contentEncoding": "base64"},
            }.get(hint, {})


def json_schema(cls: type) -> bytes:
    """A JSON Schema of the msgpack map (field names and types; units are in the names)."""
    hints = typing.get_type_hints(cls)
    props = {f.name: _json_type(hints[f.name]) for f in dataclasses.fields(cls)
             if f.name != "extra"}
    required = [f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    doc = {"title": schema_name(cls), "description": (cls.__doc__ or "").strip(),
           "type": "object", "properties": props, "required": required}
    return json.dumps(doc, sort_keys=True).encode("utf-8")
