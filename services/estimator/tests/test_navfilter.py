"""The navigation filter on synthetic truth: the truth is the filter's own model (plus a current
and measurement noise), so what is checked is the filter's algebra, not the model's fidelity
(that is the lab's NEES/coverage table)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rovnav.config import updated
from rovnav.messages import DvlVelocity, UsblFix

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.navfilter import NavFilter, StepInputs
from rovnav_estimator.navfilter.ekf import NavNoise
from rovnav_estimator.navfilter.tracker import ModelPositionTracker

DT = 0.01
PARAMS = EstimatorParams(position="model")
MODEL = PARAMS.vehicle_model()


def noise(current_sigma0: float = 0.2, q_current: float = 1e-6) -> NavNoise:
    return NavNoise(q_position_m2_s=1e-4, q_surge_m2_s3=1e-4, q_sway_m2_s3=1e-4,
                    q_current_m2_s3=q_current, current_sigma0_m_s=current_sigma0)


class Truth:
    """The model itself integrated finely, with a current: u, v through the water, yaw."""

    def __init__(self, current=(0.0, 0.0)):
        self.x = self.y = self.u = self.v = 0.0
        self.yaw, self.current = 0.0, current

    def step(self, dt: float, port: float, starboard: float, r: float) -> None:
        m = MODEL
        du, dv = m.accelerations(self.u, self.v, r, m.thrust_n(port) + m.thrust_n(starboard), (0.0, 0.0))
        self.u, self.v = self.u + du * dt, self.v + dv * dt
        self.yaw += r * dt
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        self.x += (c * self.u - s * self.v + self.current[0]) * dt
        self.y += (s * self.u + c * self.v + self.current[1]) * dt

    def ground_body(self) -> tuple[float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        cn, ce = self.current
        return self.u + c * cn + s * ce, self.v - s * cn + c * ce


def fly(f: NavFilter, truth: Truth, seconds: float, t0: float = 0.0, on_step=None) -> float:
    """A lawnmower-like drive: forward with a turn every 20 s; returns the end time."""
    t = t0
    for k in range(int(round(seconds / DT))):
        t = t0 + (k + 1) * DT
        r = 0.3 if (t % 20.0) < 2.0 else 0.0
        port, stbd = (0.5, 0.3) if r else (0.4, 0.4)
        truth.step(DT, port, stbd, r)
        f.predict(t, StepInputs(DT, truth.yaw, r, port, stbd, 3.0))
        if on_step:
            on_step(t)
    return t


def model_without_tether():
    return PARAMS.vehicle_model().__class__(**{**MODEL.__dict__, "tether_enabled": False})


def test_thrust_map_and_top_speed_match_the_specification():
    # both thrusters full forward: the 1.29 m/s of thesis table 3.2 at steady state
    u = 1.29
    du, _ = MODEL.accelerations(u, 0.0, 0.0, 2 * MODEL.thrust_n(1.0), (0.0, 0.0))
    assert du == pytest.approx(0.0, abs=0.01)
    assert MODEL.thrust_n(-0.5) == pytest.approx(-0.463 * MODEL.thrust_n(0.5))
    assert MODEL.thrust_n(2.0) == MODEL.thrust_n(1.0)


def test_dead_reckoning_with_the_right_model_is_exact_and_sigma_grows():
    f = NavFilter(model_without_tether(), noise())
    truth = Truth()
    fly(f, truth, 120.0)
    assert math.hypot(f.x[0] - truth.x, f.x[1] - truth.y) < 0.05
    assert f.x[2] == pytest.approx(truth.u, abs=1e-3)
    # the current is unobservable: its uncertainty only grows, and the position's with it
    assert f.sigmas()[4] >= 0.2 and f.position_sigma_m > 0.2 * 120 * 0.5


def test_dvl_observes_the_current_and_bounds_the_error():
    f = NavFilter(model_without_tether(), noise())
    truth = Truth(current=(0.1, -0.05))
    rng = np.random.default_rng(3)

    def dvl(t: float) -> None:
        if round(t / DT) % 20 == 0:
            vx, vy = truth.ground_body()
            f.update_dvl(t, vx + rng.normal(0, 0.01), vy + rng.normal(0, 0.01), 0.01)

    fly(f, truth, 100.0, on_step=dvl)
    assert f.x[4] == pytest.approx(0.1, abs=0.01) and f.x[5] == pytest.approx(-0.05, abs=0.01)
    assert f.counters["dvl_used"] >= 490 and f.counters["dvl_gated"] <= 5


def test_delayed_fix_equals_the_same_fix_on_time():
    on_time, late = NavFilter(model_without_tether(), noise()), NavFilter(model_without_tether(), noise())
    t_fix, z = 30.0, (14.0, -1.0)
    t_a = fly(on_time, Truth(), 30.0)
    assert t_a == pytest.approx(t_fix)
    on_time.update_position(t_fix, *z, 1.5)
    fly(on_time, _after(30.0), 0.8, t0=t_a)
    fly(late, Truth(), 30.8)
    assert late.update_position(t_fix + 1e-9, *z, 1.5)  # arrives 0.8 s after it was measured
    np.testing.assert_allclose(late.x, on_time.x, atol=1e-6)
    np.testing.assert_allclose(late.P, on_time.P, atol=1e-9)


def test_a_late_fix_does_not_undo_a_newer_one():
    f = NavFilter(model_without_tether(), noise())
    fly(f, Truth(), 10.0)
    assert f.update_position(f.t, 5.0, 5.0, 0.1)  # newest first: valid now
    assert f.update_position(f.t - 1.0, 4.5, 4.5, 3.0)  # then an older, looser one
    assert f.x[0] == pytest.approx(5.0, abs=0.2) and f.position_sigma_m < 0.2


def _after(seconds: float) -> Truth:
    truth = Truth()
    fly(NavFilter(model_without_tether(), noise()), truth, seconds)
    return truth


def test_usbl_fixes_estimate_the_current_and_outliers_are_gated_and_counted():
    f = NavFilter(model_without_tether(), noise())
    truth = Truth(current=(0.12, 0.08))
    rng = np.random.default_rng(7)
    errors = []

    def usbl(t: float) -> None:
        if round(t / DT) % 100 == 0:
            ex, ey = rng.normal(0, 1.5, 2)
            if round(t) % 37 == 0:
                ex += 20.0  # an outlier
            f.update_position(t, truth.x + ex, truth.y + ey, 1.5, source="usbl")
            errors.append(math.hypot(f.x[0] - truth.x, f.x[1] - truth.y))

    fly(f, truth, 250.0, on_step=usbl)
    assert f.counters["usbl_gated"] >= 5
    assert f.counters["usbl_used"] >= 235
    assert math.sqrt(np.mean(np.square(errors[60:]))) < 1.5
    assert math.hypot(f.x[4] - 0.12, f.x[5] - 0.08) < 0.03


def test_persistently_rejected_fixes_reinitialise_the_filter():
    f = NavFilter(model_without_tether(), noise(current_sigma0=0.0, q_current=0.0), max_consecutive_rejects=3)
    fly(f, Truth(), 10.0)
    for _ in range(3):
        taken = f.update_position(f.t, 100.0, 100.0, 1.0)
    assert taken and f.counters["fix_gated"] == 2 and f.counters["fix_reinit"] == 1
    assert math.hypot(f.x[0] - 100.0, f.x[1] - 100.0) < 2.0


def test_joseph_update_keeps_p_symmetric_positive():
    f = NavFilter(MODEL, noise())
    fly(f, Truth(), 5.0)
    for _ in range(50):
        f.update_position(f.t, f.x[0], f.x[1], 1e-3)
        f.update_dvl(f.t, f.x[2], f.x[3], 1e-3)
    np.testing.assert_allclose(f.P, f.P.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(f.P) > -1e-12)


def test_too_old_measurement_is_counted_not_applied():
    f = NavFilter(MODEL, noise(), history_s=1.0)
    fly(f, Truth(), 5.0)
    x = f.x.copy()
    assert not f.update_position(1.0, 50.0, 50.0, 1.0, source="usbl")
    assert f.counters["usbl_too_old"] == 1 and np.array_equal(f.x, x)


def test_estimator_model_path_publishes_filter_fields_and_counts_bad_aiding(rest_samples):
    est = Estimator(EstimatorParams(position="model"))
    samples = rest_samples(400, 100.0)
    est.calibrate(samples[:200])
    est.set_thrusters(0.5, 0.5)
    states = [est.update(s) for s in samples[200:]]
    s = states[-1]
    assert s.x_m > 0.1 and s.u_water_m_s > 0.3 and s.speed_m_s == s.u_water_m_s
    assert s.position_sigma_m > 0 and s.position_cov_m2[0] > 0
    assert s.current_north_sigma_m_s >= PARAMS.nav_current_sigma0_m_s
    t = s.t
    assert not est.on_dvl(DvlVelocity(t, 0, 0.4, 0.0, 0.0, False, 0.01, 5.0, t))
    assert not est.on_dvl(DvlVelocity(t, 1, math.nan, 0.0, 0.0, True, 0.01, 5.0, t))
    assert not est.on_usbl(UsblFix(t, 0, 1.0, 1.0, 3.0, -1.0, t, True))
    assert est.on_usbl(UsblFix(t, 1, s.x_m, s.y_m, 3.0, 1.0, t - 0.5, True))
    c = est.nav.counters()
    assert (c["dvl_invalid"], c["dvl_malformed"], c["usbl_malformed"], c["usbl_used"]) == (1, 1, 1, 1)


def test_switching_to_model_starts_where_the_dead_reckoning_is(rest_samples):
    est = Estimator(EstimatorParams())
    samples = rest_samples(300, 100.0)
    est.calibrate(samples[:100])
    est.set_thrusters(0.5, 0.5)
    for s in samples[100:200]:
        est.update(s)
    before = est.position.x_m
    est.set_params({"position": "model"})
    state = est.update(samples[200])  # the first state after the switch
    assert state.x_m == pytest.approx(before, abs=0.05)


def _position_variance_after(f: NavFilter, seconds: float, port: float, at_rest: bool = False,
                             aided: bool = False) -> float:
    t = f.t
    for k in range(int(round(seconds / 0.02))):
        f.predict(t + (k + 1) * 0.02,
                  StepInputs(0.02, 0.0, 0.0, port, port, 3.0, at_rest, aided))
    return float(f.P[0, 0] + f.P[1, 1])


def _track_noise(**kw: float) -> NavNoise:
    return NavNoise(q_position_m2_s=1e-5, q_surge_m2_s3=0.0, q_sway_m2_s3=0.0, q_current_m2_s3=0.0,
                    current_sigma0_m_s=0.0, **kw)


def test_track_error_grows_the_sigma_with_distance_flown_not_with_time():
    """Heading and speed-scale error displace a moving vehicle only: the position variance
    grows at 2 tau (sigma V)^2 at cruise, not at all while it hovers (thrust neutral) beyond the
    white q_position, and not at all at rest."""
    n = _track_noise(heading_error_rad=0.003, heading_error_time_s=10.0,
                     speed_scale_error_frac=0.005, sideslip_error_frac=0.004,
                     speed_error_time_s=10.0)  # across: 0.003^2 + 0.004^2 = 0.005^2
    cruise = NavFilter(model_without_tether(), n)  # a steady speed: no tether paying out
    _position_variance_after(cruise, 30.0, 0.5)  # up to the steady speed
    speed = float(cruise.x[2])
    before = float(cruise.P[0, 0] + cruise.P[1, 1])
    grown = _position_variance_after(cruise, 100.0, 0.5) - before
    expected = 2 * 100.0 * (1e-5 + 2 * 10.0 * (0.005 * speed) ** 2)  # two axes
    assert speed > 0.5 and grown == pytest.approx(expected, rel=0.02)
    hover = NavFilter(model_without_tether(), n)
    before = _position_variance_after(hover, 30.0, 0.0)  # the initial speed doubt gone
    grown = _position_variance_after(hover, 100.0, 0.0) - before
    assert grown == pytest.approx(2 * 100.0 * 1e-5, rel=0.05)
    rest = NavFilter(model_without_tether(), n)
    assert _position_variance_after(rest, 100.0, 0.0, at_rest=True) == 0.0


def test_heading_and_sideslip_widen_across_the_track_and_speed_scale_along_it():
    """Flying north (yaw 0): a heading or sideslip error moves the vehicle east (across), a
    speed-scale error north (along); each term grows only its own axis, at 2 tau (sigma V)^2."""
    for kw, along, across in (({"heading_error_rad": 0.01, "heading_error_time_s": 10.0}, 0, 1),
                              ({"sideslip_error_frac": 0.01, "speed_error_time_s": 10.0}, 0, 1),
                              ({"speed_scale_error_frac": 0.01, "speed_error_time_s": 10.0},
                               1, 0)):
        f = NavFilter(model_without_tether(), _track_noise(**kw))
        _position_variance_after(f, 30.0, 0.5)
        speed = float(f.x[2])
        p0 = f.P[:2, :2].copy()
        _position_variance_after(f, 100.0, 0.5)
        grown = f.P[:2, :2] - p0
        moved = 100.0 * 2 * 10.0 * (0.01 * speed) ** 2
        assert grown[0, 0] == pytest.approx(1e-3 + along * moved, rel=0.02), kw  # north
        assert grown[1, 1] == pytest.approx(1e-3 + across * moved, rel=0.02), kw  # east
        assert abs(grown[0, 1]) < 1e-9


def test_speed_errors_are_left_out_while_a_dvl_aids_and_heading_error_is_not():
    """velocity_aided (a DVL bottom track taken recently): the velocity over ground is measured,
    so only the heading term (and q_position) widens the position, not the model's speed
    errors (scale along, sideslip across)."""
    n = _track_noise(heading_error_rad=0.004, heading_error_time_s=10.0,
                     speed_scale_error_frac=0.02, sideslip_error_frac=0.02,
                     speed_error_time_s=10.0)
    free, aided = NavFilter(model_without_tether(), n), NavFilter(model_without_tether(), n)
    _position_variance_after(free, 30.0, 0.5)
    _position_variance_after(aided, 30.0, 0.5)
    speed = float(free.x[2])
    n0, e0 = float(aided.P[0, 0]), float(aided.P[1, 1])
    _position_variance_after(free, 100.0, 0.5)
    _position_variance_after(aided, 100.0, 0.5, aided=True)
    assert aided.P[0, 0] - n0 == pytest.approx(100.0 * 1e-5, rel=0.02)  # along: white only
    assert aided.P[1, 1] - e0 == pytest.approx(
        100.0 * (1e-5 + 2 * 10.0 * (0.004 * speed) ** 2), rel=0.02)  # across: the heading
    assert free.P[0, 0] - n0 > 20 * (aided.P[0, 0] - n0)  # the same start
    assert free.P[1, 1] - e0 > 10 * (aided.P[1, 1] - e0)


def test_acceleration_error_widens_the_speed_only_while_the_vehicle_accelerates():
    """accel_error_frac: the inertia is fixed, not fitted, so a start is uncertain; a steady
    cruise is not (its speed variance relaxes back to what q_surge alone holds)."""
    quiet = NavNoise(q_position_m2_s=0.0, q_surge_m2_s3=1e-4, q_sway_m2_s3=1e-4,
                     q_current_m2_s3=0.0, current_sigma0_m_s=0.0)
    unsure = NavNoise(**{**quiet.__dict__, "accel_error_frac": 0.1})
    f0, f1 = NavFilter(model_without_tether(), quiet), NavFilter(model_without_tether(), unsure)
    _position_variance_after(f0, 0.2, 0.8)
    _position_variance_after(f1, 0.2, 0.8)
    assert f1.P[2, 2] > 30 * f0.P[2, 2]  # the first 0.2 s of a start: far wider
    _position_variance_after(f0, 60.0, 0.8)
    _position_variance_after(f1, 60.0, 0.8)
    assert f1.P[2, 2] == pytest.approx(f0.P[2, 2], rel=0.01)  # cruising: the same again


def test_tracker_drops_the_speed_error_terms_while_dvl_fixes_are_taken_and_not_after():
    """A DVL that stops returning fixes must not leave P small: nav_dvl_aid_timeout_s after the
    last velocity taken the model's speed errors are back in the prediction; an invalid report
    (no bottom lock) does not count as aiding."""
    params = updated(EstimatorParams(), {"position": "model", "nav_tether_enabled": False,
                                         "nav_speed_scale_error_frac": 0.05,
                                         "nav_sideslip_error_frac": 0.05,
                                         "nav_dvl_aid_timeout_s": 1.0,
                                         # still water: the current's prior would dominate P
                                         "nav_current_sigma0_m_s": 0.0,
                                         "nav_q_current_m2_s3": 0.0})
    tracker = ModelPositionTracker(params)
    f = tracker.filter

    def fly(seconds: float, dvl_valid: bool | None) -> float:
        """Position variance grown per second over ``seconds`` at half thrust, north."""
        p0, t0 = float(f.P[0, 0]), f.t
        for k in range(int(round(seconds / 0.02))):
            t = f.t + 0.02
            tracker.step(t, 0.02, 0.0, 0.0, 0.5, 0.5, 3.0)
            if dvl_valid is not None and k % 10 == 0:  # 5 Hz, over ground = through the water
                tracker.on_dvl(DvlVelocity(t, k, float(f.x[2]), 0.0, 0.0, dvl_valid, 0.01, 5.0, t))
        return (float(f.P[0, 0]) - p0) / (f.t - t0)

    fly(30.0, None)
    unaided = fly(10.0, None)
    fly(5.0, True)
    assert f._history[-1].inputs.velocity_aided
    aided = fly(10.0, True)
    assert aided < 0.1 * unaided
    fly(1.5, False)  # lock lost: invalid reports past the timeout
    assert not f._history[-1].inputs.velocity_aided
    assert fly(10.0, False) > 0.5 * unaided
