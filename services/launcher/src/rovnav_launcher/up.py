"""``rovnav up``: a Zenoh router plus every service as a supervised child process."""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import shlex
import sys
import threading
from pathlib import Path
from typing import TextIO

from rovnav import logs
from rovnav.errors import ConfigError, LinkError
from rovnav.keys import DEFAULT_VEHICLE
from rovnav.signals import set_on_stop_signals
from rovnav_launcher import router as router_cmd
from rovnav_launcher import services as table
from rovnav_launcher import zenoh_config as zc
from rovnav_launcher.already import alive_in, alive_services, refusal
from rovnav_launcher.supervisor import PrefixedLog, Supervisor

DEFAULT_LISTEN = f"tcp/127.0.0.1:{table.ROUTER_PORT}"
MAY_RUN_TWICE = {"console"}  # several consoles watch one vehicle; one of them holds control


def add_arguments(parser: argparse.ArgumentParser) -> None:
    p = parser
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"router endpoint (repeatable; default {DEFAULT_LISTEN}, with --pki "
                        f"{router_cmd.TLS_LISTEN}); anything but loopback needs --pki or "
                        "--insecure")
    p.add_argument("--pki", metavar="DIR",
                   help="PKI folder (rovnav pki init DIR): the router listens on mTLS with "
                        "access control and each service connects with its own certificate "
                        "(issued here when missing)")
    p.add_argument("--insecure", action="store_true",
                   help="allow a plain (no TLS, no access control) endpoint beyond loopback")
    p.add_argument("--san", action="append", default=[], metavar="HOST",
                   help="with --pki: a name/address remote clients reach the router at, for "
                        "its certificate when it is first issued")
    p.add_argument("--no-router", action="store_true",
                   help="start no router: the services connect to one already running at the "
                        "--listen endpoint (`rovnav router`), and ride out its restarts")
    p.add_argument("--vehicle", help="vehicle id passed to every service")
    p.add_argument("--only", metavar="SVC,SVC", help="start only these services")
    p.add_argument("--without", metavar="SVC,SVC", help="start every service but these")
    p.add_argument("--hardware", action="store_true",
                   help="no simulator: gateway on a real serial port and CAN adapter")
    p.add_argument("--seed", type=int, help="simulator random seed")
    p.add_argument("--speed", type=float, help="simulator speed factor")
    p.add_argument("--mission", metavar="FILE", help="mission file passed to the pilot")
    p.add_argument("--record", metavar="FILE.mcap", help="also run the recorder into FILE")
    p.add_argument("--aiding", action="store_true",
                   help="simulated DVL and USBL in the sim, and their drivers (dvl, usbl)")
    p.add_argument("--check", action="store_true", help="print the plan and start nothing")
    p.add_argument("--can-port", type=int, default=table.CAN_PORT, help="simulator SLCAN port")
    p.add_argument("--icb-port", type=int, default=table.ICB_PORT, help="simulator ICB port")
    p.add_argument("--camera-port", type=int, default=table.CAMERA_PORT,
                   help="simulator camera port")
    p.add_argument("--dvl-port", type=int, default=table.DVL_PORT,
                   help="simulator DVL (TCP JSON) port, with --aiding")
    p.add_argument("--ugps-port", type=int, default=table.UGPS_PORT,
                   help="simulator Underwater GPS (HTTP) port, with --aiding")
    p.add_argument("--overhead-port", type=int, default=table.OVERHEAD_PORT,
                   help="simulator overhead tank camera port (for the tracker)")
    p.add_argument("--http-port", type=int, default=table.HTTP_PORT, help="console HTTP port")
    p.add_argument("--http-host", default="127.0.0.1",
                   help="console HTTP address (0.0.0.0 serves other machines)")
    p.add_argument("--serial", default="/dev/ttyUSB0",
                   help="hardware: the ICB's RS-232 port (pyserial URL)")
    p.add_argument("--video-source", default="/dev/video0", help="hardware: camera source")
    p.add_argument("--gcs", default="udpout:127.0.0.1:14550", metavar="ENDPOINT",
                   help="the MAVLink bridge's link(s) to QGC/Cockpit, comma-separated "
                        "(udpout:, udpin:, tcpin:, tcp: HOST:PORT)")
    p.add_argument("--log-json", action="store_true",
                   help=f"every line one JSON object, the services' too (also {logs.JSON_ENV}=1)")
    p.add_argument("--stop-timeout", type=float, default=5.0, metavar="S",
                   help="seconds between SIGINT, SIGTERM and SIGKILL when stopping")


