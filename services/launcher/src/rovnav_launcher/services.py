"""The one table of rovnav services: module, arguments, environment, ports, start order.

``rovnav up``, ``rovnav run``, the compose generator and its checker all read this table, so a
service started by the launcher and the same service in docker compose cannot drift apart.

Arguments and environment values are templates with ``{placeholders}`` filled by a
:class:`Target`: the launcher fills them with loopback addresses, compose with container names
(the simulator is ``sim`` there, and servers bind to ``0.0.0.0``). The Zenoh session flags
(``--connect`` etc.) are not in the table: the launcher adds them, compose sets
``ROVNAV_CONNECT``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

from rovnav.errors import ConfigError

ROUTER_PORT = 7447
CAN_PORT = 7600
ICB_PORT = 7601
CAMERA_PORT = 7602
DVL_PORT = 7603
UGPS_PORT = 7604
OVERHEAD_PORT = 7605
HTTP_PORT = 8080
FOXGLOVE_PORT = 8765
GATEWAY_RESTARTS_AT_ONCE = 5
# A gateway that stops pinging (frozen, hung) for this long is killed and restarted at once
# (systemd's WatchdogSec, done by rovnav up): its ICB keeps the last command meanwhile.
GATEWAY_WATCHDOG_S = 1.0


@dataclass(frozen=True)
class ServiceSpec:
    """One service: ``python -m <module> <args>`` with ``env``.

    ``ports`` are the TCP ports it listens on (placeholder names, resolved by the target);
    ``published`` the ones a user reaches from outside compose. ``depends_on`` must be started
    (and their ports accepting) before this one. ``optional`` services run only when asked.
    ``restart_at_once``: that many consecutive crashes are restarted with no delay before the
    backoff begins (the gateway: the ICB keeps the last command, so a dead gateway may leave
    the thrusters running until the next one writes neutral). ``watchdog_s`` (0: none): the
    service pings over ``$NOTIFY_SOCKET`` and is killed and restarted when it stops for that
    long (:mod:`rovnav_launcher.watchdog`).
    """

    name: str
    module: str
    args: tuple[str, ...] = ()
    env: tuple[tuple[str, str], ...] = ()
    ports: tuple[str, ...] = ()
    published: tuple[str, ...] = ()
    depends_on: tuple[str, ...] = ()
    optional: bool = False
    devices: tuple[tuple[str, str], ...] = ()  # (host-override env var, device path template)
    restart_at_once: int = 0
    watchdog_s: float = 0.0


@dataclass
class Target:
    """Values for the table's placeholders.

    ``sim_host``: where clients reach the simulator; ``bind_host``: the address servers listen
    on; ``mission_args``/``sim_args``/``record_args`` are appended extras (empty in compose).
    """

    sim_host: str = "127.0.0.1"
    bind_host: str = "127.0.0.1"
    can_port: int = CAN_PORT
    icb_port: int = ICB_PORT
    camera_port: int = CAMERA_PORT
    dvl_port: int = DVL_PORT
    ugps_port: int = UGPS_PORT
    overhead_port: int = OVERHEAD_PORT
    http_host: str = "127.0.0.1"
    http_port: int = HTTP_PORT
    foxglove_port: int = FOXGLOVE_PORT
    serial_device: str = "/dev/ttyUSB0"
    video_source: str = "/dev/video0"
    can_interface: str = "slcan"
    can_channel: str = "/dev/ttyACM0"
    can_device: str = "/dev/ttyACM0"
    can_bitrate: str = "250000"
    record_file: str = "recording.mcap"
    gcs_endpoint: str = "udpout:127.0.0.1:14550"  # where QGC listens, as ArduPilot's SITL sends
    extra_args: dict[str, list[str]] = field(default_factory=dict)

    def fill(self, template: str) -> str:
        try:
            return template.format(**{k: v for k, v in vars(self).items() if k != "extra_args"})
        except KeyError as err:
            raise ConfigError(f"service table uses an unknown placeholder {err}") from err


_SIM = ServiceSpec(
    name="sim",
    module="rovnav_sim",
    args=("--host", "{bind_host}", "--can-port", "{can_port}", "--icb-port", "{icb_port}",
          "--camera-port", "{camera_port}", "--dvl-port", "{dvl_port}",
          "--ugps-port", "{ugps_port}", "--overhead-port", "{overhead_port}"),
    # the DVL and UGPS ports listen only when the sim's aiding is enabled: not waited for
    ports=("{can_port}", "{icb_port}", "{camera_port}"),
)

_CAN_ENV_SIM = (("CAN_INTERFACE", "slcan"),
                ("CAN_CHANNEL", "socket://{sim_host}:{can_port}"),
                ("CAN_BITRATE", "250000"))

_GATEWAY_SIM = ServiceSpec(
    name="gateway",
    module="rovnav_gateway",
    # python-can's slcan waits 2 s after opening for a USB adapter to reset; a TCP device
    # needs no such wait, and the gateway reopens the bus after every simulator restart.
    args=("--serial", "socket://{sim_host}:{icb_port}", "--can-option", "sleep_after_open=0"),
    env=_CAN_ENV_SIM,
    depends_on=("sim",),
    restart_at_once=GATEWAY_RESTARTS_AT_ONCE,
    watchdog_s=GATEWAY_WATCHDOG_S,
)

# On the vehicle the CAN adapter is chosen by python-can's own variables (pcan, kvaser,
# slcan on a USB serial adapter, socketcan); the ICB is a real RS-232 port.
_GATEWAY_HW = ServiceSpec(
    name="gateway",
    module="rovnav_gateway",
    args=("--serial", "{serial_device}"),
    env=(("CAN_INTERFACE", "{can_interface}"),
         ("CAN_CHANNEL", "{can_channel}"),
         ("CAN_BITRATE", "{can_bitrate}")),
    devices=(("ROVNAV_SERIAL_DEVICE", "{serial_device}"), ("ROVNAV_CAN_DEVICE", "{can_device}")),
    restart_at_once=GATEWAY_RESTARTS_AT_ONCE,
    watchdog_s=GATEWAY_WATCHDOG_S,
)

_ESTIMATOR = ServiceSpec(name="estimator", module="rovnav_estimator",
                         depends_on=("gateway",))
_PILOT = ServiceSpec(name="pilot", module="rovnav_pilot", depends_on=("estimator",))
_VIDEO_SIM = ServiceSpec(name="video", module="rovnav_video",
                         args=("--source", "http://{sim_host}:{camera_port}/front.mjpg"),
                         depends_on=("sim",))
_VIDEO_HW = ServiceSpec(name="video", module="rovnav_video", args=("--source", "{video_source}"),
                        devices=(("ROVNAV_VIDEO_DEVICE", "{video_source}"),))
_CONSOLE = ServiceSpec(name="console", module="rovnav_console",
                       args=("--http-host", "{http_host}", "--http-port", "{http_port}"),
                       ports=("{http_port}",), published=("{http_port}",))
_MAVLINK = ServiceSpec(name="mavlink", module="rovnav_mavlink",
                       args=("--endpoints", "{gcs_endpoint}"), depends_on=("pilot",))
# The live Foxglove WebSocket bridge: optional (`rovnav run foxglove`, `rovnav up --only ...`).
_FOXGLOVE = ServiceSpec(name="foxglove", module="rovnav_foxglove",
                        args=("--host", "{http_host}", "--port", "{foxglove_port}"),
                        ports=("{foxglove_port}",), published=("{foxglove_port}",),
                        optional=True)
_RECORDER = ServiceSpec(name="recorder", module="rovnav_recorder", args=("{record_file}",),
                        optional=True)

# Aiding drivers: optional, started with the simulator's DVL/USBL (`rovnav up --aiding`). They
# retry until the device answers, so they need not wait for it.
_DVL_SIM = ServiceSpec(name="dvl", module="rovnav_dvl",
                       args=("--host", "{sim_host}", "--port", "{dvl_port}"),
                       depends_on=("sim",), optional=True)
_USBL_SIM = ServiceSpec(name="usbl", module="rovnav_usbl",
                        args=("--url", "http://{sim_host}:{ugps_port}"),
                        depends_on=("sim",), optional=True)
# The overhead-camera tracker (thesis App. C): optional, `rovnav run tracker`; in simulation it
# watches the sim's overhead tank camera with the calibration the sim's geometry gives.
_TRACKER_SIM = ServiceSpec(name="tracker", module="rovnav_tracker",
                           args=("--source", "http://{sim_host}:{overhead_port}/overhead.mjpg",
                                 "--calibration", "sim-overhead"),
                           depends_on=("sim",), optional=True)
AIDING = ("dvl", "usbl")
# Sim settings that go with the aiding drivers.
AIDING_SIM_ARGS = ("--set", "dvl_enabled=true", "--set", "usbl_enabled=true")

SIMULATION: tuple[ServiceSpec, ...] = (_SIM, _GATEWAY_SIM, _ESTIMATOR, _PILOT, _VIDEO_SIM,
                                       _CONSOLE, _MAVLINK, _RECORDER, _DVL_SIM, _USBL_SIM,
                                       _TRACKER_SIM, _FOXGLOVE)
HARDWARE: tuple[ServiceSpec, ...] = (_GATEWAY_HW, _ESTIMATOR, _PILOT, _VIDEO_HW, _CONSOLE,
                                     _MAVLINK, _RECORDER, _FOXGLOVE)

# `rovnav run gateway` is friendlier than the liveliness name.
# the gateway's earlier service name, still accepted on the command line
ALIASES = {"sensor-gateway": "gateway", "sensor_gateway": "gateway"}


def table(hardware: bool = False) -> tuple[ServiceSpec, ...]:
    """The services of a simulated (default) or hardware system, in start order."""
    return HARDWARE if hardware else SIMULATION


def lookup(name: str, hardware: bool = False) -> ServiceSpec:
    name = ALIASES.get(name, name)
    for spec in table(hardware):
        if spec.name == name:
            return spec
    names = ", ".join(s.name for s in table(hardware))
    raise ConfigError(f"unknown service {name!r}; known: {names}")


@dataclass(frozen=True)
class Launch:
    """One resolved child process: its argv (without the interpreter) and extra env."""

    name: str
    module: str
    args: tuple[str, ...]
    env: tuple[tuple[str, str], ...]
    ports: tuple[int, ...]
    depends_on: tuple[str, ...]
    restart_at_once: int = 0
    watchdog_s: float = 0.0

    def argv(self, python: str = sys.executable) -> list[str]:
        return [python, "-m", self.module, *self.args]


def resolve(spec: ServiceSpec, target: Target) -> Launch:
    args = tuple(target.fill(a) for a in spec.args) + tuple(target.extra_args.get(spec.name, ()))
    return Launch(
        name=spec.name,
        module=spec.module,
        args=args,
        env=tuple((k, target.fill(v)) for k, v in spec.env),
        ports=tuple(int(target.fill(p)) for p in spec.ports),
        depends_on=spec.depends_on,
        restart_at_once=spec.restart_at_once,
        watchdog_s=spec.watchdog_s,
    )


def select(specs: tuple[ServiceSpec, ...], only: list[str] | None = None,
           without: list[str] | None = None, record: bool = False,
           aiding: bool = False) -> list[ServiceSpec]:
    """Services to start, in table order. Dependencies left out are simply not waited for.
    Optional services: the recorder with ``record``, the aiding drivers with ``aiding``, any
    of them when named in ``only``."""
    known = {s.name for s in specs}
    only_n = [ALIASES.get(n, n) for n in (only or [])]
    without_n = [ALIASES.get(n, n) for n in (without or [])]
    for n in only_n + without_n:
        if n not in known:
            raise ConfigError(f"unknown service {n!r}; known: {', '.join(sorted(known))}")
    chosen = []
    for spec in specs:
        if only_n and spec.name not in only_n:
            continue
        if spec.name in without_n:
            continue
        if spec.optional and spec.name not in only_n and not (
                record if spec.name == "recorder" else aiding if spec.name in AIDING else False):
            continue
        if spec.name == "recorder" and not record and only_n:
            raise ConfigError("the recorder needs --record FILE")
        chosen.append(spec)
    return chosen
