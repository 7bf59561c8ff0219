"""Pure DVL driver core: bytes from the TCP JSON API in, :class:`DvlVelocity` messages out.

Lines are split on newlines (the protocol's delimiter); each line is one JSON object. Velocity
reports become messages (invalid ones too, with ``valid`` false, so a consumer sees the lock
loss); dead-reckoning reports and command responses are counted; anything malformed (not JSON,
truncated, NaN, a missing field, an over-long line) is counted in ``bad_lines`` and dropped.

Time of validity: the DVL's clock is only as good as its NTP sync (before it, its time stamps
count from "some arbitrary time in the past", Water Linked's "Time" page). So by default
(``time_source="receipt"``) ``measured_t`` is the receipt time less the report's own age,
``time_of_transmission - time_of_validity``: a difference of two stamps of the same clock, right
whatever that clock's offset (TCP adds ~4 ms, the manufacturer's figure). ``"device"`` takes
``time_of_validity`` as it is, for a DVL synchronized to the surface's time server.

Frames: the DVL's vehicle frame (x forward, y right, z down) is BODY for a DVL mounted level
with transducers down and its mounting rotation offset set, so velocities pass unchanged.
"""

from __future__ import annotations

import logging
from collections import Counter

from rovnav.errors import MessageError
from rovnav.messages import DvlVelocity
from rovnav.protocol import waterlinked as wl

log = logging.getLogger("rovnav.dvl")


TIME_SOURCES = ("receipt", "device")


class DvlDriver:
    def __init__(self, time_source: str = "receipt") -> None:
        if time_source not in TIME_SOURCES:
            raise ValueError(f"time_source must be one of {', '.join(TIME_SOURCES)}, "
                             f"got {time_source!r}")
        self.time_source = time_source
        self._buf = b""
        self.counts: Counter[str] = Counter()
        self.last_error = ""
        self.last_dead_reckoning: wl.DvlPositionReport | None = None

    def reset(self) -> None:
        """A new connection: a partial line of the old one is not a line."""
        self._buf = b""

    def feed(self, data: bytes, now_s: float) -> list[DvlVelocity]:
        """Messages for the complete lines in ``data`` (``t`` = ``now_s``, receipt time)."""
        buf = self._buf + data
        *lines, rest = buf.split(b"\n")
        if len(rest) > wl.MAX_LINE_BYTES:
            self._bad(f"line longer than {wl.MAX_LINE_BYTES} bytes")
            rest = b""
        self._buf = rest
        out = []
        for line in lines:
            msg = self.line(line, now_s)
            if msg is not None:
                out.append(msg)
        return out

    def _bad(self, why: str) -> None:
        self.counts["bad_lines"] += 1
        self.last_error = why
        log.debug("bad DVL line: %s", why)

    def line(self, line: bytes, now_s: float) -> DvlVelocity | None:
        line = line.strip()
        if not line:
            return None
        self.counts["lines"] += 1
        if len(line) > wl.MAX_LINE_BYTES:
            self._bad("line too long")
            return None
        try:
            obj = wl.loads_object(line)
            kind = wl.report_type(obj)
            if kind == "velocity":
                return self._velocity(wl.parse_dvl_velocity(obj), now_s)
            if kind == "position_local":
                self.last_dead_reckoning = wl.parse_dvl_position(obj)
                self.counts["dead_reckoning"] += 1
            elif kind == "response":
                self.counts["responses"] += 1
            else:  # e.g. velocity_water (water tracking): not bottom track
                self.counts["other_reports"] += 1
        except MessageError as err:
            self._bad(str(err))
        return None

    def _measured_t(self, r: wl.DvlVelocityReport, now_s: float) -> float:
        if self.time_source == "device":
            return r.time_of_validity_s
        age_s = r.time_of_transmission_s - r.time_of_validity_s
        if not 0.0 <= age_s <= 10.0:  # stamps out of order: the report's age is unknown
            self.counts["bad_time_stamps"] += 1
            age_s = 0.0
        return now_s - age_s

    def _velocity(self, r: wl.DvlVelocityReport, now_s: float) -> DvlVelocity:
        self.counts["velocity"] += 1
        if not r.velocity_valid:
            self.counts["invalid"] += 1
        return DvlVelocity(
            t=now_s, seq=0, vx_m_s=r.vx_m_s, vy_m_s=r.vy_m_s, vz_m_s=r.vz_m_s,
            valid=r.velocity_valid, fom_m_s=r.fom_m_s, altitude_m=r.altitude_m,
            measured_t=self._measured_t(r, now_s),
            device_time_of_validity_s=r.time_of_validity_s,
            time_of_transmission_s=r.time_of_transmission_s, status=r.status,
            beams_valid=[bool(t.get("beam_valid")) for t in r.transducers],
            bad_lines=self.counts["bad_lines"], format=r.format)