def _names(value: str | None) -> list[str]:
    return [n.strip() for n in (value or "").split(",") if n.strip()]


def connect_endpoint(listen: str) -> str:
    """Where children reach a router listening on ``listen`` (a wildcard becomes loopback)."""
    proto, _, addr = listen.partition("/")
    host, _, port = addr.rpartition(":")
    if host in ("0.0.0.0", "[::]", ""):
        host = "127.0.0.1"
    return f"{proto}/{host}:{port}"


def plan(args: argparse.Namespace) -> tuple[list[table.Launch], list[str]]:
    """The children to start and the session flags each gets."""
    target = table.Target(
        can_port=args.can_port, icb_port=args.icb_port, camera_port=args.camera_port,
        dvl_port=args.dvl_port, ugps_port=args.ugps_port,
        overhead_port=getattr(args, "overhead_port", table.OVERHEAD_PORT),
        http_host=args.http_host, http_port=args.http_port, serial_device=args.serial,
        video_source=args.video_source,
        can_interface=os.environ.get("CAN_INTERFACE", "slcan"),
        can_channel=os.environ.get("CAN_CHANNEL", "/dev/ttyACM0"),
        can_bitrate=os.environ.get("CAN_BITRATE", "250000"),
        record_file=args.record or "recording.mcap", gcs_endpoint=args.gcs)
    sim_extra = []
    if args.seed is not None:
        sim_extra += ["--seed", str(args.seed)]
    if args.speed is not None:
        sim_extra += ["--speed", repr(args.speed)]
    aiding = bool(getattr(args, "aiding", False))
    if aiding:
        sim_extra += list(table.AIDING_SIM_ARGS)
    target.extra_args = {"sim": sim_extra,
                         "pilot": ["--mission", args.mission] if args.mission else []}
    specs = table.select(table.table(args.hardware), _names(args.only), _names(args.without),
                         record=bool(args.record), aiding=aiding)
    listen = listen_endpoints(args)
    session_args = ["--connect", connect_endpoint(listen[0])]
    if args.vehicle:
        session_args += ["--vehicle", args.vehicle]
    return [table.resolve(s, target) for s in specs], session_args


def listen_endpoints(args: argparse.Namespace) -> list[str]:
    return args.listen or router_cmd.default_listen(getattr(args, "pki", None))


def with_identities(launches: list[table.Launch], pki_dir: str, connect: str,
                    hosts: list[str], router: bool = True) -> tuple[list[table.Launch], list[str]]:
    """Each child with ``--zenoh-config`` of its own identity (certificates issued where the
    folder lacks them, configs written to ``DIR/zenoh/``); the names newly issued."""
    issued = router_cmd.ensure_identities(pki_dir, [la.name for la in launches], hosts, router)
    out = []
    for launch in launches:
        path = zc.write(Path(pki_dir) / "zenoh" / f"{launch.name}.json5",
                        zc.client_config(pki_dir, launch.name, [connect]))
        out.append(dataclasses.replace(launch, args=(*launch.args, "--zenoh-config", str(path))))
    return out, issued


def _probe_config(launches: list[table.Launch]) -> str | None:
    """A zenoh config to ask an mTLS router who is alive: a child's own (``--zenoh-config``,
    written by :func:`with_identities`); None for a plain router."""
    for launch in launches:
        if "--zenoh-config" in launch.args:
            return launch.args[launch.args.index("--zenoh-config") + 1]
    return None


