"""The detector and CamShift tracker on synthetic frames: acquisition, following, loss."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from rovnav.errors import ConfigError
from rovnav_tracker.tracking import BlobTracker, DetectorConfig

DARK = (60, 70, 40)
YELLOW = (20, 200, 245)


def frame(centre: tuple[int, int] | None, size: tuple[int, int] = (40, 30),
          extra: list[tuple[int, int, int]] = ()) -> np.ndarray:
    img = np.full((240, 320, 3), DARK, np.uint8)
    if centre is not None:
        u, v = centre
        w, h = size
        cv2.rectangle(img, (u - w // 2, v - h // 2), (u + w // 2, v + h // 2), YELLOW, -1)
    for u, v, r in extra:
        cv2.circle(img, (u, v), r, (200, 200, 200), -1)
    return img


def test_acquires_the_largest_bright_blob_not_a_small_marker():
    tracker = BlobTracker()
    det = tracker.step(frame((100, 120), extra=[(300, 20, 3)]))
    assert det is not None and det.valid and det.acquired
    assert (det.u_px, det.v_px) == pytest.approx((100, 120), abs=0.6)
    assert det.confidence == 1.0


def test_follows_a_moving_target_with_camshift():
    tracker = BlobTracker()
    tracker.step(frame((60, 120)))
    for u in range(64, 260, 4):
        det = tracker.step(frame((u, 120 + (u - 60) // 8)))
        assert det.valid and not det.acquired  # followed, not searched for again
        assert det.u_px == pytest.approx(u, abs=0.6)
        assert det.confidence > 0.8
    assert tracker.acquisitions == 1


def test_lost_then_reacquired_elsewhere():
    tracker = BlobTracker(DetectorConfig(lost_frames=2))
    tracker.step(frame((60, 60)))
    gone = tracker.step(frame(None))
    assert gone is not None and not gone.valid and gone.confidence == 0.0
    assert (gone.u_px, gone.v_px) == pytest.approx((60, 60), abs=0.6)  # the last known
    assert not tracker.tracking
    back = tracker.step(frame((250, 180)))
    assert back.valid and back.acquired
    assert (back.u_px, back.v_px) == pytest.approx((250, 180), abs=0.6)
    assert tracker.acquisitions == 2


def test_partly_hidden_target_lowers_the_confidence():
    tracker = BlobTracker()
    tracker.step(frame((150, 120), size=(40, 30)))
    half = tracker.step(frame((150, 120), size=(14, 30)))
    assert half.valid and half.confidence < 0.6


def test_nothing_bright_is_none_and_thresholds_are_checked():
    assert BlobTracker().step(frame(None)) is None
    # A higher V threshold than the hull's brightness: nothing to track.
    assert BlobTracker(DetectorConfig(v_min=250)).step(frame((100, 100))) is None
    with pytest.raises(ConfigError, match="v_min must not exceed v_max"):
        BlobTracker(DetectorConfig(v_min=200, v_max=100))
    with pytest.raises(ValueError, match="uint8 BGR"):
        BlobTracker().step(np.zeros((10, 10), np.uint8))
