"""The console's doors over real HTTP: commands whatever their body, Origin and content type,
per-client login throttling, anonymous reads that never hold up an operator, HTTPS."""

from __future__ import annotations

import datetime
import ipaddress
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
import websockets.sync.client as ws_client
from websockets.exceptions import InvalidStatus

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.session import SessionOptions, open_session
from rovnav_console.app import create_app
from rovnav_console.auth import OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.server import BackgroundServer

PASSWORD = "test-operator-pw"  # the console fixture's (conftest.py)


def _login(c: httpx.Client) -> None:
    r = c.post("/api/login", json={"password": PASSWORD})
    assert r.status_code == 200, r.text


class Served:
    """RPCs on their own session that record what they were asked."""

    def __init__(self, session, served: dict[str, object]):
        keys = VehicleKeys("videoray")
        self.calls: list[tuple[str, dict | None]] = []
        self.pool = ThreadPoolExecutor(max_workers=80)
        self._declared = []
        for path, reply in served.items():
            service, name = path.split("/")
            self._declared.append(rpc.serve(session, keys.rpc(service, name),
                                            self._handler(path, reply), pool=self.pool))

    def _handler(self, path, reply):
        def handle(req):
            self.calls.append((path, req))
            return reply(req) if callable(reply) else dict(reply)  # type: ignore[arg-type]
        return handle

    def close(self):
        for d in self._declared:
            d.undeclare()
        self.pool.shutdown(wait=False, cancel_futures=True)


@pytest.fixture
def served(session_factory):
    s = Served(session_factory(), {"estimator/calibrate": {"samples": 1}, "sim/reset": {"pose": {}},
                                   "pilot/mode": {"mode": "idle"}, "pilot/mission": {"name": ""}})
    yield s
    s.close()


def test_empty_posts_to_command_rpcs_need_the_operator(console, served):
    url, _ = console
    with httpx.Client(base_url=url, timeout=10) as c:
        for path in ("estimator/calibrate", "sim/reset"):
            r = c.post(f"/api/rpc/{path}")  # no body at all
            assert r.status_code == 401, (path, r.text)
            r = c.post(f"/api/rpc/{path}", content=b"", headers={"content-type": "application/json"})
            assert r.status_code == 401, (path, r.text)
        assert served.calls == []  # neither reached a service
        assert c.post("/api/rpc/pilot/mission").json()["ok"]  # a declared read stays open
        _login(c)
        assert c.post("/api/rpc/sim/reset").json()["ok"]
    assert served.calls[-1] == ("sim/reset", None)


def test_cross_origin_and_non_json_posts_are_refused(console, served):
    url, _ = console
    with httpx.Client(base_url=url, timeout=10) as c:
        _login(c)
        evil = {"origin": "http://evil.example", "content-type": "application/json"}
        r = c.post("/api/rpc/pilot/mode", content=b'{"mode": "auto"}', headers=evil)
        assert r.status_code == 403 and "cross-origin" in r.json()["error"]
        r = c.post("/api/rpc/pilot/mode", content=b'{"mode": "auto"}',
                   headers={"content-type": "text/plain"})
        assert r.status_code == 415 and "application/json" in r.json()["error"]
        r = c.post("/api/login", content=b'{"password": "x"}', headers=evil)
        assert r.status_code == 403
        assert served.calls == []
        own = {"origin": url, "content-type": "application/json"}
        r = c.post("/api/rpc/pilot/mode", content=b'{"mode": "auto"}', headers=own)
        assert r.status_code == 200 and r.json()["ok"]
    assert served.calls == [("pilot/mode", {"mode": "auto"})]


def test_websocket_from_another_origin_is_refused(console):
    url, _ = console
    ws_url = url.replace("http://", "ws://") + "/ws"
    with pytest.raises(InvalidStatus):
        ws_client.connect(ws_url, origin="http://evil.example", open_timeout=5)  # type: ignore[arg-type]
    with ws_client.connect(ws_url, origin=url, open_timeout=5) as ws:  # type: ignore[arg-type]
        assert '"hello"' in str(ws.recv(timeout=5))


def test_wrong_passwords_lock_out_their_sender_only(console):
    url, _ = console
    stranger = httpx.Client(base_url=url, timeout=10,
                            transport=httpx.HTTPTransport(local_address="127.0.0.2"))
    with stranger, httpx.Client(base_url=url, timeout=10) as operator:
        for _ in range(5):
            assert stranger.post("/api/login", json={"password": "guess"}).status_code == 401
        assert operator.post("/api/login", json={"password": PASSWORD}).status_code == 200
        r = stranger.post("/api/login", json={"password": PASSWORD})
        assert r.status_code == 429 and "127.0.0.2" in r.json()["error"]


