"""Which thruster command goes on the RS-232 wire: the fail-safe policy, clock-injected.

Demands arrive in force terms and are mapped to direction bits by the vehicle's
:class:`~rovnav_gateway.thrust_map.ThrustMap`, so a :class:`Decision`'s ``command`` is what goes
on the wire (``rovnav.protocol.rovcom`` terms).

Times are the gateway's own monotonic clock (seconds) at *receipt*, never the sender's ``t``,
so a publisher with a wrong clock cannot keep the thrusters running.

Arming (ArduSub's rule): a demand moves the thrusters only if it says ``armed``; any other
demand, whatever thrust it asks for, is written as zero thrust (its lights kept) with reason
``disarmed``. So neither a pilot that is disarmed nor a sample forged without the pilot's arming
can turn a propeller.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from rovnav.messages import ThrusterDemand
from rovnav.protocol import rovcom
from rovnav.vehicle import load_vehicle

from rovnav_gateway.thrust_map import ThrustMap

STALE_AFTER_S = 0.5
REASONS = ("demand", "disarmed", "stale", "startup", "shutdown")


class Decision(NamedTuple):  # immutable; one per exchange step (cheaper than a frozen dataclass)
    command: rovcom.Command  # direction-bit terms, ready for rovcom.encode_command
    reason: str  # demand | disarmed | stale | startup | shutdown
    demand_age_s: float  # since the last good demand arrived; inf before the first


def _in_range(value: object, lo: float, hi: float) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and lo <= value <= hi)


class ThrustLink:
    """Holds the latest good :class:`ThrusterDemand` and decides each exchange's command."""

    def __init__(self, stale_after_s: float = STALE_AFTER_S, thrust_map: ThrustMap | None = None):
        """``thrust_map`` defaults to the default vehicle file's (``rovnav.vehicle``)."""
        if not (math.isfinite(stale_after_s) and stale_after_s > 0):
            raise ValueError(f"stale_after_s must be > 0, got {stale_after_s!r}")
        self.stale_after_s = stale_after_s
        self.thrust_map = thrust_map if thrust_map is not None else ThrustMap(load_vehicle())
        self.demands_accepted = 0
        self.demands_refused = 0
        self._command: rovcom.Command | None = None
        self._received_s: float | None = None
        self._armed = False
        self._shutdown = False

    def on_demand(self, demand: ThrusterDemand, now_s: float) -> bool:
        """Take a demand received at ``now_s``; False (counted) if NaN/inf or out of range,
        in which case the previous good demand stays in force."""
        ok = (_in_range(demand.port, -1.0, 1.0) and _in_range(demand.starboard, -1.0, 1.0)
              and _in_range(demand.vertical, -1.0, 1.0) and _in_range(demand.lights, 0.0, 1.0))
        if not ok:
            self.demands_refused += 1
            return False
        self._armed = getattr(demand, "armed", False) is True
        thrust = (float(demand.port), float(demand.starboard), float(demand.vertical)) \
            if self._armed else (0.0, 0.0, 0.0)
        self._command = self.thrust_map.to_wire(*thrust, float(demand.lights))
        self._received_s = now_s
        self.demands_accepted += 1
        return True

    def shutdown(self) -> None:
        """From now on every decision is neutral with reason ``shutdown``."""
        self._shutdown = True

    def decide(self, now_s: float) -> Decision:
        """The command for an exchange starting at ``now_s``."""
        age = math.inf if self._received_s is None else max(0.0, now_s - self._received_s)
        if self._shutdown:
            return Decision(rovcom.NEUTRAL, "shutdown", age)
        if self._command is None:
            return Decision(rovcom.NEUTRAL, "startup", age)
        if age > self.stale_after_s:
            return Decision(rovcom.NEUTRAL, "stale", age)
        return Decision(self._command, "demand" if self._armed else "disarmed", age)

    def counters(self) -> dict:
        return {"demands_accepted": self.demands_accepted, "demands_refused": self.demands_refused,
                "vehicle_file": self.thrust_map.vehicle.path}
