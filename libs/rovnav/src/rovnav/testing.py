"""Helpers for tests and benchmarks of rovnav programs: polling and free loopback ports.

The fake devices on the far side of the gateway's links (an ICB, an SLCAN adapter, a CAN
navigation module) are in ``rovnav_gateway.testing``; pytest fixtures (a Zenoh router on a free
port, client sessions) in the repository's top-level ``conftest.py``.
"""

from __future__ import annotations

import socket
import time
from typing import Callable, TypeVar

T = TypeVar("T")


def wait_for(predicate: Callable[[], T], timeout_s: float = 5.0, period_s: float = 0.02) -> T:
    """Poll ``predicate`` until it returns something truthy (returned at once) or ``timeout_s``
    runs out (its last value is returned, so ``assert wait_for(...)`` fails then)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    return free_ports(1)[0]


def free_ports(n: int) -> list[int]:
    """``n`` different free loopback ports (all held open while they are chosen)."""
    socks = [socket.socket(socket.AF_INET, socket.SOCK_STREAM) for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def listening(port: int, host: str = "127.0.0.1") -> bool:
    """Something accepts TCP connections on ``host:port``."""
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False
