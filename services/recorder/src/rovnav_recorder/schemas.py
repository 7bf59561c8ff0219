"""Which rovnav payload type a key carries, and a JSON Schema describing it for MCAP readers."""

from __future__ import annotations

import dataclasses
import json
import re
import typing

from rovnav import messages

# Key suffix after ``rov/<vehicle>/`` -> schema class (see docs/api.md).
_BY_SUFFIX: tuple[tuple[re.Pattern[str], type], ...] = (
    (re.compile(r"^gateway/navmodule$"), messages.NavModuleSample),
    (re.compile(r"^gateway/navmodule_ack$"), messages.NavModuleAck),
    (re.compile(r"^gateway/icb$"), messages.IcbStatus),
    (re.compile(r"^gateway/thrusters$"), messages.ThrustersWritten),
    (re.compile(r"^estimator/state$"), messages.EstimatorState),
    (re.compile(r"^pilot/status$"), messages.PilotStatus),
    (re.compile(r"^pilot/thrusters$"), messages.ThrusterDemand),
    (re.compile(r"^sim/truth$"), messages.SimTruth),
    (re.compile(r"^dvl/velocity$"), messages.DvlVelocity),
    (re.compile(r"^usbl/fix$"), messages.UsblFix),
    (re.compile(r"^tracker/position$"), messages.TrackerPosition),
    (re.compile(r"^video/[^/]+/jpeg$"), messages.VideoFrame),
    (re.compile(r"^video/status$"), messages.VideoStatus),
)


def schema_class(key: str) -> type | None:
    """The payload dataclass of ``key`` (``rov/<v>/...``), or None for a key rovnav does not
    define (third-party samples are recorded too, without a schema)."""
    parts = key.split("/", 2)
    if len(parts) < 3 or parts[0] != "rov":
        return None
    for pattern, cls in _BY_SUFFIX:
        if pattern.match(parts[2]):
            return cls
    return None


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
