"""The system really distributed: three hosts in Linux network namespaces, mTLS with ACL.

    vehicle (router, sim, gateway) ── 10.77.1.0/24 ── surface (estimator, pilot)
            └─────────────────────── 10.77.2.0/24 ── laptop (console, an operator, a viewer)

Every host runs `rovnav up` with the same PKI folder (each service its own certificate); the
laptop's operator and viewer are clients that know only docs/api.md. A mission flies to
completion over clean links, then with 50 ms delay and 1 % loss each way; a 3 s cut of the
surface host brings the thrusters written to the ICB to neutral within 1 s and the mission
goes on when the link returns. A client without a certificate cannot join; a viewer watches
but its thruster demands never reach the wire and its commands are refused.
Links are veth pairs under ``tc netem``; on a kernel without netem, TUN devices joined by
``tunlink.py``, which delays and drops packets itself (tests/netns.py). Skipped, saying why,
where namespaces cannot be made (not root, no iproute2, neither netem nor TUN).
"""

from __future__ import annotations

import json
import math
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import netns
import secure
from rovnav.testing import wait_for

pytestmark = pytest.mark.slow

HERE = Path(__file__).resolve().parent
ROVNAV = str(Path(sys.executable).with_name("rovnav"))
PORT = 7447  # every host is its own namespace: the documented port collides with nothing
HOSTS = ("surface", "laptop")


class Agent:
    """tests/netns_agent.py on a host: one JSON line per request."""

    def __init__(self, net: netns.Net, host: str, endpoint: str, pki: Path | None, name: str | None):
        argv = [sys.executable, str(HERE / "netns_agent.py"), endpoint]
        if pki is not None:
            argv += ["--pki", str(pki)] + (["--name", name] if name else [])
        self.proc = subprocess.Popen(net.exec_argv(host, argv), stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._pump, daemon=True).start()
        self.hello = self._read(20.0)

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(json.loads(line))

    def _read(self, timeout_s: float) -> dict:
        try:
            return self.lines.get(timeout=timeout_s)
        except queue.Empty:
            return {"error": "agent did not answer"}

    def ask(self, cmd: str, wait_s: float = 15.0, **fields) -> dict:
        self.proc.stdin.write(json.dumps({"cmd": cmd, **fields}) + "\n")
        self.proc.stdin.flush()
        return self._read(wait_s)

    def rpc(self, service: str, name: str, request=None, timeout_s: float = 5.0) -> dict:
        return self.ask("rpc", timeout_s + 5.0, service=service, name=name, request=request,
                        timeout_s=timeout_s)

    def latest(self, suffix: str):
        return self.ask("latest", suffix=suffix)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()


class Host:
    """`rovnav up` (or part of it) on one host, its output in a log file."""

    def __init__(self, net: netns.Net, host: str, args: list[str], log: Path):
        self.log = log
        with open(log, "w") as f:
            self.proc = subprocess.Popen(net.exec_argv(host, [ROVNAV, "up", *args]), stdout=f,
                                         stderr=subprocess.STDOUT, start_new_session=True,
                                         env={**os.environ, "PYTHONUNBUFFERED": "1"})

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    reason = netns.unavailable()
    if reason:
        pytest.skip(reason)
    tmp = tmp_path_factory.mktemp("netns")
    net = netns.Net("vehicle", HOSTS)
    hosts: list[Host] = []
    agents: list[Agent] = []
    try:
        net.up()
        pki = secure.make_pki(tmp / "pki", router_hosts=[net.links[h].hub_ip for h in HOSTS])
        vehicle_ep = {h: f"tls/{net.links[h].hub_ip}:{PORT}" for h in HOSTS}
        common = ["--pki", str(pki), "--stop-timeout", "3"]
        hosts.append(Host(net, "vehicle", [*common, "--only", "sim,gateway", "--seed", "3",
                                           "--listen", f"tls/0.0.0.0:{PORT}"], tmp / "vehicle.log"))
        hosts.append(Host(net, "surface", [*common, "--no-router", "--only", "estimator,pilot",
                                           "--listen", vehicle_ep["surface"]], tmp / "surface.log"))
        hosts.append(Host(net, "laptop", [*common, "--no-router", "--only", "console",
                                          "--http-host", "0.0.0.0",
                                          "--listen", vehicle_ep["laptop"]], tmp / "laptop.log"))

        def logs() -> str:
            return "\n".join(f"--- {h.log.name}\n{h.log.read_text()[-3000:]}" for h in hosts)

        operator = wait_for(lambda: _agent(net, vehicle_ep["laptop"], pki, "alice", agents), 30)
        assert operator, logs()
        operator.ask("watch", suffixes=["estimator/state", "pilot/status", "sim/truth",
                                        "gateway/thrusters"], keep=3000)
        want = {"sim", "gateway", "estimator", "pilot", "console"}
        assert wait_for(lambda: want <= set(operator.ask("alive").get("alive", [])), 60), logs()
        assert wait_for(lambda: operator.latest("estimator/state")["age_s"] < 0.5, 60), logs()
        yield net, pki, vehicle_ep, operator, agents, logs
    finally:
        for agent in agents:
            agent.close()
        for host in reversed(hosts):
            host.stop()
        net.down()


