"""Stand-ins for the services the console talks to, written against docs/api.md, and a running
console (real Bridge + FastAPI app + uvicorn) on the test router."""

from __future__ import annotations

import math
import sys
import threading
import time
from pathlib import Path
from typing import ClassVar

import cv2
import numpy as np
import pytest

from rovnav import rpc
from rovnav.errors import RequestError
from rovnav.keys import VehicleKeys
from rovnav.messages import pack
from rovnav.session import SessionOptions, open_session
from rovnav_console.app import create_app
from rovnav_console.auth import OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.missionfile import validate_mission
from rovnav_console.server import BackgroundServer

# this folder on sys.path: the tests share browser_util and the stand-ins below
sys.path.insert(0, str(Path(__file__).resolve().parent))

PASSWORD = "test-operator-pw"
GAIN_LIMITS = {"yaw_kp": (0, 10), "yaw_ki": (0, 5), "depth_kp": (0, 10), "depth_ki": (0, 5),
               "surge": (0, 1), "yaw_gate_deg": (0, 180), "integral_limit": (0, 1),
               "los_lookahead_m": (0.5, 50), "ilos_kappa": (0, 5), "los_turn_radius_m": (0, 10),
               "los_min_speed_m_s": (0, 1), "los_surge_max": (0, 0.9)}
GUIDANCE_LAWS = ("thesis", "los", "ilos")


