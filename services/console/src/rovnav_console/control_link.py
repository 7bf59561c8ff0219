"""The Zenoh side of control: one :class:`~control.ControlBoard` shared by this console's browsers
and kept in step with the other consoles of the vehicle.

- announcements on ``rov/<v>/console/control`` (every change, and every ``repeat_s`` while one of
  this console's operators holds control, so a console that starts later learns it);
- a liveliness token ``rov/<v>/@console/<console id>`` per console process: when a holder's
  token goes, the others free control;
- every change is broadcast to this console's browsers as a ``control`` event.
"""

from __future__ import annotations

import logging
import os
import secrets
import socket
import threading
from typing import Any, Callable

import zenoh

from rovnav.errors import MessageError
from rovnav.keys import VehicleKeys
from rovnav.messages import ConsoleControl, decode, encode

from rovnav_console.control import Change, ControlBoard, is_stop

log = logging.getLogger("rovnav.console.control")


def new_console_id() -> str:
    """A unique, readable id for this console process: host, pid and a random tail."""
    host = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname())[:24] or "host"
    return f"{host}-{os.getpid()}-{secrets.token_hex(2)}"


def control_key(vehicle: str) -> str:
    return f"{VehicleKeys(vehicle).prefix}/console/control"


def instance_key(vehicle: str, console_id: str = "*") -> str:
    return f"{VehicleKeys(vehicle).prefix}/@console/{console_id}"


class ControlLink:
    def __init__(self, session: zenoh.Session, vehicle: str, broadcast: Callable[[dict], None],
                 console_id: str | None = None, repeat_s: float = 1.0):
        self.session = session
        self.vehicle = vehicle
        self.board = ControlBoard(console_id or new_console_id())
        self._broadcast = broadcast
        self.repeat_s = repeat_s
        self._lock = threading.Lock()
        self._seq = 0
        self._declared: list[Any] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._repeat, name="console-control", daemon=True)
        self.dropped = 0

    @property
    def console_id(self) -> str:
        return self.board.console_id

    # --- lifetime ------------------------------------------------------------------------
    def start(self) -> ControlLink:
        key = control_key(self.vehicle)
        self._declared.append(self.session.declare_subscriber(key, self._on_sample))
        self._declared.append(self.session.liveliness().declare_token(
            instance_key(self.vehicle, self.console_id)))
        self._declared.append(self.session.liveliness().declare_subscriber(
            instance_key(self.vehicle), self._on_token, history=True))
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        with self._lock:
            if self.board.holder is not None and self.board.holder.console == self.console_id:
                change = self.board.release(self.board.holder.session)
                if change is not None:
                    self._announce("release")
        for item in reversed(self._declared):
            try:
                item.undeclare()
            except zenoh.ZError as err:
                log.debug("undeclare failed: %s", err)
        self._declared.clear()

    # --- what the HTTP side asks ---------------------------------------------------------
    def snapshot(self) -> dict:
        with self._lock:
            return self.board.snapshot()

    def may_command(self, session: str | None, name: str, service: str, rpc: str,
                    body: dict | None) -> str | None:
        """None if ``session`` may send this command (taking control if nobody holds it), else
        why not."""
        if session is None:
            return "operator login required to send commands"
        if is_stop(service, rpc, body):
            return None
        with self._lock:
            h = self.board.holder
            if h is None:
                self._apply(self.board.take(session, name))
                return None
            if self.board.holds(session):
                return None
            return f"{h.name} is in control: take control to command"

    def take(self, session: str, name: str) -> dict:
        with self._lock:
            self._apply(self.board.take(session, name))
            return self.board.snapshot()

    def release(self, session: str | None) -> dict:
        with self._lock:
            self._apply(self.board.release(session))
            return self.board.snapshot()

    # --- internals -----------------------------------------------------------------------
    def _apply(self, change: Change | None, announce: bool = True) -> None:
        if change is None:
            return
        log.info("control: %s (%s, was %s)", change.holder.name if change.holder else "nobody",
                 change.reason, change.previous.name if change.previous else "nobody")
        if announce:
            self._announce(change.reason)
        self._broadcast(change.as_event())

    def _announce(self, reason: str) -> None:
        self._seq += 1
        try:
            self.session.put(control_key(self.vehicle),
                             encode(self.board.announcement(self._seq, reason)))
        except zenoh.ZError as err:  # a closing session: the others learn from liveliness
            log.warning("cannot announce control: %s", err)

    def _repeat(self) -> None:
        while not self._stop.wait(self.repeat_s):
            with self._lock:
                h = self.board.holder
                if h is not None and h.console == self.console_id:
                    self._announce("held")

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            msg = decode(ConsoleControl, sample.payload.to_bytes())
        except MessageError as err:
            self.dropped += 1
            log.warning("dropped control announcement: %s", err)
            return
        with self._lock:
            self._apply(self.board.on_announcement(msg), announce=False)

    def _on_token(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.DELETE:
            return
        console_id = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            self._apply(self.board.on_console_gone(console_id), announce=False)
