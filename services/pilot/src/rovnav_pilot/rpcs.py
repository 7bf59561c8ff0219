"""The pilot's RPC handlers (docs/api.md, "RPCs / pilot"), as plain functions of a request map.

Each handler takes the decoded request (None for a read), returns the reply fields (the shell's
``rovnav.rpc`` adds ``"ok": true``) or raises RequestError, which becomes
``{"ok": false, "error": ...}``. A refused request changes nothing. All access to the pilot goes
through ``lock``: Zenoh calls handlers on its own threads while the control loop runs.
"""

from __future__ import annotations

import threading
from typing import Any, Callable

from rovnav import config
from rovnav.errors import ConfigError, RequestError
from rovnav_pilot.mission import mission_from_request, with_limits
from rovnav_pilot.motor_test import request_from as motor_test_request
from rovnav_pilot.patterns import pattern_from_request
from rovnav_pilot.pilot import Pilot


class PilotRpcs:
    """RPC handlers bound to one pilot; ``clock()`` gives the pilot's ``now_s``."""

    def __init__(self, pilot: Pilot, lock: threading.Lock, clock: Callable[[], float]):
        self.pilot, self.lock, self.clock = pilot, lock, clock

    def handlers(self) -> dict[str, Callable[[dict | None], dict]]:
        return {"mission": self.mission, "pattern": self.pattern, "mode": self.mode,
                "gains": self.gains, "manual": self.manual, "motor_test": self.motor_test,
                "arm": self.arm, "disarm": self.disarm}

    def arm(self, request: dict | None) -> dict:
        """Arm after the pre-arm checks; a refusal names the failing ``check``. An empty
        request (or none) arms too: arming is always a command, never a read."""
        operator = (request or {}).get("operator", "")
        if not isinstance(operator, str) or len(operator) > 100:
            raise RequestError(f"operator must be a text of at most 100 characters, got {operator!r}")
        with self.lock:
            self.pilot.arm(self.clock(), operator)
            return {"armed": self.pilot.arming.armed, "reason": self.pilot.arming.reason}

    def disarm(self, _request: dict | None) -> dict:
        """Disarm at once (always accepted, whatever the body)."""
        with self.lock:
            self.pilot.disarm("operator command", self.clock())
            return {"armed": self.pilot.arming.armed, "reason": self.pilot.arming.reason}

    def mission(self, request: dict | None) -> dict:
        with self.lock:
            if request is None:
                current = self.pilot.mission
                return current.as_dict() if current else {"name": "", "waypoints": []}
        with self.lock:
            origin = self.pilot.origin  # places waypoints given as lat_deg/lon_deg
        mission = mission_from_request(request, origin)  # validate outside the lock
        with self.lock:
            self.pilot.set_mission(mission)
        return {"name": mission.name, "waypoints_total": len(mission.waypoints)}

    def pattern(self, request: dict | None) -> dict:
        if request is None:
            raise RequestError("pattern needs a request: type, start, z_m, radius_m, heading_deg, ...")
        upload = request.get("upload", False)
        if not isinstance(upload, bool):
            raise RequestError(f"upload must be true or false, got {upload!r}")
        params = {k: v for k, v in request.items() if k != "upload"}
        with self.lock:
            origin = self.pilot.origin
        mission = with_limits(pattern_from_request(params, origin), params)
        if upload:
            with self.lock:
                self.pilot.set_mission(mission)
        return {**mission.as_dict(), "uploaded": upload}

    def mode(self, request: dict | None) -> dict:
        with self.lock:
            if request is not None:
                if "mode" not in request:
                    raise RequestError("mode request needs 'mode'")
                self.pilot.set_mode(request["mode"], self.clock())
            return {"mode": self.pilot.mode}

    def gains(self, request: dict | None) -> dict:
        with self.lock:
            if request is not None:
                try:
                    self.pilot.set_gains(request)
                except ConfigError as err:
                    raise RequestError(str(err)) from err
            return {"gains": config.as_dict(self.pilot.gains)}

    def manual(self, request: dict | None) -> dict:
        if request is None:
            raise RequestError("manual needs surge, yaw and heave in [-1, 1]")
        missing = [k for k in ("surge", "yaw", "heave") if k not in request]
        if missing:
            raise RequestError(f"manual lacks {', '.join(missing)}")
        args: dict[str, Any] = {k: request[k] for k in ("surge", "yaw", "heave")}
        with self.lock:
            self.pilot.manual_input(**args, now_s=self.clock(), lights=request.get("lights"))
        return {}

    def motor_test(self, request: dict | None) -> dict:
        """Start a motor test ({thruster, thrust, seconds}); None reads the running or last one.
        The reply comes at once; ``pilot/status`` shows the test and its end."""
        if request is None:
            with self.lock:
                now, run = self.clock(), self.pilot.motor_test
                return {"mode": self.pilot.mode, "motor_test": run.as_dict(now) if run else None}
        checked = motor_test_request(request)  # validate outside the lock
        with self.lock:
            now = self.clock()
            run = self.pilot.start_motor_test(checked, now)
            return {"mode": self.pilot.mode, "motor_test": run.as_dict(now)}
