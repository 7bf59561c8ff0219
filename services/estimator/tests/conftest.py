"""Synthetic navigation-module samples for the estimator tests (seeded, no I/O)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rovnav.messages import NavModuleSample
from rovnav.protocol.frames import rotation_zyx
from rovnav.protocol.pressure import STANDARD_ATMOSPHERE_PA, adc_to_pa, pa_to_adc

GRAVITY_M_S2 = 9.81
SURFACE_ADC = pa_to_adc(STANDARD_ATMOSPHERE_PA)


def specific_force(roll_rad: float, pitch_rad: float) -> np.ndarray:
    """What a still accelerometer reads in BODY: f = -g_body (level: [0, 0, -9.81])."""
    return -(rotation_zyx(roll_rad, pitch_rad, 0.0).T @ np.array([0.0, 0.0, GRAVITY_M_S2]))


def make_sample(t: float, *, roll_rad: float = 0.0, pitch_rad: float = 0.0,
                heading_deg: float = 0.0, gyro_body_rad_s=(0.0, 0.0, 0.0),
                accel_noise: float = 0.0, gyro_noise: float = 0.0, heading_noise_deg: float = 0.0,
                rng: np.random.Generator | None = None, compass_valid: bool = True,
                pressure_adc: int = SURFACE_ADC, seq: int = 0) -> NavModuleSample:
    rng = rng or np.random.default_rng(0)
    accel = specific_force(roll_rad, pitch_rad) + rng.normal(0.0, accel_noise, 3)
    gyro = np.asarray(gyro_body_rad_s, float) + rng.normal(0.0, gyro_noise, 3)
    heading = (heading_deg + rng.normal(0.0, heading_noise_deg)) % 360.0
    return NavModuleSample(t=t, seq=seq, accel_body_m_s2=accel.tolist(), gyro_body_rad_s=gyro.tolist(),
                           heading_deg=heading, temperature_c=20.0, pressure_adc=pressure_adc,
                           pressure_pa=adc_to_pa(pressure_adc),
                           compass_valid=compass_valid, compass_fresh=compass_valid)


@pytest.fixture
def sample_maker():
    return make_sample


@pytest.fixture
def rest_samples():
    """``rest_samples(n, rate_hz, t0=0, **kw)``: a still vehicle with ADIS/OS4000-like noise."""

    def make(n: int, rate_hz: float = 100.0, t0: float = 0.0, seed: int = 1, **kw):
        rng = np.random.default_rng(seed)
        kw.setdefault("accel_noise", 0.046)  # 4.7 mg rms
        kw.setdefault("gyro_noise", math.radians(0.6))  # +-300 deg/s range
        kw.setdefault("heading_noise_deg", 1.5)
        return [make_sample(t0 + i / rate_hz, rng=rng, seq=i, **kw) for i in range(n)]

    return make
