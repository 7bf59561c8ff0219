"""The video service through a real Zenoh router: frames, idling, settings, lost sources."""

from __future__ import annotations

import json
import threading
import time

import cv2
import numpy as np
import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import VideoFrame, VideoStatus, decode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_video.capture import OpenCvSource
from rovnav_video.config import VideoConfig
from rovnav_video.service import VideoService
from rovnav.testing import wait_for

KEYS = VehicleKeys()


class CountingSource:
    """A real source that counts what the service asks of it."""

    def __init__(self, inner):
        self.inner, self.description = inner, inner.description
        self.opens = self.reads = self.closes = 0

    def open(self):
        self.opens += 1
        self.inner.open()

    def read(self):
        self.reads += 1
        return self.inner.read()

    def close(self):
        self.closes += 1
        self.inner.close()


class Collector:
    """Decoded samples of one key, with a wait helper."""

    def __init__(self, session, key, cls):
        self.items, self.cond = [], threading.Condition()
        self.cls = cls
        self.sub = session.declare_subscriber(key, self._on)

    def _on(self, sample):
        msg = decode(self.cls, sample.payload.to_bytes())
        with self.cond:
            self.items.append(msg)
            self.cond.notify_all()

    def wait_for(self, pred, timeout_s=5.0):
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while True:
                found = [m for m in self.items if pred(m)]
                if found:
                    return found
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"timed out; last samples: {self.items[-3:]}")
                self.cond.wait(left)

    def wait_count(self, n, timeout_s=5.0):
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while len(self.items) < n:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"only {len(self.items)} of {n} samples")
                self.cond.wait(left)
            return list(self.items)

    def close(self):
        self.sub.undeclare()


@pytest.fixture
def start_service(session_factory):
    made = []

    def make(frame_source=None, **settings):
        shell = ServiceShell("video", SessionOptions(), session=session_factory())
        service = VideoService(shell, VideoConfig(**settings), source=frame_source).start()
        made.append((service, shell))
        return service

    yield make
    for service, shell in made:
        service.stop()
        shell.close()


def test_frames_only_while_subscribed(start_service, session_factory, video_file):
    src = CountingSource(OpenCvSource(video_file))
    service = start_service(src, source=video_file)
    viewer = session_factory()
    status = Collector(viewer, KEYS.video_status, VideoStatus)
    idle = status.wait_for(lambda s: s.state == "idle")[0]
    assert idle.subscribers is False and idle.online is False and idle.camera == "front"
    time.sleep(0.5)
    assert (src.opens, src.reads, service.frames_encoded) == (0, 0, 0)

    frames = Collector(viewer, KEYS.video_jpeg("front"), VideoFrame)
    got = frames.wait_count(12)
    seqs = [f.seq for f in got]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    assert all((f.width, f.height, f.camera) == (160, 120, "front") for f in got)
    img = cv2.imdecode(np.frombuffer(got[-1].jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (120, 160, 3)
    live = status.wait_for(lambda s: s.online and s.subscribers)[-1]
    assert live.source == video_file and live.error == ""

    frames.close()
    assert wait_for(lambda: src.closes >= 1 and not service.policy.is_open)
    reads, encoded = src.reads, service.frames_encoded
    time.sleep(0.5)
    assert (src.reads, service.frames_encoded) == (reads, encoded)
    status.wait_for(lambda s: s.state == "idle" and s.t > live.t)

    again = Collector(viewer, KEYS.video_jpeg("front"), VideoFrame)  # a new viewer: resumes
    later = again.wait_count(3)
    assert later[0].seq > seqs[-1] and src.opens == 2


def test_settings_rpc_round_trip_and_validation(start_service, session_factory, video_file):
    start_service(OpenCvSource(video_file), source=video_file)
    client = session_factory()
    key = KEYS.rpc("video", "settings")
    assert rpc.call(client, key) == {"ok": True, "quality": 80, "rate_hz": 25.0}
    reply = rpc.call(client, key, {"quality": 30, "rate_hz": 5})
    assert reply == {"ok": True, "quality": 30, "rate_hz": 5.0}
    for bad, word in (({"quality": 500}, "quality"), ({"rate_hz": 0.1}, "rate_hz"),
                      ({"quality": 50, "fps": 3}, "fps")):
        reply = rpc.call(client, key, bad)
        assert reply["ok"] is False and word in reply["error"]
    assert rpc.call(client, key) == {"ok": True, "quality": 30, "rate_hz": 5.0}  # unchanged
    replies = list(client.get(key, payload=b'{"rate_hz": 4}', timeout=3.0))
    assert json.loads(replies[0].ok.payload.to_bytes()) == {"ok": True, "quality": 30, "rate_hz": 4.0}

    frames = Collector(client, KEYS.video_jpeg("front"), VideoFrame)
    frames.wait_count(1)
    n0, t0 = len(frames.items), time.monotonic()
    time.sleep(1.5)
    got = list(frames.items)
    window_s = time.monotonic() - t0
    # paced at the new 4 Hz: never more than 4/s plus the pacer's burst (slower under load)
    assert 1 <= len(got) - n0 <= 4 * window_s + 3, len(got) - n0
    assert got[-1].quality == 30
    status = Collector(client, KEYS.video_status, VideoStatus).wait_for(lambda s: True)[0]
    assert (status.quality, status.rate_hz) == (30, 4.0)


@pytest.mark.parametrize("bad_source", ["/nonexistent/clip.avi"])
def test_missing_source_is_reported_and_retried(start_service, session_factory, bad_source):
    service = start_service(source=bad_source, backoff_initial_s=0.05, backoff_max_s=0.2)
    viewer = session_factory()
    Collector(viewer, KEYS.video_jpeg("front"), VideoFrame)
    status = Collector(viewer, KEYS.video_status, VideoStatus)
    bad = status.wait_for(lambda s: s.subscribers and not s.online and s.error)[-1]
    assert "no such video file" in bad.error and bad.state == "retrying"
    assert wait_for(lambda: service.policy.open_attempts >= 4)


def test_camera_server_lost_and_back(start_service, session_factory, small_renderer, port):
    from rovnav_sim.camera import CameraServer

    pose = lambda: {"z_m": 1.5}  # noqa: E731
    server = CameraServer(pose, port=port, renderer=small_renderer).start()
    try:
        start_service(source=server.url, timeout_s=1.0, backoff_initial_s=0.1, backoff_max_s=0.4)
        viewer = session_factory()
        status = Collector(viewer, KEYS.video_status, VideoStatus)
        frames = Collector(viewer, KEYS.video_jpeg("front"), VideoFrame)
        got = frames.wait_count(5)
        assert (got[-1].width, got[-1].height) == (320, 256)
        status.wait_for(lambda s: s.online)

        server.stop()
        lost = status.wait_for(lambda s: not s.online and s.error)[-1]
        assert lost.subscribers and "source" in lost.error
        last_seq = frames.items[-1].seq

        server = CameraServer(pose, port=port, renderer=small_renderer).start()
        resumed = frames.wait_for(lambda f: f.seq > last_seq + 3, timeout_s=20.0)
        assert resumed[0].width == 320
        status.wait_for(lambda s: s.online and s.t > lost.t)
    finally:
        server.stop()
