"""The ``sim/fault`` RPC's request, checked (pure): how much noise to put on which link.

``{"can_garbage_lines": N, "can_bad_frames": N, "icb_garbage_bytes": N}``, any subset, each a
non-negative integer up to :data:`MAX_COUNT`. The live shell (``live.py``) does the injecting.
"""

from __future__ import annotations

from typing import Any

from rovnav.errors import RequestError

FAULT_FIELDS = ("can_garbage_lines", "can_bad_frames", "icb_garbage_bytes")
MAX_COUNT = 10000  # enough to bury a link for seconds; bounded so a typo cannot stall the sim


def parse_fault_request(request: Any) -> dict[str, int]:
    """The counts asked for (missing fields: 0). RequestError names the first bad field."""
    if request is None:
        raise RequestError(f"fault needs at least one of {', '.join(FAULT_FIELDS)}")
    if not isinstance(request, dict):
        raise RequestError(f"fault request must be a map, got {type(request).__name__}")
    unknown = sorted(str(k) for k in set(request) - set(FAULT_FIELDS))
    if unknown:
        raise RequestError(f"unknown fault field(s) {', '.join(unknown)}; known: "
                           f"{', '.join(FAULT_FIELDS)}")
    if not request:
        raise RequestError(f"fault needs at least one of {', '.join(FAULT_FIELDS)}")
    counts = {name: 0 for name in FAULT_FIELDS}
    for name, value in request.items():
        if isinstance(value, bool) or not isinstance(value, int):
            raise RequestError(f"{name} must be an integer, got {value!r}")
        if not 0 <= value <= MAX_COUNT:
            raise RequestError(f"{name} must be in [0, {MAX_COUNT}], got {value}")
        counts[name] = value
    return counts
