"""The CAN side of the gateway: a receive thread around python-can and the ack matcher.

The bus comes from ``can.Bus(**overrides)``: only the flags given on the command line are
passed, so python-can's own configuration (``CAN_INTERFACE``/``CAN_CHANNEL``/``CAN_BITRATE``,
``~/.canrc``, ``can.ini``) decides the rest. A failing bus (adapter unplugged, TCP device
gone) is logged and reopened; the thread never exits until stopped.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any, Callable

import can

from rovnav.errors import ConfigError, LinkError
from rovnav.messages import NavModuleAck, NavModuleSample

from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_gateway.slcan_bus import open_bus

RECV_TIMEOUT_S = 0.2
MAX_GARBLED_IN_A_ROW = 1000  # then the link is reopened: it carries nothing but garbage
RETRY_S = 1.0


def bus_overrides(interface: str | None, channel: str | None, bitrate: int | None,
                  options: list[str] | None = None) -> dict:
    """``can.Bus`` keyword arguments for the flags that were given (none: python-can config).

    ``options`` are extra ``KEY=VALUE`` backend arguments (``sleep_after_open=0`` for slcan,
    ``fd=true``...); values that read as int, float or true/false are converted. ConfigError
    for an item without ``=``.
    """
    out: dict[str, Any] = {}
    if interface:
        out["interface"] = interface
    if channel:
        out["channel"] = channel
    if bitrate:
        out["bitrate"] = bitrate
    for item in options or []:
        key, sep, text = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise ConfigError(f"--can-option takes KEY=VALUE, got {item!r}")
        out[key.strip()] = _option_value(text.strip())
    return out


def _option_value(text: str) -> Any:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


class AckWaiter:
    """Matches MSG_ACK frames to the command that is waiting for them, by token and command."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._next_token = 0
        self._pending: dict[tuple[int, str], tuple[threading.Event, list]] = {}

    def expect(self, command: str) -> int:
        """A fresh token (0..255) registered for ``command``."""
        with self._lock:
            for _ in range(256):
                token = self._next_token
                self._next_token = (self._next_token + 1) & 0xFF
                if (token, command) not in self._pending:
                    self._pending[(token, command)] = (threading.Event(), [])
                    return token
        raise LinkError("256 navigation-module commands are already waiting for an ack")

    def deliver(self, ack: NavModuleAck) -> bool:
        with self._lock:
            entry = self._pending.get((ack.token, ack.command))
        if entry is None:
            return False
        entry[1].append(ack)
        entry[0].set()
        return True

    def wait(self, token: int, command: str, timeout_s: float) -> NavModuleAck | None:
        with self._lock:
            entry = self._pending.get((token, command))
        try:
            if entry is None or not entry[0].wait(timeout_s):
                return None
            return entry[1][0]
        finally:
            self.cancel(token, command)

    def cancel(self, token: int, command: str) -> None:
        with self._lock:
            self._pending.pop((token, command), None)


