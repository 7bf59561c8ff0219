"""The launcher's service watchdog speaks systemd's notify protocol: the gateway's own
``sdnotify.notify`` (what it sends under systemd) is the client here."""

from __future__ import annotations

import signal
import sys
import threading
import time

import pytest

from rovnav_gateway.sdnotify import notify, watchdog_period_s
from rovnav_launcher.services import Launch
from rovnav_launcher.supervisor import PrefixedLog, Supervisor
from rovnav_launcher.watchdog import NotifyWatchdog


def test_pings_arm_and_feed_the_watchdog_and_silence_expires_it():
    dog = NotifyWatchdog("gateway", 1.0)
    try:
        env = dog.environment()
        assert watchdog_period_s(env, pid=123) == pytest.approx(0.5)  # what the gateway reads
        dog.drain(10.0)
        assert not dog.armed and not dog.expired(100.0)  # not watched before it is up
        assert notify("READY=1", env)
        dog.drain(10.0)
        assert dog.armed and not dog.expired(10.9)
        assert dog.expired(11.1)
        assert notify("WATCHDOG=1", env)
        assert notify("STATUS=busy", env)  # other states do not count as pings
        dog.drain(11.0)
        assert not dog.expired(11.9) and dog.expired(12.1) and dog.pings == 2
        dog.restarted()
        assert not dog.expired(100.0)
    finally:
        dog.close()


def test_bad_timeouts_are_refused():
    with pytest.raises(ValueError):
        NotifyWatchdog("gateway", 0.0)
    with pytest.raises(ValueError):
        NotifyWatchdog("gateway", float("nan"))


PINGER = """
import os, socket, time
sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
while True:
    sock.sendto(b"WATCHDOG=1", os.environ["NOTIFY_SOCKET"])
    time.sleep(0.1)
"""


def test_a_frozen_child_is_killed_and_restarted(tmp_path, capsys):
    launch = Launch(name="gateway", module="unused", args=(), env=(), ports=(), depends_on=(),
                    restart_at_once=3, watchdog_s=0.5)
    sup = Supervisor([launch], [], PrefixedLog(sys.stdout))
    sup.command = lambda _launch: [sys.executable, "-c", PINGER]  # type: ignore[method-assign]
    sup.start_all(threading.Event())
    try:
        child = sup.children[0]
        first = child.process
        assert first is not None
        deadline = time.monotonic() + 10
        while not (child.watchdog and child.watchdog.armed) and time.monotonic() < deadline:
            sup.poll()
            time.sleep(0.05)
        assert child.watchdog is not None and child.watchdog.armed
        for _ in range(10):  # pinging: left alone
            sup.poll()
            time.sleep(0.1)
        assert child.process is first and first.poll() is None
        first.send_signal(signal.SIGSTOP)
        t0 = time.monotonic()
        while child.process is first and time.monotonic() - t0 < 5:
            sup.poll()
            time.sleep(0.05)
        replaced_s = time.monotonic() - t0
        assert child.process is not first and child.restarts == 1
        assert first.returncode == -9
        assert 0.4 < replaced_s < 1.5, replaced_s
        assert "no watchdog ping" in capsys.readouterr().out
    finally:
        sup.stop_all(timeout_s=2.0)
