"""Fan-out core: downsampling, latest-wins coalescing, video gating, vehicle filter."""

from __future__ import annotations

from rovnav_console.fanout import Hub, Message, Registry, interval_for, is_video_topic


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def state(seq: int, vehicle: str = "videoray") -> Message:
    return Message("sample", vehicle, "estimator/state", {"seq": seq})


def video(seq: int, camera: str = "front") -> Message:
    return Message("video", "videoray", f"video/{camera}/jpeg", {"seq": seq}, jpeg=b"\xff\xd8")


def make():
    clock = FakeClock()
    hub = Hub(clock, video_ack_timeout_s=2.0)
    wakes = []
    box = hub.add_client(lambda: wakes.append(1), vehicle="videoray")
    return clock, hub, box, wakes


def test_topic_rates():
    assert interval_for("estimator/state") == 1 / 20
    assert interval_for("pilot/status") == 1 / 5
    assert interval_for("something/new") == 1 / 5
    assert is_video_topic("video/front/jpeg") and not is_video_topic("video/status")


def test_state_downsampled_to_20_hz_and_last_value_kept():
    clock, hub, box, wakes = make()
    delivered = []
    # 1 s of a 905 Hz publisher, the sender polling whenever woken
    for i in range(905):
        clock.t = 100.0 + i / 905
        hub.publish(state(i))
        msgs, _ = box.take()
        delivered += [m.data["seq"] for m in msgs]
    clock.t += 1.0
    msgs, wait = box.take()
    delivered += [m.data["seq"] for m in msgs]
    assert 19 <= len(delivered) <= 22
    assert delivered[0] == 0 and delivered[-1] == 904  # the newest value always arrives
    assert wait is None
    assert box.stats.coalesced == 905 - len(delivered)
    assert len(wakes) == len(delivered)  # woken once per delivery, not once per sample


def test_held_sample_reports_when_due():
    clock, hub, box, _ = make()
    hub.publish(state(0))
    assert [m.data["seq"] for m in box.take()[0]] == [0]
    clock.t += 0.01
    hub.publish(state(1))
    msgs, wait = box.take()
    assert msgs == [] and abs(wait - 0.04) < 1e-9
    clock.t += 0.04
    assert [m.data["seq"] for m in box.take()[0]] == [1]


def test_slow_client_memory_is_bounded_by_topics():
    clock, hub, box, _ = make()
    topics = ["estimator/state", "pilot/status", "gateway/icb"]
    for i in range(10_000):
        hub.publish(Message("sample", "videoray", topics[i % 3], {"seq": i}))
    clock.t += 1.0
    msgs, _ = box.take()
    assert sorted(m.topic for m in msgs) == sorted(topics)
    assert {m.data["seq"] for m in msgs} == {9999, 9998, 9997}


def test_video_one_frame_in_flight_until_ack():
    clock, hub, box, _ = make()
    hub.publish(video(0))
    assert [m.data["seq"] for m in box.take()[0]] == [0]
    for seq in (1, 2, 3):
        hub.publish(video(seq))
    msgs, wait = box.take()
    assert msgs == [] and wait == 2.0  # frame 0 still in flight
    box.ack_video("videoray", "video/front/jpeg")
    assert [m.data["seq"] for m in box.take()[0]] == [3]  # the stale ones were dropped
    assert box.stats.video_dropped == 2 and box.stats.video_sent == 2


def test_video_ack_timeout_lets_next_frame_go():
    clock, hub, box, _ = make()
    hub.publish(video(0))
    box.take()
    hub.publish(video(1))
    clock.t += 2.5  # the browser never acknowledged (lost tab, crashed decoder)
    assert [m.data["seq"] for m in box.take()[0]] == [1]


def test_cameras_are_independent():
    clock, hub, box, _ = make()
    hub.publish(video(0, "front"))
    hub.publish(video(0, "rear"))
    assert sorted(m.topic for m in box.take()[0]) == ["video/front/jpeg", "video/rear/jpeg"]


def test_several_clients_and_vehicle_filter():
    clock = FakeClock()
    hub = Hub(clock)
    a = hub.add_client(lambda: None, vehicle="videoray")
    b = hub.add_client(lambda: None, vehicle="other")
    c = hub.add_client(lambda: None, vehicle=None)
    hub.publish(state(1, "videoray"))
    hub.publish(Message("sample", "other", "estimator/state", {"seq": 2}))
    hub.broadcast({"type": "alive"})
    kinds = lambda box: sorted((m.kind, m.vehicle) for m in box.take()[0])  # noqa: E731
    assert kinds(a) == [("event", ""), ("sample", "videoray")]
    assert kinds(b) == [("event", ""), ("sample", "other")]
    assert kinds(c) == [("event", ""), ("sample", "other"), ("sample", "videoray")]
    hub.remove_client(c)
    assert hub.clients == 2
    b.select("videoray")
    clock.t += 1
    hub.publish(state(3, "videoray"))
    assert [m.data["seq"] for m in b.take()[0]] == [3]


def test_registry_alive_and_vehicles():
    reg = Registry()
    assert reg.set_alive("videoray", "pilot", True)
    assert not reg.set_alive("videoray", "pilot", True)
    assert reg.saw("rov2") and not reg.saw("rov2")
    assert reg.vehicles() == ["rov2", "videoray"]
    assert reg.set_alive("videoray", "pilot", False)
    assert reg.snapshot() == {"videoray": []}
    assert reg.vehicles() == ["rov2"]
