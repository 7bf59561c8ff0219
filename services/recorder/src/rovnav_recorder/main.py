"""``python -m rovnav_recorder FILE`` (the recorder service), ``rovnav record`` and
``rovnav replay``."""

from __future__ import annotations

import argparse
import logging
import threading
import time

from rovnav.errors import ConfigError, LinkError, MessageError
from rovnav.keys import ALL_SAMPLES
from rovnav.service import ServiceShell
from rovnav.session import add_session_args, open_session, options_from
from rovnav.signals import set_on_stop_signals
from rovnav_recorder.shell import Recorder, replay

log = logging.getLogger("rovnav.recorder")


def _record_parser(prog: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description="Record rov/** samples into MCAP.")
    p.add_argument("file", metavar="FILE.mcap", help="output file (overwritten)")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument("--key", default=ALL_SAMPLES, help=f"key expression (default {ALL_SAMPLES})")
    add_session_args(p)
    return p


def record_main(argv: list[str] | None = None, prog: str = "rovnav record") -> int:
    """Record until SIGINT/SIGTERM or ``--duration``; holds the ``recorder`` liveliness token."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    args = _record_parser(prog).parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        print(f"{prog}: --duration must be > 0 s, got {args.duration}")
        return 2
    try:
        opts = options_from(args)
        shell = ServiceShell("recorder", opts)
    except (ConfigError, LinkError) as err:
        print(f"{prog}: {err}")
        return 2
    try:
        recorder = Recorder(shell.session, args.file, args.key)
    except OSError as err:
        shell.close()
        print(f"{prog}: cannot write {args.file}: {err}")
        return 1
    log.info("recording %s into %s", args.key, args.file)
    set_on_stop_signals(shell.stop_event)
    deadline = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not shell.stop_event.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                break
            shell.stop_event.wait(0.05 if deadline is None else
                                  max(0.0, min(0.05, deadline - time.monotonic())))
    finally:
        recorder.close()
        shell.close()
    log.info("recorded %d samples into %s", recorder.messages, args.file)
    return 0


def main(argv: list[str] | None = None) -> int:
    """The recorder service, as started by ``rovnav up --record FILE``."""
    return record_main(argv, prog="python -m rovnav_recorder")


def replay_main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(prog="rovnav replay",
                                description="Publish a recording again with its original timing.")
    p.add_argument("file", metavar="FILE.mcap")
    p.add_argument("--speed", type=float, default=1.0, help="time scale (2 = twice as fast)")
    p.add_argument("--loop", action="store_true", help="start again at the end")
    add_session_args(p)
    args = p.parse_args(argv)
    stop = threading.Event()
    try:
        opts = options_from(args)
        session = open_session(opts)
    except (ConfigError, LinkError) as err:
        print(f"rovnav replay: {err}")
        return 2
    set_on_stop_signals(stop)
    try:
        count = replay(session, args.file, speed=args.speed, loop=args.loop, stop=stop)
    except (ConfigError, MessageError, OSError) as err:
        print(f"rovnav replay: {err}")
        return 1
    finally:
        session.close()
    log.info("replayed %d samples from %s", count, args.file)
    return 0
