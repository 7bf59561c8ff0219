"""Shared pieces of the tracker tests: the simulator's overhead view and its calibration."""

from __future__ import annotations

import math
import tomllib

import pytest

from rovnav_sim.camera.overhead import OverheadRenderer, calibration_toml
from rovnav_tracker.calibration import Calibration, from_mapping


@pytest.fixture(scope="session")
def sim_calibration() -> Calibration:
    return from_mapping(tomllib.loads(calibration_toml()))


@pytest.fixture
def renderer() -> OverheadRenderer:
    return OverheadRenderer()


@pytest.fixture
def square_path():
    return make_square_path


def make_square_path(n: int, side_m: float = 1.6, rate_hz: float = 25.0) -> list[dict]:
    """Poses along a square search pattern with rounded turns, heading along the path,
    at about 0.4 m/s: ``n`` frames at ``rate_hz``."""
    poses = []
    speed = 0.4
    perimeter = 4 * side_m
    for k in range(n):
        s = (k / rate_hz * speed) % perimeter
        edge, along = int(s // side_m), s % side_m
        h = side_m / 2.0
        corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
        (x0, y0), (x1, y1) = corners[edge], corners[(edge + 1) % 4]
        f = along / side_m
        poses.append({"x_m": x0 + f * (x1 - x0), "y_m": y0 + f * (y1 - y0), "z_m": 0.0,
                      "yaw_rad": math.atan2(y1 - y0, x1 - x0)})
    return poses
