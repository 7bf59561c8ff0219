"""Every service process ends with the runner's exit codes (docs/api.md, "Running a service"):
0 for a clean stop, 1 for a runtime failure, 2 for bad usage or configuration."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading

import pytest

from rovnav.keys import VehicleKeys
from rovnav.testing import free_port, wait_for

# module -> the arguments it needs to start without devices or fixed ports
SERVICES = {
    "rovnav_sim": lambda tmp: ["--can-port", "0", "--icb-port", "0", "--camera-port", str(free_port())],
    "rovnav_gateway": lambda tmp: ["--no-can", "--no-serial"],
    "rovnav_estimator": lambda tmp: [],
    "rovnav_pilot": lambda tmp: [],
    "rovnav_video": lambda tmp: ["--source", str(tmp / "none.avi")],
    "rovnav_console": lambda tmp: ["--http-port", str(free_port()), "--operator-password", "x"],
    "rovnav_recorder": lambda tmp: [str(tmp / "out.mcap")],
    "rovnav_dvl": lambda tmp: ["--host", "127.0.0.1", "--port", str(free_port())],
    "rovnav_usbl": lambda tmp: ["--url", f"http://127.0.0.1:{free_port()}"],
}


def _run(module: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize("module", SERVICES)
def test_bad_usage_exits_2(module, tmp_path):
    r = _run(module, *SERVICES[module](tmp_path), "--no-such-flag")
    assert r.returncode == 2, r.stderr
    r = _run(module, *SERVICES[module](tmp_path), "--cfg", "transport/unicast/max_links:many")
    assert r.returncode == 2 and "--cfg" in r.stderr, r.stderr


@pytest.mark.parametrize("module", SERVICES)
def test_stop_while_waiting_for_the_router_exits_0(module, tmp_path):
    dead = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([sys.executable, "-m", module, *SERVICES[module](tmp_path),
                             "--connect", dead], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True).start()
    try:
        assert wait_for(lambda: any("no router at" in line for line in lines), timeout_s=30), lines
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0, "".join(lines)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_busy_device_port_exits_1(zenoh_router):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        r = _run("rovnav_sim", "--connect", zenoh_router, "--can-port", "0", "--icb-port",
                 str(busy.getsockname()[1]), "--camera-port", str(free_port()))
    assert r.returncode == 1, r.stderr


def test_cfg_reaches_a_real_service(zenoh_router, session_factory):
    """``--connect`` names a dead port; the ``--cfg`` that names the router wins (it is applied
    last), so the estimator's liveliness token shows up on the router."""
    client = session_factory()
    keys = VehicleKeys()
    alive: list[str] = []
    sub = client.liveliness().declare_subscriber(keys.alive("estimator"),
                                                 lambda s: alive.append(str(s.kind)), history=True)
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_estimator", "--connect",
                             f"tcp/127.0.0.1:{free_port()}", "--cfg",
                             f"connect/endpoints:{json.dumps([zenoh_router])}"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert wait_for(lambda: alive, timeout_s=15), "the estimator never reached the router"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
        sub.undeclare()
