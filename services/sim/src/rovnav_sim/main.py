"""``python -m rovnav_sim``: the simulator in real time, devices on TCP, truth on Zenoh."""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass
from typing import Any

from rovnav.config import load, parse_set_args
from rovnav.errors import ConfigError, LinkError
from rovnav.runner import Service, run_service
from rovnav.service import ServiceShell

from rovnav_sim.config import SimConfig
from rovnav_sim.live import LiveSim

log = logging.getLogger("rovnav.sim")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address the device ports bind to")
    parser.add_argument("--can-port", type=int, default=7600, help="SLCAN adapter TCP port")
    parser.add_argument("--icb-port", type=int, default=7601, help="ICB RS-232 TCP port")
    parser.add_argument("--camera-port", type=int, default=7602,
                        help="camera stream TCP port (served by rovnav_sim.camera when present)")
    parser.add_argument("--dvl-port", type=int, default=7603,
                        help="DVL (Water Linked A50 TCP JSON) port, when dvl_enabled")
    parser.add_argument("--ugps-port", type=int, default=7604,
                        help="USBL (Water Linked Underwater GPS HTTP API) port, when usbl_enabled")
    parser.add_argument("--overhead-port", type=int, default=7605,
                        help="overhead tank camera stream TCP port (/overhead.mjpg; 0 picks one)")
    parser.add_argument("--seed", type=int, help="random seed (default from config, 0)")
    parser.add_argument("--speed", type=float, help="simulated seconds per wall second")
    parser.add_argument("--config", metavar="TOML", help="settings file, section [sim]")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override one SimConfig setting (repeatable)")


def start_camera(live: LiveSim, host: str, port: int) -> Any:
    """The synthetic front camera (``rovnav_sim.camera``) on ``http://host:port/front.mjpg``,
    rendering the true pose; None if that package or OpenCV is unavailable."""
    try:
        from rovnav_sim.camera import CameraServer
    except ImportError as err:
        log.warning("no camera stream: %s", err)
        return None
    return CameraServer(live.pose, host=host, port=port).start()


def start_overhead(live: LiveSim, host: str, port: int) -> Any:
    """The overhead tank camera (``rovnav_sim.camera.overhead``) on
    ``http://host:port/overhead.mjpg``, for the tracker; None without OpenCV or the port."""
    try:
        from rovnav_sim.camera import CameraServer
        from rovnav_sim.camera.overhead import OverheadRenderer
    except ImportError as err:
        log.warning("no overhead camera stream: %s", err)
        return None
    try:
        return CameraServer(live.pose, host=host, port=port, renderer=OverheadRenderer(),
                            name="overhead").start()
    except LinkError as err:
        # An extra view for the tracker: a taken port must not stop the vehicle's simulation.
        log.warning("no overhead camera stream: %s", err)
        return None


@dataclass
class Settings:
    config: SimConfig
    host: str
    can_port: int
    icb_port: int
    camera_port: int
    dvl_port: int
    ugps_port: int
    overhead_port: int


def configure(args: argparse.Namespace) -> Settings:
    overrides: dict = dict(parse_set_args(args.set))
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.speed is not None:
        overrides["speed"] = args.speed
    config = load(SimConfig, file=args.config, section="sim", env_prefix="ROVNAV_SIM",
                  overrides=overrides)
    for name, port in (("--can-port", args.can_port), ("--icb-port", args.icb_port),
                       ("--camera-port", args.camera_port), ("--dvl-port", args.dvl_port),
                       ("--overhead-port", args.overhead_port), ("--ugps-port", args.ugps_port)):
        if not 0 <= port <= 65535:
            raise ConfigError(f"{name} must be in [0, 65535], got {port}")
    return Settings(config, args.host, args.can_port, args.icb_port, args.camera_port,
                    args.dvl_port, args.ugps_port, args.overhead_port)


def run(shell: ServiceShell, s: Settings) -> None:
    live = LiveSim(s.config, s.host, s.can_port, s.icb_port, dvl_port=s.dvl_port,
                   ugps_port=s.ugps_port)  # binds the device ports
    camera = overhead = None
    try:
        truth_pub = shell.publisher(shell.keys.sim_truth)
        shell.rpc("environment", live.handle_environment)
        shell.rpc("reset", live.handle_reset)
        shell.rpc("fault", live.handle_fault)
        live.start(truth_pub.put)
        camera = start_camera(live, s.host, s.camera_port)
        overhead = start_overhead(live, s.host, s.overhead_port)
        log.info("sim up: SLCAN on %s:%d, ICB on %s:%d, seed %d, speed %.1f", live.can.host,
                 live.can.port, live.icb.host, live.icb.port, s.config.seed, s.config.speed)
        for name, server in (("DVL A50 JSON API", live.dvl), ("UGPS HTTP API", live.ugps)):
            if server is not None:
                log.info("%s on %s:%d", name, server.host, server.port)
        shell.run_until_stopped(live.tick, period_s=0.002)
    finally:
        for server in (camera, overhead):
            if server is not None:
                server.stop()
        live.stop()


SERVICE = Service("sim", "VideoRay Pro 3 simulator: navigation module on SLCAN over TCP, ICB "
                  "RS-232 over TCP, truth on rov/<v>/sim/truth", add_arguments, configure, run)


def main(argv: list[str] | None = None) -> int:
    return run_service(SERVICE, argv)
