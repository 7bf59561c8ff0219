"""DVL and USBL models: statistics over many seeded samples, rates, dropouts, latency, frames."""

from __future__ import annotations

import math
import random
import statistics

import pytest
from rovnav.messages import DvlVelocity, UsblFix, decode, encode
from rovnav_sim.aiding import DvlConfig, DvlModel, UsblConfig, UsblModel, as_message, ground_velocity_body
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World

POLL_S = 0.01


def truth(**kw) -> dict:
    base = {"x_m": 0.0, "y_m": 0.0, "z_m": 10.0, "roll_rad": 0.0, "pitch_rad": 0.0,
            "yaw_rad": 0.0, "u_m_s": 0.0, "v_m_s": 0.0, "w_m_s": 0.0,
            "current_north_m_s": 0.0, "current_east_m_s": 0.0}
    base.update(kw)
    return base


def run(model, state: dict, duration_s: float) -> list[tuple[float, object]]:
    """(report time, measurement) for a model polled every 10 ms with a constant truth."""
    out = []
    for k in range(int(duration_s / POLL_S)):
        t = k * POLL_S
        m = model.poll(t, state)
        if m is not None:
            out.append((t, m))
    return out


def test_ground_velocity_in_body_adds_the_current_and_rotates_by_the_attitude():
    # heading east at 0.5 m/s through the water, current 0.2 m/s north: over ground
    # (0.2 N, 0.5 E); in BODY that is 0.5 forward and 0.2 to port
    v = ground_velocity_body(truth(yaw_rad=math.pi / 2, u_m_s=0.5, current_north_m_s=0.2))
    assert v == pytest.approx((0.5, -0.2, 0.0), abs=1e-12)
    # pitched nose-down while sinking straight down: the down velocity shows up forward
    v = ground_velocity_body(truth(pitch_rad=-0.1, w_m_s=0.3))
    assert v == pytest.approx((0.3 * math.sin(0.1), 0.0, 0.3 * math.cos(0.1)), abs=1e-12)


def test_dvl_noise_matches_its_fom_over_many_pings():
    cfg = DvlConfig(seabed_depth_m=20.0, lock_loss_rate_hz=0.0, invalid_fraction=0.0,
                    scale_error_sigma=0.0)
    model = DvlModel(cfg, random.Random(3))
    reports = [m for _, m in run(model, truth(u_m_s=0.5), 600.0)]
    assert all(m.valid for m in reports)
    sigma = cfg.sigma_m_s(10.0, 0.5)
    assert 0.005 < sigma < 0.01  # 0.5-1 cm/s at 10 m altitude and 0.5 m/s
    assert {round(m.fom_m_s, 12) for m in reports} == {round(sigma, 12)}
    ex = [m.vx_m_s - 0.5 for m in reports]
    ey = [m.vy_m_s for m in reports]
    assert len(ex) > 3000
    for e in (ex, ey):
        assert statistics.pstdev(e) == pytest.approx(sigma, rel=0.06)
        assert abs(statistics.fmean(e)) < 4 * sigma / math.sqrt(len(e))
    assert all(m.altitude_m == pytest.approx(10.0) for m in reports)


@pytest.mark.parametrize("depth_m, hz", [(19.6, 15.0), (18.0, 10.0), (10.0, 5.5), (0.0, 7.5)])
def test_dvl_rate_follows_the_a50_range_modes(depth_m, hz):
    model = DvlModel(DvlConfig(lock_loss_rate_hz=0.0, invalid_fraction=0.0),
                     random.Random(1))
    reports = run(model, truth(z_m=depth_m), 20.0)
    assert len(reports) / 20.0 == pytest.approx(hz, rel=0.05)


def test_dvl_random_invalid_reports_and_lock_loss_bursts():
    cfg = DvlConfig(lock_loss_rate_hz=0.0, invalid_fraction=0.1)
    reports = [m for _, m in run(DvlModel(cfg, random.Random(5)), truth(), 600.0)]
    invalid = [m for m in reports if not m.valid]
    assert len(invalid) / len(reports) == pytest.approx(0.1, abs=0.02)
    assert all(m.altitude_m == -1.0 and m.vx_m_s == 0.0 for m in invalid)
    # bursts: about one a minute, 2 s mean: more invalid time than the random pings alone
    cfg = DvlConfig(lock_loss_rate_hz=1 / 30.0, invalid_fraction=0.0)
    reports = run(DvlModel(cfg, random.Random(5)), truth(), 1200.0)
    runs, prev = 0, True
    for _, m in reports:
        runs += prev and not m.valid
        prev = m.valid
    assert 20 <= runs <= 65  # ~40 bursts in 20 minutes


@pytest.mark.parametrize("state, hz", [(truth(z_m=-40.0), 4.0), (truth(z_m=19.99), 4.0),
                                       (truth(pitch_rad=0.5), 5.5), (truth(roll_rad=-0.5), 5.5)])
def test_dvl_has_no_lock_out_of_range_or_tilted_and_keeps_reporting(state, hz):
    reports = run(DvlModel(DvlConfig(), random.Random(2)), state, 10.0)
    assert reports and not any(m.valid for _, m in reports)
    # out of range it searches (4 Hz); tilted it keeps its range mode's rate
    assert len(reports) / 10.0 == pytest.approx(hz, rel=0.1)


