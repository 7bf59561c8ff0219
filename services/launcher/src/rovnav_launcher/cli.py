"""``rovnav``: one command for the whole system.

    rovnav up [--only ..] [--without ..] [--hardware] [--check] ...   router + every service
    rovnav run SERVICE [args]                                          one service
    rovnav record FILE.mcap [--duration S] [--key rov/**]              rov/** samples to MCAP
    rovnav replay FILE.mcap [--speed X] [--loop]                       publish them again
    rovnav replay-can FILE.asc|.log|.blf --report DIR                  rovnav_lab.replay_can
    rovnav mission run ...                                             rovnav_lab.mission
    rovnav navmodule ...                                               rovnav_gateway.navmodule_cli
    rovnav navmodule flash FILE.hex [--interface I --channel C]        firmware/tools/rovnav_flash.py
    rovnav tracker track VIDEO --calibration C.toml --out T.csv       rovnav_tracker.cli
    rovnav thrusters test port|starboard|vertical [--thrust T --seconds S]  rovnav_launcher.thrusters
    rovnav compose [--hardware] [--check FILE]                         docker compose files
    rovnav pki init DIR | issue NAME --role R | services | list ...    CA and certificates
    rovnav router [--listen tls/HOST:PORT --pki DIR] [--insecure]      the Zenoh router alone
    rovnav health SERVICE [SERVICE ...]                                 0 when all are alive
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
from pathlib import Path
from typing import Callable

from rovnav import version
from rovnav.errors import ConfigError
from rovnav_launcher import services as table
from rovnav_launcher import up as up_cmd

# The distributions of this repository (libs/rovnav is "rovnav"), for `rovnav --version`.
DISTRIBUTIONS = ("console", "dvl", "estimator", "gateway", "lab", "launcher", "mavlink", "pilot",
                 "recorder", "sim", "tracker", "usbl", "video")
# Commands whose arguments belong to another package's own parser: (module, function, package).
DELEGATED = {
    "record": ("rovnav_recorder.main", "record_main", "rovnav-recorder"),
    "replay": ("rovnav_recorder.main", "replay_main", "rovnav-recorder"),
    "mission": ("rovnav_lab.mission", "main", "rovnav-lab"),
    "replay-can": ("rovnav_lab.replay_can", "main", "rovnav-lab"),
    "lab": ("rovnav_lab.lab_cli", "main", "rovnav-lab"),
    "navmodule": ("rovnav_gateway.navmodule_cli", "main", "rovnav-gateway"),
    "tracker": ("rovnav_tracker.cli", "main", "rovnav-tracker"),
    "thrusters": ("rovnav_launcher.thrusters", "main", "rovnav-launcher"),
    "pki": ("rovnav_launcher.pki_cli", "main", "rovnav-launcher"),
    "router": ("rovnav_launcher.router", "main", "rovnav-launcher"),
    "health": ("rovnav_launcher.health", "main", "rovnav-launcher"),
}
HELP = {
    "up": "start a Zenoh router and every service, supervised (Ctrl-C stops all)",
    "run": "run one service against any router (--connect tcp/HOST:7447)",
    "record": "record rov/** samples into an MCAP file",
    "replay": "publish a recording again with its original timing",
    "mission": "lockstep mission runs (rovnav mission run ...)",
    "replay-can": "a recorded CAN log (.asc/.log/.blf) through the gateway and estimator cores "
                  "offline, with a mission run's report",
    "lab": "navigation experiments (rovnav lab montecarlo ...)",
    "navmodule": "commands to the navigation module through the gateway; "
                 "`navmodule flash FILE.hex` programs it over CAN",
    "tracker": "overhead-camera tracker offline (rovnav tracker calibrate/track ...)",
    "thrusters": "motor test: one thruster alone through the pilot (bring-up, direction check)",
    "compose": "print or check the docker compose file generated from the service table",
    "pki": "a CA and one certificate per service, operator and viewer (mTLS, access control)",
    "router": "run the Zenoh router alone (TLS and access control with --pki)",
    "health": "exit 0 when the named services hold their liveliness tokens (container HEALTHCHECK)",
}


def delegate(command: str, argv: list[str]) -> int:
    """Import the owner of ``command`` lazily and hand it the rest of the command line."""
    module_name, func_name, package = DELEGATED[command]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        print(f"rovnav {command}: needs the {package} package ({err.name} is not installed); "
              f"install it with: pip install -e <repo>/{_folder(package)}", file=sys.stderr)
        return 2
    func: Callable[[list[str]], int] = getattr(module, func_name)
    return int(func(argv) or 0)


def firmware_dir() -> Path:
    """``$ROVNAV_FIRMWARE_DIR``, else ``firmware/`` of the repository this launcher runs from."""
    env = os.environ.get("ROVNAV_FIRMWARE_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[4] / "firmware"


def load_flasher(fw: Path | None = None):
    """``tools/rovnav_flash.py`` of the firmware folder, loaded by path (a tool, not a package).
    ConfigError when it is not there."""
    fw = firmware_dir() if fw is None else fw
    path = fw / "tools" / "rovnav_flash.py"
    if not path.is_file():
        raise ConfigError(f"the flasher {path} is not there; set ROVNAV_FIRMWARE_DIR to the "
                          "repository's firmware/ folder")
    spec = importlib.util.spec_from_file_location("rovnav_flash", path)
    if spec is None or spec.loader is None:
        raise ConfigError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules["rovnav_flash"] = module  # dataclasses look their module up by name
    try:
        spec.loader.exec_module(module)
    except ImportError as err:
        sys.modules.pop("rovnav_flash", None)
        raise ConfigError(f"{path} needs {err.name} (pip install python-can cantools)") from err
    return module


def flash_main(argv: list[str]) -> int:
    """``rovnav navmodule flash FILE.hex ...``: ``rovnav_flash.main``. A relative FILE that is
    not found from the current folder is also looked for in the firmware folder, so
    ``build/avr/navmodule.hex`` works from anywhere in the checkout."""
    fw = firmware_dir()
    try:
        flasher = load_flasher(fw)
    except ConfigError as err:
        print(f"rovnav navmodule flash: {err}", file=sys.stderr)
        return 2
    argv = list(argv)
    for i, arg in enumerate(argv):
        if not arg.startswith("-"):
            if not Path(arg).exists() and not Path(arg).is_absolute() and (fw / arg).exists():
                argv[i] = str(fw / arg)
            break
    return int(flasher.main(argv) or 0)


def _folder(package: str) -> str:
    return {"rovnav-lab": "lab", "rovnav-gateway": "services/gateway"}.get(
        package, "services/" + package.removeprefix("rovnav-"))


def run_service(argv: list[str]) -> int:
    """``rovnav run SERVICE [args]``: exec ``python -m <module> <table args> <args>``."""
    parser = argparse.ArgumentParser(
        prog="rovnav run", description=HELP["run"],
        epilog="Arguments after SERVICE go to the service and override the table's defaults.")
    parser.add_argument("service", help=", ".join(s.name for s in table.SIMULATION))
    parser.add_argument("--hardware", action="store_true",
                        help="use the hardware variant's defaults (gateway, video)")
    parser.add_argument("--print", action="store_true", dest="dry_run",
                        help="print the command instead of running it")
    if not argv or argv[0] in ("-h", "--help"):
        parser.print_help()
        return 0 if argv else 2
    # Only flags before the service name are ours; everything after it is the service's.
    own = []
    while argv and argv[0].startswith("--") and argv[0] in ("--hardware", "--print"):
        own.append(argv.pop(0))
    if not argv:
        parser.error("SERVICE is required")
    opts = parser.parse_args(own + argv[:1])
    try:
        spec = table.lookup(opts.service, hardware=opts.hardware)
    except ConfigError as err:
        print(f"rovnav run: {err}", file=sys.stderr)
        return 2
    launch = table.resolve(spec, table.Target())
    cmd = launch.argv(sys.executable) + argv[1:]
    env = dict(os.environ)
    for key, value in launch.env:
        env.setdefault(key, value)  # the caller's CAN_* settings win over the simulator's
    if opts.dry_run:
        print(" ".join(f"{k}={v}" for k, v in launch.env), " ".join(cmd))
        return 0
    sys.stdout.flush()
    # exec: the service gets the terminal's signals and its exit code is ours.
    os.execve(sys.executable, cmd, env)
    return 1  # not reached


def compose_main(argv: list[str]) -> int:
    from rovnav_launcher import compose

    parser = argparse.ArgumentParser(prog="rovnav compose", description=HELP["compose"])
    parser.add_argument("--hardware", action="store_true", help="the hardware variant")
    parser.add_argument("--check", metavar="FILE", help="compare FILE with the table")
    opts = parser.parse_args(argv)
    if opts.check:
        import yaml

        with open(opts.check, encoding="utf-8") as f:
            problems = compose.check(yaml.safe_load(f), hardware=opts.hardware)
        for p in problems:
            print(f"{opts.check}: {p}")
        return 1 if problems else 0
    sys.stdout.write(compose.dump(hardware=opts.hardware))
    return 0


def versions() -> str:
    """``rovnav 0.1.0`` and, one a line, every installed rovnav distribution with its version."""
    lines = [f"rovnav {version.of('rovnav-launcher')}"]
    for dist in ("rovnav", *(f"rovnav-{name}" for name in DISTRIBUTIONS)):
        found = version.of(dist)
        if found != "unknown":
            lines.append(f"  {dist} {found}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rovnav", description="rovnav command line",
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="`rovnav COMMAND --help` shows each command's options.")
    parser.add_argument("--version", action="version", version=versions())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    up_cmd.add_arguments(sub.add_parser("up", help=HELP["up"], description=HELP["up"]))
    for name in ("run", "record", "replay", "replay-can", "mission", "lab", "navmodule",
                 "thrusters", "compose", "pki", "router", "health"):
        sub.add_parser(name, help=HELP[name], add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:2] == ["navmodule", "flash"]:
        return flash_main(argv[2:])
    if argv and argv[0] in DELEGATED:
        return delegate(argv[0], argv[1:])
    if argv and argv[0] == "run":
        return run_service(argv[1:])
    if argv and argv[0] == "compose":
        return compose_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "up":
        return up_cmd.run(args)
    parser.print_help()
    return 0 if not argv else 2
