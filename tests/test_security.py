"""mTLS and access control over loopback: who may connect, publish and command.

A router built from a PKI folder (`rovnav pki`) refuses a client without a certificate (and
plain TCP); a viewer's certificate watches every sample but its thruster demands never reach
the gateway and its command RPCs get no answer; an operator's certificate commands; a service
may only put its own keys.
"""

from __future__ import annotations

import json
import time

import pytest
import zenoh
from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.testing import free_port, wait_for

import secure

V = "rov/videoray"


@pytest.fixture
def system(tmp_path):
    folder = secure.make_pki(tmp_path / "pki")
    endpoint = f"tls/127.0.0.1:{free_port()}"
    router = secure.tls_router(folder, endpoint)
    sessions: list[zenoh.Session] = []

    def connect(name):
        s = secure.client(folder, name, endpoint)
        sessions.append(s)
        return s

    yield folder, endpoint, connect
    for s in sessions:
        s.close()
    router.close()


def test_a_client_without_a_certificate_cannot_connect(system):
    folder, endpoint, _ = system
    with pytest.raises(zenoh.ZError):
        zenoh.open(secure.anonymous_config(endpoint, ca=folder / "ca.crt"))
    plain = endpoint.replace("tls/", "tcp/")
    with pytest.raises(zenoh.ZError):
        zenoh.open(secure.anonymous_config(plain))


def test_a_certificate_from_another_ca_cannot_connect(system, tmp_path):
    _, endpoint, _ = system
    other = secure.make_pki(tmp_path / "other", services=("pilot",), operators=(), viewers=())
    with pytest.raises(zenoh.ZError):
        secure.client(other, "pilot", endpoint)


def _collect(session, key):
    got: list[bytes] = []
    sub = session.declare_subscriber(key, lambda s: got.append(s.payload.to_bytes()))
    return got, sub


def test_only_the_pilot_puts_thrusters_and_a_viewer_watches(system):
    _, _, connect = system
    gateway, pilot, viewer, alice, estimator = (
        connect(n) for n in ("gateway", "pilot", "bob", "alice", "estimator"))
    at_gateway, _sub1 = _collect(gateway, f"{V}/pilot/thrusters")
    at_viewer, _sub2 = _collect(viewer, f"{V}/**")
    time.sleep(0.5)  # declarations reach the router
    for _ in range(5):
        viewer.put(f"{V}/pilot/thrusters", b"viewer")
        alice.put(f"{V}/pilot/thrusters", b"operator")
        estimator.put(f"{V}/pilot/thrusters", b"estimator")
        pilot.put(f"{V}/pilot/thrusters", b"pilot")
    assert wait_for(lambda: len(at_gateway) >= 5, timeout_s=3.0)
    time.sleep(0.3)
    assert set(at_gateway) == {b"pilot"}  # nobody else's demand reaches the gateway
    # the viewer sees what the pilot sent (and its own puts, delivered inside its session)
    assert set(at_viewer) == {b"pilot", b"viewer"}


def test_a_forged_state_never_reaches_the_pilot(system):
    _, _, connect = system
    pilot, estimator, gateway = connect("pilot"), connect("estimator"), connect("gateway")
    at_pilot, _sub = _collect(pilot, f"{V}/estimator/state")
    time.sleep(0.5)
    gateway.put(f"{V}/estimator/state", b"forged")
    estimator.put(f"{V}/estimator/state", b"real")
    assert wait_for(lambda: at_pilot, timeout_s=3.0)
    time.sleep(0.3)
    assert at_pilot == [b"real"]


def test_command_rpcs_answer_operators_only(system):
    _, _, connect = system
    pilot, gateway, viewer, alice, console = (
        connect(n) for n in ("pilot", "gateway", "bob", "alice", "console"))
    calls: list[str] = []

    def serve(name):
        return rpc.serve(pilot, f"{V}/@rpc/pilot/{name}",
                         lambda req: calls.append(name) or {"mode": "manual"})

    _q = serve("mode")
    _status = rpc.serve(gateway, f"{V}/@rpc/gateway/status", lambda req: {"can": {}})
    time.sleep(0.5)
    with pytest.raises(LinkError):
        rpc.call(viewer, f"{V}/@rpc/pilot/mode", {"mode": "manual"}, timeout_s=1.0)
    with pytest.raises(LinkError):  # a service that carries no operator's commands
        rpc.call(gateway, f"{V}/@rpc/pilot/mode", {"mode": "manual"}, timeout_s=1.0)
    assert calls == []
    assert rpc.call(alice, f"{V}/@rpc/pilot/mode", {"mode": "manual"})["ok"] is True
    assert rpc.call(console, f"{V}/@rpc/pilot/mode", {"mode": "manual"})["ok"] is True
    assert calls == ["mode", "mode"]
    # a viewer reads what only reads
    assert rpc.call(viewer, f"{V}/@rpc/gateway/status", {})["ok"] is True


