"""Real-time shell around :class:`World`: paces it against the wall clock (times ``speed``),
moves CAN frames over the SLCAN server and RS-232 bytes over the ICB server, publishes truth
and serves the ``environment``, ``reset`` and ``fault`` RPCs. All world access holds one lock, because the
servers call in from their own threads."""

from __future__ import annotations

import logging
import random
import threading
import time
from typing import Callable

from rovnav.errors import RequestError

from rovnav_sim.aiding import DvlMeasurement
from rovnav_sim.aiding_servers import DvlServer, UgpsServer, UgpsState
from rovnav_sim.config import SimConfig
from rovnav_sim.faults import parse_fault_request
from rovnav_sim.icb_server import IcbServer
from rovnav_sim.slcan_server import SlcanServer
from rovnav_sim.world import World

MAX_CATCH_UP_S = 0.5  # after a stall, jump the pacing clock rather than run a burst
TRUTH_PERIOD_S = 0.05  # 20 Hz
RESET_FIELDS = ("x_m", "y_m", "z_m", "yaw_rad")

log = logging.getLogger("rovnav.sim")


class LiveSim:
    def __init__(self, config: SimConfig, host: str = "127.0.0.1", can_port: int = 7600,
                 icb_port: int = 7601, clock: Callable[[], float] = time.monotonic,
                 dvl_port: int = 7603, ugps_port: int = 7604,
                 wall_clock: Callable[[], float] = time.time):
        self.config = config
        self.world = World(config)
        self.lock = threading.Lock()
        self._clock = clock
        self.speed = config.speed
        self.can = SlcanServer(host, can_port, self._on_can_frame)
        try:
            self.icb = IcbServer(host, icb_port, self._on_icb_bytes, self._on_icb_connect,
                                 on_overrun=self._on_icb_overrun)
        except Exception:
            self.can.stop()
            raise
        self._wall_clock = wall_clock
        self.dvl: DvlServer | None = None
        self.ugps: UgpsServer | None = None
        try:  # the aiding devices exist only when enabled: otherwise nothing listens there
            if config.dvl_enabled:
                self.dvl = DvlServer(host, dvl_port)
            if config.usbl_enabled:
                self.ugps = UgpsServer(host, ugps_port, UgpsState(
                    config.usbl_topside_x_m, config.usbl_topside_y_m,
                    config.usbl_topside_heading_deg))
        except Exception:
            self.stop()
            raise
        self._wall0 = clock()
        self._sim0 = 0.0
        self._next_truth_wall = 0.0
        self._icb_command_t = 0.0  # wall time the ICB took its current command (0: none yet)
        self._publish: Callable[[dict], None] | None = None
        # its own stream: injecting faults never changes the world's noise
        self._fault_rng = random.Random(config.seed ^ 0xFA17)
        self._fault_lock = threading.Lock()
        self.frames_muted = 0  # module frames not sent: navmodule_muted

    # --- from the server threads -----------------------------------------------------------
    def _on_can_frame(self, frame_id: int, data: bytes) -> None:
        if self.config.navmodule_muted:
            return  # off the bus; the frame still reached the other adapters
        with self.lock:
            self.world.can_receive(frame_id, data)

    def _on_icb_bytes(self, data: bytes) -> bytes:
        with self.lock:
            before = self.world.icb.exchanges
            reply = self.world.icb_receive(data)
            if self.world.icb.exchanges != before:
                # on the wall clock, when the line completed it (the server's clock is monotonic)
                late_s = time.monotonic() - self.icb.line.receiving_s
                self._icb_command_t = time.time() - max(0.0, late_s)
            return reply

    def _on_icb_overrun(self) -> None:
        with self.lock:
            self.world.icb.overrun()

    def _on_icb_connect(self) -> None:
        with self.lock:
            self.world.icb_power_on()

    # --- lifetime ------------------------------------------------------------------------
    def start(self, publish_truth: Callable[[dict], None] | None = None) -> None:
        self._publish = publish_truth
        self.can.start()
        self.icb.start()
        for server in (self.dvl, self.ugps):
            if server is not None:
                server.start()
        self._wall0, self._sim0 = self._clock(), self.world.t

    def stop(self) -> None:
        for server in (self.ugps, self.dvl):
            if server is not None:
                server.stop()
        self.icb.stop()
        self.can.stop()

    def tick(self) -> None:
        """Advance the world to the paced time, send its frames, publish truth when due."""
        now = self._clock()
        target = self._sim0 + (now - self._wall0) * self.speed
        with self.lock:
            behind = target - self.world.t
            if behind > MAX_CATCH_UP_S * self.speed:
                self._wall0, self._sim0 = now, self.world.t  # drop the lost time
                behind = 0.0
            frames = self.world.step(max(0.0, behind))
            truth = self.world.truth() if now >= self._next_truth_wall else None
            if truth is not None:
                # when, and which bytes: lets a client date what the vehicle flies
                truth["icb_command_t"] = self._icb_command_t
                truth["icb_command_hex"] = self.world.icb.raw_command.hex()
            aiding = self.world.poll_aiding()
            world_t, s = self.world.t, self.world.plant.s
            attitude = (s.roll_rad, s.pitch_rad, s.yaw_rad)
        if self.config.navmodule_muted:
            self.frames_muted += len(frames)
        else:
            for _, frame_id, data in frames:
                self.can.send_frame(frame_id, data)
        if self.dvl is not None or self.ugps is not None:
            self._send_aiding(aiding, world_t, attitude)
        if truth is not None and self._publish is not None:
            self._next_truth_wall = max(self._next_truth_wall + TRUTH_PERIOD_S, now)
            truth["sim_t_s"] = truth["t"]
            truth["t"] = time.time()  # live samples carry wall time (docs/api.md)
            self._publish(truth)

    def _send_aiding(self, measurements: list, world_t: float,
                     attitude: tuple[float, float, float]) -> None:
        """Measurements out on the devices' ports, their times on the wall clock (Unix s)."""
        wall = self._wall_clock()
        for m in measurements:
            if isinstance(m, DvlMeasurement):
                if self.dvl is not None:
                    validity = wall - (world_t - m.measured_t) / self.speed
                    self.dvl.device.integrate(m, attitude[2], m.measured_t)
                    self.dvl.broadcast(self.dvl.device.velocity_line(m, validity, wall))
            elif self.ugps is not None:
                self.ugps.state.update(m)
        if self.dvl is not None:
            line = self.dvl.device.dead_reckoning_line(wall, *attitude)
            if line is not None:
                self.dvl.broadcast(line)

    def pose(self) -> dict:
        """The true pose (T frame) for the camera renderer; thread-safe."""
        with self.lock:
            t = self.world.truth()
        return {k: t[k] for k in ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")}

    # --- RPC handlers ----------------------------------------------------------------------
    def handle_environment(self, request: dict | None) -> dict:
        with self.lock:
            if request is None:
                return {"environment": self.world.environment()}
            return {"environment": self.world.set_environment(**request)}

    def handle_reset(self, request: dict | None) -> dict:
        request = request or {}
        unknown = sorted(set(request) - set(RESET_FIELDS))
        if unknown:
            raise RequestError(f"unknown reset field(s) {', '.join(unknown)}; known: "
                               f"{', '.join(RESET_FIELDS)}")
        c = self.config
        pose = {"x_m": c.start_x_m, "y_m": c.start_y_m, "z_m": c.start_z_m,
                "yaw_rad": c.start_yaw_rad, **request}
        with self.lock:
            self.world.reset_pose(**pose)
        return {"pose": pose}

    def handle_fault(self, request: dict | None) -> dict:
        """Inject line noise (``faults.parse_fault_request``); the counts, and how many open
        SLCAN adapters / ICB clients received them."""
        counts = parse_fault_request(request)
        with self._fault_lock:
            rng = self._fault_rng
            can_lines = self.can.inject_garbage_lines(counts["can_garbage_lines"], rng)
            can_frames = self.can.inject_bad_frames(counts["can_bad_frames"], rng)
            n = counts["icb_garbage_bytes"]
            icb = self.icb.inject(bytes(rng.randrange(256) for _ in range(n))) if n else False
        log.info("fault injected: %s", counts)
        return {"injected": counts,
                "receivers": {"can_adapters": max(can_lines, can_frames), "icb": bool(icb)}}
