"""Motor test (as QGroundControl's and Cockpit's): one thruster alone, bounded, for a while. Pure.

The request is checked here; :class:`rovnav_pilot.pilot.Pilot` runs it in the ``motor_test``
mode, refusing it unless IDLE, so the pilot stays the only writer of ``pilot/thrusters``.

Bounds: ``thrust`` in [-0.5, 0.5] of full force (half of the 11 N the Pro 3's horizontals give
together, enough to see and hear each thruster turn without driving the vehicle off the bench or
far across a tank); ``seconds`` in (0, 5] (long enough to read the heading change, short enough
that a thruster turning the wrong way cannot carry the vehicle far).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rovnav.errors import RequestError

THRUSTERS = ("port", "starboard", "vertical")
THRUST_LIMIT = 0.5
MAX_SECONDS = 5.0


@dataclass(frozen=True)
class MotorTestRequest:
    thruster: str
    thrust: float  # normalized force: +forward (port, starboard) or +down (vertical)
    seconds: float

    def demand(self) -> tuple[float, float, float]:
        """(port, starboard, vertical) with only the tested thruster running."""
        port, starboard, vertical = (self.thrust if name == self.thruster else 0.0 for name in THRUSTERS)
        return port, starboard, vertical


def request_from(request: Any) -> MotorTestRequest:
    """Check an RPC request map; RequestError names the bad field and its bound."""
    if not isinstance(request, dict):
        raise RequestError("motor_test needs {thruster: port|starboard|vertical, thrust, seconds}")
    unknown = sorted(set(request) - {"thruster", "thrust", "seconds"})
    if unknown:
        raise RequestError(f"motor_test: unknown field(s) {', '.join(unknown)}")
    thruster = request.get("thruster")
    if thruster not in THRUSTERS:
        raise RequestError(f"thruster must be one of {', '.join(THRUSTERS)}, got {thruster!r}")
    thrust, seconds = _finite(request, "thrust"), _finite(request, "seconds")
    if not -THRUST_LIMIT <= thrust <= THRUST_LIMIT:
        raise RequestError(f"thrust must be in [-{THRUST_LIMIT:g}, {THRUST_LIMIT:g}], got {thrust!r}",
                           {"result": "out_of_range"})
    if not 0.0 < seconds <= MAX_SECONDS:
        raise RequestError(f"seconds must be in (0, {MAX_SECONDS:g}], got {seconds!r}",
                           {"result": "out_of_range"})
    return MotorTestRequest(thruster, thrust, seconds)


def _finite(request: dict, name: str) -> float:
    value = request.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{name} must be a finite number, got {value!r}")
    return float(value)


class MotorTestRun:
    """One running test: started at ``start_s``; ``outcome`` is set when it ends. ``test_id``
    counts the pilot's tests, so a client can tell its own test's end from an earlier one's."""

    def __init__(self, request: MotorTestRequest, start_s: float, test_id: int = 1):
        self.request, self.start_s, self.test_id = request, start_s, test_id
        self.end_s = start_s + request.seconds
        self.ran_s = 0.0
        self.outcome = ""  # "" while running, then "done" or "aborted: <why>"

    def remaining_s(self, now_s: float) -> float:
        return max(0.0, self.end_s - now_s)

    def finish(self, now_s: float, outcome: str) -> None:
        if not self.outcome:
            self.ran_s = min(self.request.seconds, max(0.0, now_s - self.start_s))
            self.outcome = outcome

    def as_dict(self, now_s: float) -> dict:
        r = self.request
        return {"id": self.test_id, "thruster": r.thruster, "thrust": r.thrust, "seconds": r.seconds,
                "remaining_s": 0.0 if self.outcome else self.remaining_s(now_s),
                "ran_s": self.ran_s if self.outcome else max(0.0, now_s - self.start_s),
                "running": not self.outcome, "outcome": self.outcome}
