"""The overhead picture as an operator sees it: calibration markers, search window, target."""

from __future__ import annotations

import cv2
import numpy as np

from rovnav.messages import TrackerPosition

from rovnav_tracker.calibration import Calibration

MARKER_BGR = (0, 0, 255)
WINDOW_BGR = (255, 128, 0)
TARGET_BGR = (0, 255, 0)
LOST_BGR = (0, 128, 255)


def annotate(frame: np.ndarray, calibration: Calibration, pos: TrackerPosition | None) -> np.ndarray:
    """A copy of ``frame`` with the reference points (and the plane they span), the window
    and the tracked point drawn on it."""
    img = frame.copy()
    pts = [(int(round(p.u_px)), int(round(p.v_px))) for p in calibration.pairs]
    if len(pts) >= 3:
        hull = cv2.convexHull(np.array(pts, np.int32))
        cv2.polylines(img, [hull], True, (0, 200, 0), 1, cv2.LINE_AA)
    for i, (u, v) in enumerate(pts, 1):
        cv2.circle(img, (u, v), 6, MARKER_BGR, 2, cv2.LINE_AA)
        cv2.putText(img, str(i), (u + 8, v - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.45, MARKER_BGR, 1,
                    cv2.LINE_AA)
    cv2.putText(img, f"reprojection {calibration.rms_error_m * 100:.1f} cm RMS", (8, 18),
                cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    if pos is not None:
        x, y, w, h = (int(v) for v in pos.extra.get("window", (0, 0, 0, 0)))
        colour = TARGET_BGR if pos.valid else LOST_BGR
        if pos.valid and w and h:
            cv2.rectangle(img, (x, y), (x + w, y + h), WINDOW_BGR, 1)
        c = (int(round(pos.u_px)), int(round(pos.v_px)))
        cv2.drawMarker(img, c, colour, cv2.MARKER_CROSS, 14, 2)
        label = (f"x {pos.x_m:.2f} y {pos.y_m:.2f} m  conf {pos.confidence:.2f}" if pos.valid
                 else "lost: searching")
        cv2.putText(img, label, (8, 38), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)
    return img
