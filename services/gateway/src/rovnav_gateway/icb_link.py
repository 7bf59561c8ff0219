"""The RS-232 side of the gateway: one thread that runs the ICB exchange on a pyserial URL.

``serial.serial_for_url(url, baudrate=9600)`` takes ``/dev/ttyUSB0``, ``socket://host:port``
or ``rfc2217://``, so the simulator's ICB is reached through the same code as the real one.
The logic of each step (which command, when to write, neutral first after an open) is
:class:`~rovnav_gateway.icb_exchange.IcbExchange`; this thread only does its I/O. On stop a
last neutral is written. A port that goes away (open or read failure, peer closed) is
reopened; a peer that is slow is not a failure: a write that times out counts as an exchange
timeout (buffers discarded, latest command next), so a slow peer cannot cause a reconnect
storm. (With the 1 s write timeout used before, pyserial's ``socket://`` port raised
``SerialTimeoutException`` whenever the socket stayed unwritable for a second, even for a
write that had gone out, and each one reopened the port.)
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable, Protocol, cast

import serial

from rovnav.messages import IcbStatus, ThrustersWritten
from rovnav.protocol import rovcom

from rovnav_gateway.icb_core import REPLY_TIMEOUT_S, IcbCore
from rovnav_gateway.icb_exchange import IcbExchange
from rovnav_gateway.thrust_link import Decision, ThrustLink

READ_TIMEOUT_S = 0.01
# 8 bytes take 8.3 ms on the wire; a port that cannot take them within a reply timeout is a
# slow peer (the exchange times out and starts clean), not a failed port
WRITE_TIMEOUT_S = REPLY_TIMEOUT_S
PUBLISH_PERIOD_S = 0.1
RETRY_S = 1.0


class IcbPort(Protocol):
    """What the link uses of a pyserial port (every platform's port and URL handler has it)."""

    def read(self, size: int = 1) -> bytes: ...
    def write(self, data: bytes, /) -> int | None: ...
    def flush(self) -> None: ...
    def close(self) -> None: ...
    def reset_input_buffer(self) -> None: ...
    def reset_output_buffer(self) -> None: ...


# pyserial's typing names SerialBase, which declares no reset_*: each concrete port defines them
_serial_for_url = cast(Callable[..., IcbPort], serial.serial_for_url)


class IcbLink:
    """Runs :class:`IcbCore` against a serial port, commands from a :class:`ThrustLink`.

    ``on_status(IcbStatus)`` and ``on_written(ThrustersWritten)`` are called from the link
    thread about every ``publish_period_s``. ``thrust_lock`` guards ``thrust`` (its
    ``on_demand`` runs in another thread).
    """

    def __init__(self, url: str, thrust: ThrustLink, thrust_lock: threading.Lock,
                 on_status: Callable[[IcbStatus], None], on_written: Callable[[ThrustersWritten], None],
                 *, core: IcbCore | None = None, publish_period_s: float = PUBLISH_PERIOD_S,
                 retry_s: float = RETRY_S,
                 serial_factory: Callable[..., IcbPort] = _serial_for_url,
                 monotonic: Callable[[], float] = time.monotonic, wall: Callable[[], float] = time.time,
                 log: logging.Logger | None = None):
        self.url = url
        self.thrust, self.thrust_lock = thrust, thrust_lock
        self.on_status, self.on_written = on_status, on_written
        self.exchange = IcbExchange(thrust, core)
        self.core = self.exchange.core
        self.publish_period_s, self.retry_s = publish_period_s, retry_s
        self.serial_factory, self.monotonic, self.wall = serial_factory, monotonic, wall
        self.log = log or logging.getLogger("rovnav.gateway.icb")
        self.opens = 0
        self.failures = 0
        self.last_error = ""
        self.write_timeouts = 0
        self.buffer_resets = 0
        self._port: IcbPort | None = None
        self._started_s = monotonic()
        self.turned_s = self._started_s  # the link thread's last turn (an exchange step or a retry)
        self._next_publish_s = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gateway-icb", daemon=True)

    @property
    def last_written(self) -> tuple[Decision, bytes] | None:
        """(Decision, the 8 bytes) of the last write, or None."""
        return self.exchange.last_written

    @property
    def connected(self) -> bool:
        return self._port is not None

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Write neutral (reason ``shutdown``) and stop the thread."""
        with self.thrust_lock:
            self.thrust.shutdown()
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    def turning(self, within_s: float) -> bool:
        """The link thread runs and turned within ``within_s`` (not hung)."""
        return self._thread.is_alive() and self.monotonic() - self.turned_s <= within_s

    def counters(self) -> dict:
        now = self.monotonic()
        return {"connected": self.connected, "url": self.url, "opens": self.opens,
                "failures": self.failures, "last_error": self.last_error,
                "write_timeouts": self.write_timeouts, "buffer_resets": self.buffer_resets,
                **self.core.counters(now), **self.thrust.counters()}

    # --- link thread ---------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self._port = self.serial_factory(self.url, baudrate=rovcom.BAUD, timeout=READ_TIMEOUT_S,
                                                 write_timeout=WRITE_TIMEOUT_S)
                self.opens += 1
                self.log.info("ICB port open: %s", self.url)
                with self.thrust_lock:
                    self.exchange.opened()
                self._exchange(self._port)
            except (serial.SerialException, OSError, ValueError) as err:
                self._fail(err)
            except Exception as err:  # noqa: BLE001 - the link thread must survive anything
                self.log.exception("unexpected ICB link failure")
                self._fail(err)
            self._close()
            if not self._stop.is_set():
                self.turned_s = self.monotonic()
                self._publish(self.turned_s, force=True)
                self._stop.wait(self.retry_s)
                self.turned_s = self.monotonic()

    def _exchange(self, port: IcbPort) -> None:
        rx = b""
        while not self._stop.is_set():
            now = self.turned_s = self.monotonic()
            with self.thrust_lock:
                step = self.exchange.step(now, rx)
            if step.write is not None:
                if step.discard_pending:
                    # the reply timed out: a command still queued is out of date and a late
                    # reply would be taken for the next command's
                    port.reset_output_buffer()
                    port.reset_input_buffer()
                    self.buffer_resets += 1
                self._write(port, step.write)
            self._publish(now)
            # read(7) returns as soon as a reply is in, or after READ_TIMEOUT_S
            rx = port.read(rovcom.REPLY_LEN)
        self._write_shutdown(port)

    def _write(self, port: IcbPort, data: bytes) -> None:
        try:
            port.write(data)
        except serial.SerialTimeoutException:
            # The peer is not taking bytes: the exchange will time out and start clean.
            self.write_timeouts += 1
            if self.write_timeouts % 100 == 1:
                self.log.warning("ICB write timed out (%d so far): the peer is slow", self.write_timeouts)

    def _write_shutdown(self, port: IcbPort) -> None:
        try:
            with self.thrust_lock:
                command = self.exchange.shutdown_command(self.monotonic())
            port.reset_output_buffer()
            port.write(command)
            port.flush()
            # collect the answer so the final status reflects it; the ICB is already safe
            self.exchange.shutdown_reply(self.monotonic(), port.read(rovcom.REPLY_LEN))
        except (serial.SerialException, OSError) as err:
            self.log.warning("could not write the shutdown neutral: %s", err)
        self._publish(self.monotonic(), force=True)

    def _publish(self, now: float, force: bool = False) -> None:
        if not force and now < self._next_publish_s:
            return
        self._next_publish_s = now + self.publish_period_s
        try:
            self.on_status(self.core.status(now, self.wall()))
            if self.last_written is not None:
                self.on_written(self._written(now, self.last_written))
        except Exception:  # noqa: BLE001 - a publish failure must not stop the link
            self.log.exception("publishing ICB status failed")

    def _written(self, now: float, written: tuple[Decision, bytes]) -> ThrustersWritten:
        decision, raw = written
        cmd = self.thrust.thrust_map.force_from_bytes(raw)  # force terms, after quantization
        with self.thrust_lock:
            age = self.thrust.decide(now).demand_age_s
        if age == float("inf"):
            age = now - self._started_s  # no demand yet: at least as old as the link
        return ThrustersWritten(t=self.wall(), seq=0, port=cmd.port, starboard=cmd.starboard,
                                vertical=cmd.vertical, lights=cmd.lights, raw=raw,
                                reason=decision.reason, demand_age_s=age)

    def _fail(self, err: Exception) -> None:
        self.failures += 1
        text = f"{type(err).__name__}: {err}"
        if text != self.last_error or self.failures % 30 == 1:
            self.log.warning("ICB port %s failed (%s); retrying every %.1f s", self.url, text, self.retry_s)
        self.last_error = text

    def _close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError) as err:
                self.log.debug("closing the ICB port: %s", err)
