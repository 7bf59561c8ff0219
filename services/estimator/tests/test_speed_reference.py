"""The estimator's fast code computes what its plain code computed: the ESKF, the navigation
filter and the core's per-sample glue, run side by side with the implementations they replaced
(``estimator_reference/``, frozen) on the same seeded inputs, every output equal to 1e-9.

The inputs are made to reach every branch of the hot path: turns and translations (the
accelerometer's norm test and adaptive R), fresh and held compass headings, an invalid compass,
a raw magnetometer with a disturbance, rests (thrust neutral, IMU quiet), gaps longer than
``max_dt_s``, refused samples (repeated time, non-finite, out of range, bad pressure), aiding
(DVL, delayed USBL fixes, the ``position`` RPC), a calibration, parameter changes and a switch
of attitude filter; states built per sample and, as with ``state_rate_hz``, now and then.
"""

from __future__ import annotations

import math
import random
import sys
from dataclasses import fields
from pathlib import Path

import pytest
from rovnav.config import updated
from rovnav.messages import DvlVelocity, EstimatorState, NavModuleSample, UsblFix
from rovnav.protocol.pressure import STANDARD_ATMOSPHERE_PA, adc_to_pa, pa_to_adc

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.attitude import EskfAttitude
from rovnav_estimator.attitude import quaternion as quat
from rovnav_estimator.navfilter.ekf import NavFilter, StepInputs

sys.path.insert(0, str(Path(__file__).parent))
from estimator_reference import core as ref_core  # noqa: E402
from estimator_reference import ekf as ref_ekf  # noqa: E402
from estimator_reference import eskf as ref_eskf  # noqa: E402

RATE_HZ = 905.0
G = 9.81
SURFACE_ADC = pa_to_adc(STANDARD_ATMOSPHERE_PA)
MAG_NED = (20.0, 0.0, 45.0)
REL, ABS = 1e-9, 1e-12


