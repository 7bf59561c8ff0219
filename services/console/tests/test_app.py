"""HTTP API: who may command, RPC proxying, mission files, the WebSocket (no browser)."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from rovnav.errors import LinkError
from rovnav_console.app import create_app
from rovnav_console.doors import needs_operator
from rovnav_console.auth import OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.fanout import Hub, Message
from rovnav_console.wire import decode_video
from rovnav.testing import wait_for


class FakeSubscriber:
    def __init__(self, session, key) -> None:
        self.session, self.key = session, key

    def undeclare(self) -> None:
        self.session.subscribed.remove(self.key)


class FakeSession:
    """Records which keys are subscribed (the bridge's on-demand video subscriptions)."""

    def __init__(self) -> None:
        self.subscribed: list[str] = []
        self.puts: list[tuple[str, bytes]] = []

    def declare_subscriber(self, key, callback):
        self.subscribed.append(key)
        return FakeSubscriber(self, key)

    def put(self, key, payload):
        self.puts.append((key, payload))


class FakeBridge(Bridge):
    """A bridge without Zenoh: RPCs are answered from a table."""

    def __init__(self) -> None:
        super().__init__(session=FakeSession(), vehicle="videoray", hub=Hub())  # type: ignore[arg-type]
        self.calls = []

    def call(self, service, name, request, vehicle=None, timeout_s=None):
        self.calls.append((service, name, request, vehicle, timeout_s))
        if service == "nobody":
            raise LinkError("no reply from rov/videoray/@rpc/nobody/x within 3.0 s")
        if name == "gains" and request and request.get("yaw_kp", 0) < 0:
            return {"ok": False, "error": "yaw_kp must be >= 0"}
        return {"ok": True, "echo": request, "nan": float("nan")}


@pytest.fixture
def client():
    bridge = FakeBridge()
    app = create_app(bridge, OperatorAuth("pw"))
    with TestClient(app) as c:
        c.bridge = bridge
        yield c


def login(c) -> None:
    r = c.post("/api/login", json={"password": "pw"})
    assert r.status_code == 200 and r.json()["ok"]


def test_page_and_static_files_are_served(client):
    r = client.get("/")
    assert r.status_code == 200 and "rovnav" in r.text
    for name in ("app.js", "map.js", "gauges.js", "mission.js", "manual.js", "forms.js", "api.js",
                 "style.css"):
        assert client.get(f"/static/{name}").status_code == 200, name


def test_commands_need_login(client):
    mission = {"name": "m", "waypoints": [{"x_m": 1, "y_m": 2, "z_m": 1, "radius_m": 1}]}
    r = client.post("/api/rpc/pilot/mission", json=mission)
    assert r.status_code == 401 and "login" in r.json()["error"]
    assert client.post("/api/rpc/pilot/mode", json={"mode": "auto"}).status_code == 401
    assert client.post("/api/rpc/pilot/manual", json={"surge": 1, "yaw": 0, "heave": 0}).status_code == 401
    assert client.post("/api/rpc/pilot/pattern", json={"type": "line", "upload": True}).status_code == 401
    assert client.bridge.calls == []  # nothing reached the vehicle
    # watching and previewing are open
    assert client.post("/api/rpc/pilot/mission").status_code == 200
    assert client.post("/api/rpc/pilot/pattern", json={"type": "line", "upload": False}).status_code == 200
    assert client.post("/api/login", json={"password": "nope"}).status_code == 401
    login(client)
    assert client.get("/api/info").json()["authenticated"] is True
    r = client.post("/api/rpc/pilot/mission?vehicle=rov2", json=mission)
    assert r.status_code == 200 and r.json()["echo"] == mission
    assert client.bridge.calls[-1][3] == "rov2"
    client.post("/api/logout")
    assert client.post("/api/rpc/pilot/mode", json={"mode": "auto"}).status_code == 401


def test_bearer_token_works(client):
    token = client.post("/api/login", json={"password": "pw"}).json()["token"]
    client.cookies.clear()
    r = client.post("/api/rpc/pilot/mode", json={"mode": "hold"},
                    headers={"Authorization": f"Bearer {token}"})
    assert r.status_code == 200


def test_rpc_errors_are_passed_verbatim(client):
    login(client)
    r = client.post("/api/rpc/pilot/gains", json={"yaw_kp": -1})
    assert r.status_code == 200 and r.json() == {"ok": False, "error": "yaw_kp must be >= 0"}
    r = client.post("/api/rpc/nobody/x", json={})
    assert r.status_code == 504 and "no reply" in r.json()["error"]
    r = client.post("/api/rpc/pilot/gains", content=b"{not json",
                    headers={"content-type": "application/json"})
    assert r.status_code == 400 and "not valid JSON" in r.json()["error"]
    r = client.post("/api/rpc/pilot/gains", json=[1, 2])
    assert r.status_code == 400
    r = client.post("/api/rpc/estimator/calibrate?timeout_s=99", json={})
    assert r.status_code == 400 and "timeout_s" in r.json()["error"]
    r = client.post("/api/rpc/estimator/calibrate?timeout_s=10", json={"duration_s": 2})
    assert r.status_code == 200 and client.bridge.calls[-1][4] == 10
    assert r.json()["nan"] is None  # browsers cannot parse NaN


def test_login_lockout_answers_429(client):
    for _ in range(5):
        client.post("/api/login", json={"password": "guess"})
    r = client.post("/api/login", json={"password": "pw"})
    assert r.status_code == 429 and "try again" in r.json()["error"]


def test_mission_file_endpoints(client):
    mission = {"name": "m", "waypoints": [{"x_m": 1, "y_m": 2, "z_m": 1, "radius_m": 1}]}
    toml = client.post("/api/mission/format", json={"mission": mission, "format": "toml"})
    assert toml.status_code == 200 and "[[waypoints]]" in toml.text
    back = client.post("/api/mission/parse", json={"text": toml.text, "filename": "m.toml"})
    assert back.json()["mission"]["waypoints"][0]["y_m"] == 2.0
    bad = client.post("/api/mission/parse", json={"text": '{"waypoints": []}', "filename": "m.json"})
    assert bad.status_code == 400 and "1 to 1000" in bad.json()["error"]


def test_needs_operator():
    assert not needs_operator("pilot", "mission", None)
    assert not needs_operator("pilot", "pattern", {"upload": False})
    assert needs_operator("pilot", "pattern", {})
    assert needs_operator("pilot", "gains", {})
    # commands whatever their body, and unknown RPCs are commands
    assert needs_operator("estimator", "calibrate", None)
    assert needs_operator("sim", "reset", None)
    assert needs_operator("sim", "fault", None)
    assert needs_operator("pilot", "manual", None)
    assert needs_operator("someone", "else", None)
    assert not needs_operator("recorder", "recording", None)
    assert needs_operator("recorder", "recording", {"recording": True})


def test_websocket_hello_samples_video_and_garbage(client):
    hub = client.bridge.hub
    with client.websocket_connect("/ws") as ws:
        hello = json.loads(ws.receive_text())
        assert hello["type"] == "hello" and hello["vehicle"] == "videoray"
        control = json.loads(ws.receive_text())
        assert control["type"] == "control" and control["holder"] is None
        ws.send_text("garbage that is not JSON")  # ignored, the socket stays up
        ws.send_text(json.dumps([1]))
        ws.send_bytes(b"\x00\x01")
        hub.publish(Message("sample", "videoray", "estimator/state", {"seq": 1, "x_m": float("inf")}, 1.0))
        msg = json.loads(ws.receive_text())
        assert msg["topic"] == "estimator/state" and msg["data"]["x_m"] is None
        hub.publish(Message("video", "videoray", "video/front/jpeg", {"seq": 7}, 2.0, b"\xff\xd8"))
        head, jpeg = decode_video(ws.receive_bytes())
        assert head["seq"] == 7 and jpeg == b"\xff\xd8"
        ws.send_text(json.dumps({"type": "ack", "vehicle": "videoray", "topic": "video/front/jpeg"}))
        hub.publish(Message("video", "videoray", "video/front/jpeg", {"seq": 8}, 2.0, b"\xff\xd8"))
        assert decode_video(ws.receive_bytes())[0]["seq"] == 8
        assert hub.clients == 1


def test_video_is_subscribed_only_while_a_browser_watches(client):
    bridge, subscribed = client.bridge, client.bridge.session.subscribed
    assert subscribed == []  # no browser: no video subscription
    with client.websocket_connect("/ws") as ws1:
        ws1.receive_text()  # hello: the browser is attached
        assert subscribed == ["rov/videoray/video/*/jpeg"]
        with client.websocket_connect("/ws") as ws2:
            ws2.receive_text()
            assert subscribed == ["rov/videoray/video/*/jpeg"]  # shared by both browsers
            ws2.send_text(json.dumps({"type": "select", "vehicle": "rov2"}))
            ws2.send_text(json.dumps({"type": "select", "vehicle": "a/**"}))  # garbage: nothing
            ws2.send_text(json.dumps({"type": "select", "vehicle": "rov2"}))
            client.get("/api/info")  # a round trip so the selects are handled
            assert wait_for(lambda: sorted(subscribed) == ["rov/rov2/video/*/jpeg",
                                                           "rov/videoray/video/*/jpeg"])
            assert client.get("/api/info").json()["video_subscriptions"] == {"videoray": 1, "rov2": 1}
        assert wait_for(lambda: subscribed == ["rov/videoray/video/*/jpeg"])  # rov2's last one left
    assert wait_for(lambda: subscribed == [])
    assert bridge.video_subscriptions() == {}


def test_a_logged_in_page_heartbeat_is_an_operator_heartbeat(client):
    from rovnav.messages import OperatorHeartbeat, decode

    puts = client.bridge.session.puts
    assert client.post("/api/heartbeat", json={}).status_code == 401  # nobody logged in
    assert puts == []
    login(client)
    assert client.post("/api/heartbeat", json={}).json() == {"ok": True}
    assert client.post("/api/heartbeat", json={"vehicle": "rov2"}).status_code == 200
    assert client.post("/api/heartbeat", json={"vehicle": "no/such"}).status_code == 400
    assert [k for k, _ in puts] == ["rov/videoray/operator/heartbeat", "rov/rov2/operator/heartbeat"]
    beat = decode(OperatorHeartbeat, puts[0][1])
    assert beat.operator == "console" and beat.t > 0
    client.post("/api/logout")
    assert client.post("/api/heartbeat", json={}).status_code == 401
    assert len(puts) == 2
