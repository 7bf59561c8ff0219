"""The service process (signals, liveliness, shutdown neutral) and the navmodule CLI."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import uuid

import can
import pytest

from rovnav.keys import VehicleKeys
from rovnav.protocol import rovcom
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions

from rovnav_gateway import navmodule_cli
from rovnav_gateway.gateway import SERVICE, Gateway

from rovnav_gateway.testing import FakeIcb, FakeNavModule, wait_for

KEYS = VehicleKeys()


def test_service_process_runs_and_stops_on_sigterm(zenoh_router, session_factory):
    icb = FakeIcb()
    client = session_factory()
    alive = []
    token_sub = client.liveliness().declare_subscriber(KEYS.alive_all, lambda s: alive.append(
        (str(s.key_expr), str(s.kind))), history=True)
    proc = subprocess.Popen(
        [sys.executable, "-m", "rovnav_gateway", "--connect", zenoh_router, "--can-interface", "virtual",
         "--can-channel", f"gw-{uuid.uuid4().hex}", "--serial", icb.url, "--log-level", "WARNING"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: len(icb.commands) > 3, timeout_s=10)
        assert icb.commands[0][1] == rovcom.NEUTRAL
        assert wait_for(lambda: any(k == KEYS.alive(SERVICE) for k, _ in alive))
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        assert icb.commands[-1][1] == rovcom.NEUTRAL
        assert wait_for(lambda: alive[-1][1].endswith("DELETE"))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        token_sub.undeclare()
        icb.close()
    assert "Traceback" not in proc.stderr.read()


def test_bad_flags_exit_2(zenoh_router):
    r = subprocess.run([sys.executable, "-m", "rovnav_gateway", "--connect", "nonsense", "--no-can",
                        "--no-serial"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "endpoint" in r.stderr


@pytest.fixture
def can_gateway(zenoh_router):
    channel = f"gw-{uuid.uuid4().hex}"
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, {"interface": "virtual", "channel": channel}, None, ack_timeout_s=0.5).start()
    bus = can.Bus(interface="virtual", channel=channel)
    module = FakeNavModule(bus)
    assert wait_for(lambda: gw.can.connected)
    yield gw
    module.close()
    gw.stop()
    shell.close()
    bus.shutdown()


def run_cli(capsys, router, *argv):
    code = navmodule_cli.main(["--connect", router, *argv])
    return code, json.loads(capsys.readouterr().out)


def test_cli_commands_through_the_rpc(can_gateway, zenoh_router, capsys):
    code, reply = run_cli(capsys, zenoh_router, "rate", "200")
    assert code == 0 and reply["value"] == 200
    code, reply = run_cli(capsys, zenoh_router, "rate", "800")
    assert code == 1 and reply["result"] == "out_of_range"
    code, reply = run_cli(capsys, zenoh_router, "imu", "--range", "150", "--bias-null")
    assert code == 0 and reply["command"] == "config_imu"
    code, reply = run_cli(capsys, zenoh_router, "compass", "set_rate", "10")
    assert code == 0
    code, reply = run_cli(capsys, zenoh_router, "compass", "set_rate", "99")
    assert code == 1 and "arg" in reply["error"]
    code, reply = run_cli(capsys, zenoh_router, "reset")
    assert code == 0
    code, reply = run_cli(capsys, zenoh_router, "status")
    assert code == 0 and reply["can"]["acks"] == 5


def test_cli_without_gateway_exits_1(zenoh_router, capsys):
    navmodule_cli.RPC_TIMEOUT_S = 0.3
    try:
        assert navmodule_cli.main(["--connect", zenoh_router, "status"]) == 1
    finally:
        navmodule_cli.RPC_TIMEOUT_S = 3.0
    assert "no reply" in capsys.readouterr().err