def close(a: float, b: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    return a == b or math.isclose(a, b, rel_tol=REL, abs_tol=ABS)


def assert_same(new, ref, what: str) -> None:
    """Equal to 1e-9 (relative; 1e-12 absolute near zero), recursively through lists."""
    if isinstance(ref, (list, tuple)):
        assert len(new) == len(ref), what
        for i, (a, b) in enumerate(zip(new, ref)):
            assert_same(a, b, f"{what}[{i}]")
    elif isinstance(ref, dict):
        assert new.keys() == ref.keys(), what
        for k in ref:
            assert_same(new[k], ref[k], f"{what}.{k}")
    elif isinstance(ref, float) and not isinstance(ref, bool):
        assert isinstance(new, float) and close(new, ref), f"{what}: {new!r} != {ref!r}"
    else:
        assert new == ref and type(new) is type(ref), f"{what}: {new!r} != {ref!r}"


def outcome(fn, *args):
    """What a call gives: its result, or its error's type and text."""
    try:
        return fn(*args)
    except Exception as err:  # noqa: BLE001 - compared, not handled
        return (type(err).__name__, str(err))


def assert_states_same(new: EstimatorState, ref: EstimatorState, what: str) -> None:
    for f in fields(EstimatorState):
        assert_same(getattr(new, f.name), getattr(ref, f.name), f"{what}.{f.name}")


class Motion:
    """A seeded vehicle: piecewise rates and translations, with rests in between."""

    def __init__(self, seed: int, mag: bool = False):
        self.rng = random.Random(seed)
        self.q = quat.from_euler_zyx(0.05, -0.03, 1.0)
        self.t = 100.0
        self.seq = 0
        self.mag = mag
        self.rate = (0.0, 0.0, 0.0)
        self.accel_nav = (0.0, 0.0, 0.0)
        self.bias = (0.004, -0.003, 0.002)
        self.depth_adc = SURFACE_ADC

    def segment(self) -> tuple[int, bool]:
        """A new segment: (samples, at rest)."""
        rng = self.rng
        rest = rng.random() < 0.3
        if rest:
            self.rate, self.accel_nav = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            return int(RATE_HZ * rng.uniform(2.0, 7.0)), True
        self.rate = (rng.gauss(0.0, 0.15), rng.gauss(0.0, 0.15), rng.gauss(0.0, 0.8))
        big = rng.random() < 0.3  # a shove: beyond the accelerometer's norm test
        self.accel_nav = tuple(rng.gauss(0.0, 3.0 if big else 0.3) for _ in range(3))
        return int(RATE_HZ * rng.uniform(0.3, 2.0)), False

    def sample(self, dt: float) -> NavModuleSample:
        rng = self.rng
        self.t += dt
        self.seq += 1
        w = self.rate
        self.q = quat.normalized(quat.multiply(self.q, quat.from_rotation_vector(
            w[0] * dt, w[1] * dt, w[2] * dt)))
        R = quat.rotation_matrix(self.q)
        a = self.accel_nav
        fn = (a[0], a[1], a[2] - G)
        f = [R[0] * fn[0] + R[3] * fn[1] + R[6] * fn[2] + rng.gauss(0.0, 0.05),
             R[1] * fn[0] + R[4] * fn[1] + R[7] * fn[2] + rng.gauss(0.0, 0.05),
             R[2] * fn[0] + R[5] * fn[1] + R[8] * fn[2] + rng.gauss(0.0, 0.05)]
        g = [w[i] + self.bias[i] + rng.gauss(0.0, 0.004) for i in range(3)]
        yaw = math.atan2(R[3], R[0])
        heading = math.degrees(yaw + rng.gauss(0.0, 0.02)) % 360.0
        fresh = self.seq % 90 == 0
        valid = rng.random() > 0.02
        if rng.random() < 0.01:
            self.depth_adc = min(1023, max(0, self.depth_adc + rng.choice((-3, -1, 1, 2, 5))))
        extra: dict = {}
        if self.mag:
            m = [R[0] * MAG_NED[0] + R[3] * MAG_NED[1] + R[6] * MAG_NED[2],
                 R[1] * MAG_NED[0] + R[4] * MAG_NED[1] + R[7] * MAG_NED[2],
                 R[2] * MAG_NED[0] + R[5] * MAG_NED[1] + R[8] * MAG_NED[2]]
            if 40.0 < self.t % 60.0 < 45.0:  # a magnet nearby
                m[0] += 30.0
            extra["mag_body"] = [v + rng.gauss(0.0, 0.3) for v in m]
        return NavModuleSample(
            t=self.t, seq=self.seq, accel_body_m_s2=f, gyro_body_rad_s=g, heading_deg=heading,
            temperature_c=20.0, pressure_adc=self.depth_adc, pressure_pa=adc_to_pa(self.depth_adc),
            compass_fresh=fresh, compass_valid=valid, extra=extra)


def bad_sample(motion: Motion, kind: str) -> NavModuleSample:
    s = motion.sample(1.0 / RATE_HZ)
    if kind == "repeat":
        s.t = motion.t - 1.0 / RATE_HZ
    elif kind == "nan":
        s.gyro_body_rad_s = [math.nan, 0.0, 0.0]
    elif kind == "range":
        s.accel_body_m_s2 = [0.0, 0.0, 500.0]
    elif kind == "pressure":
        s.pressure_adc = 5000
    elif kind == "mag":
        s.extra = {"mag_body": [1.0, "x", 2.0]}
    return s


def run_side_by_side(params: EstimatorParams, seed: int, seconds: float, *, every_state: bool,
                     mag: bool = False, switch_to: str | None = None) -> int:
    """Both estimators on one input stream; returns the number of states compared."""
    new, ref = Estimator(params), ref_core.Estimator(params)
    motion = Motion(seed, mag=mag)
    rng = random.Random(seed + 1)
    compared = 0
    calibration: list[NavModuleSample] = []
    end_t = motion.t + seconds
    while motion.t < end_t:
        n, rest = motion.segment()
        thrust = (0.0, 0.0) if rest else (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))
        for est in (new, ref):
            est.set_thrusters(*thrust)
        for i in range(n):
            dt = 1.0 / RATE_HZ
            if rng.random() < 0.002:
                dt = rng.choice((0.05, 0.8))  # a gap, one longer than max_dt_s
            if rng.random() < 0.003:
                s = bad_sample(motion, rng.choice(("repeat", "nan", "range", "pressure", "mag")))
            else:
                s = motion.sample(dt)
            if rest and len(calibration) < 400:
                calibration.append(s)
            if every_state or i % 7 == 0:
                a, b = new.update(s), ref.update(s)
                assert_states_same(a, b, f"state at t={s.t:.4f}")
                compared += 1
            else:
                assert new.step(s) == ref.step(s)
            if rng.random() < 0.002:
                dvl = DvlVelocity(t=s.t, seq=i, vx_m_s=rng.gauss(0.3, 0.1), vy_m_s=rng.gauss(0.0, 0.05),
                                  vz_m_s=0.0, valid=rng.random() > 0.1, altitude_m=5.0,
                                  fom_m_s=0.02, measured_t=s.t - rng.uniform(0.0, 0.5))
                assert new.on_dvl(dvl) == ref.on_dvl(dvl)
            if rng.random() < 0.0015:
                fix = UsblFix(t=s.t, seq=i, x_m=rng.gauss(0.0, 3.0), y_m=rng.gauss(0.0, 3.0),
                              z_m=1.0, sigma_m=rng.choice((0.5, 2.0)),
                              measured_t=s.t - rng.uniform(0.0, 1.5), valid=True)
                assert new.on_usbl(fix) == ref.on_usbl(fix)
            if rng.random() < 0.0003:
                xy = (rng.gauss(0.0, 2.0), rng.gauss(0.0, 2.0), 0.5)
                new.fix_position(*xy)
                ref.fix_position(*xy)
        if rest and len(calibration) >= 400:
            reset = rng.random() < 0.5
            assert_same(outcome(new.calibrate, calibration, reset),
                        outcome(ref.calibrate, calibration, reset), "calibrate")
            calibration = []
        if switch_to is not None and motion.t > end_t - seconds / 2:
            changes = {"attitude": switch_to, "nav_period_s": 0.01}
            new.set_params(changes)
            ref.set_params(changes)
            switch_to = None
    assert_states_same(new.state(), ref.state(), "final state")
    assert new.dropped == ref.dropped
    assert new.nav.counters() == ref.nav.counters()
    return compared


