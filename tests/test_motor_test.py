"""`rovnav thrusters test` end to end on the simulator: the CLI calls the pilot, the pilot runs
one thruster, the gateway writes it through the vehicle file, the simulated ICB's own propeller
physics moves the vehicle, and the report says what happened."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from apiclient import ApiClient
from system import System, wait

pytestmark = pytest.mark.slow

ROVNAV = str(Path(sys.executable).with_name("rovnav"))


@pytest.fixture(scope="module")
def system():
    sysm = System("--without", "video,console,recorder", "--seed", "5").start()
    client = None
    try:
        client = wait(lambda: _try_client(sysm.endpoint), 30)
        assert client is not None, sysm.log()
        client.watch("estimator/state", "pilot/status")
        assert wait(lambda: {"sim", "gateway", "estimator", "pilot"} <= client.alive(), 60), sysm.log()
        assert wait(lambda: client.age_s("estimator/state") < 0.5, 30), sysm.log()
        yield sysm, client
    finally:
        if client is not None:
            client.close()
        assert sysm.stop() == 0, sysm.log()


def _try_client(endpoint):
    try:
        return ApiClient(endpoint)
    except Exception:  # noqa: BLE001 - the router is not listening yet
        return None


def motor_test(endpoint: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([ROVNAV, "thrusters", "test", *args, "--connect", endpoint],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("thruster, wire, motion", [
    # 0.3 x 220 = 66 = 0x42. Forward force: port D4 = 0 (reversed), starboard D5 = 1.
    ("port", "23 31 42 00 00 00 00 00", "clockwise and forward"),
    ("starboard", "23 31 00 42 00 00 00 20", "anticlockwise and forward"),
    ("vertical", "23 31 00 00 42 00 00 40", "down"),
])
def test_motor_test_from_the_cli_reports_bytes_force_and_motion(system, thruster, wire, motion):
    sysm, client = system
    assert wait(lambda: client.get("pilot/status")["mode"] == "idle", 10)
    r = motor_test(sysm.endpoint, thruster, "--thrust", "0.3", "--seconds", "2", "--json")
    assert r.returncode == 0, (r.stdout, r.stderr, sysm.log())
    report = json.loads(r.stdout)
    assert report["outcome"] == "done"
    assert report["bytes_written"] == wire, report
    assert report["gateway_force"][thruster] == pytest.approx(0.3, abs=0.005)
    sim = report["sim"]
    assert sim["thrust_n"][thruster] > 0.3  # 5.64 N x 0.3^2 = 0.51 N
    assert all(abs(v) < 1e-9 for k, v in sim["thrust_n"].items() if k != thruster)
    assert sim["observed_motion"] == motion == report["expected_motion"] and sim["agrees"], json.dumps(report)
    assert wait(lambda: client.get("pilot/status")["mode"] == "idle", 5)


def test_text_report_and_refusals(system):
    sysm, client = system
    r = motor_test(sysm.endpoint, "starboard", "--thrust", "-0.2", "--seconds", "1")
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert "bytes written: 23 31 00 2c 00 00 00 00" in r.stdout  # 0.2 x 220 = 44, backward: D5 = 0
    assert "clockwise and backward (as expected)" in r.stdout
    r = motor_test(sysm.endpoint, "port", "--thrust", "0.8")
    assert r.returncode == 1 and "thrust must be in [-0.5, 0.5]" in r.stderr
    assert client.rpc("pilot", "manual", {"surge": 0.0, "yaw": 0.0, "heave": 0.0})["ok"]
    assert client.rpc("pilot", "mode", {"mode": "manual"})["mode"] == "manual"
    try:
        r = motor_test(sysm.endpoint, "port", "--seconds", "1")
        assert r.returncode == 1 and "needs the pilot in idle, it is in manual" in r.stderr
    finally:
        client.rpc("pilot", "mode", {"mode": "idle"})
