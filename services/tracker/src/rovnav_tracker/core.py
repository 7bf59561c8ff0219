"""Frame in, position out: the tracker's pure core (no I/O, no clock of its own)."""

from __future__ import annotations

import math

import numpy as np

from rovnav.messages import TrackerPosition

from rovnav_tracker.calibration import Calibration
from rovnav_tracker.tracking import BlobTracker, DetectorConfig


class PositionTracker:
    """Detects the vehicle in each frame and maps it to the T frame through the calibration.

    ``process(frame, t)`` returns a :class:`TrackerPosition` (``seq`` left 0 for the publisher
    to stamp), or None while the target has never been seen.
    """

    def __init__(self, calibration: Calibration, detector: DetectorConfig | None = None):
        self.calibration = calibration
        self.blobs = BlobTracker(detector)
        self.frames = 0
        self.frames_lost = 0

    def process(self, frame: np.ndarray, t: float) -> TrackerPosition | None:
        self.frames += 1
        det = self.blobs.step(frame)
        if det is None:
            self.frames_lost += 1
            return None
        if not det.valid:
            self.frames_lost += 1
        cal = self.calibration
        try:
            x_m, y_m = cal.to_world(det.u_px, det.v_px)
        except ValueError:
            return None  # a point on the horizon line: no position in the plane
        pixel_sigma_m = cal.metres_per_pixel(det.u_px, det.v_px) * self.blobs.cfg.pixel_sigma_px
        base_m = math.hypot(cal.rms_error_m, pixel_sigma_m)
        # A doubtful window means a part of the hull (or a reflection): widen the uncertainty.
        sigma_m = base_m / max(det.confidence, 0.1)
        return TrackerPosition(
            t=t, seq=0, x_m=x_m, y_m=y_m, sigma_m=sigma_m, u_px=det.u_px, v_px=det.v_px,
            confidence=det.confidence, valid=det.valid,
            extra={"area_px": det.area_px, "window": list(det.window),
                   "reprojection_rms_m": cal.rms_error_m,
                   "reacquisitions": max(0, self.blobs.acquisitions - 1)})
