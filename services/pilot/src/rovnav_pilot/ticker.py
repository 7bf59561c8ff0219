"""The pilot's control cadence, clock-injected: when to step, what to publish, how to stop.

The live shell (:class:`rovnav_pilot.node.PilotNode`) and the lab's lockstep runner drive the
same :class:`PilotTicker`, so both fly the pilot at the same rate with the same rules:

- steps fall on a fixed grid (``next_s += period_s``), so the rate does not drift with the
  time a step takes;
- after a stall longer than one period (a paused process, a loaded machine) the grid restarts
  at the present instead of bursting to catch up: the missed steps are dropped, not replayed;
- every step's demand is published; the status only every ``status_every``-th step;
- stopping disarms, switches the pilot to ``idle`` and yields one last, neutral demand.

``now_s`` is the pilot's monotonic clock (receipt clock live, simulation time in lockstep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav.messages import PilotStatus, ThrusterDemand

from rovnav_pilot.pilot import Pilot

CONTROL_RATE_HZ = 20.0
STATUS_RATE_HZ = 5.0


@dataclass(frozen=True)
class Tick:
    """One control step's outputs. ``publish_status`` says whether this step's status goes out
    (the demand always does)."""

    demand: ThrusterDemand
    status: PilotStatus
    publish_status: bool


class PilotTicker:
    """Steps one :class:`Pilot` at ``rate_hz`` and decimates its status to ``status_rate_hz``."""

    def __init__(self, pilot: Pilot, rate_hz: float = CONTROL_RATE_HZ,
                 status_rate_hz: float = STATUS_RATE_HZ):
        for name, value in (("rate_hz", rate_hz), ("status_rate_hz", status_rate_hz)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if status_rate_hz > rate_hz:
            raise ValueError(f"status_rate_hz ({status_rate_hz:g}) must not exceed rate_hz ({rate_hz:g})")
        self.pilot = pilot
        self.period_s = 1.0 / rate_hz
        self.status_every = max(1, round(rate_hz / status_rate_hz))
        self.steps = 0
        self.steps_skipped = 0  # grid slots dropped after stalls (never replayed)
        self.next_s: float | None = None  # the next step's time on the grid; None: step at once

    def start(self, now_s: float) -> None:
        """Put the grid's origin at ``now_s`` (the first step falls there)."""
        self.next_s = now_s

    def due(self, now_s: float) -> bool:
        """True when a step is due at ``now_s`` (always before the first step)."""
        return self.delay_s(now_s) <= 0.0

    def delay_s(self, now_s: float) -> float:
        """Seconds until the next step is due (<= 0: now). Applies the catch-up rule: more
        than one period behind, the grid restarts at ``now_s``."""
        if self.next_s is None:
            return 0.0
        behind_s = now_s - self.next_s
        if behind_s > self.period_s:
            self.steps_skipped += int(behind_s / self.period_s + 1e-9)
            self.next_s = now_s
        return self.next_s - now_s

    def tick(self, now_s: float) -> Tick:
        """Step the pilot at ``now_s`` and move the grid on by one period."""
        demand, status = self.pilot.step(now_s)
        publish_status = self.steps % self.status_every == 0
        self.steps += 1
        self.next_s = (now_s if self.next_s is None else self.next_s) + self.period_s
        return Tick(demand, status, publish_status)

    def stop(self, now_s: float) -> Tick:
        """Switch the pilot to ``idle`` and return its last (neutral) demand and status, both to
        be published: subscribers see the stop rather than a silence."""
        self.pilot.set_mode("idle", now_s)
        self.pilot.disarm("pilot stopping", now_s)
        demand, status = self.pilot.step(now_s)
        self.steps += 1
        return Tick(demand, status, True)
