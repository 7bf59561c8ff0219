"""The video benchmark measures real frames through Zenoh (short runs). The frame rate is a figure
for ``make bench``; a test on a shared machine only checks that frames were counted and sized."""

from __future__ import annotations

import pytest

from rovnav_lab.video_bench import measure_fps


@pytest.fixture
def video_file(tmp_path):
    """A 20-frame 160x120 MJPEG clip at 25 fps."""
    import cv2
    import numpy as np

    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (160, 120))
    if not writer.isOpened():
        raise RuntimeError("cv2.VideoWriter cannot write MJPG AVI here")
    for i in range(20):
        writer.write(np.full((120, 160, 3), 10 * i, np.uint8))
    writer.release()
    return str(path)


def test_measure_fps_on_a_file(video_file):
    result = measure_fps(video_file, 1.0)
    assert result["frames"] >= 1 and result["fps"] == round(result["frames"] / 1.0, 2), result
    # paced at the 25 Hz setting, not as fast as it decodes: 25/s plus the pacer's 3.5-frame burst
    assert result["frames"] <= 25 * 1.0 + 4
    assert (result["width"], result["height"]) == (160, 120)


def test_measure_fps_on_the_simulated_camera():
    result = measure_fps("sim", 1.5)
    assert result["frames"] >= 1, result
    assert (result["width"], result["height"]) == (720, 576)
