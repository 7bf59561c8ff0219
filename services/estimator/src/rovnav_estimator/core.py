"""The estimator core: thesis 5.4 attitude Kalman filter, depth by eq. 5.3, surge dead reckoning.

Pure and clock-injected: time comes only from ``sample.t``; no I/O. The live shell (main.py) and
the lab's lockstep runner call the same object::

    est = Estimator(EstimatorParams())
    est.set_thrusters(port, starboard)      # latest thrusters written (normalized, [-1, 1])
    state = est.update(sample)              # one NavModuleSample -> EstimatorState

Until :meth:`calibrate` runs, the first ``align_window_s`` of samples give a coarse alignment
(roll/pitch from the mean accelerometer, yaw from the compass) and ``calibrated`` stays false.
During that window the published angles are the unfiltered measurements.
"""

from __future__ import annotations

import math
from typing import Any
from collections import Counter

from rovnav.config import as_dict, updated
from rovnav.messages import (DvlVelocity, EstimatorState, NavModuleSample, TrackerPosition,
                             UsblFix)
from rovnav.protocol.frames import unwrap_to, wrap_pi
from rovnav.protocol.pressure import depth_m

from rovnav_estimator.attitude import EskfAttitude, make_attitude
from rovnav_estimator.calibration import Alignment, align, heading_usable, sample_is_finite
from rovnav_estimator.deadreckoning import PositionTracker
from rovnav_estimator.health import MAX_YAW_RAD, sample_in_range, unhealthy_reason
from rovnav_estimator.navfilter.tracker import ModelPositionTracker
from rovnav_estimator.rest import RestDetector
from rovnav_estimator.thesis_filter import ThesisFilter, euler_rates, tangent_rates
from rovnav_estimator.model import (GRAVITY_M_S2, rates_to_tangent, tilt_from_specific_force)
from rovnav_estimator.params import EstimatorParams, normalize_changes


