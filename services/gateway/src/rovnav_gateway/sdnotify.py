"""systemd's notify protocol, spoken directly: one datagram on ``$NOTIFY_SOCKET`` (sd_notify(3)).

Under ``deploy/rovnav-gateway.service`` (``Type=notify``, ``WatchdogSec=``) the gateway says
``READY=1`` once its links run and ``WATCHDOG=1`` every half watchdog period while its ICB link
thread keeps turning; if the pings stop (a hung process, a stuck link), systemd kills and
restarts it at once (``Restart=always``), and the new gateway writes neutral first. No library:
the protocol is a text datagram on a unix socket (``@`` names the abstract namespace). Outside
systemd (no ``NOTIFY_SOCKET``) every call does nothing.
"""

from __future__ import annotations

import os
import socket
from typing import Mapping


def notify(state: str, env: Mapping[str, str] | None = None) -> bool:
    """Send ``state`` (e.g. ``READY=1``, ``WATCHDOG=1``); False when not under systemd or the
    socket is gone (a notification is never worth failing the gateway for)."""
    env = os.environ if env is None else env
    path = env.get("NOTIFY_SOCKET", "")
    if not path:
        return False
    address = "\0" + path[1:] if path.startswith("@") else path
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC) as sock:
            sock.connect(address)
            sock.sendall(state.encode("utf-8"))
    except OSError:
        return False
    return True


def watchdog_period_s(env: Mapping[str, str] | None = None, pid: int | None = None) -> float | None:
    """Half of ``$WATCHDOG_USEC`` in seconds (systemd's advice for the ping period), None when
    no watchdog is asked for this process (``$WATCHDOG_PID``, when set, must be ours)."""
    env = os.environ if env is None else env
    usec, owner = env.get("WATCHDOG_USEC", ""), env.get("WATCHDOG_PID", "")
    if not usec.isdigit() or int(usec) <= 0:
        return None
    if owner and owner != str(os.getpid() if pid is None else pid):
        return None
    return int(usec) / 2e6
