"""The overhead camera on a lockstep run: render the true track, track it, compare (App. C)."""

from __future__ import annotations

import math

import numpy as np

from rovnav_sim.camera.overhead import OverheadRenderer, TankView, calibration_points
from rovnav_tracker.calibration import PointPair, calibrate
from rovnav_tracker.core import PositionTracker

FRAME_PERIOD_S = 0.2  # 5 frames a second of the run are filmed: enough for the track's shape


def tank_over(xy: np.ndarray, plane_z_m: float) -> TankView:
    """A tank view whose 2.5 m marker square is centred on the track, markers at the depth the
    vehicle runs at (the homography holds in that plane only)."""
    cx, cy = (float(v) for v in (xy.min(axis=0) + xy.max(axis=0)) / 2.0)
    side = max(2.5, float(np.max(xy.max(axis=0) - xy.min(axis=0))) + 0.5)
    return TankView(tank_centre_ned_m=(cx, cy), marker_side_m=side, plane_z_m=plane_z_m,
                    floor_z_m=plane_z_m + 1.0, camera_ned_m=(cx - 1.0 - side / 2, cy, -3.0),
                    look_at_ned_m=(cx + 0.25, cy, plane_z_m))


def film_and_track(log: dict, plane_z_m: float) -> tuple[np.ndarray, float]:
    """The tracker's (x, y) per filmed log row (N, 2) and its RMS error against the truth.
    The vehicle is filmed at the calibration plane's depth (the thesis's runs were in one
    plane), so the error is the tracker's own, not the perspective of a depth change."""
    t = np.asarray(log["t_s"])
    true_xy = np.column_stack([log["true_x_m"], log["true_y_m"]])
    view = tank_over(true_xy, plane_z_m)
    renderer = OverheadRenderer(view)
    pairs = [PointPair(*p) for p in calibration_points(view)]
    tracker = PositionTracker(calibrate(pairs, image_size=(view.width, view.height)))
    step = max(1, int(round(FRAME_PERIOD_S / max(1e-6, float(np.median(np.diff(t)))))))
    out, errors = [], []
    for i in range(0, len(t), step):
        pose = {"x_m": float(true_xy[i, 0]), "y_m": float(true_xy[i, 1]), "z_m": plane_z_m,
                "yaw_rad": float(log["true_yaw_rad"][i])}
        pos = tracker.process(renderer.render(pose), float(t[i]))
        if pos is None or not pos.valid:
            continue
        out.append((pos.x_m, pos.y_m))
        errors.append(math.hypot(pos.x_m - pose["x_m"], pos.y_m - pose["y_m"]))
    tracked = np.asarray(out, float).reshape(-1, 2)
    rms = math.sqrt(float(np.mean(np.square(errors)))) if errors else float("nan")
    return tracked, rms