class Estimator:
    """Attitude (roll, pitch, continuous yaw), depth and dead-reckoned position in the T frame."""

    def __init__(self, params: EstimatorParams):
        self.params = params
        self.kf = ThesisFilter()
        self.attitude: EskfAttitude | None = make_attitude(params)  # None: the thesis filter
        self.filter_ready = False
        self.calibrated = False
        self.position = PositionTracker()
        self.nav = ModelPositionTracker(params)  # used when params.position == "model"
        self._rest = RestDetector(params.rest_hold_s, params.rest_gyro_rad_s, params.rest_accel_m_s2)
        self.dropped: Counter[str] = Counter()  # reason -> count of refused inputs
        self._align_buffer: list[NavModuleSample] = []
        self._last_t: float | None = None
        self._port = 0.0
        self._starboard = 0.0
        self._depth_m = 0.0
        self._yaw_unfiltered_rad = 0.0
        # the latest accepted specific force, and the (roll, pitch) it gives (None: not yet
        # computed); a level (0, 0) before any sample
        self._accel_meas: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._tilt_meas: tuple[float, float] | None = (0.0, 0.0)
        self._compass_used = False
        self._eskf_yaw_rad = 0.0  # the ESKF's yaw, continuous (unwrapped)
        self._depth_key: tuple | None = None  # (adc, surface_pa, gamma) of _depth_m
        self._last_state: EstimatorState | None = None
        self.resets = 0  # re-alignments after a non-finite or diverged state
        self.reset_reason = ""  # why the latest one: non_finite | diverged | filter_error

    # --- inputs ------------------------------------------------------------------------------
    @property
    def samples_dropped(self) -> int:
        return sum(self.dropped.values())

    @property
    def speed_m_s(self) -> float:
        """Surge speed the dead reckoning assumes: scale x mean of port and starboard."""
        return self.params.surge_speed_m_s * 0.5 * (self._port + self._starboard)

    def set_thrusters(self, port: float, starboard: float) -> None:
        """Latest normalized thrusters written (positive forward); non-finite is refused."""
        try:
            p, s = float(port), float(starboard)
        except (TypeError, ValueError):
            self.dropped["thrusters"] += 1
            return
        if not (math.isfinite(p) and math.isfinite(s)):
            self.dropped["thrusters"] += 1
            return
        self._port = min(1.0, max(-1.0, p))
        self._starboard = min(1.0, max(-1.0, s))

    def update(self, sample: NavModuleSample) -> EstimatorState:
        """Process one sample (``sample.t`` gives dT). A refused sample (non-finite IMU values,
        time not increasing, out of range) is counted in :attr:`dropped` and the previous state
        returned. A step that leaves the state non-finite or diverged re-aligns the filter
        (:meth:`_realign`)."""
        if self.step(sample):
            return self.state()
        if self._last_state is not None:
            return self._last_state
        t = float(sample.t)
        return self._snapshot(t if math.isfinite(t) else 0.0)

    def step(self, sample: NavModuleSample) -> bool:
        """:meth:`update` without building the state (the cheap per-sample path when states
        are published at a lower rate): True if the sample was taken, False if refused (and
        counted in :attr:`dropped`). A filter step that raises re-aligns here; a state gone
        non-finite or diverged is caught when the next state is built (:meth:`state`), so no
        such state is ever published."""
        t = float(sample.t)
        accel, gyro = sample.accel_body_m_s2, sample.gyro_body_rad_s
        # The common case in one sum (finite unless a value is NaN/inf, or all overflow); a
        # non-finite sum takes the element-wise checks, which tell the two apart.
        if len(accel) == 3 and len(gyro) == 3 and math.isfinite(
                t + accel[0] + accel[1] + accel[2] + gyro[0] + gyro[1] + gyro[2]):
            g_max, a_max = self.params.imu_gyro_range_rad_s, self.params.imu_accel_range_m_s2
            in_range = (abs(gyro[0]) <= g_max and abs(gyro[1]) <= g_max and abs(gyro[2]) <= g_max
                        and abs(accel[0]) <= a_max and abs(accel[1]) <= a_max
                        and abs(accel[2]) <= a_max)
        elif not math.isfinite(t) or not sample_is_finite(sample):
            self.dropped["non_finite"] += 1
            return False
        else:
            in_range = sample_in_range(gyro, accel, self.params.imu_gyro_range_rad_s,
                                       self.params.imu_accel_range_m_s2)
        if not in_range:
            self.dropped["out_of_range"] += 1
            return False
        last_t = self._last_t
        if last_t is not None and t <= last_t:
            self.dropped["time_not_increasing"] += 1
            return False
        dt_s = 0.0 if last_t is None else min(t - last_t, self.params.max_dt_s)
        self._last_t = t

        try:
            # roll/pitch from this specific force (eqs. 2.5, 2.6) when first needed: the thesis
            # filter needs them per sample, the ESKF only in the published state
            self._accel_meas = (accel[0], accel[1], accel[2])
            self._tilt_meas = None
            self._update_depth(sample)
            if not self.filter_ready:
                self._align_step(sample, t)
            elif self.attitude is not None:
                self._eskf_step(self.attitude, sample, dt_s)
            else:
                self._filter_step(sample, dt_s)
            self._step_position(gyro, accel, t, dt_s)
        except (ArithmeticError, ValueError):  # numpy's LinAlgError is a ValueError
            self._realign("filter_error", t, self._last_state)
        return True

    @property
    def _roll_meas_rad(self) -> float:
        return self._tilt()[0]

    @property
    def _pitch_meas_rad(self) -> float:
        return self._tilt()[1]

    def _tilt(self) -> tuple[float, float]:
        """(roll, pitch) of the latest accepted specific force, eqs. 2.5 and 2.6 (computed once
        per sample, on first use)."""
        tilt = self._tilt_meas
        if tilt is None:
            tilt = self._tilt_meas = tilt_from_specific_force(self._accel_meas)
        return tilt

    def state(self) -> EstimatorState:
        """The state after the latest accepted sample; a non-finite or diverged one re-aligns
        the filter first and the state says so (``resets``, ``reset_reason``)."""
        t = self._last_t if self._last_t is not None else 0.0
        state = self._snapshot(t)
        reason = unhealthy_reason(state)
        if reason:
            self._realign(reason, t, self._last_state)
            state = self._snapshot(t)
        self._last_state = state
        return state

    def _realign(self, reason: str, t: float, previous: EstimatorState | None) -> None:
        """Drop a filter whose state went non-finite or diverged (or whose step raised on such
        numbers) and coarse-align again on the next ``align_window_s`` of samples, as at
        start-up (``aligned`` and ``calibrated`` false until then). The position restarts at
        the last sound state's, as uncertain as it was."""
        self.resets += 1
        self.reset_reason = reason
        self.calibrated = False
        self.filter_ready = False
        self._align_buffer = []
        self.kf = ThesisFilter()
        self.attitude = make_attitude(self.params)
        self._eskf_yaw_rad = 0.0
        self._compass_used = False
        roll, pitch = self._tilt()
        if not (math.isfinite(roll) and math.isfinite(pitch)):
            self._tilt_meas = (0.0, 0.0)
        for name in ("_yaw_unfiltered_rad", "_depth_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and abs(value) <= MAX_YAW_RAD):
                setattr(self, name, 0.0)  # the next compass heading sets the yaw again
        x_m, y_m, sigma_m = 0.0, 0.0, 0.0
        if previous is not None and not unhealthy_reason(previous):
            x_m, y_m, sigma_m = previous.x_m, previous.y_m, previous.position_sigma_m
        self.position = PositionTracker()
        self.position.fix(x_m, y_m, sigma_m)
        self.nav = ModelPositionTracker(self.params)
        self.nav.reset(t, x_m, y_m, sigma_m)

    # --- commands ----------------------------------------------------------------------------
    def calibrate(self, samples: list[NavModuleSample], reset_position: bool = True) -> dict:
        """Align at rest on ``samples``; RequestError if none are usable or the vehicle moves.

        Sets the surface pressure, the initial gyro bias and the attitude; position to (0, 0)
        unless ``reset_position`` is false. Returns the RPC reply fields.
        """
        a = align(samples, self.params, require_rest=True)
        if a.surface_pa is not None:
            self.params = updated(self.params, {"surface_pa": a.surface_pa})
        self._init_filter(a)
        self.calibrated = True
        if reset_position:
            self.position.fix(0.0, 0.0)
            self.nav.reset(self._last_t or 0.0, 0.0, 0.0, 0.0)
        return {
            "surface_pa": self.params.surface_pa,
            "gyro_bias_rad_s": a.gyro_bias_body_rad_s,
            "roll_rad": a.roll_rad,
            "pitch_rad": a.pitch_rad,
            "yaw_rad": self.yaw_rad,
            "yaw_from_compass": a.yaw_rad is not None,
            "samples": a.samples,
        }

    def set_params(self, changes: dict) -> EstimatorParams:
        """Apply ``changes`` all-or-nothing; ConfigError (naming the key) changes nothing."""
        before_attitude, before = self.params.attitude, self.params.position
        self.params = updated(self.params, normalize_changes(changes))
        if self.params.attitude != before_attitude:
            self._switch_attitude()
        self.nav.configure(self.params)
        if before != "model" and self.params.position == "model":
            # start the filter where the dead reckoning is, as uncertain as it says
            k_dist, k_time = self.params.position_sigma_growth
            self.nav.reset(self._last_t or 0.0, self.position.x_m, self.position.y_m,
                           self.position.sigma_m(k_dist, k_time))
        return self.params

    def fix_position(self, x_m: float, y_m: float, sigma_m: float = 0.0) -> None:
        """An external horizontal position fix (T frame, m); ValueError if not finite."""
        values = (float(x_m), float(y_m), float(sigma_m))
        if not all(math.isfinite(v) for v in values) or values[2] < 0.0:
            raise ValueError(f"position fix must be finite with sigma >= 0, got {values!r}")
        self.position.fix(*values)
        if self.params.position == "model":
            self.nav.fix(*values)

    def on_dvl(self, dvl: DvlVelocity) -> bool:
        """DVL bottom-track velocity for the navigation filter; True if used (counted by
        reason in ``nav.counters()`` otherwise). Ignored by the thesis dead reckoning."""
        return self.params.position == "model" and self.nav.on_dvl(dvl)

    def on_usbl(self, fix: UsblFix) -> bool:
        """An acoustic fix (applied at its ``measured_t``); True if used. The thesis dead
        reckoning takes a fix at once, as the ``position`` RPC does."""
        return self._external_fix(fix, "usbl")

    def _external_fix(self, fix: UsblFix, source: str) -> bool:
        if self.params.position == "model":
            return self.nav.on_usbl(fix)
        values = (fix.x_m, fix.y_m, fix.sigma_m)
        if not fix.valid or not all(math.isfinite(float(v)) for v in values) or fix.sigma_m < 0:
            self.dropped[source] += 1
            return False
        self.position.fix(*values)
        return True

    def on_tracker(self, pos: TrackerPosition) -> bool:
        """An overhead-camera position, used as a position fix (at its capture time ``t``) when
        ``tracker_fixes`` is set; True if used. Lost or low-confidence ones are counted."""
        if not self.params.tracker_fixes:
            return False
        if not pos.valid or not (isinstance(pos.confidence, (int, float))
                                 and pos.confidence >= self.params.tracker_min_confidence):
            self.dropped["tracker"] += 1
            return False
        fix = UsblFix(t=pos.t, seq=pos.seq, x_m=pos.x_m, y_m=pos.y_m, z_m=self._depth_m,
                      sigma_m=pos.sigma_m, measured_t=pos.t, valid=True)
        return self._external_fix(fix, "tracker")

    def params_dict(self) -> dict:
        return as_dict(self.params)

    # --- internals ---------------------------------------------------------------------------
    @property
    def yaw_rad(self) -> float:
        if not self.filter_ready:
            return self._yaw_unfiltered_rad
        if self.attitude is not None:
            return self._eskf_yaw_rad
        return self.kf.x[4]

    def _switch_attitude(self) -> None:
        """Another attitude filter selected: it starts from the current estimate."""
        state = self._snapshot(self._last_t or 0.0)
        self.attitude = make_attitude(self.params)
        if self.filter_ready:
            self.filter_ready = False
            self._yaw_unfiltered_rad = state.yaw_rad
            self._init_filter(Alignment(state.roll_rad, state.pitch_rad, state.yaw_rad,
                                        list(state.gyro_bias_rad_s), None, 0, True))

    def _step_position(self, g: list[float], accel: list[float], t: float, dt_s: float) -> None:
        p = self.params
        rest = self._rest
        rest.hold_s, rest.gyro_rad_s, rest.accel_m_s2 = p.rest_hold_s, p.rest_gyro_rad_s, p.rest_accel_m_s2
        # the rate less the estimated bias (an uncalibrated ADIS16354 may read 0.05 rad/s still);
        # the thesis filter's bias is in the eq. 2.7 channels, close to BODY near level
        if not self.filter_ready:
            rate = (g[0] - 0.0, g[1] - 0.0, g[2] - 0.0)
        elif self.attitude is not None:
            b = self.attitude.b
            rate = (g[0] - b[0], g[1] - b[1], g[2] - b[2])
        else:
            x = self.kf.x
            rate = (g[0] - -x[1], g[1] - -x[3], g[2] - -x[5])
        at_rest = rest.observe(rate, accel, self._port, self._starboard, dt_s)
        if p.position == "model":
            # yaw rate: the BODY z gyro (small roll/pitch), only for the turning coupling terms
            self.nav.step(t, dt_s, self.yaw_rad, float(g[2]), self._port,
                          self._starboard, self._depth_m, at_rest)
        else:
            self.position.step(self.speed_m_s, self.yaw_rad, dt_s, at_rest)

    def _update_depth(self, sample: NavModuleSample) -> None:
        adc = sample.pressure_adc
        if isinstance(adc, bool) or not isinstance(adc, int) or not 0 <= adc <= 1023:
            self.dropped["pressure"] += 1  # keep the last depth
            return
        p = self.params
        key = (adc, p.surface_pa, p.gamma_n_m3)  # the count changes far less often than 905/s
        if key != self._depth_key:
            self._depth_m = depth_m(adc, p.surface_pa, p.gamma_n_m3)
            self._depth_key = key

    def _compass_yaw(self, sample: NavModuleSample, reference_rad: float) -> float | None:
        """The compass heading as a continuous yaw near ``reference_rad``, None if unusable."""
        if not heading_usable(sample):
            return None
        return unwrap_to(math.radians(sample.heading_deg), reference_rad)

    def _align_step(self, sample: NavModuleSample, t: float) -> None:
        self._align_buffer.append(sample)
        yaw = self._compass_yaw(sample, self._yaw_unfiltered_rad)
        self._compass_used = yaw is not None
        if yaw is not None:
            self._yaw_unfiltered_rad = yaw
        if t - float(self._align_buffer[0].t) >= self.params.align_window_s:
            a = align(self._align_buffer, self.params, require_rest=False)
            if a.yaw_rad is not None:
                # The latest heading, not the window's mean: the vehicle may be turning already.
                a.yaw_rad = self._yaw_unfiltered_rad
            self._init_filter(a)

    def _init_filter(self, a: Alignment) -> None:
        bias_t = rates_to_tangent(a.gyro_bias_body_rad_s, a.roll_rad, a.pitch_rad)
        reference = self.yaw_rad
        yaw = reference if a.yaw_rad is None else unwrap_to(a.yaw_rad, reference)
        if self.attitude is not None:
            self.attitude.reset(a.roll_rad, a.pitch_rad, yaw, a.gyro_bias_body_rad_s)
            self._eskf_yaw_rad = yaw
        # The thesis state b is added to the gyro rate, so it starts at minus the sensor bias.
        self.kf.reset([a.roll_rad, -bias_t[0], a.pitch_rad, -bias_t[1], yaw, -bias_t[2]],
                      self.params.p0_diag)
        self._yaw_unfiltered_rad = yaw
        self._align_buffer = []
        self.filter_ready = True

    def _eskf_step(self, att: EskfAttitude, sample: NavModuleSample, dt_s: float) -> None:
        mag = self._mag_body(sample) if sample.extra else None
        heading = None
        if mag is None and sample.compass_fresh and heading_usable(sample):
            heading = math.radians(sample.heading_deg)  # a new reading, not the held one
            self._yaw_unfiltered_rad = unwrap_to(heading, self._yaw_unfiltered_rad)
        att.step(sample.gyro_body_rad_s, sample.accel_body_m_s2, dt_s, heading, mag)
        self._compass_used = att.heading_used
        # only the yaw per sample (to keep it continuous); roll and pitch when a state is built
        self._eskf_yaw_rad = unwrap_to(att.yaw(), self._eskf_yaw_rad)

    def _mag_body(self, sample: NavModuleSample) -> list[float] | None:
        """The optional raw field ``extra["mag_body"]``; a malformed one is counted and unused."""
        raw = sample.extra.get("mag_body") if isinstance(sample.extra, dict) else None
        if raw is None:
            return None
        try:
            mag = [float(v) for v in raw]
        except (TypeError, ValueError):
            mag = []
        if len(mag) != 3 or not all(math.isfinite(v) for v in mag):
            self.dropped["mag_body"] += 1
            return None
        return mag

    def _filter_step(self, sample: NavModuleSample, dt_s: float) -> None:
        """The thesis filter's step (the ESKF's is :meth:`_eskf_step`)."""
        p = self.params
        tau = p.bias_time_constant_s
        kf = self.kf
        # omega* = R(roll, pitch, 0) omega_body (eq. 2.7; or the Euler rates), from the estimate.
        u = self._filter_input(sample.gyro_body_rad_s, kf.x[0], kf.x[2])
        # x = phi x + Delta u ;  P = phi P phi' + Q  (per axis: see thesis_filter.py)
        kf.predict(u, dt_s, tau, p.q_diag)
        yaw_prior = kf.x[4]
        yaw_meas = self._compass_yaw(sample, yaw_prior)
        self._compass_used = yaw_meas is not None
        # Measurements unwrapped next to the prediction, so the innovation y = z - Hx is the
        # short way round (roll near +-180 deg, yaw through 0/360).
        roll_meas, pitch_z = self._tilt()
        roll_z = unwrap_to(roll_meas, kf.x[0])
        use_tilt = True
        if p.accel_gate_m_s2 > 0.0:
            norm = math.sqrt(sum(v * v for v in sample.accel_body_m_s2))
            use_tilt = abs(norm - GRAVITY_M_S2) <= p.accel_gate_m_s2
        # K = P H' (H P H' + R)^-1 ;  x = x + K y ;  P Joseph form. H picks one angle per row
        # and R is diagonal, so each row is its own scalar update.
        if use_tilt:
            kf.update_angle(0, roll_z, p.r_diag[0])
            kf.update_angle(1, pitch_z, p.r_diag[1])
        if yaw_meas is not None:
            self._yaw_unfiltered_rad = yaw_meas
            kf.update_angle(2, yaw_meas, p.r_diag[2])
        kf.x[0] = wrap_pi(kf.x[0])

    def _filter_input(self, gyro_body_rad_s, roll_rad: float,
                      pitch_rad: float) -> tuple[float, float, float]:
        if self.params.gyro_transform == "euler":
            # Near pitch +-90 deg the Euler rates blow up; hold the pitch used just short of it.
            limit = math.radians(89.0)
            pitch_rad = max(-limit, min(limit, pitch_rad))
            return euler_rates(gyro_body_rad_s, roll_rad, pitch_rad)
        return tangent_rates(gyro_body_rad_s, roll_rad, pitch_rad)

    def _snapshot(self, t: float) -> EstimatorState:
        p = self.params
        att = self.attitude
        roll_meas, pitch_meas = self._tilt()
        if att is not None:
            accel_y, accel_s = list(att.accel_innovation), list(att.accel_innovation_var)
            heading_y, heading_s = att.heading_innovation, att.heading_innovation_var
        else:
            # the thesis filter's compass innovation y[2] and S[2, 2] (its tilt innovations are
            # angles, not the specific force, so the accelerometer fields stay zero)
            accel_y, accel_s = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            heading_y, heading_s = ((self.kf.yaw_innovation, self.kf.yaw_innovation_var)
                                    if self._compass_used else (0.0, 0.0))
        if self.filter_ready and att is not None:
            roll, pitch, _ = att.euler()  # of the latest step: R changes only in step and reset
            yaw = self._eskf_yaw_rad
            bias = list(att.b)
            cov = att.covariance_diag()
        elif self.filter_ready:
            x = self.kf.x
            roll, pitch, yaw = x[0], x[2], x[4]
            bias = [-x[1], -x[3], -x[5]]
            cov = self.kf.covariance_diag()
        else:
            roll, pitch, yaw = roll_meas, pitch_meas, self._yaw_unfiltered_rad
            bias = [0.0, 0.0, 0.0]
            cov = [float(v) for v in p.p0_diag]
        if p.position == "model":
            position: dict[str, Any] = self.nav.state_fields()
        else:
            k_dist, k_time = p.position_sigma_growth
            pos = self.position
            sigma = pos.sigma_m(k_dist, k_time)
            position = {"x_m": pos.x_m, "y_m": pos.y_m, "position_sigma_m": sigma,
                        "position_cov_m2": [sigma * sigma, 0.0, sigma * sigma],
                        "time_since_fix_s": pos.time_since_fix_s, "speed_m_s": self.speed_m_s}
        return EstimatorState(
            t=t, seq=0, roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw,
            z_m=self._depth_m,
            roll_unfiltered_rad=roll_meas, pitch_unfiltered_rad=pitch_meas,
            yaw_unfiltered_rad=self._yaw_unfiltered_rad,
            gyro_bias_rad_s=bias, covariance_diag=cov,
            calibrated=self.calibrated, source_t=t, **position,
            accel_innovation_m_s2=accel_y, accel_innovation_var=accel_s,
            heading_innovation_rad=heading_y, heading_innovation_var_rad2=heading_s,
            aligned=self.filter_ready, compass_used=self._compass_used,
            samples_dropped=sum(self.dropped.values()), resets=self.resets,
            reset_reason=self.reset_reason,
        )
