"""systemd's notify protocol from the gateway: READY, then WATCHDOG pings while its ICB link
thread turns, none when it hangs; nothing at all outside systemd."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

from rovnav_gateway.sdnotify import notify, watchdog_period_s


def _listener(path: str) -> socket.socket:
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(0.2)
    return sock


def _received(sock: socket.socket, until_s: float) -> list[str]:
    got = []
    while time.monotonic() < until_s:
        try:
            got.append(sock.recv(256).decode())
        except TimeoutError:
            continue
    return got


def test_notify_sends_one_datagram_and_is_silent_outside_systemd(tmp_path):
    path = str(tmp_path / "notify")
    sock = _listener(path)
    try:
        assert notify("READY=1", {"NOTIFY_SOCKET": path})
        assert sock.recv(64) == b"READY=1"
        assert not notify("READY=1", {})
        assert not notify("READY=1", {"NOTIFY_SOCKET": str(tmp_path / "gone")})
    finally:
        sock.close()


def test_watchdog_period_is_half_of_watchdog_usec_for_this_process_only():
    assert watchdog_period_s({"WATCHDOG_USEC": "2000000"}) == 1.0
    assert watchdog_period_s({"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": str(os.getpid())}) == 1.0
    assert watchdog_period_s({"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": "1"}, pid=2) is None
    assert watchdog_period_s({}) is None and watchdog_period_s({"WATCHDOG_USEC": "x"}) is None


def test_the_gateway_process_says_ready_then_pings_the_watchdog(tmp_path, zenoh_router):
    path = str(tmp_path / "notify")
    sock = _listener(path)
    env = {**os.environ, "NOTIFY_SOCKET": path, "WATCHDOG_USEC": "1000000"}
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_gateway", "--connect", zenoh_router,
                             "--no-can", "--serial", "socket://127.0.0.1:1"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        got = _received(sock, time.monotonic() + 12.0)
    finally:
        proc.terminate()
        proc.wait(10)
        tail = _received(sock, time.monotonic() + 0.5)
        sock.close()
    assert "READY=1" in got, got
    after_ready = got[got.index("READY=1") + 1:]
    # the ICB port refuses (nothing listens on port 1): the link thread retries, still turning
    assert after_ready.count("WATCHDOG=1") >= 3, got
    assert "STOPPING=1" in tail, tail


def test_a_link_thread_that_does_not_turn_is_not_healthy():
    import threading

    from rovnav_gateway.icb_link import IcbLink
    from rovnav_gateway.thrust_link import ThrustLink

    now = [100.0]
    link = IcbLink("loop://", ThrustLink(), threading.Lock(), lambda s: None, lambda w: None,
                   monotonic=lambda: now[0])
    assert not link.turning(5.0)  # the thread never started
    link._thread = threading.Thread(target=threading.Event().wait, args=(2.0,), daemon=True)
    link._thread.start()
    assert link.turning(5.0)
    now[0] += 6.0  # no turn for 6 s: hung
    assert not link.turning(5.0)
