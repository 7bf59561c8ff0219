"""The benchmark helper measures real frames through Zenoh."""

from __future__ import annotations

from rovnav_video.bench import measure_fps


def test_measure_fps_on_a_file(video_file):
    result = measure_fps(video_file, 1.0)
    assert result["frames"] > 10 and 15.0 < result["fps"] <= 27.0, result
    assert (result["width"], result["height"]) == (160, 120)
    assert result["seq_gaps"] == 0


def test_measure_fps_on_the_simulated_camera():
    result = measure_fps("sim", 1.5)
    assert result["fps"] > 12.0, result  # 25 on an idle machine; tests share two cores
    assert (result["width"], result["height"]) == (720, 576)
