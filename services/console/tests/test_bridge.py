"""Bridge: sample decoding, bad input counted and dropped, liveliness, over a real router."""

from __future__ import annotations

import json
import time

import msgpack
import pytest

from rovnav import rpc
from rovnav.errors import LinkError, RequestError
from rovnav_console.bridge import Bridge, to_message
from rovnav_console.fanout import Hub
from rovnav_console.wire import decode_video, encode_text, encode_video, jsonable
from rovnav.testing import wait_for


def pack(obj) -> bytes:
    return msgpack.packb(obj, use_bin_type=True)


class SinkHub:
    """A fake hub that records what the bridge hands it."""

    def __init__(self) -> None:
        self.published, self.broadcasts = [], []
        self.clients = 0

    def publish(self, msg) -> None:
        self.published.append(msg)

    def broadcast(self, data) -> None:
        self.broadcasts.append(data)


def test_to_message_and_wire():
    msg = to_message("rov/v1/estimator/state", pack({"t": 1.0, "seq": 0, "x_m": float("nan"),
                                                      "raw": b"\x01\x02"}), 5.0)
    assert (msg.kind, msg.vehicle, msg.topic) == ("sample", "v1", "estimator/state")
    text = json.loads(encode_text(msg))  # NaN must not reach JSON.parse
    assert text["data"]["x_m"] is None and text["data"]["raw"] == "0102" and text["rx_t"] == 5.0
    vid = to_message("rov/v1/video/front/jpeg", pack({"t": 1.0, "seq": 3, "width": 4, "height": 2,
                                                      "jpeg": b"\xff\xd8jpeg"}), 6.0)
    head, jpeg = decode_video(encode_video(vid))
    assert jpeg == b"\xff\xd8jpeg" and head["camera"] == "front" and head["seq"] == 3
    assert jsonable({"a": [float("inf"), 1]}) == {"a": [None, 1]}


def test_bad_samples_are_counted_and_dropped():
    hub = SinkHub()
    bridge = Bridge(session=None, vehicle="videoray", hub=hub)  # type: ignore[arg-type]
    bridge.handle_sample("rov/videoray/estimator/state", b"\xc1garbage")
    bridge.handle_sample("rov/videoray/estimator/state", pack([1, 2, 3]))
    bridge.handle_sample("rov/videoray/video/front/jpeg", pack({"t": 0, "seq": 0}))
    bridge.handle_sample("rov", pack({"t": 0}))
    assert hub.published == [] and sum(bridge.dropped.values()) == 4
    bridge.handle_sample("rov/videoray/pilot/status", pack({"t": 0, "seq": 0, "mode": "idle"}))
    assert len(hub.published) == 1 and bridge.received == 1
    assert hub.broadcasts[-1]["vehicles"] == ["videoray"]  # a new vehicle was announced


def test_bad_rpc_names_are_refused():
    bridge = Bridge(session=None, vehicle="videoray", hub=SinkHub())  # type: ignore[arg-type]
    with pytest.raises(RequestError):
        bridge.call("pilot", "mission/../x", None)
    with pytest.raises(RequestError):
        bridge.call("pilot", "mission", None, vehicle="a b")


def test_bridge_over_router_sees_samples_tokens_and_proxies_rpc(session_factory):
    pub_session, console_session = session_factory(), session_factory()
    token = pub_session.liveliness().declare_token("rov/videoray/@alive/pilot")
    hub = SinkHub()
    bridge = Bridge(console_session, "videoray", hub=hub, rpc_timeout_s=1.0).start()
    try:
        assert wait_for(lambda: "pilot" in bridge.registry.alive.get("videoray", set()))  # history
        q = rpc.serve(pub_session, "rov/videoray/@rpc/pilot/mode", lambda req: {"mode": "hold"})

        def answered():  # the queryable reaches the router a moment after serve() returns
            try:
                return bridge.call("pilot", "mode", {"mode": "hold"})
            except LinkError:
                return None
        assert wait_for(answered, 10) == {"ok": True, "mode": "hold"}
        pub_session.put("rov/rov2/estimator/state", pack({"t": 1.0, "seq": 0, "x_m": 1.0}))
        pub_session.put("rov/rov2/estimator/state", b"not msgpack \xc1")
        assert wait_for(lambda: len(hub.published) == 1 and sum(bridge.dropped.values()) == 1)
        assert hub.published[0].vehicle == "rov2"
        assert wait_for(lambda: bridge.alive_message()["vehicles"] == ["rov2", "videoray"])
        token.undeclare()
        assert wait_for(lambda: "pilot" not in bridge.registry.alive["videoray"])
        q.undeclare()
        with pytest.raises(LinkError):
            bridge.call("estimator", "params", None)
    finally:
        bridge.close()


class RecordingHub(Hub):
    """A real hub (browsers can attach) that also records what the bridge hands it."""

    def __init__(self) -> None:
        super().__init__()
        self.published, self.broadcasts = [], []

    def publish(self, msg) -> None:
        self.published.append(msg)
        super().publish(msg)


def _matching(pub) -> bool:
    status = pub.matching_status
    return bool(getattr(status, "matching", status))


def test_video_publisher_has_no_subscriber_until_a_browser_watches(session_factory):
    """The video service captures only while its frame publisher matches a subscriber."""
    video_session, console_session = session_factory(), session_factory()
    frames = video_session.declare_publisher("rov/videoray/video/front/jpeg")
    status = video_session.declare_publisher("rov/videoray/video/status")
    hub = RecordingHub()
    bridge = Bridge(console_session, "videoray", hub=hub).start()
    try:
        # The non-video samples (video/status included) still arrive...
        assert wait_for(lambda: (status.put(pack({"t": 0.0, "seq": 0, "online": True})),
                                 any(m.topic == "video/status" for m in hub.published))[1])
        # ...but the frame publisher sees nobody.
        time.sleep(0.3)  # a wrong subscription would have propagated by now
        assert not _matching(frames)
        box = bridge.attach(lambda: None)
        assert wait_for(lambda: _matching(frames))
        frames.put(pack({"t": 1.0, "seq": 1, "width": 2, "height": 2, "jpeg": b"\xff\xd8x"}))
        assert wait_for(lambda: any(m.kind == "video" for m in hub.published))
        bridge.select(box, "other")  # watching another vehicle: this one's camera can rest
        assert wait_for(lambda: not _matching(frames))
        bridge.select(box, None)  # every vehicle
        assert wait_for(lambda: _matching(frames))
        second = bridge.attach(lambda: None)
        hub.published.clear()
        frames.put(pack({"t": 2.0, "seq": 2, "width": 2, "height": 2, "jpeg": b"\xff\xd8y"}))
        assert wait_for(lambda: any(m.kind == "video" for m in hub.published))
        time.sleep(0.2)
        assert sum(m.kind == "video" for m in hub.published) == 1  # not once per subscriber
        bridge.detach(box)
        assert _matching(frames)  # the second browser still watches
        bridge.detach(second)
        assert wait_for(lambda: not _matching(frames))
        assert bridge.video_subscriptions() == {}
    finally:
        bridge.close()
