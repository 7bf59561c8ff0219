"""systemd's service watchdog, for children of ``rovnav up``.

A frozen gateway (SIGSTOP, a hung interpreter) is worse than a dead one: the ICB keeps the
last command it was given, so the thrusters run on until something writes neutral. Under
systemd the gateway's unit has ``WatchdogSec`` and systemd kills a gateway that stops pinging;
``rovnav up`` does the same for its own children, with the same protocol (sd_notify(3)), so
the gateway needs one way of saying it is alive: ``READY=1`` once up, then ``WATCHDOG=1`` every
half period while its ICB link thread turns (``rovnav_gateway.sdnotify``).

:class:`NotifyWatchdog` is one child's notify socket: a Unix datagram socket the launcher reads
without blocking. The launcher kills a child whose pings stopped for ``timeout_s`` and restarts
it at once; the new gateway writes neutral before anything else.
"""

from __future__ import annotations

import os
import shutil
import socket
import tempfile


class NotifyWatchdog:
    """The ``$NOTIFY_SOCKET`` of one child and when it last pinged."""

    def __init__(self, name: str, timeout_s: float):
        if not timeout_s > 0:
            raise ValueError(f"watchdog timeout must be > 0 s, got {timeout_s!r}")
        self.name, self.timeout_s = name, timeout_s
        self._dir = tempfile.mkdtemp(prefix=f"rovnav-{name}-notify-")
        self.path = os.path.join(self._dir, "notify")
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        self._sock.bind(self.path)
        self._sock.setblocking(False)
        self.armed = False  # after the child's first READY=1 or WATCHDOG=1
        self.last_ping_s = 0.0
        self.pings = 0
        self.expiries = 0

    def environment(self) -> dict[str, str]:
        """What systemd sets for a ``Type=notify`` unit with ``WatchdogSec``."""
        return {"NOTIFY_SOCKET": self.path, "WATCHDOG_USEC": str(int(self.timeout_s * 1e6))}

    def restarted(self) -> None:
        """A new process: not watched until it says it is up (start-up may take seconds)."""
        self.armed = False

    def drain(self, now_s: float) -> None:
        """Read every pending notification."""
        while True:
            try:
                data = self._sock.recv(4096)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            states = data.decode("utf-8", "replace").split("\n")
            if "READY=1" in states or "WATCHDOG=1" in states:
                self.armed = True
                self.last_ping_s = now_s
                self.pings += 1

    def expired(self, now_s: float) -> bool:
        """The child said it was up and has not pinged for ``timeout_s`` (drain first)."""
        return self.armed and now_s - self.last_ping_s > self.timeout_s

    def close(self) -> None:
        self._sock.close()
        shutil.rmtree(self._dir, ignore_errors=True)
