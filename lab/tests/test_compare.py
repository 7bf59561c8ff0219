"""Track comparison figures on tracks whose differences are known."""

import numpy as np
import pytest

from rovnav_lab.compare import track_difference


def square_track(t_s, speed_m_s=0.25):
    """Along a 2.5 m square at constant speed: (x, y) at each time."""
    s = np.asarray(t_s) * speed_m_s
    corners = np.array([[0, 0], [2.5, 0], [2.5, 2.5], [0, 2.5], [0, 0]], dtype=float)
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))]
    return np.interp(s, cum, corners[:, 0]), np.interp(s, cum, corners[:, 1])


def test_identical_tracks_differ_by_nothing():
    t = np.arange(0.0, 40.0, 0.05)
    x, y = square_track(t)
    f = track_difference(t, x, y, t, x, y)
    assert f["time_rms_m"] == pytest.approx(0.0, abs=1e-12) and f["path_max_m"] < 1e-9
    assert f["final_m"] == 0.0 and f["duration_diff_s"] == 0.0


def test_an_offset_shows_in_time_path_and_final():
    t = np.arange(0.0, 40.0, 0.05)
    x, y = square_track(t)
    f = track_difference(t, x + 0.03, y + 0.04, t, x, y)
    assert f["time_rms_m"] == pytest.approx(0.05, abs=1e-9)
    assert f["final_m"] == pytest.approx(0.05, abs=1e-9)
    assert 0.02 < f["path_rms_m"] <= 0.05 + 1e-9


def test_running_late_on_the_same_path_shows_in_time_not_in_path():
    t = np.arange(0.0, 40.0, 0.05)
    x, y = square_track(t)
    late_x, late_y = square_track(np.maximum(t - 0.4, 0.0))  # 0.4 s behind, 0.1 m
    f = track_difference(t, late_x, late_y, t, x, y)
    assert f["time_rms_m"] == pytest.approx(0.1, rel=0.05)
    assert f["path_max_m"] < 1e-9


def test_durations_and_bad_input():
    t = np.arange(0.0, 10.0, 0.1)
    x, y = square_track(t)
    assert track_difference(t[:-10], x[:-10], y[:-10], t, x, y)["duration_diff_s"] == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="increase"):
        track_difference(t[::-1], x, y, t, x, y)
    with pytest.raises(ValueError, match="finite"):
        track_difference(t, x * np.nan, y, t, x, y)
    with pytest.raises(ValueError, match="overlap"):
        track_difference(t + 100.0, x, y, t, x, y)
    with pytest.raises(ValueError, match="matching"):
        track_difference(t, x[:-1], y, t, x, y)
