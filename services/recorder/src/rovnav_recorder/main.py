"""``python -m rovnav_recorder FILE`` (the recorder service), ``rovnav record`` and
``rovnav replay``."""

from __future__ import annotations

import argparse
import logging
import sys
import threading
import time
from pathlib import Path

from rovnav.errors import ConfigError, MessageError
from rovnav.keys import ALL_SAMPLES
from rovnav.runner import Service, build_parser, run_program, run_service
from rovnav.service import ServiceShell
from rovnav.session import open_session, options_from
from rovnav.signals import set_on_stop_signals
from rovnav_recorder.recording import RecordingSwitch
from rovnav_recorder.recover import recover
from rovnav_recorder.shell import Recorder, replay

log = logging.getLogger("rovnav.recorder")


def _record_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.mcap", help="output file (overwritten)")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument("--key", default=ALL_SAMPLES, help=f"key expression (default {ALL_SAMPLES})")
    p.add_argument("--paused", action="store_true",
                   help="start without recording: wait for the recording RPC (the console's Record)")


def _configure(args: argparse.Namespace) -> argparse.Namespace:
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration must be > 0 s, got {args.duration}")
    return args


def _record(shell: ServiceShell, args: argparse.Namespace) -> None:
    """Record until SIGINT/SIGTERM or ``--duration``; holds the ``recorder`` liveliness token and
    serves the ``recording`` RPC (start/stop while running)."""
    key = args.key

    def open_recorder(path: Path) -> Recorder:
        recorder = Recorder(shell.session, path, key)
        log.info("recording %s into %s", key, path)
        return recorder

    switch = RecordingSwitch(args.file, open_recorder)
    if not args.paused:
        try:
            switch.start()
        except OSError as err:
            raise OSError(f"cannot write {args.file}: {err}") from err
    shell.rpc("recording", switch.handle)
    shell.announce()
    deadline = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not shell.stop_event.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                break
            shell.stop_event.wait(0.05 if deadline is None else
                                  max(0.0, min(0.05, deadline - time.monotonic())))
    finally:
        recorder = switch.recorder
        switch.stop()
    if recorder is not None:
        log.info("recorded %d samples into %s", getattr(recorder, "messages", 0), switch.path)


SERVICE = Service("recorder", "Record rov/** samples into MCAP.", _record_arguments, _configure,
                  _record, prog="python -m rovnav_recorder", distribution="rovnav-recorder")


def record_main(argv: list[str] | None = None, prog: str = "rovnav record") -> int:
    args = list(argv) if argv is not None else None
    if args is not None and "--recover" in args:
        return recover_main(args, prog)
    return run_service(SERVICE, argv, prog=prog)


def _recover_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--recover", metavar="FILE.mcap", required=True,
                   help="rewrite a cut-off recording (e.g. after a crash) as a complete MCAP")
    p.add_argument("--out", metavar="OUT.mcap", help="write there instead of over FILE")


def recover_main(argv: list[str], prog: str = "rovnav record") -> int:
    """``rovnav record --recover FILE [--out OUT]``: exit 0 recovered (or already complete),
    1 nothing readable in FILE, 2 bad usage."""
    parser = argparse.ArgumentParser(prog=f"{prog} --recover",
                                     description="Rewrite a cut-off recording as complete MCAP.")
    _recover_arguments(parser)
    args = parser.parse_args(argv)
    try:
        result = recover(args.recover, args.out)
    except (MessageError, OSError) as err:
        print(f"{prog}: {err}", file=sys.stderr)
        return 1
    state = "was complete" if result.complete else f"was cut off ({result.problem})"
    print(f"{args.out or args.recover}: {result.messages} messages on {result.channels} "
          f"channels; the input {state}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """The recorder service, as started by ``rovnav up --record FILE``."""
    return run_service(SERVICE, argv)


def _replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.mcap")
    p.add_argument("--speed", type=float, default=1.0, help="time scale (2 = twice as fast)")
    p.add_argument("--loop", action="store_true", help="start again at the end")


def replay_main(argv: list[str] | None = None) -> int:
    prog = "rovnav replay"
    parser = build_parser(prog, "Publish a recording again with its original timing.",
                          _replay_arguments)

    def body(args: argparse.Namespace) -> None:
        stop = threading.Event()
        session = open_session(options_from(args))
        set_on_stop_signals(stop)
        try:
            count = replay(session, args.file, speed=args.speed, loop=args.loop, stop=stop)
        finally:
            session.close()
        log.info("replayed %d samples from %s", count, args.file)

    return run_program(prog, parser, body, argv)
