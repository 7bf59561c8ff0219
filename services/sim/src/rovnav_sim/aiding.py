"""Aiding sensors: a bottom-tracking DVL and an acoustic positioning system (USBL), pure and seeded.

``poll(t_s, truth)`` is called often (the world calls it on every navigation-module tick) with
the true state at ``t_s`` (the fields of :meth:`World.truth`); it returns a measurement when one
is *reported* at ``t_s``, else None. A measurement carries ``measured_t``, its time of validity:
earlier than ``t_s`` by the device's latency. Polls must be more frequent than measurements
(several per ping); a model never reports a burst of missed measurements.

Where the numbers come from:

- DVL, Water Linked DVL A50 (docs.waterlinked.com: "DVL A50" key specifications, "Range mode",
  "DVL A50/A125 TCP JSON API"): 0.05-50 m altitude; report rate by altitude 15 Hz below 0.6 m,
  10 Hz to 3 m, 5-6 Hz to 14 m, 7-8 Hz to 36 m, 2-4 Hz beyond; long-term accuracy +-0.1 cm/s
  (a per-run scale error here); the JSON API's example report is 189 ms from time of validity to
  time of transmission at 0.5 m altitude (processing, not sound travel: 0.7 ms there).
  Per-ping noise is not specified; 0.3 cm/s + 0.5 % of speed + 0.02 % of altitude gives the
  0.3-1 cm/s usual for small DVLs and is what ``fom`` reports. Bottom lock is lost beyond the
  altitude range, when tilted so far that the beams miss (25 deg here, an assumption), in
  random dropouts (fish, soft bottom, aeration: 2 % of pings, and lock-loss bursts of mean 2 s
  once a minute), and the device then sends ``velocity_valid: false`` reports.
- USBL, Water Linked Underwater GPS G2 with a Locator on the vehicle and generic USBL practice:
  1 Hz fixes, horizontal noise 1 m + 1 % of slant range (1-2 m over a 76 m tether), 0.3-1.0 s
  from measurement to report (the API's reply has no time stamp), 2 % multipath outliers 10-20
  m off, 5 % of fixes lost, none beyond 300 m. The swagger's "expected update frequency: 4 Hz"
  is the API's refresh, not the acoustic fix rate.
"""

from __future__ import annotations

import bisect
import math
import random
from collections import deque
from collections.abc import Mapping
from dataclasses import asdict, dataclass

from rovnav.messages import DvlVelocity, UsblFix

@dataclass
class DvlMeasurement:
    """As :class:`rovnav.messages.DvlVelocity` without ``t``/``seq`` (BODY, m/s)."""

    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    valid: bool
    fom_m_s: float
    altitude_m: float
    measured_t: float
    extra: dict


@dataclass
class UsblMeasurement:
    """As :class:`rovnav.messages.UsblFix` without ``t``/``seq`` (T frame, m)."""

    x_m: float
    y_m: float
    z_m: float
    sigma_m: float
    measured_t: float
    valid: bool
    extra: dict


def as_message(m: DvlMeasurement | UsblMeasurement, t_s: float,
               seq: int = 0) -> DvlVelocity | UsblFix:
    """The payload a driver would publish for ``m`` reported at ``t_s`` (lockstep runs)."""
    fields = asdict(m)
    fields["extra"] = dict(m.extra)
    cls = DvlVelocity if isinstance(m, DvlMeasurement) else UsblFix
    return cls(t=t_s, seq=seq, **fields)