class FakeVehicle:
    """A fake estimator, pilot, video and sim on one session, as another service would be."""

    def __init__(self, session, vehicle: str = "videoray", rate_hz: float = 50.0):
        self.session = session
        self.keys = VehicleKeys(vehicle)
        self.rate_hz = rate_hz
        self.missions: list[dict] = []
        self.modes: list[str] = []
        self.manual: list[dict] = []
        self.mission = {"name": "", "waypoints": []}
        self.mode = "idle"
        self.gains = {"yaw_kp": 0.8, "yaw_ki": 0.05, "depth_kp": 1.2, "depth_ki": 0.1, "surge": 0.5,
                      "yaw_gate_deg": 45.0, "integral_limit": 0.3, "guidance": "thesis",
                      "los_lookahead_m": 3.0, "ilos_kappa": 0.5, "los_turn_radius_m": 1.0,
                      "los_min_speed_m_s": 0.3, "los_surge_max": 0.6}
        self.params = {"q_diag": [1e-4, 1e-8, 1e-4, 1e-8, 1e-4, 1e-8], "r_diag": [0.01, 0.01, 0.02],
                       "bias_time_constant_s": 300.0, "surge_speed_m_s": 0.8, "position_sigma_growth": 0.1}
        self.motor_tests: list[dict] = []
        self._motor_test: dict | None = None  # the running stand-in test, until it ends
        self.status_extra: dict = {}  # more pilot/status fields (reason, distance_to_waypoint_m)
        self.state_extra: dict = {}  # estimator/state fields to override (position_sigma_m)
        # what a test fakes: the estimator silent, the ICB link or its command age, arming
        self.publish_state = True
        self.icb_link_ok = True
        self.icb_command_age_s: float | None = 0.05
        self.disarms = 0
        self.armed: bool | None = None  # None: a pilot without arming (no `armed` field)
        self.written_override: dict | None = None  # fields of gateway/thrusters a test forces
        self._stop = threading.Event()
        self._declared = []
        self._thread = threading.Thread(target=self._run, daemon=True)

    # --- RPC handlers (docs/api.md, pilot and estimator) ---------------------------------
    def on_mission(self, req):
        if req is None:
            return dict(self.mission)
        try:
            m = validate_mission(req)
        except RequestError:
            raise
        self.mission = m
        self.missions.append(m)
        return {"name": m["name"], "waypoints_total": len(m["waypoints"])}

    def on_mode(self, req):
        if req is None:
            return {"mode": self.mode}
        mode = req.get("mode")
        if mode not in ("idle", "manual", "auto", "hold"):
            raise RequestError(f"mode must be idle, manual, auto or hold, got {mode!r}")
        if mode == "auto" and not self.mission["waypoints"]:
            raise RequestError("AUTO needs a mission")
        self.mode = mode
        self.modes.append(mode)
        if mode == "idle" and self._motor_test is not None:  # idle ends a motor test at once
            self._motor_test["outcome"], self._motor_test = "stopped", None
        return {"mode": mode}

    def on_disarm(self, req):
        self.disarms += 1
        self.armed = False
        return {"armed": False}

    def on_gains(self, req):
        new = dict(self.gains)
        for k, v in (req or {}).items():
            if k == "guidance":
                if v not in GUIDANCE_LAWS:
                    raise RequestError(f"guidance must be one of {', '.join(GUIDANCE_LAWS)}, got {v!r}")
                new[k] = v
                continue
            if k not in GAIN_LIMITS:
                raise RequestError(f"unknown gain {k!r}")
            lo, hi = GAIN_LIMITS[k]
            if not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
                raise RequestError(f"{k} must be between {lo} and {hi}, got {v!r}")
            new[k] = float(v)
        self.gains = new
        return {"gains": new}

    def on_params(self, req):
        self.params.update(req or {})
        return {"params": self.params}

    def on_pattern(self, req):
        if not req or req.get("type") not in ("square", "line", "lawnmower", "expanding_square"):
            raise RequestError("type must be square, line, lawnmower or expanding_square")
        x0, y0 = req["start"]["x_m"], req["start"]["y_m"]
        side = float(req.get("side_m", req.get("length_m", 10.0)))
        corners = [(0, 0), (side, 0), (side, side), (0, side), (0, 0)]
        wps = [{"x_m": x0 + dx, "y_m": y0 + dy, "z_m": req["z_m"], "radius_m": req["radius_m"]}
               for dx, dy in corners]
        name = f"{req['type']} {side:g} m"
        if req.get("upload"):
            self.on_mission({"name": name, "waypoints": wps})
        return {"name": name, "waypoints": wps}

    def on_manual(self, req):
        self.manual.append(req)
        return {}

    # A stand-in for the pilot's motor test (docs/api.md): refused unless idle; while it runs,
    # pilot/status says motor_test and the "gateway" and "sim" publish what a Pro 3 would.
    WIRE: ClassVar[dict[str, tuple[int, int, int]]] = {
        "port": (2, 0x10, -1), "starboard": (3, 0x20, 1), "vertical": (4, 0x40, 1)}

    def on_motor_test(self, req):
        if self.mode != "idle":
            raise RequestError(f"motor test needs the pilot in idle, it is in {self.mode}")
        thrust = req.get("thrust")
        if not isinstance(thrust, (int, float)) or not -0.5 <= thrust <= 0.5:
            raise RequestError(f"thrust must be in [-0.5, 0.5], got {thrust!r}")
        test = {"id": len(self.motor_tests) + 1, "thruster": req["thruster"], "thrust": float(thrust),
                "seconds": float(req["seconds"]), "outcome": "", "end_s": time.time() + req["seconds"]}
        self.motor_tests.append(test)
        self._motor_test, self.mode = test, "motor_test"
        return {"mode": "motor_test", "motor_test": {k: v for k, v in test.items() if k != "end_s"}}

    def _motor_test_samples(self, t: float) -> dict:
        """The thrusters' part of this step's samples: gateway/thrusters and sim/truth fields."""
        test = self._motor_test
        force = {"port": 0.0, "starboard": 0.0, "vertical": 0.0}
        if test is not None and t >= test["end_s"]:
            test["outcome"], self.mode, self._motor_test = "done", "idle", None
        elif test is not None:
            force[test["thruster"]] = test["thrust"]
        raw = bytearray(b"\x23\x31" + bytes(6))
        for name, (slot, bit, sign) in self.WIRE.items():
            raw[slot] = round(abs(force[name]) * 220)
            raw[7] |= bit if sign * force[name] > 0 else 0
        yaw_rate = 0.3 * (force["port"] - force["starboard"])
        return {"demand": dict(force),
                "written": {"port": force["port"], "starboard": force["starboard"],
                            "vertical": force["vertical"], "lights": 0.0, "raw": bytes(raw),
                            "reason": "demand" if test else "startup"},
                "truth": {"thrusters": force, "r_rad_s": yaw_rate, "w_m_s": 0.2 * force["vertical"],
                          "u_m_s": 0.3 * (force["port"] + force["starboard"]),
                          "thrust_n": {k: 5.64 * v * abs(v) for k, v in force.items()}}}

    # --- samples -------------------------------------------------------------------------
    def serve_disarm(self) -> None:
        """Serve ``pilot/disarm`` (branch arm's RPC) from now on."""
        self._declared.append(rpc.serve(self.session, self.keys.rpc("pilot", "disarm"), self.on_disarm))

    def start(self) -> FakeVehicle:
        k, s = self.keys, self.session
        for name, fn in (("mission", self.on_mission), ("mode", self.on_mode), ("gains", self.on_gains),
                         ("pattern", self.on_pattern), ("manual", self.on_manual),
                         ("motor_test", self.on_motor_test)):
            self._declared.append(rpc.serve(s, k.rpc("pilot", name), fn))
        self._declared.append(rpc.serve(s, k.rpc("estimator", "params"), self.on_params))
        for svc in ("estimator", "pilot", "video", "sim", "gateway"):
            self._declared.append(s.liveliness().declare_token(k.alive(svc)))
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        for d in self._declared:
            d.undeclare()

    def _jpeg(self, i: int) -> bytes:
        img = np.full((120, 160, 3), 235, np.uint8)
        cv2.putText(img, f"frame {i}", (10, 70), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 0), 2)
        return cv2.imencode(".jpg", img)[1].tobytes()

    def _run(self) -> None:
        k, s = self.keys, self.session
        i, t0 = 0, time.time()
        while not self._stop.is_set():
            t = time.time()
            a = 0.2 * (t - t0)
            if self.publish_state:
                s.put(k.estimator_state, pack({
                    "t": t, "seq": i, "roll_rad": 0.05 * math.sin(3 * a), "pitch_rad": 0.03 * math.cos(2 * a),
                    "yaw_rad": a + math.pi / 2, "x_m": 4 * math.sin(a), "y_m": 4 - 4 * math.cos(a),
                    "z_m": 1.5 + 0.5 * math.sin(a), "roll_unfiltered_rad": 0.05 * math.sin(3 * a) + 0.01,
                    "pitch_unfiltered_rad": 0.03 * math.cos(2 * a) - 0.01, "yaw_unfiltered_rad": a + 1.6,
                    "position_sigma_m": 0.3 + 0.05 * (t - t0), "calibrated": True, **self.state_extra}))
            thrusters = self._motor_test_samples(t)
            if i % 2 == 0:
                s.put(k.sim_truth, pack({"t": t, "seq": i, "roll_rad": 0, "pitch_rad": 0, "yaw_rad": a + 1.57,
                                         "x_m": 4.2 * math.sin(a), "y_m": 4 - 4.2 * math.cos(a), "z_m": 1.5,
                                         **thrusters["truth"]}))
                s.put(k.gateway_thrusters, pack({"t": t, "seq": i, **thrusters["written"],
                                                 **(self.written_override or {})}))
                s.put(k.pilot_thrusters, pack({"t": t, "seq": i, **thrusters["demand"], "mode": self.mode}))
            if i % 10 == 0:
                s.put(k.pilot_status, pack({
                    "t": t, "seq": i, "mode": self.mode, "mission_name": self.mission["name"],
                    "waypoint_index": 0, "waypoints_total": len(self.mission["waypoints"]),
                    "mission_complete": False, "depth_setpoint_m": 2.0, "state_stale": False,
                    **({"armed": self.armed} if self.armed is not None else {}),
                    **self.status_extra,
                    **({"motor_test": {k: v for k, v in self.motor_tests[-1].items() if k != "end_s"}}
                       if self.motor_tests else {})}))
                s.put(k.icb, pack({"t": t, "seq": i, "heading_deg": 90.0, "depth_raw": 100, "depth_m": 1.5,
                                   "link_ok": self.icb_link_ok, "exchange_rate_hz": 10.0,
                                   "command_age_s": self.icb_command_age_s}))
                s.put(k.navmodule, pack({"t": t, "seq": i, "triplets_dropped": 3, "frames_corrupt": 1,
                                         "frames_orphaned": 0, "compass_valid": True}))
            if i % 5 == 0:
                s.put(k.video_jpeg("front"), pack({"t": t, "seq": i, "camera": "front", "width": 160,
                                                   "height": 120, "jpeg": self._jpeg(i)}))
            i += 1
            self._stop.wait(1.0 / self.rate_hz)


@pytest.fixture
def fake_vehicle(session_factory):
    fake = FakeVehicle(session_factory()).start()
    yield fake
    fake.close()


@pytest.fixture
def console(zenoh_router, port):
    """A running console on the test router; yields ``(url, bridge)``."""
    session = open_session(SessionOptions(mode="client", connect=[zenoh_router]))
    bridge = Bridge(session, "videoray", rpc_timeout_s=2.0).start()
    token = session.liveliness().declare_token("rov/videoray/@alive/console")
    server = BackgroundServer(create_app(bridge, OperatorAuth(PASSWORD)), port=port).start()
    try:
        yield server.url, bridge
    finally:
        server.stop()
        token.undeclare()
        bridge.close()
        session.close()
