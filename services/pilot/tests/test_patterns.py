import math

import pytest

from rovnav.errors import RequestError
from rovnav_pilot.patterns import Frame, expanding_square, lawnmower, line, pattern_from_request, square


def points(m):
    return [(w.x_m, w.y_m) for w in m.waypoints]


def legs(start, m):
    """(length, heading_rad) of every leg, starting from ``start``."""
    pts = [start] + points(m)
    return [(math.dist(a, b), math.atan2(b[1] - a[1], b[0] - a[0])) for a, b in zip(pts, pts[1:])]


def turns_deg(legs_):
    return [math.degrees(math.remainder(b[1] - a[1], 2 * math.pi)) for a, b in zip(legs_, legs_[1:])]


@pytest.mark.parametrize("heading_deg", [0.0, 37.0, -120.0])
def test_square_has_four_equal_legs_right_turns_and_returns_home(heading_deg):
    m = square(Frame(3.0, -2.0, heading_deg), 2.5, 0.5, 0.4)
    lg = legs((3.0, -2.0), m)
    assert [length for length, _ in lg] == pytest.approx([2.5] * 4)
    assert lg[0][1] == pytest.approx(math.radians(heading_deg))
    assert turns_deg(lg) == pytest.approx([90.0] * 3)
    assert points(m)[-1] == pytest.approx((3.0, -2.0))
    assert all(w.z_m == 0.5 and w.radius_m == 0.4 for w in m.waypoints)


def test_left_turning_square_turns_minus_90():
    lg = legs((0, 0), square(Frame(0, 0, 0, turn="left"), 4.0, 1.0, 0.5))
    assert turns_deg(lg) == pytest.approx([-90.0] * 3)
    assert points(square(Frame(0, 0, 0, turn="left"), 4.0, 1.0, 0.5))[1] == pytest.approx((4.0, -4.0))


def test_line_goes_out_and_back():
    m = line(Frame(1.0, 1.0, 90.0), 15.0, 1.5, 1.0)
    assert points(m)[0] == pytest.approx((1.0, 16.0)) and points(m)[1] == pytest.approx((1.0, 1.0))
    assert abs(turns_deg(legs((1.0, 1.0), m))[0]) == pytest.approx(180.0)


def test_lawnmower_legs_spacing_and_first_leg_half_spacing_inside():
    width, length, spacing = 12.0, 20.0, 3.0
    m = lawnmower(Frame(0, 0, 0), width, length, spacing, 3.0, 0.8)
    pts = points(m)
    assert len(pts) == 8  # four legs of two waypoints
    assert pts[0] == pytest.approx((1.5, 1.5))  # commence-search point S/2 inside the corner
    across = [pts[i][1] for i in range(0, 8, 2)]
    assert across == pytest.approx([1.5, 4.5, 7.5, 10.5])
    assert [b - a for a, b in zip(across, across[1:])] == pytest.approx([3.0] * 3)
    assert width - across[-1] == pytest.approx(spacing / 2)  # last leg S/2 inside too
    for k in range(4):  # legs along the heading, alternating direction, S/2 inside each end
        (xa, ya), (xb, yb) = pts[2 * k], pts[2 * k + 1]
        assert ya == pytest.approx(yb) and abs(xb - xa) == pytest.approx(length - spacing)
        assert (xb > xa) == (k % 2 == 0)


def test_lawnmower_rotates_with_heading():
    m = lawnmower(Frame(0, 0, 90.0), 6.0, 10.0, 2.0, 1.0, 0.5)  # legs east, stepping south
    pts = points(m)
    assert pts[0] == pytest.approx((-1.0, 1.0))
    assert pts[1] == pytest.approx((-1.0, 9.0))
    assert pts[2] == pytest.approx((-3.0, 9.0))


def test_expanding_square_leg_lengths_and_turns():
    m = expanding_square(Frame(0, 0, 0), 2.0, 8, 2.0, 0.5)
    lg = legs((0, 0), m)
    assert [length for length, _ in lg] == pytest.approx([2, 2, 4, 4, 6, 6, 8, 8])
    assert turns_deg(lg) == pytest.approx([90.0] * 7)
    assert lg[0][1] == pytest.approx(0.0)


@pytest.mark.parametrize("req, match", [
    ({"type": "circle", "z_m": 1, "radius_m": 1}, "type"),
    ({"type": "square", "z_m": 1, "radius_m": 1}, "side_m"),
    ({"type": "square", "z_m": 1, "radius_m": 1, "side_m": -2}, "side_m"),
    ({"type": "square", "z_m": 1, "radius_m": 1, "side_m": float("nan")}, "side_m"),
    ({"type": "square", "z_m": 60, "radius_m": 1, "side_m": 2}, "z_m"),
    ({"type": "line", "z_m": 1, "radius_m": 0, "length_m": 2}, "radius_m"),
    ({"type": "lawnmower", "z_m": 1, "radius_m": 1, "width_m": 2, "length_m": 10, "spacing_m": 3},
     "spacing_m"),
    ({"type": "lawnmower", "z_m": 1, "radius_m": 1, "width_m": 5000, "length_m": 10, "spacing_m": 0.01},
     "waypoints"),
    ({"type": "expanding_square", "z_m": 1, "radius_m": 1, "spacing_m": 2, "legs": 0}, "legs"),
    ({"type": "expanding_square", "z_m": 1, "radius_m": 1, "spacing_m": 2, "legs": 2.5}, "legs"),
    ({"type": "square", "z_m": 1, "radius_m": 1, "side_m": 2, "start": [0, 0]}, "start"),
    ({"type": "square", "z_m": 1, "radius_m": 1, "side_m": 2, "turn": "up"}, "turn"),
])
def test_bad_pattern_requests_are_refused_clearly(req, match):
    with pytest.raises(RequestError, match=match):
        pattern_from_request(req)


def test_pattern_request_defaults_and_name():
    m = pattern_from_request({"type": "square", "z_m": 1.0, "radius_m": 0.5, "side_m": 3.0})
    assert m.name == "square" and points(m)[0] == pytest.approx((3.0, 0.0))
    m = pattern_from_request({"type": "line", "name": "survey", "start": {"x_m": 1, "y_m": 2},
                              "heading_deg": 180, "z_m": 1.0, "radius_m": 0.5, "length_m": 4})
    assert m.name == "survey" and points(m)[0] == pytest.approx((-3.0, 2.0))
