"""The one way a rovnav program starts, runs and ends, with the same exit codes everywhere.

=====  =====================================================================================
code   meaning
=====  =====================================================================================
0      clean stop: SIGINT/SIGTERM (also while still waiting for the router), or work done
1      runtime failure: a device, port or session failed, an RPC was refused or unanswered,
       anything unexpected (logged with its traceback)
2      bad usage or configuration: unknown flag, a value out of range, unreadable config
=====  =====================================================================================

A service is a :class:`Service`: its flags, a ``configure(args)`` that checks them and builds
what the service needs before it touches the network, and a ``run(shell, config)`` that blocks
until the shell's stop event is set (``shell.run_until_stopped()`` or a loop of its own; it
declares the liveliness token with ``shell.announce()`` once its RPCs are served)::

    SERVICE = Service("estimator", __doc__, add_arguments, configure, run)

    def main(argv=None) -> int:
        return run_service(SERVICE, argv)

Every program gets the Zenoh session flags (``--connect/--listen/--mode/--vehicle``,
``--zenoh-config FILE``, ``--cfg KEY:VALUE``: :mod:`rovnav.session`), ``--log-level``,
``--log-json`` (or ``ROVNAV_LOG_JSON=1``: :mod:`rovnav.logs`) and ``--version``. Errors and logs
go to stderr; only a program's results go to stdout.
A program that is not a service (a client command) uses :func:`run_program`.
"""

from __future__ import annotations

import argparse
import logging
import sys
import threading
from dataclasses import dataclass
from typing import Any, Callable

from rovnav import logs, version
from rovnav.errors import ConfigError, LinkError, RovnavError
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, options_from
from rovnav.signals import die_with_parent, set_on_stop_signals

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2

LOG_FORMAT = logs.TEXT_FORMAT


@dataclass(frozen=True)
class Service:
    """``name`` is the service's name in keys and liveliness (``estimator``, ``gateway``);
    ``configure`` raises ConfigError (or ValueError, or OSError for a file it cannot read) for
    bad flags and must not open devices or ports; ``run`` blocks until stopped and raises for a
    failure."""

    name: str
    description: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    configure: Callable[[argparse.Namespace], Any]
    run: Callable[[ServiceShell, Any], None]
    prog: str = ""  # default rovnav-<name>
    distribution: str | None = None  # whose version --version prints; default the prog


def add_log_args(parser: argparse.ArgumentParser, prog: str, distribution: str | None = None) -> None:
    """``--log-level``, ``--log-json`` and ``--version``: the flags every rovnav program has."""
    parser.add_argument("--log-level", default="INFO",
                        help="logging level: DEBUG, INFO, WARNING, ERROR (default INFO)")
    parser.add_argument("--log-json", action="store_true",
                        help=f"log one JSON object per line (also {logs.JSON_ENV}=1)")
    parser.add_argument("--version", action="version", version=version.line(prog, distribution))


def build_parser(prog: str, description: str,
                 add_arguments: Callable[[argparse.ArgumentParser], None],
                 distribution: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=description)
    add_arguments(parser)
    add_session_args(parser)
    add_log_args(parser, prog, distribution)
    return parser


def run_program(prog: str, parser: argparse.ArgumentParser,
                body: Callable[[argparse.Namespace], int | None],
                argv: list[str] | None = None) -> int:
    """Parse ``argv``, set up logging and run ``body(args)``, mapping how it ends to the exit
    codes above (ConfigError 2; other rovnav errors and OSError 1). ``body`` may return an exit
    code itself (None is 0). A child of ``rovnav up`` dies with it (:func:`die_with_parent`)."""
    die_with_parent()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 for bad usage, 0 for --help
        return EXIT_USAGE if exc.code not in (0, None) else EXIT_OK
    level = str(getattr(args, "log_level", "INFO")).upper()
    if not isinstance(logging.getLevelName(level), int):
        print(f"{prog}: --log-level must be DEBUG, INFO, WARNING or ERROR, got {level!r}",
              file=sys.stderr)
        return EXIT_USAGE
    logs.configure(level, logs.json_wanted(bool(getattr(args, "log_json", False))))
    log = logging.getLogger(f"rovnav.{prog}")
    try:
        code = body(args)
    except ConfigError as err:
        print(f"{prog}: {err}", file=sys.stderr)
        return EXIT_USAGE
    except (RovnavError, OSError) as err:
        print(f"{prog}: {err}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:  # a stop before the signal handlers were in place
        return EXIT_OK
    except Exception:  # noqa: BLE001 - one exit code for the unexpected, with the traceback
        log.exception("%s failed", prog)
        return EXIT_FAILURE
    return EXIT_OK if code is None else int(code)


def run_service(service: Service, argv: list[str] | None = None, prog: str | None = None) -> int:
    """Run ``service`` as a process: parse, configure (exit 2 on a bad value), open the shell
    (waits for the router; a stop meanwhile is a clean exit), run until stopped, close."""
    prog = prog or service.prog or f"rovnav-{service.name}"
    parser = build_parser(prog, service.description, service.add_arguments, service.distribution)

    def body(args: argparse.Namespace) -> int | None:
        try:
            config = service.configure(args)
        except ConfigError:
            raise
        except (ValueError, OSError) as err:  # before anything ran: a bad value or a missing
            raise ConfigError(str(err)) from err  # file is a configuration error
        opts = options_from(args)
        stop = threading.Event()  # a stop signal while the session still waits for its router
        set_on_stop_signals(stop)
        try:
            shell = ServiceShell(service.name, opts, announce=False)
        except LinkError:
            if stop.is_set():
                return EXIT_OK
            raise
        with shell:
            service.run(shell, config)
        return None

    return run_program(prog, parser, body, argv)
