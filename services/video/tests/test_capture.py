"""The OpenCV frame source on real files and streams."""

from __future__ import annotations

import time

import pytest

from rovnav.errors import LinkError
from rovnav_video.capture import OpenCvSource, parse_source, source_kind


def test_parse_source_kinds():
    assert parse_source("0") == 0 and source_kind(0) == "device"
    assert source_kind(parse_source("http://127.0.0.1:7602/front.mjpg")) == "stream"
    assert source_kind(parse_source("/tmp/clip.avi")) == "file"


def test_file_plays_at_its_rate_and_loops(video_file):
    now_s = [100.0]  # the source's clock; its sleeps advance it, so pacing is exact

    def sleep(seconds: float) -> None:
        now_s[0] += seconds

    src = OpenCvSource(video_file, clock=lambda: now_s[0], sleep=sleep)
    src.open()
    try:
        t0 = now_s[0]
        frames = [src.read() for _ in range(30)]  # the clip has 20: it must loop
        elapsed = now_s[0] - t0
    finally:
        src.close()
    assert all(f.shape == (120, 160, 3) for f in frames)
    assert elapsed == pytest.approx(29 * 0.04, abs=1e-6)  # 30 frames at 25 fps, the first at once
    assert abs(int(frames[20][60, 100, 0]) - int(frames[0][60, 100, 0])) < 8  # back to the start


def test_missing_file_is_a_link_error(tmp_path):
    with pytest.raises(LinkError):
        OpenCvSource(str(tmp_path / "nothing.avi")).open()


def test_read_before_open_is_a_link_error(video_file):
    with pytest.raises(LinkError):
        OpenCvSource(video_file).read()


def test_unreachable_stream_is_a_link_error(port):
    src = OpenCvSource(f"http://127.0.0.1:{port}/front.mjpg", timeout_s=1.0)
    t0 = time.monotonic()
    with pytest.raises(LinkError):
        src.open()
    assert time.monotonic() - t0 < 15.0  # its own 1 s timeout, not OpenCV's 30 s


def test_mjpeg_stream_from_the_camera_server(small_renderer, port):
    from rovnav_sim.camera import CameraServer

    with CameraServer(lambda: {"z_m": 1.0}, port=port, renderer=small_renderer) as server:
        src = OpenCvSource(server.url, timeout_s=2.0)
        src.open()
        frames = [src.read() for _ in range(5)]
        assert all(f.shape == (256, 320, 3) for f in frames)
        server.stop()
        with pytest.raises(LinkError):
            for _ in range(50):  # whatever FFmpeg had buffered, then the end of the stream
                src.read()
        src.close()
