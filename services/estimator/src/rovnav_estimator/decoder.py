"""A fast decoder for the estimator's hot message, ``gateway/navmodule`` (up to 3 620/s).

The generic :func:`rovnav.messages.decode` walks the schema per field in Python (35-90 us per
sample on the shared 2-core machine); msgspec's msgpack decoder checks the same fields in C
into a struct derived from :class:`NavModuleSample` (so the two cannot drift), which becomes the
dataclass in one call: about 3 us. The wire stays msgpack and the rules are the generic ones:
numbers for float fields (an integer is taken as a float), exact integers and booleans, lists
for the vectors, required fields present.

Anything msgspec refuses goes through the generic decoder, so a malformed sample gets exactly
the generic :class:`~rovnav.errors.MessageError` (and anything the generic rules accept that
msgspec would not is still accepted). msgspec does not keep undeclared fields: a payload that
carries the one the estimator reads (``mag_body``, a raw magnetometer) takes the generic path
so that it lands in ``extra``; other undeclared fields are dropped on the fast path.
"""

from __future__ import annotations

import dataclasses
import typing

import msgspec
from rovnav.messages import NavModuleSample, decode

__all__ = ["NavModuleDecoder", "wire_struct"]

_MAG_FIELD = b"mag_body"  # the one undeclared field the estimator reads


def wire_struct(cls: type) -> type[msgspec.Struct]:
    """A msgspec struct with the dataclass ``cls``'s fields (but ``extra``), in its order."""
    hints = typing.get_type_hints(cls)
    fields: list[tuple] = []
    for f in dataclasses.fields(cls):
        if f.name == "extra":
            continue
        if f.default is not dataclasses.MISSING:
            fields.append((f.name, hints[f.name], f.default))
        elif f.default_factory is not dataclasses.MISSING:
            fields.append((f.name, hints[f.name], msgspec.field(default_factory=f.default_factory)))
        else:
            fields.append((f.name, hints[f.name]))
    return msgspec.defstruct(f"{cls.__name__}Wire", fields, gc=False)


class NavModuleDecoder:
    """``decode(raw) -> NavModuleSample``; MessageError for a malformed payload."""

    def __init__(self) -> None:
        self._fast = msgspec.msgpack.Decoder(wire_struct(NavModuleSample)).decode
        self._astuple = msgspec.structs.astuple
        self.fallbacks = 0  # payloads that took the generic path (malformed or with mag_body)

    def decode(self, raw: bytes) -> NavModuleSample:
        if _MAG_FIELD not in raw:
            try:
                return NavModuleSample(*self._astuple(self._fast(raw)))
            except (msgspec.DecodeError, msgspec.ValidationError):
                pass
        self.fallbacks += 1
        return decode(NavModuleSample, raw)
