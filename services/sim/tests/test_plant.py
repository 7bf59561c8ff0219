"""Plant: top speed, time constants, reverse asymmetry, buoyancy, current, tether yaw."""

import math

import pytest

from rovnav_sim.plant import Environment, Plant, PlantState, thrust_n

DT = 0.001


def run(plant: Plant, seconds: float, port: float, stbd: float, vert: float = 0.0, hook=None):
    for _ in range(round(seconds / DT)):
        if hook is not None:
            port, stbd, vert = hook(plant)
        plant.step(DT, port, stbd, vert)
    return plant.s


def no_tether(**kw) -> Environment:
    return Environment(tether_enabled=False, **kw)


def test_top_speed_is_2_5_knots_at_full_forward_thrust():
    s = run(Plant(env=no_tether()), 20.0, 1.0, 1.0)
    assert s.u_m_s == pytest.approx(1.29, abs=0.01)
    assert abs(s.yaw_rad) < 1e-9 and abs(s.v_m_s) < 1e-9


def test_surge_time_constant_is_plausible():
    p = Plant(env=no_tether())
    t = 0.0
    while p.s.u_m_s < 0.63 * 1.29:
        p.step(DT, 1.0, 1.0, 0.0)
        t += DT
    assert 0.3 < t < 2.0  # 3.6 kg + added mass against quadratic drag: well under 2 s


def test_reverse_thrust_is_46_percent_of_forward():
    assert thrust_n(-0.5) / thrust_n(0.5) == pytest.approx(-0.463, abs=0.001)
    s = run(Plant(env=no_tether()), 20.0, -1.0, -1.0)
    assert -1.0 < s.u_m_s < -0.7  # weaker astern


def test_differential_thrust_yaws_clockwise_with_port_forward():
    s = run(Plant(env=no_tether()), 5.0, 0.5, -0.5)
    assert s.r_rad_s > 0.2  # port forward, starboard astern: turn to starboard (clockwise)
    assert math.degrees(s.r_rad_s) < 120  # tens of degrees per second, not a blur
    assert abs(math.degrees(s.roll_rad)) < 5 and abs(math.degrees(s.pitch_rad)) < 5


def test_roll_and_pitch_stay_within_a_few_degrees_while_manoeuvring():
    p = Plant(env=no_tether())
    worst = 0.0
    for cmd in ((1, 1), (1, 0.2), (-1, -1), (1, -1)):
        for _ in range(3000):
            p.step(DT, *cmd, 0.0)
            worst = max(worst, abs(p.s.roll_rad), abs(p.s.pitch_rad))
    assert math.radians(0.5) < worst <= math.radians(5.0)


def test_positive_buoyancy_floats_slowly_to_the_surface():
    p = Plant(state=PlantState(z_m=5.0), env=no_tether())
    run(p, 20.0, 0.0, 0.0)
    assert -0.1 < p.s.w_m_s < -0.01  # centimetres per second upward
    run(p, 300.0, 0.0, 0.0)
    assert p.s.z_m == 0.0  # and stays at the surface


def test_current_drifts_a_neutral_vehicle():
    p = Plant(env=no_tether(current_north_m_s=0.2, current_east_m_s=-0.1))
    run(p, 10.0, 0.0, 0.0)
    assert p.s.x_m == pytest.approx(2.0, abs=1e-6)
    assert p.s.y_m == pytest.approx(-1.0, abs=1e-6)
    assert p.s.u_m_s == 0.0  # no motion through the water


def yaw_error_under_p_control(env: Environment, kp: float = 0.3, seconds: float = 60.0) -> float:
    """Hold heading east (90 deg) with a P-only yaw loop (differential thrust)."""
    p = Plant(state=PlantState(x_m=0.0, y_m=0.0, z_m=2.0, yaw_rad=math.pi / 2), env=env)
    setpoint = math.pi / 2

    def control(plant):
        n = max(-1.0, min(1.0, kp * (setpoint - plant.s.yaw_rad)))
        return n, -n, 0.0

    run(p, seconds, 0.0, 0.0, hook=control)
    return math.degrees(setpoint - p.s.yaw_rad)


def test_tether_pull_gives_a_steady_yaw_error_under_p_control():
    # vehicle 30 m east of the deployment point, current from the south: the tether is pushed
    # north, its pull at the stern yaws the vehicle; a P-only loop needs an error to resist it.
    free = yaw_error_under_p_control(Environment(tether_enabled=False, current_north_m_s=0.15))
    short = yaw_error_under_p_control(Environment(tether_length_m=20.0, current_north_m_s=0.15,
                                                  deploy_y_m=-20.0))
    long = yaw_error_under_p_control(Environment(tether_length_m=60.0, current_north_m_s=0.15,
                                                 deploy_y_m=-60.0))
    assert abs(free) < 0.5
    assert 3.0 < abs(short) < abs(long)
    assert abs(long) < 60.0


def test_tether_drag_grows_with_distance():
    def pull(distance):
        # holding station against the current (ground velocity zero, 0.25 m/s through water)
        p = Plant(state=PlantState(x_m=distance, v_m_s=-0.25), env=Environment(current_east_m_s=0.25))
        p.step(DT, 0, 0, 0)
        return math.hypot(*p.tether_force_t_n[:2]), p.tether_deployed_m

    f10, l10 = pull(10.0)
    f50, l50 = pull(50.0)
    assert l10 == pytest.approx(10.0) and l50 == pytest.approx(50.0)
    assert f50 > 4 * f10
    assert 4.0 < f50 < 10.0  # models.md: about 7 N at the vehicle end for 50 m in 0.25 m/s


def test_nan_command_is_no_thrust():
    assert thrust_n(float("nan")) == 0.0
    assert thrust_n(5.0) == thrust_n(1.0)


def test_a_run_of_steps_in_one_call_is_the_same_as_one_call_per_step():
    # World.step hands the plant a master-routine period's substeps at once; the state lives in
    # locals meanwhile and must come back exactly, across tether refreshes and the surface
    def fresh() -> Plant:
        return Plant(state=PlantState(z_m=0.002, yaw_rad=0.3, u_m_s=0.2, w_m_s=-0.5),
                     env=Environment(current_north_m_s=0.1, current_east_m_s=-0.05,
                                     tether_length_m=20.0))

    dts = [0.001, 0.0007, 0.001, 0.0003] * 30  # 60 ms: three tether refreshes
    one_by_one, batched = fresh(), fresh()
    for k in range(0, len(dts), 10):
        command = (0.6 - 0.01 * k, -0.4, 0.2 if k < 60 else -0.3)
        for dt in dts[k:k + 10]:
            one_by_one.step(dt, *command)
        batched.steps(dts[k:k + 10], *command)
    assert batched.s == one_by_one.s and batched.tether_force_t_n == one_by_one.tether_force_t_n
    assert one_by_one.s.z_m == 0.0 and one_by_one.tether_force_t_n != (0.0, 0.0, 0.0)
