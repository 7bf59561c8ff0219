"""The synthetic front camera: deterministic, moves with the pose, shows the target."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovnav.errors import MessageError
from rovnav_sim.camera import CameraModel, CameraRenderer, Scene

POSE = {"x_m": 0.0, "y_m": 0.0, "z_m": 1.5, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0}


def orange_mask(img: np.ndarray) -> np.ndarray:
    """Pixels that read as the orange buoy (BGR: red well above green, green above blue)."""
    b, g, r = (img[..., i].astype(int) for i in range(3))
    return (r > g + 40) & (g > b + 20)


def test_same_pose_gives_the_same_image(small_renderer):
    a = small_renderer.render(POSE)
    b = small_renderer.render(dict(POSE))
    assert a.shape == (256, 320, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b)
    other = CameraRenderer(CameraModel(width=320, height=256))  # same scene seed, same texture
    assert np.array_equal(a, other.render(POSE))


def test_image_is_not_flat(small_renderer):
    img = small_renderer.render(POSE)
    assert img.std() > 8.0  # seabed, haze gradient and target, not a uniform fill


def test_yaw_turn_moves_features_the_right_way(small_renderer):
    marker = (3.0, 0.0, small_renderer.scene.seabed_depth_m)
    u0, v0 = small_renderer.project(POSE, marker)
    turned = dict(POSE, yaw_rad=math.radians(10))  # turn to starboard (clockwise from above)
    u1, v1 = small_renderer.project(turned, marker)
    assert u1 < u0 - 20  # a turn to starboard moves the world left in the picture
    a, b = small_renderer.render(POSE), small_renderer.render(turned)
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 2.0


def test_moving_forward_changes_the_picture(small_renderer):
    a = small_renderer.render(POSE)
    b = small_renderer.render(dict(POSE, x_m=1.0))
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 2.0


def test_target_visible_when_facing_it_and_not_when_facing_away(small_renderer):
    tx, ty, _ = small_renderer.scene.target_ned_m
    facing = dict(POSE, yaw_rad=math.atan2(ty, tx))
    img = small_renderer.render(facing)
    mask = orange_mask(img)
    assert mask.sum() > 100
    u, v = small_renderer.project(facing, small_renderer.scene.target_ned_m)
    rows, cols = np.nonzero(mask)
    assert abs(cols.mean() - u) < 10 and abs(rows.mean() - v) < 10
    away = small_renderer.render(dict(facing, yaw_rad=facing["yaw_rad"] + math.pi))
    assert orange_mask(away).sum() == 0


def test_roll_and_pitch_are_applied(small_renderer):
    base = small_renderer.render(POSE)
    for field in ("roll_rad", "pitch_rad"):
        moved = small_renderer.render(dict(POSE, **{field: 0.2}))
        assert np.abs(base.astype(int) - moved.astype(int)).mean() > 1.0, field


def test_deeper_water_is_darker(small_renderer):
    shallow = small_renderer.render(dict(POSE, z_m=0.2, yaw_rad=math.pi / 2))
    deep = small_renderer.render(dict(POSE, z_m=2.5, yaw_rad=math.pi / 2))
    assert deep[:40].mean() < shallow[:40].mean()  # the water above the horizon


@pytest.mark.parametrize("bad", [{"x_m": math.nan}, {"yaw_rad": "north"}, {"z_m": True}])
def test_bad_pose_is_refused(small_renderer, bad):
    with pytest.raises(MessageError):
        small_renderer.render(dict(POSE, **bad))


def test_bad_camera_model_is_refused():
    with pytest.raises(ValueError):
        CameraModel(width=4, height=4)


def test_seabed_depth_is_configurable():
    shallow = CameraRenderer(CameraModel(width=160, height=128), Scene(seabed_depth_m=2.0, rocks_n=10))
    deep = CameraRenderer(CameraModel(width=160, height=128), Scene(seabed_depth_m=8.0, rocks_n=10))
    assert not np.array_equal(shallow.render(POSE), deep.render(POSE))


def test_pal_frame_follows_the_pose():
    # CPU time per frame against the 40 ms PAL period is a figure of `make bench` (cpu_bench)
    renderer = CameraRenderer()  # 720x576
    a, b = renderer.render(POSE), renderer.render(dict(POSE, yaw_rad=0.05))
    assert a.shape == b.shape == (576, 720, 3) and a.dtype == np.uint8
    assert not np.array_equal(a, b)