def rotation_t_from_body(roll: float, pitch: float, yaw: float) -> list[list[float]]:
    """zyx Euler R (BODY -> T)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def ground_velocity_t(truth: Mapping) -> tuple[float, float, float]:
    """Velocity over ground, T frame: the plant's through-water velocity plus the current
    (the plant rotates u, v by yaw only: roll and pitch are a few degrees)."""
    yaw, u, v = truth["yaw_rad"], truth["u_m_s"], truth["v_m_s"]
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * u - s * v + truth.get("current_north_m_s", 0.0),
            s * u + c * v + truth.get("current_east_m_s", 0.0), truth["w_m_s"])


def ground_velocity_body(truth: Mapping) -> tuple[float, float, float]:
    """What a body-fixed DVL sees: R^T times the ground velocity in T."""
    r = rotation_t_from_body(truth["roll_rad"], truth["pitch_rad"], truth["yaw_rad"])
    vn, ve, vd = ground_velocity_t(truth)
    return (r[0][0] * vn + r[1][0] * ve + r[2][0] * vd,
            r[0][1] * vn + r[1][1] * ve + r[2][1] * vd,
            r[0][2] * vn + r[1][2] * ve + r[2][2] * vd)


@dataclass
class DvlConfig:
    seabed_depth_m: float = 20.0  # flat bottom, T-frame z
    min_altitude_m: float = 0.05
    max_altitude_m: float = 50.0
    max_tilt_rad: float = math.radians(25.0)
    noise_floor_m_s: float = 0.003
    noise_per_speed: float = 0.005
    noise_per_altitude_s: float = 0.0002  # (m/s) per m of altitude
    scale_error_sigma: float = 0.001  # per-run, "long term accuracy"
    latency_s: float = 0.19
    invalid_fraction: float = 0.02
    lock_loss_rate_hz: float = 1.0 / 60.0
    lock_loss_mean_s: float = 2.0
    search_rate_hz: float = 4.0  # reports while no bottom is within range
    noise: bool = True

    def rate_hz(self, altitude_m: float) -> float:
        """A50 range modes: the ping rate for an altitude (docs.waterlinked.com, Range mode)."""
        for top_m, hz in ((0.6, 15.0), (3.0, 10.0), (14.0, 5.5), (36.0, 7.5)):
            if altitude_m < top_m:
                return hz
        return 3.0

    def sigma_m_s(self, altitude_m: float, speed_m_s: float) -> float:
        return (self.noise_floor_m_s + self.noise_per_speed * speed_m_s
                + self.noise_per_altitude_s * max(0.0, altitude_m))


class DvlModel:
    def __init__(self, config: DvlConfig, rng: random.Random):
        self.c, self.rng = config, rng
        self.scale = 1.0 + (rng.gauss(0.0, config.scale_error_sigma) if config.noise else 0.0)
        self._next_ping_t = 0.0
        self._lock_lost_until_t = -math.inf
        self._pending: deque[tuple[float, DvlMeasurement]] = deque()
        self.pings = 0

    def altitude_m(self, truth: Mapping) -> float:
        """Along the DVL's z axis to a flat bottom (the beams tilt with the vehicle)."""
        tilt = math.cos(truth["roll_rad"]) * math.cos(truth["pitch_rad"])
        return (self.c.seabed_depth_m - truth["z_m"]) / max(tilt, 1e-3)

    def _lock(self, t_s: float, altitude: float, truth: Mapping) -> bool:
        c = self.c
        if not c.min_altitude_m <= altitude <= c.max_altitude_m:
            return False
        if max(abs(truth["roll_rad"]), abs(truth["pitch_rad"])) > c.max_tilt_rad:
            return False
        if not c.noise:
            return True
        if t_s < self._lock_lost_until_t:
            return False
        period = 1.0 / c.rate_hz(altitude)
        if self.rng.random() < c.lock_loss_rate_hz * period:
            self._lock_lost_until_t = t_s + self.rng.expovariate(1.0 / c.lock_loss_mean_s)
            return False
        return self.rng.random() >= c.invalid_fraction

    def _ping(self, t_s: float, truth: Mapping) -> DvlMeasurement:
        c = self.c
        altitude = self.altitude_m(truth)
        locked = self._lock(t_s, altitude, truth)
        # no bottom in range: the device cycles through its range modes at the search rate
        in_range = c.min_altitude_m <= altitude <= c.max_altitude_m
        period = 1.0 / (c.rate_hz(altitude) if in_range else c.search_rate_hz)
        # keep the device's own schedule (not the poll's): the rate stays exact
        self._next_ping_t += period
        if self._next_ping_t <= t_s:
            self._next_ping_t = t_s + period
        self.pings += 1
        if not locked:
            return DvlMeasurement(0.0, 0.0, 0.0, False, 0.0, -1.0, t_s, {})
        v = ground_velocity_body(truth)
        sigma = c.sigma_m_s(altitude, math.sqrt(sum(x * x for x in v)))
        g = self.rng.gauss if c.noise else (lambda mu, _s: mu)
        vx, vy, vz = (g(self.scale * x, sigma) for x in v)
        return DvlMeasurement(vx, vy, vz, True, sigma, altitude, t_s, {})

    def poll(self, t_s: float, truth: Mapping) -> DvlMeasurement | None:
        if t_s >= self._next_ping_t:
            self._pending.append((t_s + self.c.latency_s, self._ping(t_s, truth)))
        if self._pending and self._pending[0][0] <= t_s:
            return self._pending.popleft()[1]
        return None