def test_a_service_serves_and_announces_only_itself(system):
    _, _, connect = system
    gateway, alice = connect("gateway"), connect("alice")
    _fake = rpc.serve(gateway, f"{V}/@rpc/pilot/mode", lambda req: {"mode": "auto"})
    _token = gateway.liveliness().declare_token(f"{V}/@alive/pilot")
    _own = gateway.liveliness().declare_token(f"{V}/@alive/gateway")
    time.sleep(0.5)
    with pytest.raises(LinkError):
        rpc.call(alice, f"{V}/@rpc/pilot/mode", {"mode": "auto"}, timeout_s=1.0)
    alive = wait_for(lambda: [str(r.ok.key_expr) for r in
                              alice.liveliness().get(f"{V}/@alive/*", timeout=1.0) if r.ok])
    assert alive == [f"{V}/@alive/gateway"]


def _service_session(folder, name, endpoint, tmp_path):
    """A session opened the way every service opens it: its own zenoh config file, the
    runner's settings on top (keep retrying the router, never exit)."""
    from rovnav.session import SessionOptions, open_session
    from rovnav_launcher import zenoh_config as zc

    path = zc.write(tmp_path / f"{name}.json5", zc.client_config(folder, name, [endpoint]))
    return open_session(SessionOptions(connect=[endpoint], zenoh_config_file=str(path),
                                       explicit=frozenset({"connect"})), wait=True)


def test_clients_ride_out_a_router_restart(tmp_path):
    """`rovnav router` killed with -9 and started again: states flow again, no manual step."""
    import signal
    import subprocess
    import sys
    import threading

    folder = secure.make_pki(tmp_path / "pki")
    endpoint = f"tls/127.0.0.1:{free_port()}"
    cmd = [sys.executable, "-m", "rovnav_launcher", "router", "--pki", str(folder),
           "--listen", endpoint]

    def start():
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
        assert "listening on" in (proc.stdout.readline() if proc.stdout else "")
        return proc

    router = start()
    estimator = _service_session(folder, "estimator", endpoint, tmp_path)
    pilot = _service_session(folder, "pilot", endpoint, tmp_path)
    got, _sub = _collect(pilot, f"{V}/estimator/state")
    stop = threading.Event()

    def publish():
        n = 0
        while not stop.wait(0.05):
            n += 1
            estimator.put(f"{V}/estimator/state", str(n).encode())

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        assert wait_for(lambda: len(got) > 5, timeout_s=5.0)
        router.send_signal(signal.SIGKILL)
        router.wait(5)
        time.sleep(1.0)
        before = len(got)
        time.sleep(0.5)
        assert len(got) == before  # nothing flows without the router
        router = start()
        assert wait_for(lambda: len(got) > before + 5, timeout_s=20.0), "states did not resume"
    finally:
        stop.set()
        thread.join(2)
        estimator.close()
        pilot.close()
        router.terminate()
        router.wait(5)


@pytest.mark.slow
def test_rovnav_up_with_certificates_runs_each_service_as_itself(tmp_path):
    """`rovnav up --pki`: a TLS router with ACL, each child with its own identity; a viewer
    sees the samples, a client without a certificate sees nothing."""
    from apiclient import ApiClient
    from system import System

    folder = tmp_path / "pki"
    from rovnav_launcher import pki as pki_mod

    pki_mod.init(folder)
    pki_mod.issue(folder, "bob", "viewer")
    sysm = System("--only", "sim,gateway", "--pki", str(folder))
    sysm.endpoint = f"tls/127.0.0.1:{sysm.router_port}"
    sysm.args[sysm.args.index("--listen") + 1] = sysm.endpoint
    sysm.start()
    viewer = None
    try:
        tls = secure.tls_section(folder, "bob")
        viewer = wait_for(lambda: _api_client(ApiClient, sysm.endpoint, tls), 30)
        assert viewer is not None, sysm.log()
        viewer.watch("gateway/navmodule")
        assert wait_for(lambda: viewer.age_s("gateway/navmodule") < 0.5, 30), sysm.log()
        assert {"sim", "gateway"} <= viewer.alive()
        for name in ("sim", "gateway"):  # issued by `rovnav up`, one config each
            conf = json.loads((folder / "zenoh" / f"{name}.json5").read_text())
            assert conf["transport"]["link"]["tls"]["connect_certificate"].endswith(f"{name}.crt")
        assert "mTLS + access control" in sysm.log()
        with pytest.raises(zenoh.ZError):
            zenoh.open(secure.anonymous_config(sysm.endpoint, ca=folder / "ca.crt"))
    finally:
        if viewer is not None:
            viewer.close()
        assert sysm.stop() == 0, sysm.log()


def _api_client(cls, endpoint, tls):
    try:
        return cls(endpoint, tls=tls)
    except zenoh.ZError:  # the router is not listening yet
        return None
