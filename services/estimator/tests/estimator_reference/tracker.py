"""The estimator's side of the navigation filter: inputs in, EstimatorState fields out.

Holds a :class:`NavFilter`, feeds it one prediction per navigation-module sample (yaw and yaw
rate from the attitude filter, the thrust last written, depth) and the aiding messages
(:class:`rovnav.messages.DvlVelocity`, :class:`rovnav.messages.UsblFix`, the ``position`` RPC).
Refused aiding is counted by reason in ``dropped``; nothing here raises on bad input.
"""

from __future__ import annotations

import math
from collections import Counter

from rovnav.messages import DvlVelocity, UsblFix

from estimator_reference.ekf import CE, CN, PE, PN, U, V, NavFilter, StepInputs
from rovnav_estimator.navfilter.params import NavFilterParams


def _finite(*values: object) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in values)


class ModelPositionTracker:
    def __init__(self, params: NavFilterParams):
        self.filter = NavFilter(params.vehicle_model(), params.nav_noise())
        self.dropped: Counter[str] = Counter()
        self.configure(params)
        self.time_since_fix_s = 0.0
        self._pending_dt_s = 0.0
        self._dvl_taken_t = -math.inf  # measured_t of the newest DVL velocity taken

    def configure(self, params: NavFilterParams) -> None:
        """Take new parameters; the state and covariance are kept."""
        f = self.filter
        f.model, f.noise = params.vehicle_model(), params.nav_noise()
        f.gate_chi2, f.history_s = params.nav_gate_chi2, params.nav_history_s
        f.max_consecutive_rejects = params.nav_max_consecutive_rejects
        self.dvl_min_sigma_m_s = params.dvl_min_sigma_m_s
        self.period_s = params.nav_period_s
        self.dvl_aid_timeout_s = params.nav_dvl_aid_timeout_s

    def reset(self, t: float, x_m: float, y_m: float, sigma_m: float) -> None:
        """Calibration (at rest) or a hard position reset."""
        self.filter.reset(t, x_m, y_m, sigma_m)
        self.time_since_fix_s = 0.0
        self._pending_dt_s = 0.0

    def step(self, t: float, dt_s: float, yaw_rad: float, yaw_rate_rad_s: float, port: float,
             starboard: float, depth_m: float, at_rest: bool = False) -> None:
        """One navigation-module sample's worth of time. The filter predicts once every
        ``nav_period_s`` (the accumulated time, the latest attitude and thrust): the vehicle's
        time constants are seconds, the IMU's rate is for the attitude filter. ``at_rest``
        (rest.py): the step has no unmodelled motion and the water velocity is measured zero."""
        if dt_s <= 0.0:
            return
        self.time_since_fix_s += dt_s
        self._pending_dt_s += dt_s
        if self._pending_dt_s < self.period_s:
            return
        rate = yaw_rate_rad_s if math.isfinite(yaw_rate_rad_s) else 0.0
        aided = t - self._dvl_taken_t <= self.dvl_aid_timeout_s
        self.filter.predict(t, StepInputs(self._pending_dt_s, yaw_rad, rate, port, starboard,
                                          depth_m, at_rest, aided))
        self._pending_dt_s = 0.0
        if at_rest:
            self.filter.update_at_rest()

    # --- aiding -------------------------------------------------------------------------------
    def fix(self, x_m: float, y_m: float, sigma_m: float) -> bool:
        """An external fix valid now (the ``position`` RPC)."""
        taken = self.filter.update_position(self.filter.t, x_m, y_m, sigma_m, source="rpc_fix")
        if taken:
            self.time_since_fix_s = 0.0
        return taken

    def on_usbl(self, fix: UsblFix) -> bool:
        if not fix.valid:
            self.dropped["usbl_invalid"] += 1
            return False
        if not _finite(fix.x_m, fix.y_m, fix.sigma_m, fix.measured_t) or fix.sigma_m < 0.0:
            self.dropped["usbl_malformed"] += 1
            return False
        taken = self.filter.update_position(fix.measured_t, fix.x_m, fix.y_m, fix.sigma_m,
                                            source="usbl")
        if taken:
            self.time_since_fix_s = max(0.0, self.filter.t - fix.measured_t)
        return taken

    def on_dvl(self, dvl: DvlVelocity) -> bool:
        if not dvl.valid:
            self.dropped["dvl_invalid"] += 1  # no bottom lock: a dropout, not an error
            return False
        if not _finite(dvl.vx_m_s, dvl.vy_m_s, dvl.fom_m_s, dvl.measured_t):
            self.dropped["dvl_malformed"] += 1
            return False
        sigma = max(abs(dvl.fom_m_s), self.dvl_min_sigma_m_s)
        taken = self.filter.update_dvl(dvl.measured_t, dvl.vx_m_s, dvl.vy_m_s, sigma)
        if taken:  # velocity over ground measured: the speed-scale error is not in P (params.py)
            self._dvl_taken_t = max(self._dvl_taken_t, dvl.measured_t)
        return taken

    # --- output -------------------------------------------------------------------------------
    def state_fields(self) -> dict:
        """The EstimatorState fields this tracker owns."""
        f = self.filter
        # plain floats in two conversions: built per published state (up to 3 620/s)
        x, var = f.x.tolist(), f.P.diagonal().tolist()
        sd = [math.sqrt(v) if v > 0.0 else 0.0 for v in var]
        pxy = float(f.P[PN, PE])
        return {
            "x_m": x[PN], "y_m": x[PE],
            "position_sigma_m": math.sqrt(max(0.0, 0.5 * (var[PN] + var[PE]))),
            "position_cov_m2": [var[PN], pxy, var[PE]],
            "time_since_fix_s": self.time_since_fix_s, "speed_m_s": x[U],
            "u_water_m_s": x[U], "v_water_m_s": x[V],
            "u_water_sigma_m_s": sd[U], "v_water_sigma_m_s": sd[V],
            "current_north_m_s": x[CN], "current_east_m_s": x[CE],
            "current_north_sigma_m_s": sd[CN], "current_east_sigma_m_s": sd[CE],
        }

    def counters(self) -> dict:
        return {**dict(self.filter.counters), **dict(self.dropped)}