@dataclass
class UsblConfig:
    rate_hz: float = 1.0
    topside_x_m: float = 0.0  # the transceiver, T frame, at the surface
    topside_y_m: float = 0.0
    sigma_floor_m: float = 1.0
    sigma_per_range: float = 0.01
    depth_sigma_m: float = 0.05  # z comes from the locator's own depth sensor
    latency_min_s: float = 0.3
    latency_max_s: float = 1.0
    outlier_fraction: float = 0.02
    outlier_min_m: float = 10.0
    outlier_max_m: float = 20.0
    dropout_fraction: float = 0.05
    max_range_m: float = 300.0
    noise: bool = True

    def sigma_m(self, slant_range_m: float) -> float:
        return self.sigma_floor_m + self.sigma_per_range * slant_range_m


class UsblModel:
    def __init__(self, config: UsblConfig, rng: random.Random):
        self.c, self.rng = config, rng
        self._next_fix_t = 1.0 / config.rate_hz
        # sorted by report time: random latencies may reorder fixes at high rates
        self._pending: list[tuple[float, int, UsblMeasurement]] = []
        self.fixes = self.dropped = self.outliers = 0

    def slant_range_m(self, truth: Mapping) -> float:
        return math.sqrt((truth["x_m"] - self.c.topside_x_m) ** 2
                         + (truth["y_m"] - self.c.topside_y_m) ** 2 + truth["z_m"] ** 2)

    def _fix(self, t_s: float, truth: Mapping) -> tuple[float, UsblMeasurement] | None:
        c, rng = self.c, self.rng
        slant = self.slant_range_m(truth)
        if slant > c.max_range_m or (c.noise and rng.random() < c.dropout_fraction):
            self.dropped += 1
            return None
        sigma = c.sigma_m(slant)
        x, y, z = truth["x_m"], truth["y_m"], truth["z_m"]
        extra: dict = {"slant_range_m": slant}
        if c.noise:
            x, y = x + rng.gauss(0.0, sigma), y + rng.gauss(0.0, sigma)
            z = max(0.0, z + rng.gauss(0.0, c.depth_sigma_m))
            if rng.random() < c.outlier_fraction:
                off, bearing = rng.uniform(c.outlier_min_m, c.outlier_max_m), rng.uniform(0, 2 * math.pi)
                x, y = x + off * math.cos(bearing), y + off * math.sin(bearing)
                extra["sim_outlier"] = True  # truth-side annotation, for analysis only
                self.outliers += 1
        latency = rng.uniform(c.latency_min_s, c.latency_max_s) if c.noise else c.latency_min_s
        self.fixes += 1
        return t_s + latency, UsblMeasurement(x, y, z, sigma, t_s, True, extra)

    def poll(self, t_s: float, truth: Mapping) -> UsblMeasurement | None:
        if t_s >= self._next_fix_t:
            self._next_fix_t += 1.0 / self.c.rate_hz
            if self._next_fix_t <= t_s:  # polled too rarely: do not try to catch up
                self._next_fix_t = t_s + 1.0 / self.c.rate_hz
            fix = self._fix(t_s, truth)
            if fix is not None:
                bisect.insort(self._pending, (fix[0], self.fixes, fix[1]))
        if self._pending and self._pending[0][0] <= t_s:
            return self._pending.pop(0)[2]
        return None
