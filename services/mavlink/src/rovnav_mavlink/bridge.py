"""The bridge's pure core: rovnav samples in, MAVLink telemetry out; MAVLink requests in,
pilot RPCs and MAVLink replies out. Clock-injected (``now_s``, monotonic s), no I/O.

The shell feeds :meth:`on_state` / :meth:`on_status` from Zenoh and :meth:`on_message` from
each MAVLink link, and sends what :meth:`tick` returns (``(link, msg)``, link None: every link).
"""

from __future__ import annotations

import logging
import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.messages import EstimatorState, PilotStatus

from rovnav_mavlink import telemetry
from rovnav_mavlink.commands import Commands, Result, command_of
from rovnav_mavlink.config import MavlinkConfig
from rovnav_mavlink.geodetic import origin_or_none
from rovnav_mavlink.mission import MissionProtocol, PilotCall, statustext
from rovnav_mavlink.modes import heartbeat
from rovnav_mavlink.textlimit import TextLimiter

log = logging.getLogger("rovnav.mavlink")

STALE_S = 1.0  # no state or status for this long: not sent / reported unhealthy
# A GCS heartbeats at 1 Hz: one seen within this long is an operator at the controls, whom the
# bridge vouches for on operator/heartbeat once a second (the pilot's own failsafe does the rest)
GCS_PRESENT_S = 2.5
OPERATOR_PERIOD_S = 1.0
# capabilities a GCS reads from AUTOPILOT_VERSION: QGC asks for MISSION_REQUEST_INT by these
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2)

Sends = list[tuple["str | None", Any]]