def _agent(net, endpoint, pki, name, agents, host="laptop"):
    agent = Agent(net, host, endpoint, pki, name)
    agents.append(agent)
    if agent.hello.get("ready"):
        return agent
    agent.close()
    return None


def _mission(name, *points, radius_m=0.5):
    return {"name": name, "waypoints": [{"x_m": x, "y_m": y, "z_m": z, "radius_m": radius_m}
                                        for x, y, z in points]}


def start_mission(operator: Agent, mission: dict) -> None:
    """Upload, arm (once the pilot has arming; a pilot without the RPC is tolerated), AUTO."""
    assert operator.rpc("pilot", "mission", mission)["reply"]["ok"] is True
    operator.ask("heartbeat", operator="alice")
    armed = operator.rpc("pilot", "arm", {}, timeout_s=2.0)
    if "reply" in armed:  # the pre-arm checks pass once the pilot has read the gateway twice
        assert wait_for(lambda: operator.rpc("pilot", "arm", {"operator": "alice"}, timeout_s=2.0)
                        .get("reply", {}).get("ok"), 20), armed
    assert wait_for(lambda: operator.rpc("pilot", "mode", {"mode": "auto"})
                    .get("reply", {}).get("ok"), 15)


def fly_to_completion(operator: Agent, mission: dict, timeout_s: float) -> dict:
    start_mission(operator, mission)
    done = wait_for(lambda: (operator.latest("pilot/status")["value"] or {})
                    .get("mission_complete"), timeout_s, period_s=0.2)
    latest = operator.latest("pilot/status")
    status = latest["value"]
    assert done, (latest["age_s"], json.dumps(status))
    return status


def _neutral(thrusters: dict) -> bool:
    return all(abs(v) < 1e-6 for v in thrusters.values())


def test_a_host_without_a_certificate_cannot_join(world):
    net, pki, vehicle_ep, *_ = world
    rogue = Agent(net, "laptop", vehicle_ep["laptop"], pki, None)  # trusts the CA, has no cert
    try:
        assert rogue.hello.get("ready") is False, rogue.hello
    finally:
        rogue.close()
    plain = Agent(net, "laptop", vehicle_ep["laptop"].replace("tls/", "tcp/"), None, None)
    try:
        assert plain.hello.get("ready") is False, plain.hello
    finally:
        plain.close()


def test_a_viewer_watches_but_neither_thrusts_nor_commands(world):
    net, pki, vehicle_ep, operator, agents, logs = world
    viewer = _agent(net, vehicle_ep["laptop"], pki, "bob", agents)
    assert viewer, logs()
    viewer.ask("watch", suffixes=["estimator/state"])
    assert wait_for(lambda: viewer.latest("estimator/state")["age_s"] < 0.5, 10)
    assert operator.rpc("pilot", "mode", {"mode": "idle"})["reply"]["ok"] is True
    since = time.monotonic()
    full = {"t": time.time(), "port": 1.0, "starboard": 1.0, "vertical": 1.0, "lights": 0.0}
    viewer.ask("put", suffix="pilot/thrusters", value=full, times=40, period_s=0.025)
    time.sleep(0.5)
    wire = operator.ask("history", suffix="sim/truth", since=since)["samples"]
    assert len(wire) > 10
    assert all(_neutral(v["thrusters"]) for _, v in wire), wire[-1]
    refused = viewer.rpc("pilot", "mode", {"mode": "manual"}, timeout_s=1.0)
    assert "error" in refused, refused
    assert operator.rpc("pilot", "mode")["reply"]["mode"] == "idle"


