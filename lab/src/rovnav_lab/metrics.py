"""Mission metrics from a lockstep run's log (pure functions of arrays)."""

from __future__ import annotations

import math

import numpy as np


def wrap_pi(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rms(values: np.ndarray) -> float:
    v = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def distance_to_polyline(points_xy: np.ndarray, path_xy: np.ndarray) -> np.ndarray:
    """Shortest horizontal distance from each point (N, 2) to a polyline (M, 2), M >= 1."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(path) == 1:
        return np.linalg.norm(pts - path[0], axis=1)
    best = np.full(len(pts), np.inf)
    for a, b in zip(path[:-1], path[1:]):
        ab = b - a
        denom = float(ab @ ab)
        if denom == 0.0:
            d = np.linalg.norm(pts - a, axis=1)
        else:
            s = np.clip(((pts - a) @ ab) / denom, 0.0, 1.0)
            d = np.linalg.norm(pts - (a + s[:, None] * ab), axis=1)
        best = np.minimum(best, d)
    return best


def mission_metrics(log: dict, planned_xy: np.ndarray, waypoints_total: int,
                    waypoints_reached: int, mission_complete: bool, duration_s: float) -> dict:
    """The metrics.json fields. ``log`` holds equal-length arrays sampled during the run:
    true_* and est_* for x, y, z (m) and roll, pitch, yaw (rad)."""
    tx, ty = np.asarray(log["true_x_m"]), np.asarray(log["true_y_m"])
    ex, ey = np.asarray(log["est_x_m"]), np.asarray(log["est_y_m"])
    pos_err = np.hypot(ex - tx, ey - ty)
    return {
        "waypoints_total": int(waypoints_total),
        "waypoints_reached": int(waypoints_reached),
        "mission_complete": bool(mission_complete),
        "duration_s": float(duration_s),
        "roll_rms_error_deg":
            math.degrees(rms(wrap_pi(np.subtract(log["est_roll_rad"], log["true_roll_rad"])))),
        "pitch_rms_error_deg":
            math.degrees(rms(wrap_pi(np.subtract(log["est_pitch_rad"], log["true_pitch_rad"])))),
        "yaw_rms_error_deg":
            math.degrees(rms(wrap_pi(np.subtract(log["est_yaw_rad"], log["true_yaw_rad"])))),
        "depth_rms_error_m": rms(np.subtract(log["est_z_m"], log["true_z_m"])),
        "final_position_error_m": float(pos_err[-1]) if pos_err.size else float("nan"),
        "max_position_error_m": float(pos_err.max()) if pos_err.size else float("nan"),
        "cross_track_rms_m": rms(distance_to_polyline(np.column_stack([tx, ty]), planned_xy)),
        "estimated_cross_track_rms_m": rms(distance_to_polyline(np.column_stack([ex, ey]), planned_xy)),
        "final_position_sigma_m":
            float(log["est_sigma_m"][-1]) if len(log.get("est_sigma_m", [])) else float("nan"),
    }