def test_dvl_reports_after_its_processing_latency_and_is_deterministic():
    a = run(DvlModel(DvlConfig(), random.Random(9)), truth(u_m_s=0.3), 30.0)
    b = run(DvlModel(DvlConfig(), random.Random(9)), truth(u_m_s=0.3), 30.0)
    c = run(DvlModel(DvlConfig(), random.Random(10)), truth(u_m_s=0.3), 30.0)
    assert a == b and a != c
    for t, m in a:
        assert t - m.measured_t == pytest.approx(0.19, abs=POLL_S + 1e-9)


def test_usbl_noise_outliers_dropouts_and_latency():
    cfg = UsblConfig(topside_x_m=0.0, topside_y_m=0.0)
    state = truth(x_m=30.0, y_m=40.0, z_m=0.0)  # 50 m slant range
    model = UsblModel(cfg, random.Random(4))
    fixes = run(model, state, 4000.0)
    n_tries = len(fixes) + model.dropped
    assert n_tries == pytest.approx(4000, abs=2)  # 1 Hz
    assert model.dropped / n_tries == pytest.approx(0.05, abs=0.012)
    sigma = cfg.sigma_m(50.0)
    assert sigma == pytest.approx(1.5)
    err = [(m.x_m - 30.0, m.y_m - 40.0) for _, m in fixes]
    outliers = [e for e, (_, m) in zip(err, fixes) if m.extra.get("sim_outlier")]
    good = [e for e, (_, m) in zip(err, fixes) if not m.extra.get("sim_outlier")]
    assert len(outliers) / len(fixes) == pytest.approx(0.02, abs=0.007)
    assert all(4.0 < math.hypot(*e) < 26.0 for e in outliers)  # 10-20 m plus the noise
    for axis in (0, 1):
        assert statistics.pstdev([e[axis] for e in good]) == pytest.approx(sigma, rel=0.05)
    assert all(m.sigma_m == pytest.approx(sigma) for _, m in fixes)
    lat = [t - m.measured_t for t, m in fixes]
    assert min(lat) >= 0.3 - 1e-9 and max(lat) <= 1.0 + POLL_S
    assert statistics.fmean(lat) == pytest.approx(0.655, abs=0.02)


def test_usbl_sigma_grows_with_slant_range_and_nothing_beyond_max_range():
    cfg = UsblConfig()
    assert cfg.sigma_m(0.0) == 1.0 and cfg.sigma_m(76.0) == pytest.approx(1.76)
    model = UsblModel(cfg, random.Random(1))
    assert run(model, truth(x_m=400.0), 20.0) == []


def world(seed: int, **kw) -> World:
    return World(SimConfig(start_z_m=5.0, current_east_m_s=0.1, **kw), seed=seed)


def collect(w: World, seconds: float) -> list:
    out = []
    for _ in range(int(seconds / 0.05)):
        w.step(0.05)
        out += [(w.t, m) for m in w.poll_aiding()]
    return out


def test_world_aiding_is_off_by_default_and_deterministic_for_a_seed():
    assert collect(world(1), 3.0) == []
    a = collect(world(1, dvl_enabled=True, usbl_enabled=True), 10.0)
    b = collect(world(1, dvl_enabled=True, usbl_enabled=True), 10.0)
    assert [m for _, m in a] == [m for _, m in b]
    kinds = {type(m).__name__ for _, m in a}
    assert kinds == {"DvlMeasurement", "UsblMeasurement"}
    # measurements follow their own time of validity, never the future
    assert all(m.measured_t <= t + 1e-9 for t, m in a)


def test_world_dvl_sees_the_current_as_ground_velocity():
    # at rest in the water, a 0.1 m/s east current carries the vehicle east: a DVL heading north
    # measures it as 0.1 m/s to starboard
    w = world(2, dvl_enabled=True, tether_enabled=False, buoyancy_n=0.0)
    dvl = [m for _, m in collect(w, 20.0) if m.valid]
    assert len(dvl) > 50
    assert statistics.fmean(m.vy_m_s for m in dvl) == pytest.approx(0.1, abs=0.005)
    assert statistics.fmean(m.vx_m_s for m in dvl) == pytest.approx(0.0, abs=0.005)
    assert statistics.fmean(m.altitude_m for m in dvl) == pytest.approx(15.0, abs=0.3)


def test_enabling_aiding_leaves_the_other_sensors_noise_alone():
    a, b = world(3), world(3, dvl_enabled=True, usbl_enabled=True)
    assert a.step(0.5) == b.step(0.5)


def test_measurements_become_the_published_payloads():
    a = collect(world(5, dvl_enabled=True, usbl_enabled=True), 3.0)
    msgs = [as_message(m, t, seq=i) for i, (t, m) in enumerate(a)]
    assert {type(x) for x in msgs} == {DvlVelocity, UsblFix}
    for (t, m), msg in zip(a, msgs, strict=True):
        back = decode(type(msg), encode(msg))
        assert back.t == t and back.measured_t == m.measured_t and back.valid == m.valid