class CanLink:
    """Owns the bus: receives in a thread, decodes, and hands results to the callbacks.

    ``on_sample(NavModuleSample)`` and ``on_ack(NavModuleAck)`` run in the receive thread;
    Samples are stamped with the frame's python-can ``timestamp`` (wall seconds), or
    ``clock()`` when the interface gives none.
    """

    def __init__(self, bus_kwargs: dict, decoder: NavModuleDecoder,
                 on_sample: Callable[[NavModuleSample], None], on_ack: Callable[[NavModuleAck], None],
                 *, clock: Callable[[], float] = time.time, retry_s: float = RETRY_S,
                 bus_factory: Callable[..., can.BusABC] = open_bus, log: logging.Logger | None = None):
        self.bus_kwargs = dict(bus_kwargs)
        self.decoder = decoder
        self.on_sample, self.on_ack = on_sample, on_ack
        self.clock, self.retry_s, self.bus_factory = clock, retry_s, bus_factory
        self.log = log or logging.getLogger("rovnav.gateway.can")
        self.frames_received = 0
        self.frames_sent = 0
        self.frames_ignored = 0  # error, remote and extended-id frames
        self.frames_garbled = 0  # lines the adapter's driver could not parse (slcan garbage)
        self.opens = 0
        self.failures = 0
        self.last_error = ""
        self._bus: can.BusABC | None = None
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gateway-can", daemon=True)

    @property
    def connected(self) -> bool:
        return self._bus is not None

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)
        self._close()

    def send(self, frame_id: int, data: bytes) -> None:
        """Send one standard-id frame; LinkError if the bus is down or refuses it."""
        bus = self._bus
        if bus is None:
            raise LinkError(f"CAN bus is not open ({self.last_error or 'not connected yet'})")
        msg = can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)
        try:
            with self._send_lock:
                bus.send(msg, timeout=0.5)
        except (can.CanError, OSError, ValueError) as err:
            raise LinkError(f"cannot send CAN frame 0x{frame_id:03x}: {err}") from err
        self.frames_sent += 1

    def counters(self) -> dict:
        return {"connected": self.connected, "bus": self.bus_kwargs or "python-can config",
                "frames_received": self.frames_received, "frames_sent": self.frames_sent,
                "frames_ignored": self.frames_ignored, "frames_garbled": self.frames_garbled,
                "opens": self.opens, "failures": self.failures,
                "last_error": self.last_error, **self.decoder.counters()}

    # --- receive thread ------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self._bus = self.bus_factory(**self.bus_kwargs)
                self.opens += 1
                self.log.info("CAN bus open: %s", getattr(self._bus, "channel_info", self.bus_kwargs))
                self._receive(self._bus)
            except (can.CanError, OSError, ValueError, ImportError) as err:
                self._fail(err)
            except Exception as err:  # noqa: BLE001 - the receive thread must survive anything
                self.log.exception("unexpected CAN failure")
                self._fail(err)
            self._close()
            self._stop.wait(self.retry_s)

    def _receive(self, bus: can.BusABC) -> None:
        stop = self._stop
        # a bus that reads every pending frame at once (CountingSlcanBus) is drained per call
        recv_many: Callable[[float], list[can.Message]] | None = getattr(bus, "recv_many", None)
        garbled_in_a_row = 0
        skipped_seen = 0  # lines the bus itself counted and skipped (CountingSlcanBus)
        while not stop.is_set():
            try:
                if recv_many is not None:
                    batch = recv_many(RECV_TIMEOUT_S)
                else:
                    msg = bus.recv(RECV_TIMEOUT_S)
                    batch = [] if msg is None else [msg]
            except (ValueError, IndexError):
                # python-can's slcan parser raises on a garbled line; the link itself is fine,
                # so count it and read on (a link that yields nothing but garbage is reopened)
                self._count_garbled(1)
                garbled_in_a_row += 1
                if garbled_in_a_row >= MAX_GARBLED_IN_A_ROW:
                    raise
                continue
            garbled_in_a_row = 0
            skipped = getattr(bus, "lines_garbled", 0)
            if skipped != skipped_seen:
                self._count_garbled(skipped - skipped_seen)
                skipped_seen = skipped
            if batch:
                self._handle(batch)

    def _handle(self, batch: list[can.Message]) -> None:
        feed, clock, on_sample, on_ack = self.decoder.feed, self.clock, self.on_sample, self.on_ack
        self.frames_received += len(batch)
        for msg in batch:
            if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
                self.frames_ignored += 1
                continue
            # The adapter's receive timestamp (kernel/hardware for socketcan, pcan, kvaser) is
            # steadier than our own clock after a thread stall.
            out = feed(msg.arbitration_id, msg.data, msg.timestamp or clock())
            if out is None:
                continue
            try:
                if isinstance(out, NavModuleSample):
                    on_sample(out)
                else:
                    on_ack(out)
            except Exception:  # noqa: BLE001 - a publish failure must not stop reception
                self.log.exception("publishing a navmodule result failed")

    def _count_garbled(self, n: int) -> None:
        self.frames_garbled += n
        self.decoder.count_garbled(n)

    def _fail(self, err: Exception) -> None:
        self.failures += 1
        text = f"{type(err).__name__}: {err}"
        if text != self.last_error or self.failures % 30 == 1:
            self.log.warning("CAN bus %s failed (%s); retrying every %.1f s",
                             self.bus_kwargs or "from python-can config", text, self.retry_s)
        self.last_error = text

    def _close(self) -> None:
        bus, self._bus = self._bus, None
        if bus is not None:
            try:
                bus.shutdown()
            except (can.CanError, OSError, ValueError) as err:
                self.log.debug("closing the CAN bus: %s", err)