def test_slow_anonymous_reads_never_hold_up_an_operator(console, session_factory, served):
    """Sixty anonymous reads of an RPC that answers in 20 s; the operator's command still
    answers at once (on the old console it waited for the readers' threads)."""
    release = threading.Event()

    def slow(req):
        release.wait(20.0)
        return {"points": []}

    slow_rpcs = Served(session_factory(), {"tracker/calibration": slow})
    url, _ = console
    try:
        with httpx.Client(base_url=url, timeout=30) as op:
            _login(op)
            statuses: list[int] = []
            waits_s: list[float] = []

            # one client, 60 connections: the anonymous readers come from one place
            anon = httpx.Client(base_url=url, timeout=40, limits=httpx.Limits(max_connections=100))

            def read() -> None:
                t0 = time.monotonic()
                statuses.append(anon.post("/api/rpc/tracker/calibration?timeout_s=30").status_code)
                waits_s.append(time.monotonic() - t0)

            readers = [threading.Thread(target=read) for _ in range(60)]
            for t in readers:
                t.start()
            # every reader is in: waiting at the service or already answered (refused as busy)
            started = time.monotonic()
            deadline = time.monotonic() + 15
            while len(slow_rpcs.calls) + len(statuses) < 40 and time.monotonic() < deadline:
                time.sleep(0.05)
            assert len(slow_rpcs.calls) + len(statuses) >= 40
            time.sleep(0.3)
            t0 = time.monotonic()
            r = op.post("/api/rpc/pilot/mode", json={"mode": "hold"})
            took_s = time.monotonic() - t0
            print(f"operator command behind 60 slow anonymous reads: {took_s:.3f} s "
                  f"(readers in after {t0 - started:.1f} s)")
            assert r.status_code == 200 and r.json()["ok"]
            assert took_s < 2.0, f"operator command took {took_s:.2f} s behind anonymous reads"
            release.set()
            for t in readers:
                t.join(timeout=40)
            anon.close()
        # the readers were bounded: most refused at once as busy, the admitted ones cut off by
        # the anonymous time limit (504) instead of holding a thread for the 30 s they asked
        assert len(statuses) == 60
        assert set(statuses) <= {200, 503, 504}, statuses
        assert statuses.count(503) >= 30
        assert max(waits_s) < 25.0
    finally:
        release.set()
        slow_rpcs.close()


def _self_signed(tmp_path) -> tuple[str, str]:
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "127.0.0.1")])
    now = datetime.datetime.now(datetime.UTC)
    cert = (x509.CertificateBuilder().subject_name(name).issuer_name(name).public_key(key.public_key())
            .serial_number(x509.random_serial_number()).not_valid_before(now - datetime.timedelta(hours=1))
            .not_valid_after(now + datetime.timedelta(days=1))
            .add_extension(x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                           critical=False)
            .sign(key, hashes.SHA256()))
    cert_path, key_path = tmp_path / "console.pem", tmp_path / "console.key"
    cert_path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    key_path.write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                           serialization.NoEncryption()))
    return str(cert_path), str(key_path)


def test_https_with_a_certificate(zenoh_router, port, tmp_path, served):
    cert, key = _self_signed(tmp_path)
    session = open_session(SessionOptions(mode="client", connect=[zenoh_router]))
    bridge = Bridge(session, "videoray", rpc_timeout_s=2.0).start()
    server = BackgroundServer(create_app(bridge, OperatorAuth(PASSWORD)), port=port,
                              tls_cert=cert, tls_key=key).start()
    try:
        assert server.url.startswith("https://")
        with httpx.Client(base_url=server.url, verify=cert, timeout=10) as c:
            r = c.post("/api/login", json={"password": PASSWORD})
            assert r.status_code == 200
            assert "secure" in r.headers["set-cookie"].lower()  # the cookie never goes over http
            r = c.post("/api/rpc/pilot/mode", json={"mode": "hold"}, headers={"origin": server.url})
            assert r.json()["ok"]
            r = c.post("/api/rpc/pilot/mode", json={"mode": "hold"},
                       headers={"origin": server.url.replace("https", "http", 1)})
            assert r.status_code == 403  # the http twin of the page is another origin
    finally:
        server.stop()
        bridge.close()
        session.close()
