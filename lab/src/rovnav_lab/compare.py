"""How far apart two flights of one mission are (pure functions of arrays).

Used to compare a live run (``rovnav up``, sampled from ``sim/truth``) with the lockstep run of
the same mission and seed. Times are seconds since each run's switch to AUTO; positions are the
true T-frame north/east (m).
"""

from __future__ import annotations

import math

import numpy as np


def _track(t_s, x_m, y_m, name: str) -> tuple[np.ndarray, np.ndarray]:
    t, x, y = (np.asarray(v, dtype=float) for v in (t_s, x_m, y_m))
    if t.ndim != 1 or x.shape != t.shape or y.shape != t.shape or t.size < 2:
        raise ValueError(f"{name}: need matching 1-D t, x, y with at least 2 points, "
                         f"got shapes {t.shape}, {x.shape}, {y.shape}")
    xy = np.column_stack([x, y])
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
        raise ValueError(f"{name}: t, x and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"{name}: t must increase")
    return t, xy


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to the polyline (M, 2), segment by segment."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    rel = points[:, None, :] - a[None, :, :]
    u = np.clip(np.einsum("nmj,mj->nm", rel, ab) / length2, 0.0, 1.0)
    nearest = a[None, :, :] + u[..., None] * ab[None, :, :]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


def track_difference(t_a, x_a, y_a, t_b, x_b, y_b, period_s: float = 0.1) -> dict:
    """Figures for how track ``a`` differs from track ``b``:

    ``time_rms_m`` / ``time_max_m``: position difference at equal times since AUTO, over the
    time both flew (both interpolated every ``period_s``); ``path_rms_m`` / ``path_max_m``:
    distance of each point of ``a`` to the path of ``b`` (where, not when: insensitive to one
    run being a little ahead); ``final_m``: between the last points; ``duration_diff_s``:
    last time of ``a`` minus last time of ``b``.
    """
    if not (math.isfinite(period_s) and period_s > 0):
        raise ValueError(f"period_s must be > 0, got {period_s!r}")
    ta, a = _track(t_a, x_a, y_a, "track a")
    tb, b = _track(t_b, x_b, y_b, "track b")
    start, end = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if end <= start:
        raise ValueError("the tracks do not overlap in time")
    grid = np.arange(start, end, period_s)
    dx = np.interp(grid, ta, a[:, 0]) - np.interp(grid, tb, b[:, 0])
    dy = np.interp(grid, ta, a[:, 1]) - np.interp(grid, tb, b[:, 1])
    at_time = np.hypot(dx, dy)
    to_path = _distance_to_polyline(a, b)
    return {
        "time_rms_m": float(np.sqrt(np.mean(at_time ** 2))),
        "time_max_m": float(at_time.max()),
        "path_rms_m": float(np.sqrt(np.mean(to_path ** 2))),
        "path_max_m": float(to_path.max()),
        "final_m": float(np.linalg.norm(a[-1] - b[-1])),
        "duration_diff_s": float(ta[-1] - tb[-1]),
    }