class Bridge:
    def __init__(self, cfg: MavlinkConfig, call: PilotCall, now_s: float,
                 state_period_s: float = 0.1, slow_period_s: float = 1.0, origin_period_s: float = 5.0):
        self.cfg = cfg
        self.origin = cfg.origin()
        self.mission = MissionProtocol(self.origin, call, cfg.default_radius_m)
        self.commands = Commands(call, self._requested_messages)
        self.call = call
        self.boot_s = now_s
        self.periods = {"state": state_period_s, "slow": slow_period_s, "origin": origin_period_s}
        self._due = dict.fromkeys(self.periods, now_s)
        self.state: EstimatorState | None = None
        self.state_t = -1e9
        self.status: PilotStatus | None = None
        self.status_t = -1e9
        self._pending: list[Any] = []
        self._reason = ""
        self.texts = TextLimiter()  # pilot reasons flap: STATUSTEXT is a pop-up and a voice in QGC
        self._held_reason: str | None = None  # the current reason, not yet told (rate limit)
        self.statustext_dropped = 0  # reasons superseded before the limit let them out
        self._progress: tuple[str, int, int] | None = None  # mission name, total, index
        self.gcs_heartbeat_t: float | None = None
        self.gcs_system = 0
        self._next_operator_s = -1e9
        self.owned_mode: str | None = None  # the mode the bridge set and the failsafe guards
        self.owned_since = 0.0
        self.failsafes = 0
        self.ignored = 0  # messages for another system, or of no interest

    # --- Zenoh side ----------------------------------------------------------------------
    def on_state(self, state: EstimatorState, now_s: float) -> None:
        self.state, self.state_t = state, now_s
        # The estimator's origin, when it has one, is the vehicle's: it wins over the bridge's
        # own configuration (which keeps the surface altitude, unknown to the estimator).
        ours = origin_or_none(getattr(state, "origin_lat_deg", math.nan),
                              getattr(state, "origin_lon_deg", math.nan), self.cfg.origin_alt_m)
        if ours is not None and ours != self.origin:
            self.origin = self.mission.origin = ours
            self._due["origin"] = now_s  # tell the GCS at once

    def on_status(self, status: PilotStatus, now_s: float) -> None:
        self.status, self.status_t = status, now_s
        if status.reason and status.reason != self._reason:
            if self._held_reason is not None:
                self.statustext_dropped += 1  # superseded: only the current reason is worth telling
            self._held_reason = status.reason
        self._reason = status.reason
        key = (status.mission_name, status.waypoints_total)
        index = status.waypoint_index
        if self._progress is not None and self._progress[:2] == key and index > self._progress[2]:
            # waypoint i (0-based) is mission item i + 1: items old+1 .. new were reached
            for seq in range(self._progress[2] + 1, min(index, status.waypoints_total) + 1):
                self._pending.append(mav.MAVLink_mission_item_reached_message(seq))
            self._pending.append(telemetry.mission_current(status))
        self._progress = (*key, index)
        if (self.owned_mode is not None and status.mode != self.owned_mode
                and now_s - self.owned_since > 0.5):
            self.owned_mode = None  # someone else changed the mode, or the mission ended in HOLD

    # --- MAVLink side --------------------------------------------------------------------
    def on_message(self, msg: Any, link: str, now_s: float) -> list[Any]:
        """Replies to one message from ``link``; never raises for a malformed request."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == mav.MAV_TYPE_GCS:
                self.gcs_heartbeat_t = now_s
                self.gcs_system = msg.get_srcSystem()
            return []
        target = getattr(msg, "target_system", None)
        if target is not None and target not in (0, self.cfg.system_id):
            self.ignored += 1
            return []
        handler = {
            "MISSION_COUNT": lambda: self.mission.on_count(msg, link, now_s),
            "MISSION_ITEM_INT": lambda: self.mission.on_item(msg, link, now_s),
            "MISSION_ITEM": lambda: self.mission.on_item(msg, link, now_s),
            "MISSION_REQUEST_LIST": lambda: self.mission.on_request_list(msg),
            "MISSION_REQUEST_INT": lambda: self.mission.on_request(msg),
            "MISSION_REQUEST": lambda: self.mission.on_request(msg),
            "MISSION_ACK": lambda: self.mission.on_ack(msg),
            "MISSION_CLEAR_ALL": lambda: [
                *statustext("the pilot keeps its mission: upload a new one"),
                mav.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                mav.MAV_MISSION_DENIED, msg.mission_type)],
            "MISSION_SET_CURRENT": lambda: [*statustext("the pilot flies its mission in order")],
            "COMMAND_LONG": lambda: self._owned(self.commands.on_command(command_of(msg)), now_s),
            "COMMAND_INT": lambda: self._owned(self.commands.on_command(command_of(msg)), now_s),
            "SET_MODE": lambda: self._owned(self.commands.on_set_mode(msg), now_s),
            "MANUAL_CONTROL": lambda: self.commands.on_manual_control(
                msg, self.status.mode if self.status is not None else None),
        }.get(kind)
        if handler is None:
            self.ignored += 1
            return []
        return handler()

    def _owned(self, result: Result, now_s: float) -> list[Any]:
        if result.mode_set in ("manual", "auto"):
            self.owned_mode, self.owned_since = result.mode_set, now_s
        elif result.mode_set is not None:
            self.owned_mode = None  # IDLE or HOLD asked for: nothing left to guard
        return result.out

    def _requested_messages(self, msg_id: int) -> list[Any] | None:
        if msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return [mav.MAVLink_autopilot_version_message(
                CAPABILITIES, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0, [0] * 18)]
        if msg_id in (mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, mav.MAVLINK_MSG_ID_HOME_POSITION):
            origin, home = telemetry.origin_messages(self.origin, 0)
            return [origin if msg_id == mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN else home]
        return None

    # --- periodic ------------------------------------------------------------------------
    def tick(self, now_s: float) -> Sends:
        held = self._held_reason
        if held is not None and self.texts.allow(held, now_s):
            self._pending.extend(statustext(held, mav.MAV_SEVERITY_INFO))
            self._held_reason = None
        sends: Sends = [(None, m) for m in self._pending]
        self._pending = []
        link, retry = self.mission.tick(now_s)
        sends += [(link, m) for m in retry]
        sends += [(None, m) for m in self._failsafe(now_s)]
        boot_s = now_s - self.boot_s
        state_fresh = now_s - self.state_t < STALE_S
        status_fresh = now_s - self.status_t < STALE_S
        if self._is_due("state", now_s) and state_fresh and self.state is not None:
            sends += [(None, m) for m in telemetry.state_messages(self.state, self.origin, boot_s)]
        if self._is_due("slow", now_s):
            mode = self.status.mode if self.status is not None and status_fresh else "idle"
            armed = bool(getattr(self.status, "armed", False)) and status_fresh
            sends.append((None, heartbeat(mode, status_fresh, armed)))
            sends.append((None, telemetry.sys_status(state_fresh, status_fresh, self.status)))
            if self.status is not None and status_fresh:
                sends.append((None, telemetry.mission_current(self.status)))
        if self._is_due("origin", now_s):
            sends += [(None, m) for m in telemetry.origin_messages(self.origin, int(boot_s * 1e6))]
        return sends

    def operator_heartbeat(self, now_s: float) -> str | None:
        """The operator name to put on ``operator/heartbeat`` now (once a second while a
        ground station's HEARTBEATs arrive, as ArduSub counts a GCS present), else None."""
        if self.gcs_heartbeat_t is None or now_s - self.gcs_heartbeat_t > GCS_PRESENT_S:
            return None
        if now_s < self._next_operator_s:
            return None
        self._next_operator_s = now_s + OPERATOR_PERIOD_S
        return f"mavlink:{self.gcs_system}"

    def _is_due(self, name: str, now_s: float) -> bool:
        if now_s < self._due[name]:
            return False
        self._due[name] = max(self._due[name] + self.periods[name], now_s)
        return True

    def _failsafe(self, now_s: float) -> list[Any]:
        """ArduSub's FS_GCS: no GCS heartbeat for fs_gcs_timeout_s while the bridge flies."""
        timeout = self.cfg.fs_gcs_timeout_s
        if self.owned_mode is None or timeout <= 0.0:
            return []
        last = max(self.gcs_heartbeat_t or self.owned_since, self.owned_since)
        if now_s - last < timeout:
            return []
        action = self.cfg.fs_gcs_action
        try:
            reply = self.call("mode", {"mode": action})
        except OSError as err:
            reply = {"ok": False, "error": str(err)}
        if not reply.get("ok"):
            # keep guarding and try again in a second: the vehicle must not fly on unwatched
            log.error("GCS failsafe: cannot set %s: %s", action, reply.get("error"))
            self.owned_since = now_s - timeout + 1.0
            self.gcs_heartbeat_t = None
            return []
        self.owned_mode = None
        self.failsafes += 1
        log.warning("GCS failsafe: no GCS heartbeat for %.1f s, pilot to %s", now_s - last, action)
        return [*statustext(f"GCS failsafe: {action}", mav.MAV_SEVERITY_CRITICAL)]
