import math

import pytest

from rovnav.errors import ConfigError
from rovnav_pilot.control import PI, Gains, mix, speed_floor_surge, yaw_headroom


def test_default_gains_are_the_thesis_ones():
    g = Gains()
    assert g.yaw_kp == 0.30 and g.yaw_gate_deg == 45.0
    assert 0.0 < g.yaw_ki < 0.10  # the thesis found 0.10 marginally stable
    assert 0.0 < g.surge < 1.0


@pytest.fixture
def auto_pilot(armed_pilot, make_mission, make_state):
    """A pilot in AUTO towards one waypoint, with a fresh state at t = 0."""

    def build(yaw_rad=0.0, z_m=1.0, target=(10.0, 0.0), wp_z=1.0, gains=None):
        p = armed_pilot(gains=gains)
        p.set_mission(make_mission(target, z_m=wp_z))
        p.on_state(make_state(yaw_rad=yaw_rad, z_m=z_m), 0.0)
        p.set_mode("auto", 0.0)
        return p

    return build


def test_positive_yaw_error_gives_more_port_than_starboard(auto_pilot):
    # Waypoint due north, vehicle pointing 20 deg west of north: turn clockwise.
    demand, status = auto_pilot(yaw_rad=math.radians(-20)).step(0.0)
    assert status.yaw_error_rad == pytest.approx(math.radians(20))
    assert demand.port > demand.starboard
    assert demand.port - demand.starboard == pytest.approx(2 * 0.30 * math.radians(20))


def test_negative_yaw_error_gives_more_starboard(auto_pilot):
    demand, _ = auto_pilot(yaw_rad=math.radians(20)).step(0.0)
    assert demand.starboard > demand.port


def test_deeper_setpoint_gives_downward_thrust_and_shallower_upward(auto_pilot):
    down, status = auto_pilot(z_m=0.5, wp_z=2.0).step(0.0)
    assert status.depth_error_m == pytest.approx(1.5) and down.vertical > 0
    up, _ = auto_pilot(z_m=3.0, wp_z=2.0).step(0.0)
    assert up.vertical < 0


def test_surge_adds_equally_once_gate_is_open(auto_pilot):
    demand, status = auto_pilot(yaw_rad=0.0).step(0.0)
    assert status.surge == pytest.approx(0.4)
    assert demand.port == pytest.approx(0.4) and demand.starboard == pytest.approx(0.4)


def test_mix_saturates_each_output():
    assert mix(0.8, 0.5, 3.0) == (1.0, pytest.approx(0.3), 1.0)
    assert mix(-0.8, -0.5, -3.0) == (-1.0, pytest.approx(-0.3), -1.0)
    assert yaw_headroom(0.4) == pytest.approx(0.6)


def test_integrator_bounded_by_limit_after_long_saturation():
    saturated, clamped = PI(), PI()
    for _ in range(100_000):  # 5000 s at 20 Hz
        u = saturated.update(5.0, 0.05, kp=1.0, ki=1.0, limit=0.3)  # output far beyond 1
        clamped.update(0.5, 0.05, kp=0.1, ki=1.0, limit=0.3)  # output below 1: the clamp acts
    assert saturated.integral == 0.0 and u == pytest.approx(5.0)
    assert clamped.integral == pytest.approx(0.3)


def test_no_integration_while_saturated_in_the_same_direction():
    pi = PI()
    pi.update(2.0, 0.05, kp=1.0, ki=0.5, limit=0.3)  # p = 2 already saturates
    assert pi.integral == 0.0
    # An error of the other sign unwinds it immediately.
    pi.integral = 0.2
    pi.update(-0.1, 1.0, kp=1.0, ki=0.5, limit=0.3)
    assert pi.integral == pytest.approx(0.15)


def test_integrator_recovers_quickly_after_saturation_ends():
    pi = PI()
    for _ in range(2000):
        pi.update(0.5, 0.05, kp=0.3, ki=0.5, limit=0.3)
    assert pi.integral == pytest.approx(0.3)
    # The error reverses: within one second the output has changed sign.
    for _ in range(20):
        u = pi.update(-0.5, 0.05, kp=0.3, ki=0.5, limit=0.3)
    assert u < 0.0


def test_pilot_yaw_integrator_stays_bounded_in_a_long_tether_pull(auto_pilot, make_state):
    p = auto_pilot(yaw_rad=math.radians(-90), gains=Gains(yaw_ki=1.0))
    for k in range(1, 20 * 600):  # ten minutes stuck 90 deg off
        p.on_state(make_state(yaw_rad=math.radians(-90), z_m=1.0), k * 0.05)
        demand, status = p.step(k * 0.05)
    assert abs(status.yaw_integral) <= Gains().integral_limit + 1e-12
    assert -1.0 <= demand.starboard <= demand.port <= 1.0


def test_set_gains_is_all_or_nothing_and_refuses_nan(armed_pilot):
    p = armed_pilot()
    new = p.set_gains({"yaw_kp": 0.5, "depth_kp": 2.0})
    assert new.yaw_kp == 0.5 and p.gains.depth_kp == 2.0
    for bad in ({"yaw_kp": float("nan")}, {"yaw_kp": 0.1, "depth_ki": -1.0},
                {"surge": "fast"}, {"yaw_kp": 0.1, "bogus": 1.0}, {"yaw_gate_deg": float("inf")},
                {"integral_limit": 2.0}):
        with pytest.raises(ConfigError):
            p.set_gains(bad)
        assert p.gains.yaw_kp == 0.5 and p.gains.depth_kp == 2.0


def test_speed_floor_raises_surge_below_the_floor_only():
    assert speed_floor_surge(0.4, 0.44, 0.3, 0.6) == 0.4  # open water: above the floor
    assert speed_floor_surge(0.4, 0.25, 0.3, 0.6) == pytest.approx(0.5)  # 2 per m/s below it
    assert speed_floor_surge(0.4, 0.05, 0.3, 0.6) == 0.6  # at most surge_max
    assert speed_floor_surge(0.4, 0.05, 0.0, 0.6) == 0.4  # floor off
    assert speed_floor_surge(0.4, math.nan, 0.3, 0.6) == 0.4
    assert speed_floor_surge(0.7, 0.0, 0.3, 0.6) == 0.7  # never below the surge gain