def installed(module: str) -> bool:
    """Whether ``python -m module`` can run here (children share our interpreter and path)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def print_plan(launches: list[table.Launch], session_args: list[str], listen: list[str],
               out: TextIO, own_router: bool = True) -> None:
    if own_router:
        out.write(f"router: zenoh (in-process) listening on {', '.join(listen)}\n")
    else:
        out.write(f"router: none started; the services connect to {listen[0]}\n")
    for launch in launches:
        env = " ".join(f"{k}={shlex.quote(v)}" for k, v in launch.env)
        cmd = shlex.join(launch.argv("python") + session_args)
        note = "" if installed(launch.module) else f"  # {launch.module} is not installed"
        out.write(f"{launch.name}: {env + ' ' if env else ''}{cmd}{note}\n")
    out.flush()


def run(args: argparse.Namespace, out: TextIO | None = None) -> int:
    out = sys.stdout if out is None else out
    try:
        launches, session_args = plan(args)
    except ConfigError as err:
        print(f"rovnav up: {err}", file=sys.stderr)
        return 2
    listen = listen_endpoints(args)
    pki_dir = getattr(args, "pki", None)
    try:
        warning = router_cmd.check_listen(listen, pki_dir, getattr(args, "insecure", False))
    except ConfigError as err:
        print(f"rovnav up: {err}", file=sys.stderr)
        return 2
    if args.check:
        print_plan(launches, session_args, listen, out, own_router=not getattr(args, "no_router", False))
        return 0
    as_json = logs.json_wanted(bool(getattr(args, "log_json", False)))
    if as_json:
        os.environ[logs.JSON_ENV] = "1"  # every service the supervisor starts logs JSON too
    log = PrefixedLog(out, as_json=as_json)
    if warning:
        log.line("rovnav", warning)
    if pki_dir:
        try:
            launches, issued = with_identities(
                launches, pki_dir, connect_endpoint(listen[0]), getattr(args, "san", []),
                router=not getattr(args, "no_router", False))
        except (ConfigError, ValueError, OSError) as err:
            print(f"rovnav up: {err}", file=sys.stderr)
            return 2
        if issued:
            log.line("rovnav", f"issued certificates in {pki_dir}: {', '.join(issued)}")

    stop = threading.Event()
    set_on_stop_signals(stop)
    vehicle, endpoint = args.vehicle or DEFAULT_VEHICLE, session_args[1]
    # only the services this launcher starts clash: one system may be spread over hosts that
    # each start a part of it on one router (and consoles may be many)
    starting = {la.name for la in launches} - MAY_RUN_TWICE
    running = [n for n in alive_services(endpoint, vehicle, zenoh_config_file=_probe_config(launches))
               if n in starting]
    if running:
        print(refusal(vehicle, endpoint, running), file=sys.stderr)
        return 1
    router = None
    if not getattr(args, "no_router", False):
        try:
            router = router_cmd.open_router(listen, pki_dir)
        except (LinkError, ConfigError) as err:
            print(f"rovnav up: {err}", file=sys.stderr)
            return 1
        # services that found this router at once (orphans of a system whose router was elsewhere)
        running = [n for n in alive_in(router, vehicle, timeout_s=0.3) if n in starting]
        if running:
            router.close()
            print(refusal(vehicle, endpoint, running), file=sys.stderr)
            return 1
        mode = "mTLS + access control" if pki_dir else "plain"
        log.line("rovnav", f"router listening on {', '.join(listen)} ({mode})")
    # A missing package would only crash and restart forever: say so once and leave it out.
    for launch in [la for la in launches if not installed(la.module)]:
        log.line("rovnav", f"{launch.module} is not installed; not starting {launch.name}")
        launches.remove(launch)
    supervisor = Supervisor(launches, session_args, log)
    try:
        supervisor.start_all(stop)
        if any(la.name == "console" for la in launches):
            host = "127.0.0.1" if args.http_host in ("0.0.0.0", "::") else args.http_host
            log.line("rovnav", f"console: http://{host}:{args.http_port}/")
        while not stop.is_set():
            supervisor.poll()
            stop.wait(0.1)
        log.line("rovnav", "stopping")
    finally:
        supervisor.stop_all(timeout_s=args.stop_timeout)
        if router is not None:
            router.close()
    log.line("rovnav", "stopped")
    return 0
