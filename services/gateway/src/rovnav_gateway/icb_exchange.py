"""One step of the gateway's RS-232 side, clock-injected and pure: thrust policy + exchange.

:class:`IcbExchange` joins :class:`ThrustLink` (which command: demand, or neutral when it is
stale) and :class:`IcbCore` (when to write: one command in flight, the latest on each write)
with the rule for a (re)opened port: the first command written is neutral whatever the demand
(it also puts the ICB in computer-control mode). The live link thread (``icb_link.py``) and the
lockstep runner (``lab/lockstep.py``) both call :meth:`IcbExchange.step`, so a lockstep run
flies the same logic as the gateway.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from rovnav.errors import ProtocolError
from rovnav.protocol import rovcom

from rovnav_gateway.icb_core import IcbCore
from rovnav_gateway.thrust_link import Decision, ThrustLink

NEUTRAL_BYTES = rovcom.encode_command(rovcom.NEUTRAL)


class ExchangeStep(NamedTuple):  # immutable, one per step (cheaper than a frozen dataclass)
    """What the shell does now: with ``discard_pending`` reset the port's output and input
    buffers, then write ``write`` (None: nothing to write, a reply is due)."""

    write: bytes | None
    discard_pending: bool
    decision: Decision  # the policy's decision behind ``write`` (None write: this step's)


class IcbExchange:
    """Call :meth:`opened` after each (re)open of the port, then :meth:`step` with the bytes read
    since the previous step. Not thread-safe: the caller serialises it with ``thrust.on_demand``."""

    def __init__(self, thrust: ThrustLink, core: IcbCore | None = None):
        self.thrust = thrust
        self.core = core or IcbCore()
        self.last_written: tuple[Decision, bytes] | None = None
        self.encode_errors = 0
        self._first = True
        # the command holds between demands (a step every few ms, a demand every 0.1 s):
        # encoded once (Command is frozen)
        self._encoded: tuple[rovcom.Command, bytes] | None = None

    def _encode(self, command: rovcom.Command) -> bytes:
        if self._encoded is not None and self._encoded[0] is command:
            return self._encoded[1]
        raw = rovcom.encode_command(command)
        self._encoded = (command, raw)
        return raw

    def opened(self) -> None:
        """The port was (re)opened: forget the exchange in flight; the next write is neutral."""
        self.core.reconnected()
        self._first = True

    def step(self, now_s: float, rx: bytes) -> ExchangeStep:
        """Monotonic ``now_s``; ``rx`` the bytes read since the previous step (may be empty)."""
        decision = self.thrust.decide(now_s)
        if self._first:
            # Neutral first, whatever the demand: it also enters computer-control mode.
            reason = "startup" if decision.reason == "demand" else decision.reason
            decision = Decision(rovcom.NEUTRAL, reason, decision.demand_age_s)
        try:
            command = self._encode(decision.command)
        except ProtocolError:  # ThrustLink refuses NaN, so this means a bug: stay safe
            self.encode_errors += 1
            command, decision = NEUTRAL_BYTES, Decision(rovcom.NEUTRAL, "stale", decision.demand_age_s)
        # A demand's content dates from its receipt; a neutral the gateway chose, from now.
        fresh = decision.reason != "demand" or not math.isfinite(decision.demand_age_s)
        content_s = now_s if fresh else now_s - decision.demand_age_s
        send = self.core.step(now_s, rx, command, content_s)
        if send is None:
            return ExchangeStep(None, False, decision)
        self._first = False
        self.last_written = (decision, send.command)
        return ExchangeStep(send.command, send.discard_pending, decision)

    def shutdown_command(self, now_s: float) -> bytes:
        """The last neutral to write before closing (recorded as reason ``shutdown``); the
        reply, if any, goes to :meth:`shutdown_reply`."""
        age = self.thrust.decide(now_s).demand_age_s
        self.last_written = (Decision(rovcom.NEUTRAL, "shutdown", age), NEUTRAL_BYTES)
        self.core.reconnected()  # whatever was in flight is superseded by this neutral
        self.core.step(now_s, b"", NEUTRAL_BYTES)
        return NEUTRAL_BYTES

    def shutdown_reply(self, now_s: float, rx: bytes) -> None:
        """Feed the answer to the shutdown neutral so the final status reflects it."""
        self.core.receive(now_s, rx)
