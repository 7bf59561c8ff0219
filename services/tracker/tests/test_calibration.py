"""Calibration: the thesis's own markers and matrix (7.1), and refusals that name the reason."""

from __future__ import annotations

import numpy as np
import pytest

from rovnav_tracker.calibration import (CalibrationError, PointPair, calibrate, load_calibration,
                                        to_toml)

# Thesis section 7.2, "Camera Calibration": four pairs on the 640x480 webcam frame ...
THESIS_PAIRS = [PointPair(35, 322, 0.0, 0.0), PointPair(633, 321, 0.0, 2.5),
                PointPair(501, 45, 2.5, 2.5), PointPair(127, 44, 2.5, 0.0)]
# ... and the mapping it printed (7.1).
THESIS_C = np.array([[67.2257, 239.3318, 35.0], [-100.6588, 0.8091, 322.0], [0.2396, 0.0038, 1.0]])


def test_thesis_markers_give_the_thesis_matrix():
    cal = calibrate(THESIS_PAIRS)
    np.testing.assert_allclose(cal.pixel_from_world, THESIS_C, rtol=0.015, atol=0.02)
    assert cal.rms_error_m < 1e-9  # four pairs determine C exactly
    # The thesis's printed matrix (4 digits: C32 = 0.0038 alone moves a far marker ~2 px)
    # still maps its markers within a few pixels.
    for p in THESIS_PAIRS:
        q = THESIS_C @ [p.x_m, p.y_m, 1.0]
        assert np.hypot(q[0] / q[2] - p.u_px, q[1] / q[2] - p.v_px) < 6.5
    # C.9: pixel -> world inverts C.3/C.4 everywhere in the square.
    for x, y in [(0.3, 0.4), (1.25, 1.25), (2.2, 0.1)]:
        u, v = cal.to_pixel(x, y)
        assert cal.to_world(u, v) == pytest.approx((x, y), abs=1e-9)
    # The far side is farther away: one pixel there is more metres than near the camera.
    assert cal.metres_per_pixel(330, 50) > 1.5 * cal.metres_per_pixel(330, 320)


def test_too_few_points_refused():
    with pytest.raises(CalibrationError, match="too few points: 3"):
        calibrate(THESIS_PAIRS[:3])


def test_collinear_points_refused():
    line = [PointPair(10 * i, 5 * i, 0.1 * i, 0.0) for i in range(5)]
    with pytest.raises(CalibrationError, match="collinear"):
        calibrate(line)
    three_on_a_line = [PointPair(0, 0, 0, 0), PointPair(100, 0, 1, 0), PointPair(200, 0, 2, 0),
                       PointPair(0, 100, 0, 1)]
    with pytest.raises(CalibrationError, match="points 1, 2 and 3 are collinear"):
        calibrate(three_on_a_line)


def test_error_above_threshold_refused_and_names_the_worst_point():
    pairs = THESIS_PAIRS + [PointPair(330, 150, 1.25, 1.25)]
    good = calibrate(pairs, max_error_m=0.5)  # the fifth point is a little off the homography
    assert 0.0 < good.rms_error_m < 0.5
    bad = THESIS_PAIRS + [PointPair(330, 150, 2.0, 0.3)]  # a marker typed in wrong
    with pytest.raises(CalibrationError, match=r"above the limit 0\.050 m \(worst: point \d"):
        calibrate(bad, max_error_m=0.05)


def test_toml_round_trip_and_bad_files(tmp_path):
    path = tmp_path / "cal.toml"
    path.write_text(to_toml(THESIS_PAIRS, image_size=(640, 480)))
    cal = load_calibration(path)
    assert cal.image_size == (640, 480)
    np.testing.assert_allclose(cal.pixel_from_world, calibrate(THESIS_PAIRS).pixel_from_world, atol=1e-3)
    path.write_text("[calibration]\n[[calibration.points]]\nu_px = 1\nv_px = 2\nx_m = 0\n")
    with pytest.raises(CalibrationError, match="point 1: y_m must be a finite number"):
        load_calibration(path)
    path.write_text("not = [toml")
    with pytest.raises(CalibrationError, match="not valid TOML"):
        load_calibration(path)
    with pytest.raises(CalibrationError, match="cannot read"):
        load_calibration(tmp_path / "missing.toml")


def test_packaged_sim_calibration_matches_the_simulator():
    from rovnav_sim.camera.overhead import calibration_points

    cal = load_calibration("sim-overhead")
    got = [(p.u_px, p.v_px, p.x_m, p.y_m) for p in cal.pairs]
    np.testing.assert_allclose(got, calibration_points(), atol=1e-3)