ESKF_MODEL = {"attitude": "eskf", "position": "model"}
CASES = {
    "thesis": {},
    "thesis_euler_gate": {"gyro_transform": "euler", "accel_gate_m_s2": 1.0},
    "eskf_model": ESKF_MODEL,
    "eskf_model_every_sample": {**ESKF_MODEL, "nav_period_s": 0.0, "eskf_update_hz": 2000.0},
    "eskf_rest_gates_window": {**ESKF_MODEL, "eskf_rest_s": 1.0, "eskf_accel_gate_nis": 30.0,
                               "eskf_accel_window_s": 0.1, "eskf_heading_updates_bias": False,
                               "eskf_accel_dynamic_s": 0.0, "nav_tether_paid_out_m": 30.0},
    "eskf_thesis_position": {"attitude": "eskf"},
}


@pytest.mark.parametrize("every_state", [True, False], ids=["state_per_sample", "state_now_and_then"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_estimator_equals_reference(case: str, every_state: bool) -> None:
    params = updated(EstimatorParams(), CASES[case])
    compared = run_side_by_side(params, seed=len(case), seconds=20.0, every_state=every_state)
    assert compared > 1000


def test_raw_magnetometer_equals_reference() -> None:
    params = updated(EstimatorParams(), {**ESKF_MODEL, "eskf_heading_updates_bias": False})
    assert run_side_by_side(params, seed=3, seconds=70.0, every_state=True, mag=True) > 1000


@pytest.mark.parametrize("switch_to", ["thesis", "eskf"])
def test_switching_filters_equals_reference(switch_to: str) -> None:
    start = "eskf" if switch_to == "thesis" else "thesis"
    params = updated(EstimatorParams(), {"attitude": start, "position": "model"})
    assert run_side_by_side(params, seed=5, seconds=30.0, every_state=True, switch_to=switch_to) > 1000


def test_eskf_equals_reference_directly() -> None:
    """The attitude filter alone, its whole state after every sample (q, b, P, innovations)."""
    params = updated(EstimatorParams(), {"attitude": "eskf", "eskf_rest_s": 0.5,
                                         "eskf_accel_gate_nis": 20.0})
    new, ref = EskfAttitude(params), ref_eskf.EskfAttitude(params)
    for f in (new, ref):
        f.reset(0.05, -0.03, 1.0, [0.001, 0.0, -0.002])
    motion = Motion(11, mag=True)
    for k in range(20_000):
        if k % 1500 == 0:
            motion.segment()
        s = motion.sample(1.0 / RATE_HZ)
        heading = math.radians(s.heading_deg) if s.compass_fresh else None
        mag = s.extra["mag_body"] if k % 4000 > 2000 else None
        for f in (new, ref):
            f.step(s.gyro_body_rad_s, s.accel_body_m_s2, 1.0 / RATE_HZ, heading, mag)
        assert_same(list(new.q), list(ref.q), f"q at {k}")
        assert_same(new.b, ref.b, f"b at {k}")
        assert_same(new.P.tolist(), ref.P.tolist(), f"P at {k}")
        assert_same(list(new.euler()), list(ref.euler()), f"euler at {k}")
        for name in ("accel_innovation", "accel_innovation_var", "heading_innovation",
                     "heading_innovation_var", "accel_used", "heading_used", "mag_disturbed",
                     "rejected"):
            assert_same(getattr(new, name), getattr(ref, name), f"{name} at {k}")


def test_navfilter_equals_reference_directly() -> None:
    """The navigation filter alone: predictions, delayed fixes re-run through the history,
    DVL, rest updates and the widening after persistent rejects."""
    # the heading and speed-scale terms unequal: across- and along-track noise differ
    params = updated(EstimatorParams(), {"position": "model", "nav_tether_paid_out_m": 20.0,
                                         "nav_heading_error_rad": 0.007,
                                         "nav_speed_scale_error_frac": 0.02,
                                         "nav_sideslip_error_frac": 0.011})
    new = NavFilter(params.vehicle_model(), params.nav_noise())
    ref = ref_ekf.NavFilter(params.vehicle_model(), params.nav_noise())
    rng = random.Random(2)
    t, yaw = 0.0, 0.3
    for k in range(6000):
        t += 0.02
        yaw += rng.gauss(0.0, 0.02)
        rest = k % 700 > 600
        inputs = StepInputs(0.02, yaw, rng.gauss(0.0, 0.1), 0.0 if rest else rng.uniform(-1, 1),
                            0.0 if rest else rng.uniform(-1, 1), 2.0, rest,
                            k % 1000 < 400)  # a DVL aiding, then not
        new.predict(t, inputs)
        ref.predict(t, ref_ekf.StepInputs(*[getattr(inputs, f.name) for f in fields(StepInputs)]))
        if rest:
            assert new.update_at_rest() == ref.update_at_rest()
        if k % 50 == 0:
            far = 40.0 if 2000 < k < 2400 else 0.0  # fixes far off: gated, then widened
            args = (t - rng.uniform(0.0, 2.0), rng.gauss(far, 1.0), rng.gauss(0.0, 1.0), 1.0)
            assert new.update_position(*args, source="usbl") == ref.update_position(*args, source="usbl")
        if k % 37 == 0:
            args = (t - rng.uniform(0.0, 0.3), rng.gauss(0.3, 0.05), rng.gauss(0.0, 0.05), 0.02)
            assert new.update_dvl(*args) == ref.update_dvl(*args)
        assert_same(new.x.tolist(), ref.x.tolist(), f"x at {k}")
        assert_same(new.P.tolist(), ref.P.tolist(), f"P at {k}")
        assert new.t == ref.t
    assert new.counters == ref.counters
    assert_same(new.last_nis, ref.last_nis, "last_nis")
