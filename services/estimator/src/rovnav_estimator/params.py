"""The estimator's tunable parameters, declared with unit, range and meaning.

Defaults are the thesis's own tuning (section 5.4): diag(Q) = 0.015, R = diag(0.135, 0.135, 0.5),
T_i = 5 s. Q is applied once per filter step, as in the thesis's OpenCV implementation, so its
effect depends on the sample rate (see README.md). Everything here can be changed at run time
through the ``params`` RPC; :func:`rovnav.config.updated` applies a change all-or-nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav.config import param
from rovnav.errors import ConfigError
from rovnav.protocol.pressure import SEAWATER_GAMMA_N_M3, STANDARD_ATMOSPHERE_PA

from rovnav_estimator.navfilter.params import NavFilterParams
from rovnav_estimator.origin import OriginParams


@dataclass
class EstimatorParams(NavFilterParams, OriginParams):
    # Each value has a range (not just a type): an extreme Q (1e308) overflowed P and made every
    # later state NaN. 1 rad^2 per step already means "trust no gyro at all".
    q_diag: list[float] = param(
        [0.015] * 6, min=0.0, max=1.0,
        help="diagonal of the process noise Q per filter step, states "
             "[roll, b_roll, pitch, b_pitch, yaw, b_yaw] (rad^2, (rad/s)^2); thesis 5.4: 0.015")
    r_diag: list[float] = param(
        [0.135, 0.135, 0.5], min=0.0, max=10.0,
        help="measurement noise R: accelerometer roll, accelerometer pitch, compass yaw (rad^2); "
             "thesis 5.4: 0.135, 0.135, 0.5; must be > 0")
    bias_time_constant_s: float = param(
        5.0, unit="s", min=1e-3, max=1e6,
        help="time constant T_i of the first-order Markov gyro bias model (thesis 5.4: 5 s)")
    p0_diag: list[float] = param(
        [0.05, 1e-4, 0.05, 1e-4, 0.1, 1e-4], min=0.0, max=10.0,
        help="initial covariance P after alignment (rad^2, (rad/s)^2)")
    gyro_transform: str = param(
        "thesis", choices=("thesis", "euler"),
        help="how BODY rates become the filter input: 'thesis' = eq. 2.7, R(roll, pitch, 0) "
             "omega (exact only near level); 'euler' = the Euler-angle rates T(roll, pitch) omega "
             "(Fossen), exact at any attitude short of pitch +-90 deg")
    accel_gate_m_s2: float = param(
        0.0, unit="m/s^2", min=0.0, max=100.0,
        help="skip the accelerometer roll/pitch update while | |f| - 9.81 | exceeds this (the "
             "vehicle is accelerating, eqs. 2.5/2.6 do not hold); 0 = always update (thesis)")
    attitude: str = param(
        "thesis", choices=("thesis", "eskf"),
        help="attitude filter: 'thesis' = the 6-state Euler filter of thesis 5.4 (q_diag, "
             "r_diag, ...); 'eskf' = quaternion error-state Kalman filter with gyro bias "
             "(eskf_* parameters, noise per second), see attitude/eskf.py")
    eskf_gyro_noise_rad_s_sqrt_hz: float = param(
        1e-3, unit="rad/s/sqrt(Hz)", min=1e-7, max=1.0,
        help="eskf: gyro white-noise density (ADIS16354 at 100 Hz, 4 taps: about 5e-4)")
    eskf_gyro_bias_walk_rad_s2_sqrt_hz: float = param(
        2e-4, unit="rad/s^2/sqrt(Hz)", min=0.0, max=1.0,
        help="eskf: gyro bias random-walk density (ADIS16354 in-run 0.015 deg/s over ~300 s is "
             "2e-5; more lets the bias follow the wander, which keeps roll and pitch at rest "
             "within 0.1-0.2 deg on the simulator)")
    eskf_update_hz: float = param(
        50.0, unit="Hz", min=0.1, max=10000.0,
        help="eskf: rate of the Kalman filter step (P and the updates); the quaternion is "
             "integrated at every sample, the measurements averaged in between")
    eskf_accel_noise_m_s2_sqrt_hz: float = param(
        0.05, unit="m/s^2/sqrt(Hz)", min=1e-6, max=100.0,
        help="eskf: accelerometer noise density as a gravity sensor, including the vehicle's own "
             "small accelerations (larger = slower tilt correction)")
    eskf_accel_reject_m_s2: float = param(
        1.5, unit="m/s^2", min=0.0, max=100.0,
        help="eskf: skip the accelerometer while | |f| - 9.81 | exceeds this (translating)")
    eskf_accel_window_s: float = param(
        0.0, unit="s", min=0.0, max=60.0,
        help="eskf: average the specific force in the T frame over this long before one "
             "accelerometer update (0 = every filter step); the vehicle's own accelerations "
             "average out over a window (mean = change of velocity / window)")
    eskf_accel_dynamic_s: float = param(
        1.0, unit="s", min=0.0, max=600.0,
        help="eskf, adaptive R: the accelerometer's variance grows by A^2 times this, A^2 = "
             "(|f| - 9.81)^2 held as a peak that decays over this long; 0 = fixed R")
    eskf_accel_gate_nis: float = param(
        0.0, min=0.0, max=1e6,
        help="eskf: skip an accelerometer update whose normalised innovation squared (3 dof) "
             "exceeds this; 0 = no gate")
    eskf_heading_noise_rad_sqrt_hz: float = param(
        0.01, unit="rad/sqrt(Hz)", min=1e-6, max=10.0,
        help="eskf: heading noise density (OS4000-T: 1.5 deg rms at 10 Hz is 0.008)")
    eskf_heading_gate_nis: float = param(
        16.0, min=0.0, max=1e6,
        help="eskf: skip a heading whose normalised innovation squared (1 dof) exceeds this; "
             "0 = no gate")
    eskf_heading_updates_bias: bool = param(
        True,
        help="eskf: let heading measurements correct the gyro bias (on the ROV the compass is "
             "the only yaw-bias information; off for magnetometers whose errors vary with "
             "attitude)")
    eskf_reject_max_s: float = param(
        5.0, unit="s", min=0.0, max=3600.0,
        help="eskf: after gating out a measurement kind this long, accept it again (re-converge "
             "rather than lock a wrong estimate in)")
    eskf_mag_norm_gate: float = param(
        0.1, min=0.0, max=10.0,
        help="eskf, raw magnetometer: disturbed when |B| differs from the reference by more "
             "than this fraction")
    eskf_mag_dip_gate_rad: float = param(
        0.1745, unit="rad", min=0.0, max=3.1416,
        help="eskf, raw magnetometer: disturbed when the dip angle differs from the reference "
             "by more than this")
    eskf_mag_learn_s: float = param(
        1.0, unit="s", min=0.0, max=600.0,
        help="eskf, raw magnetometer: the reference norm and dip are the mean over this long "
             "after alignment (at rest)")
    eskf_mag_new_field_s: float = param(
        20.0, unit="s", min=0.0, max=3600.0,
        help="eskf, raw magnetometer: a different but steady field becomes the reference "
             "after this long")
    eskf_rest_s: float = param(
        0.0, unit="s", min=0.0, max=600.0,
        help="eskf: after looking still this long (rate below eskf_rest_gyro_rad_s, | |f| - g | "
             "below eskf_rest_accel_m_s2) the gyro's mean is taken as its bias; 0 = off")
    eskf_rest_gyro_rad_s: float = param(
        0.035, unit="rad/s", min=0.0, max=1.0, help="eskf: rest detection's rate threshold")
    eskf_rest_accel_m_s2: float = param(
        0.5, unit="m/s^2", min=0.0, max=10.0, help="eskf: rest detection's specific-force threshold")
    eskf_p0_attitude_rad: float = param(
        0.1, unit="rad", min=1e-6, max=3.2,
        help="eskf: initial 1-sigma attitude error per axis after alignment")
    eskf_p0_gyro_bias_rad_s: float = param(
        0.01, unit="rad/s", min=1e-9, max=1.0,
        help="eskf: initial 1-sigma gyro bias error per axis after alignment")
    surge_speed_m_s: float = param(
        1.0, unit="m/s", min=0.0, max=5.0,
        help="surge speed per unit of normalized surge (port + starboard)/2 (dead reckoning "
             "scale; the VideoRay Pro 3 tops out at about 1.29 m/s)")
    # The overhead-camera tracker is a tank's ground truth (thesis App. C); used as a fix it makes
    # the estimate track the camera, so it is off unless asked for (e.g. to test guidance alone).
    tracker_fixes: bool = param(False, help="take rov/<v>/tracker/position as position fixes")
    tracker_min_confidence: float = param(
        0.5, min=0.0, max=1.0, help="tracker positions with a lower confidence are not used")
    position_sigma_growth: list[float] = param(
        [0.2, 0.05], min=0.0, max=10.0,
        help="[k_dist (m per m travelled), k_time (m/s)]: position 1-sigma = sqrt(sigma_fix^2 + "
             "(k_dist * distance)^2 + (k_time * time)^2) since the last fix")
    surface_pa: float = param(
        STANDARD_ATMOSPHERE_PA, unit="Pa", min=50_000.0, max=200_000.0,
        help="absolute pressure at the surface for eq. 5.3 (set by calibration)")
    gamma_n_m3: float = param(
        SEAWATER_GAMMA_N_M3, unit="N/m^3", min=9000.0, max=11000.0,
        help="specific weight of the water (seawater 10050, fresh water 9790)")
    align_window_s: float = param(
        0.5, unit="s", min=0.0, max=60.0,
        help="without a calibration, coarse-align on the first samples spanning this long")
    max_dt_s: float = param(
        0.5, unit="s", min=1e-4, max=10.0,
        help="longest prediction step; a longer gap between samples is integrated as this long")
    rest_hold_s: float = param(
        5.0, unit="s", min=0.0, max=600.0,
        help="neutral thrust and a quiet IMU (rest_gyro_rad_s, rest_accel_m_s2) this long = at "
             "rest: the position sigma stops growing with time (see rest.py); 0 = never. Long enough "
             "for the surge to have died away after the thrust went neutral (lag about 2 s)")
    rest_gyro_rad_s: float = param(0.03, unit="rad/s", min=0.0, max=1.0,
                                   help="at rest: |gyro| at most this")
    rest_accel_m_s2: float = param(0.3, unit="m/s^2", min=0.0, max=10.0,
                                   help="at rest: | |f| - 9.81 | at most this")
    state_rate_hz: float = param(
        0.0, unit="Hz", min=0.0, max=10000.0,
        help="publish estimator/state at most this often (sample time); 0 = one state per "
             "navmodule sample. Every sample is integrated either way: a lower rate saves "
             "building, encoding and sending states the pilot (10 Hz) does not need")
    # The ADIS16354 reads at most 300 deg/s (5.2 rad/s) and 1.7 g (17 m/s^2): with margin, a
    # sample beyond these was never a measurement. Another IMU (BROAD's reads 2000 deg/s, 16 g)
    # sets its own range, or its fastest motions are refused and never integrated.
    imu_gyro_range_rad_s: float = param(
        20.0, unit="rad/s", min=0.1, max=1e3,
        help="refuse a sample whose gyro component exceeds this (out_of_range): the IMU's range")
    imu_accel_range_m_s2: float = param(
        100.0, unit="m/s^2", min=1.0, max=1e4,
        help="refuse a sample whose specific-force component exceeds this (out_of_range)")
    calib_max_gyro_std_rad_s: float = param(
        0.05, unit="rad/s", min=0.0, max=1.0,
        help="calibration refuses if any gyro axis spreads more than this (vehicle moving)")
    calib_max_accel_std_m_s2: float = param(
        0.5, unit="m/s^2", min=0.0, max=10.0,
        help="calibration refuses if any accelerometer axis spreads more than this")
    calib_max_gyro_mean_rad_s: float = param(
        0.1, unit="rad/s", min=0.0, max=1.0,
        help="calibration refuses a mean rate above this (turning steadily, not a bias)")

    def check(self) -> None:
        """Cross-field rules that the per-field ranges cannot express."""
        for name, length in (("q_diag", 6), ("r_diag", 3), ("p0_diag", 6),
                             ("position_sigma_growth", 2)):
            values = getattr(self, name)
            if len(values) != length:
                raise ConfigError(f"{name} must have {length} values, got {len(values)}")
            if not all(math.isfinite(v) for v in values):
                raise ConfigError(f"{name} must be finite, got {values!r}")
        self.check_nav()
        self.check_origin()
        if min(self.r_diag) <= 0.0:
            raise ConfigError(f"r_diag must be > 0 (a zero variance makes S singular), got {self.r_diag!r}")


def normalize_changes(changes: dict) -> dict:
    """Accept the RPC's shorthand: ``q_diag`` as one number means that value on all six states."""
    out = dict(changes)
    q = out.get("q_diag")
    if isinstance(q, (int, float)) and not isinstance(q, bool):
        out["q_diag"] = [float(q)] * 6
    return out