def _check_arrived(operator: Agent, status: dict, x_m: float, y_m: float) -> None:
    assert status["mode"] == "hold" and status["waypoint_index"] == 1, status
    truth = operator.latest("sim/truth")["value"]
    # dead reckoning: roughly there
    assert math.hypot(truth["x_m"] - x_m, truth["y_m"] - y_m) < 2.0, truth


def test_a_mission_flies_to_completion_over_tls(world):
    *_, operator, _agents, logs = world
    start = operator.latest("sim/truth")["value"]
    target = (start["x_m"] + 2.0, start["y_m"])
    status = fly_to_completion(operator, _mission("netns", (*target, 0.4)), 40)
    _check_arrived(operator, status, *target)


DELAY_MS, LOSS = 50.0, 0.01


def test_with_delay_and_loss_the_mission_still_completes(world):
    net, *_, operator, _agents, _logs = world
    print(f"links shaped by {net.shaping}")
    try:
        for host in HOSTS:
            net.shape(host, DELAY_MS, LOSS)
        start = operator.latest("sim/truth")["value"]
        target = (start["x_m"] - 2.0, start["y_m"])
        status = fly_to_completion(operator, _mission("netem", (*target, 0.4)), 40)
        _check_arrived(operator, status, *target)
    finally:
        for host in HOSTS:
            net.clear(host)


def test_a_cut_surface_leaves_the_thrusters_neutral_and_the_mission_resumes(world):
    net, *_, operator, _agents, logs = world

    def moving():
        th = (operator.latest("sim/truth")["value"] or {}).get("thrusters", {})
        return th and not _neutral(th)

    try:
        for host in HOSTS:
            net.shape(host, DELAY_MS, LOSS)
        start_mission(operator, _mission("long", (30.0, 0.0, 0.3)))
        assert wait_for(moving, 20), operator.latest("sim/truth")
        cut_at = time.monotonic()
        net.cut("surface")
        time.sleep(3.0)
        net.shape("surface", DELAY_MS, LOSS)
        wire = operator.ask("history", suffix="sim/truth", since=cut_at)["samples"]
        neutral_at = next((t for t, v in wire if _neutral(v["thrusters"])), None)
        assert neutral_at is not None, "the thrusters never went neutral during the cut"
        print(f"cut: thrusters neutral on the wire {neutral_at - cut_at:.3f} s after the cut")
        # the laptop's view of the wire lags it by one 50 ms hop, which this bound includes
        assert neutral_at - cut_at < 1.0, neutral_at - cut_at
        after = [v for t, v in wire if t > neutral_at and t < cut_at + 3.0]
        assert all(_neutral(v["thrusters"]) for v in after)  # and they stay neutral
        # the link is back: AUTO goes on (or the pilot holds), never a stale command
        restored_at = time.monotonic()

        def fresh_status():
            samples = operator.ask("history", suffix="pilot/status", since=restored_at)["samples"]
            return samples[-1][1] if samples else None

        def resumed_or_holding():
            status = fresh_status()  # said after the link returned, not before the cut
            return status and not status.get("state_stale") and (
                moving() or status.get("mode") == "hold")

        assert wait_for(resumed_or_holding, 20), (fresh_status(), logs())
        print(f"cut: {fresh_status()['mode']} {time.monotonic() - restored_at:.3f} s after the "
              f"link returned, thrusters {operator.latest('sim/truth')['value']['thrusters']}")
    finally:
        operator.rpc("pilot", "mode", {"mode": "idle"})
        for host in HOSTS:
            net.clear(host)
