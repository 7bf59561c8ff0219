"""Make the simulator's camera importable for these tests even before rovnav-sim is installed."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SIM_SRC = Path(__file__).resolve().parents[2] / "sim" / "src"

if importlib.util.find_spec("rovnav_sim") is None and str(SIM_SRC) not in sys.path:
    sys.path.insert(0, str(SIM_SRC))


@pytest.fixture(scope="session")
def small_renderer():
    """One renderer (texture built once) at a small size, shared by the camera tests."""
    from rovnav_sim.camera import CameraModel, CameraRenderer

    return CameraRenderer(CameraModel(width=320, height=256))


def write_video(path, frames: int = 20, size: tuple[int, int] = (160, 120), fps: float = 25.0) -> str:
    """A short MJPEG AVI whose frame i is a grey level 10*i with a moving square."""
    import cv2
    import numpy as np

    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
    if not writer.isOpened():
        raise RuntimeError("cv2.VideoWriter cannot write MJPG AVI here")
    w, h = size
    for i in range(frames):
        img = np.full((h, w, 3), (10 * i) % 256, np.uint8)
        cv2.rectangle(img, (5 * i % w, 10), (5 * i % w + 20, 30), (0, 128, 255), -1)
        writer.write(img)
    writer.release()
    return str(path)


@pytest.fixture
def video_file(tmp_path):
    return write_video(tmp_path / "clip.avi")
