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


def path_length_m(x_m: np.ndarray, y_m: np.ndarray) -> float:
    """Length of the horizontal path through the points (m)."""
    return float(np.sum(np.hypot(np.diff(x_m), np.diff(y_m)))) if len(x_m) > 1 else 0.0


def position_nees(err_x_m: np.ndarray, err_y_m: np.ndarray, pxx_m2: np.ndarray,
                  pxy_m2: np.ndarray, pyy_m2: np.ndarray) -> np.ndarray:
    """Normalised estimation error squared e' P^-1 e per sample (2 dof; chi-square with mean 2
    for an honest filter). A singular P (a fresh fix with sigma 0) gives NaN, not infinity."""
    ex, ey = np.asarray(err_x_m, float), np.asarray(err_y_m, float)
    a, b, d = np.asarray(pxx_m2, float), np.asarray(pxy_m2, float), np.asarray(pyy_m2, float)
    det = a * d - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        nees = (d * ex * ex - 2.0 * b * ex * ey + a * ey * ey) / det
    return np.where(det > 1e-12, nees, np.nan)


def uncertainty_metrics(log: dict) -> dict:
    """Coverage of the position covariance: the share of samples whose error lies inside the
    1- and 2-sigma ellipse (NEES <= 1, <= 4; a Gaussian gives 39.3 % and 86.5 % in 2-D), and the
    NEES mean (2 when honest). Logs without the covariance fall back to the circular sigma."""
    ex = np.subtract(log["est_x_m"], log["true_x_m"])
    ey = np.subtract(log["est_y_m"], log["true_y_m"])
    if "est_pxx_m2" in log:
        nees = position_nees(ex, ey, log["est_pxx_m2"], log["est_pxy_m2"], log["est_pyy_m2"])
    else:
        var = np.square(np.asarray(log["est_sigma_m"], float))
        nees = position_nees(ex, ey, var, np.zeros_like(var), var)
    nees = nees[np.isfinite(nees)]
    if not nees.size:
        return {"sigma_coverage_1": float("nan"), "sigma_coverage_2": float("nan"),
                "nees_mean": float("nan")}
    return {"sigma_coverage_1": float(np.mean(nees <= 1.0)),
            "sigma_coverage_2": float(np.mean(nees <= 4.0)), "nees_mean": float(np.mean(nees))}


def _current_error(log: dict) -> dict:
    if "est_current_n_m_s" not in log or not len(log["est_current_n_m_s"]):
        return {}
    dn = np.subtract(log["est_current_n_m_s"], log["true_current_n_m_s"])
    de = np.subtract(log["est_current_e_m_s"], log["true_current_e_m_s"])
    return {"final_current_error_m_s": float(np.hypot(dn[-1], de[-1]))}


def mission_metrics(log: dict, planned_xy: np.ndarray, waypoints_total: int,
                    waypoints_reached: int, mission_complete: bool, duration_s: float) -> dict:
    """The metrics.json fields. ``log`` holds equal-length arrays sampled during the run:
    true_* and est_* for x, y, z (m) and roll, pitch, yaw (rad)."""
    tx, ty = np.asarray(log["true_x_m"]), np.asarray(log["true_y_m"])
    ex, ey = np.asarray(log["est_x_m"]), np.asarray(log["est_y_m"])
    pos_err = np.hypot(ex - tx, ey - ty)
    distance_m = path_length_m(tx, ty)
    final_err = float(pos_err[-1]) if pos_err.size else float("nan")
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
        "position_rms_error_m": rms(pos_err),
        **_current_error(log),
        "distance_travelled_m": distance_m,
        "final_error_pct_distance": 100.0 * final_err / distance_m if distance_m > 0 else math.nan,
        **(uncertainty_metrics(log) if pos_err.size else
           {"sigma_coverage_1": math.nan, "sigma_coverage_2": math.nan, "nees_mean": math.nan}),
    }
