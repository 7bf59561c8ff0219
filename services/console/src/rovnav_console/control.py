"""One pilot in control: who may command the vehicle among all consoles (pure, clock-injected).

Any number of people may watch; one operator session at a time holds control and only that
session's commands go through (a stop, mode idle, is never refused). An operator takes control
explicitly, or by commanding while nobody holds it; taking it from another operator is allowed
(the one who had it may have walked away) and is announced to everyone. The holder releases it,
logs out, or loses it when its console's process dies.

Several console processes may serve one vehicle. Each keeps a :class:`ControlBoard` and announces
its changes on ``rov/<v>/console/control`` (:class:`rovnav.messages.ConsoleControl`); the holding
console repeats the announcement every second so a console that starts later learns it. The
newest take wins (``since_t``, then the console id, so two consoles resolve a simultaneous take
the same way). A console's liveliness token tells the others when it is gone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

from rovnav.messages import ConsoleControl

# Commands any operator may send without holding control: stopping is never refused.
STOP_COMMANDS: tuple[tuple[str, str, dict], ...] = (
    ("pilot", "mode", {"mode": "idle"}),
    ("pilot", "disarm", {}),
)


def is_stop(service: str, name: str, body: dict | None) -> bool:
    """A command that only stops: IDLE, disarm, or neutral manual thrust (lights as they are)."""
    if service == "pilot" and name == "manual" and isinstance(body, dict):
        return set(body) <= {"surge", "yaw", "heave", "lights"} and \
            all(body.get(k) == 0 and not isinstance(body.get(k), bool) for k in ("surge", "yaw", "heave"))
    return any(service == s and name == n and (body or {}) == b for s, n, b in STOP_COMMANDS)


@dataclass(frozen=True)
class Holder:
    console: str  # console instance id
    session: str  # public session id on that console
    name: str  # shown to everyone
    since_t: float  # wall time of the take

    def as_dict(self) -> dict:
        return {"console": self.console, "session": self.session, "name": self.name,
                "since_t": self.since_t}


@dataclass(frozen=True)
class Change:
    """What a browser is told: the holder now, the one before, and why it changed."""

    holder: Holder | None
    previous: Holder | None
    reason: str  # take | release | gone

    def as_event(self) -> dict:
        return {"type": "control", "holder": self.holder.as_dict() if self.holder else None,
                "previous": self.previous.as_dict() if self.previous else None,
                "reason": self.reason}


class ControlBoard:
    """Control of one vehicle as this console sees it. Not thread-safe: the caller locks."""

    def __init__(self, console_id: str, clock: Callable[[], float] = time.time):
        if not console_id:
            raise ValueError("console id must not be empty")
        self.console_id = console_id
        self._clock = clock
        self.holder: Holder | None = None
        self._released_t = -1e18  # the newest release seen: older takes are stale

    def holds(self, session: str | None) -> bool:
        h = self.holder
        return session is not None and h is not None and h.console == self.console_id \
            and h.session == session

    def take(self, session: str, name: str) -> Change | None:
        """``session`` (on this console) takes control; None if it already holds it."""
        if self.holds(session):
            return None
        since = max(self._clock(), (self.holder.since_t if self.holder else -1e18) + 1e-6,
                    self._released_t + 1e-6)
        return self._set(Holder(self.console_id, session, name, since), "take")

    def release(self, session: str | None) -> Change | None:
        """``session`` gives control up; None if it did not hold it."""
        if not self.holds(session):
            return None
        self._released_t = max(self._clock(), self.holder.since_t + 1e-6)  # type: ignore[union-attr]
        return self._set(None, "release")

    def on_announcement(self, msg: ConsoleControl) -> Change | None:
        """Another console's announcement; the change it makes here, if any."""
        if msg.console == self.console_id:
            return None  # our own, echoed back
        if msg.holder_console:
            new = Holder(msg.holder_console, msg.holder_session, msg.holder_name, msg.since_t)
            if self.holder == new or msg.since_t <= self._released_t:
                return None
            if self.holder is not None and (msg.since_t, msg.holder_console) <= \
                    (self.holder.since_t, self.holder.console):
                return None  # an older take than what we know
            return self._set(new, "take")
        # a release: only the holder's own console releases it, and only a take it has seen
        h = self.holder
        if h is None or h.console != msg.console or msg.since_t < h.since_t:
            return None
        self._released_t = max(self._released_t, msg.since_t)
        return self._set(None, "release")

    def on_console_gone(self, console_id: str) -> Change | None:
        """``console_id``'s process has gone: its operator no longer holds control."""
        if self.holder is None or self.holder.console != console_id or console_id == self.console_id:
            return None
        self._released_t = max(self._released_t, self.holder.since_t)
        return self._set(None, "gone")

    def announcement(self, seq: int, reason: str) -> ConsoleControl:
        h = self.holder
        return ConsoleControl(
            t=self._clock(), seq=seq, console=self.console_id,
            holder_console=h.console if h else "", holder_session=h.session if h else "",
            holder_name=h.name if h else "", since_t=h.since_t if h else self._released_t,
            reason=reason)

    def snapshot(self) -> dict:
        return {"holder": self.holder.as_dict() if self.holder else None, "console": self.console_id}

    def _set(self, holder: Holder | None, reason: str) -> Change:
        change = Change(holder, self.holder, reason)
        self.holder = holder
        return change
