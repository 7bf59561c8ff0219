"""The simulated grabber: MJPEG over HTTP, rendering only while somebody watches."""

from __future__ import annotations

import http.client
import time

import cv2
import numpy as np
import pytest

from rovnav.errors import LinkError
from rovnav_sim.camera import CameraServer
from rovnav_sim.camera.server import BOUNDARY


def read_parts(resp: http.client.HTTPResponse, n: int) -> list[bytes]:
    """Read ``n`` JPEG parts of a multipart/x-mixed-replace body."""
    parts = []
    while len(parts) < n:
        line = resp.readline()
        if not line:
            raise EOFError("stream ended")
        if line.strip() != f"--{BOUNDARY}".encode():
            continue
        headers = {}
        while (h := resp.readline().strip()):
            k, _, v = h.decode().partition(":")
            headers[k.strip().lower()] = v.strip()
        assert headers["content-type"] == "image/jpeg"
        parts.append(resp.read(int(headers["content-length"])))
    return parts


@pytest.fixture
def camera(small_renderer, port):
    pose = {"x_m": 0.0, "y_m": 0.0, "z_m": 1.5, "yaw_rad": 0.0}
    server = CameraServer(lambda: dict(pose), port=port, fps=25.0, renderer=small_renderer)
    server.pose = pose  # tests move the vehicle through this
    with server:
        yield server


def get(server: CameraServer, path: str) -> http.client.HTTPResponse:
    conn = http.client.HTTPConnection(server.host, server.port, timeout=5.0)
    conn.request("GET", path)
    return conn.getresponse()


def test_no_rendering_without_a_client(camera):
    time.sleep(0.3)
    assert camera.frames_rendered == 0


def test_mjpeg_stream_gives_valid_jpegs(camera):
    resp = get(camera, "/front.mjpg")
    assert resp.status == 200
    assert resp.getheader("Content-Type").startswith("multipart/x-mixed-replace")
    t0 = time.monotonic()
    parts = read_parts(resp, 10)
    elapsed = time.monotonic() - t0
    for jpeg in parts:
        assert jpeg[:2] == b"\xff\xd8" and jpeg[-2:] == b"\xff\xd9"
        img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert img.shape == (256, 320, 3)
    assert elapsed > 0.2  # paced at 25 fps (10 frames: 0.4 s), not as fast as it can render
    resp.close()


def test_rendering_stops_when_the_client_leaves(camera):
    resp = get(camera, "/front.mjpg")
    read_parts(resp, 3)
    resp.close()
    deadline = time.monotonic() + 2.0
    while camera.clients and time.monotonic() < deadline:
        time.sleep(0.02)
    assert camera.clients == 0
    count = camera.frames_rendered
    time.sleep(0.3)
    assert camera.frames_rendered <= count + 1  # at most one frame in flight


def test_picture_follows_the_pose(camera):
    resp = get(camera, "/front.mjpg")
    a = cv2.imdecode(np.frombuffer(read_parts(resp, 2)[-1], np.uint8), cv2.IMREAD_COLOR)
    camera.pose["yaw_rad"] = 1.0
    b = cv2.imdecode(np.frombuffer(read_parts(resp, 3)[-1], np.uint8), cv2.IMREAD_COLOR)
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 2.0
    resp.close()


def test_snapshot_is_one_jpeg(camera):
    resp = get(camera, "/front.jpg")
    assert resp.status == 200 and resp.getheader("Content-Type") == "image/jpeg"
    img = cv2.imdecode(np.frombuffer(resp.read(), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (256, 320, 3)


def test_unknown_path_is_404(camera):
    assert get(camera, "/nope").status == 404


def test_stop_ends_open_streams(camera):
    resp = get(camera, "/front.mjpg")
    read_parts(resp, 1)
    camera.stop()
    with pytest.raises((EOFError, OSError, http.client.HTTPException)):
        read_parts(resp, 50)


def test_bad_pose_getter_does_not_stop_the_camera(small_renderer, port):
    calls = {"n": 0}

    def flaky() -> dict:
        calls["n"] += 1
        if calls["n"] % 2:
            raise RuntimeError("truth not ready")
        return {"x_m": float("nan")} if calls["n"] % 4 == 0 else {"z_m": 1.0}

    with CameraServer(flaky, port=port, renderer=small_renderer) as server:
        parts = read_parts(get(server, "/front.mjpg"), 6)
    assert len(parts) == 6 and server.pose_errors >= 3


def test_port_in_use_is_a_link_error(camera, small_renderer):
    with pytest.raises(LinkError):
        CameraServer(dict, port=camera.port, renderer=small_renderer).start()


def test_pose_may_be_an_object_with_pose_attributes(small_renderer, port):
    from rovnav.messages import SimTruth

    truth = SimTruth(t=0.0, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.5, x_m=1.0, y_m=0.0,
                     z_m=1.2, thrusters={})
    with CameraServer(lambda: truth, port=port, renderer=small_renderer) as server:
        jpeg = get(server, "/front.jpg").read()
    img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
    expected = small_renderer.render({"yaw_rad": 0.5, "x_m": 1.0, "z_m": 1.2})
    assert server.pose_errors == 0
    assert np.abs(img.astype(int) - expected.astype(int)).mean() < 3.0  # same picture, JPEG'd
