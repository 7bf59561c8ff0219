"""Track a recorded overhead video offline: every frame, as fast as it decodes, to CSV."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import cv2

from rovnav.errors import LinkError
from rovnav.messages import TrackerPosition

from rovnav_tracker.calibration import Calibration
from rovnav_tracker.core import PositionTracker
from rovnav_tracker.tracking import DetectorConfig

CSV_FIELDS = ("frame", "t", "x_m", "y_m", "sigma_m", "u_px", "v_px", "confidence", "valid")


@dataclass
class OfflineResult:
    frames: int
    positions: int
    lost: int
    reacquisitions: int


def track_video(video: str | Path, calibration: Calibration, out_csv: str | Path,
                detector: DetectorConfig | None = None, fps: float | None = None) -> OfflineResult:
    """Write one CSV row per frame in which the target has been seen. ``t`` is the frame's
    time from the start of the file (s), at the file's own rate or ``fps``."""
    if not Path(video).is_file():
        raise LinkError(f"no such video file: {video}")
    cap = cv2.VideoCapture(str(video))
    if not cap.isOpened():
        raise LinkError(f"cannot open video file {video}")
    rate = fps or cap.get(cv2.CAP_PROP_FPS) or 25.0
    if not 0.1 <= rate <= 1000:
        rate = 25.0
    tracker = PositionTracker(calibration, detector)
    frames = positions = 0
    last: TrackerPosition | None = None
    try:
        with open(out_csv, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_FIELDS)
            while True:
                ok, frame = cap.read()
                if not ok or frame is None:
                    break
                if frame.ndim == 2:
                    frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
                pos = tracker.process(frame, frames / rate)
                if pos is not None:
                    positions += 1
                    last = pos
                    writer.writerow([frames, f"{pos.t:.4f}", f"{pos.x_m:.4f}", f"{pos.y_m:.4f}",
                                     f"{pos.sigma_m:.4f}", f"{pos.u_px:.2f}", f"{pos.v_px:.2f}",
                                     f"{pos.confidence:.3f}", int(pos.valid)])
                frames += 1
    finally:
        cap.release()
    if frames == 0:
        raise LinkError(f"{video} holds no decodable frame")
    reacq = int(last.extra["reacquisitions"]) if last is not None else 0
    return OfflineResult(frames, positions, tracker.frames_lost, reacq)


def read_track(path: str | Path) -> list[dict[str, float]]:
    """The rows of a track CSV as numbers."""
    with open(path, newline="") as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]
