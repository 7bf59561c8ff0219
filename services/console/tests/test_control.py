"""One pilot in control: the pure board, and two console processes on one vehicle over Zenoh."""

from __future__ import annotations

import os
import subprocess
import sys

import httpx
import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import ConsoleControl
from rovnav.testing import free_port, wait_for
from rovnav_console.control import ControlBoard

PASSWORD = "test-operator-pw"  # the console fixture's (conftest.py)


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        self.t += 1.0
        return self.t


def test_take_release_and_handover_between_two_boards():
    clock = Clock()
    a, b = ControlBoard("console-a", clock), ControlBoard("console-b", clock)
    change = a.take("s1", "alice")
    assert change.reason == "take" and a.holds("s1") and not a.holds("s2")
    b.on_announcement(a.announcement(1, "take"))
    assert b.holder.name == "alice" and not b.holds("s1")  # s1 is a session on a, not on b
    assert a.take("s1", "alice") is None  # already held
    change = b.take("s9", "bob")  # a take from the holder is allowed and announced
    assert change.previous.name == "alice"
    back = a.on_announcement(b.announcement(2, "take"))
    assert back.holder.name == "bob" and back.previous.name == "alice" and not a.holds("s1")
    # alice's console repeating an old announcement does not take it back
    stale = ConsoleControl(t=0, seq=3, console="console-a", holder_console="console-a",
                           holder_session="s1", holder_name="alice", since_t=101.0)
    assert a.on_announcement(stale) is None and b.on_announcement(stale) is None
    assert b.holder.name == "bob"
    # only the holder releases; the others learn it
    assert a.release("s1") is None
    b.release("s9")
    assert a.on_announcement(b.announcement(4, "release")).reason == "release" and a.holder is None
    # a take older than the release is stale
    assert a.on_announcement(stale) is None


def test_a_holder_whose_console_dies_frees_control():
    clock = Clock()
    a, b = ControlBoard("console-a", clock), ControlBoard("console-b", clock)
    a.take("s1", "alice")
    b.on_announcement(a.announcement(1, "take"))
    assert b.on_console_gone("console-x") is None
    assert b.on_console_gone("console-a").reason == "gone" and b.holder is None


def test_simultaneous_takes_resolve_the_same_way_everywhere():
    a, b = ControlBoard("console-a", lambda: 5.0), ControlBoard("console-b", lambda: 5.0)
    a.take("s1", "alice")
    b.take("s2", "bob")
    a.on_announcement(b.announcement(1, "take"))
    b.on_announcement(a.announcement(1, "take"))
    assert a.holder == b.holder and a.holder.console == "console-b"


@pytest.fixture
def two_consoles(zenoh_router, session_factory):
    """Two console processes on one vehicle, and a pilot stand-in that records modes."""
    modes: list[str] = []

    def on_mode(req):
        if req is not None:
            modes.append(req["mode"])
        return {"mode": modes[-1] if modes else "idle"}

    q = rpc.serve(session_factory(), VehicleKeys("videoray").rpc("pilot", "mode"), on_mode)
    procs, urls = [], []
    env = {**os.environ, "ROVNAV_CONSOLE_PASSWORD": PASSWORD}
    for _ in range(2):
        port = free_port()
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "rovnav_console", "--connect", zenoh_router, "--http-port", str(port)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        urls.append(f"http://127.0.0.1:{port}")

    def up(url):
        try:
            return httpx.get(url + "/api/info", timeout=1).status_code == 200
        except httpx.HTTPError:
            return False

    try:
        for url in urls:
            assert wait_for(lambda url=url: up(url), timeout_s=30)
        yield urls, modes, procs
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        q.undeclare()


def _holder(c: httpx.Client):
    return c.get("/api/info").json()["control"]["holder"]


@pytest.mark.timeout(120)
def test_two_console_processes_share_one_pilot_in_control(two_consoles):
    (url_a, url_b), modes, procs = two_consoles
    with httpx.Client(base_url=url_a, timeout=10) as a, httpx.Client(base_url=url_b, timeout=10) as b:
        for c in (a, b):
            assert c.post("/api/login", json={"password": PASSWORD}).status_code == 200
        r = a.post("/api/control", json={"take": True})
        assert r.json()["holder"]["session"] == a.get("/api/info").json()["session"]
        assert wait_for(lambda: (_holder(b) or {}).get("console") == r.json()["console"])  # b sees it
        assert a.post("/api/rpc/pilot/mode", json={"mode": "hold"}).json()["ok"]
        refused = b.post("/api/rpc/pilot/mode", json={"mode": "auto"})
        assert refused.status_code == 409 and "in control" in refused.json()["error"]
        assert b.post("/api/rpc/pilot/mode", json={"mode": "idle"}).json()["ok"]  # a stop never waits
        assert modes == ["hold", "idle"]
        # watching stays open to everyone
        assert httpx.post(url_b + "/api/rpc/pilot/mode", timeout=5).json()["ok"]
        # b takes over; a is told and is now refused
        taken = b.post("/api/control", json={"take": True}).json()
        assert wait_for(lambda: (_holder(a) or {}).get("console") == taken["console"])
        assert a.post("/api/rpc/pilot/mode", json={"mode": "auto"}).status_code == 409
        assert b.post("/api/rpc/pilot/mode", json={"mode": "hold"}).json()["ok"]
        assert modes == ["hold", "idle", "hold"]
        # b's console dies: a sees control free and its operator may command again
        procs[1].kill()
        assert wait_for(lambda: _holder(a) is None, timeout_s=15)
        assert a.post("/api/rpc/pilot/mode", json={"mode": "auto"}).json()["ok"]
        assert modes[-1] == "auto"
