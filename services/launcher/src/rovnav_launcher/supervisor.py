"""Run child processes with prefixed logs, restart them on a crash, stop them in order.

The supervisor is driven by :meth:`Supervisor.poll` from one thread (the launcher's main loop);
only the log pumps run on their own threads, and they only copy lines.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, TextIO, cast

from rovnav import logs
from rovnav.signals import PARENT_ENV
from rovnav_launcher.backoff import Backoff
from rovnav_launcher.services import Launch
from rovnav_launcher.watchdog import NotifyWatchdog


class PrefixedLog:
    """Writes each child's lines as ``[name] line`` to ``out``, one whole line at a time,
    flushed at once; the launcher's own lines (``name`` ``rovnav``) in the one log format of
    :mod:`rovnav.logs`. With ``as_json`` every line is one JSON object with ``service``: a
    child's JSON log line passes through with it added, any other line is wrapped."""

    def __init__(self, out: TextIO, as_json: bool = False):
        self._out = out
        self._lock = threading.Lock()
        self.as_json = as_json
        self._text = logging.Formatter(logs.TEXT_FORMAT)
        self._json = logs.JsonFormatter()

    def _format(self, name: str, text: str) -> str:
        own = name == "rovnav"
        if self.as_json:
            if not own and text.startswith("{"):
                try:
                    obj = json.loads(text)
                except ValueError:
                    obj = None
                if isinstance(obj, dict):
                    return json.dumps({"service": name, **obj})
            record = logging.makeLogRecord({"name": "rovnav.launcher" if own else f"rovnav.{name}",
                                            "levelname": "INFO", "msg": text})
            return json.dumps({"service": name, **json.loads(self._json.format(record))})
        if own:
            record = logging.makeLogRecord({"name": "rovnav.launcher", "levelname": "INFO", "msg": text})
            return f"[rovnav] {self._text.format(record)}"
        return f"[{name}] {text}"

    def line(self, name: str, text: str) -> None:
        out = self._format(name, text.rstrip())
        with self._lock:
            self._out.write(out + "\n")
            self._out.flush()

    def pump(self, name: str, stream: TextIO) -> threading.Thread:
        def run() -> None:
            for raw in stream:
                self.line(name, raw)
            stream.close()

        thread = threading.Thread(target=run, name=f"log-{name}", daemon=True)
        thread.start()
        return thread


@dataclass
class Child:
    launch: Launch
    process: subprocess.Popen | None = None
    started_at: float = 0.0
    restart_at: float | None = None
    restarts: int = 0
    backoff: Backoff = field(default_factory=Backoff)
    pump: threading.Thread | None = None
    watchdog: NotifyWatchdog | None = None


def port_open(port: int, host: str = "127.0.0.1", timeout_s: float = 0.2) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


class Supervisor:
    """Starts ``launches`` in order; ``session_args`` are appended to every command line."""

    def __init__(self, launches: list[Launch], session_args: list[str], log: PrefixedLog,
                 python: str = sys.executable, ready_timeout_s: float = 10.0,
                 backoff: Callable[[], Backoff] = Backoff,
                 clock: Callable[[], float] = time.monotonic):
        self.children = [Child(launch, backoff=backoff()) for launch in launches]
        for child in self.children:
            child.backoff.at_once = child.launch.restart_at_once
            if child.launch.watchdog_s > 0:
                child.watchdog = NotifyWatchdog(child.launch.name, child.launch.watchdog_s)
        self.session_args = list(session_args)
        self.log = log
        self.python = python
        self.ready_timeout_s = ready_timeout_s
        self.clock = clock
        self.stopping = False

    # --- start -------------------------------------------------------------------------------
    def command(self, launch: Launch) -> list[str]:
        return launch.argv(self.python) + self.session_args

    def environment(self, launch: Launch) -> dict[str, str]:
        env = dict(os.environ)
        for name in ("NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID"):
            env.pop(name, None)  # the launcher's own, when systemd runs it, are not the child's
        env.update(dict(launch.env))
        watchdog = next((c.watchdog for c in self.children if c.launch is launch), None)
        if watchdog is not None:
            env.update(watchdog.environment())
        env["PYTHONUNBUFFERED"] = "1"  # children's lines reach the prefixed log at once
        env[PARENT_ENV] = str(os.getpid())  # children die with the launcher (PR_SET_PDEATHSIG)
        return env

    def _spawn(self, child: Child) -> None:
        launch = child.launch
        child.process = subprocess.Popen(
            self.command(launch), env=self.environment(launch), stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
            errors="replace")
        child.started_at = self.clock()
        child.restart_at = None
        if child.watchdog is not None:
            child.watchdog.restarted()
        child.pump = self.log.pump(launch.name, cast(TextIO, child.process.stdout))  # stdout=PIPE
        self.log.line("rovnav", f"started {launch.name} (pid {child.process.pid})")

    def _wait_ready(self, child: Child, stop: threading.Event) -> None:
        """Wait until the child's listening ports accept, so dependents find them."""
        deadline = self.clock() + self.ready_timeout_s
        pending = list(child.launch.ports)
        while pending and self.clock() < deadline and not stop.is_set():
            if child.process is not None and child.process.poll() is not None:
                return
            pending = [p for p in pending if not port_open(p)]
            if pending:
                stop.wait(0.05)
        if pending and not stop.is_set():
            self.log.line("rovnav", f"{child.launch.name}: ports {pending} not open after "
                          f"{self.ready_timeout_s:.0f} s; starting the rest anyway")

    def start_all(self, stop: threading.Event) -> None:
        names = {c.launch.name for c in self.children}
        for child in self.children:
            if stop.is_set():
                return
            self._spawn(child)
            dependents = any(child.launch.name in c.launch.depends_on for c in self.children)
            if dependents and child.launch.ports and child.launch.name in names:
                self._wait_ready(child, stop)

    # --- supervise ---------------------------------------------------------------------------
    def poll(self) -> None:
        """Restart children that exited, after their backoff delay."""
        if self.stopping:
            return
        now = self.clock()
        for child in self.children:
            proc = child.process
            if child.restart_at is not None:
                if now >= child.restart_at:
                    child.restarts += 1
                    self._spawn(child)
                continue
            if proc is not None and proc.poll() is None and child.watchdog is not None:
                self._check_watchdog(child, proc, now)
            if proc is None or proc.poll() is None:
                continue
            delay = child.backoff.next_delay_s(now - child.started_at)
            child.restart_at = now + delay
            self.log.line("rovnav", f"{child.launch.name} exited with code {proc.returncode}; "
                          f"restarting in {delay:.1f} s")
            if delay == 0.0:  # at once, not at the next poll
                child.restarts += 1
                self._spawn(child)

    def _check_watchdog(self, child: Child, proc: subprocess.Popen, now: float) -> None:
        """Kill a child whose watchdog pings stopped (frozen or hung); the exit is then
        handled as a crash: restarted at once while its restarts at once last."""
        watchdog = child.watchdog
        if watchdog is None:
            return
        watchdog.drain(now)
        if not watchdog.expired(now):
            return
        watchdog.expiries += 1
        watchdog.restarted()
        self.log.line("rovnav", f"{child.launch.name}: no watchdog ping for "
                      f"{now - watchdog.last_ping_s:.1f} s (frozen or hung); killing it")
        proc.kill()  # SIGKILL also ends a stopped process
        try:
            proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            pass

    # --- stop --------------------------------------------------------------------------------
    def stop_all(self, timeout_s: float = 5.0) -> None:
        """SIGINT everyone (dependents first), then SIGTERM, then SIGKILL after ``timeout_s``."""
        self.stopping = True
        running = [(c, c.process) for c in reversed(self.children)
                   if c.process is not None and c.process.poll() is None]
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            for _, proc in running:
                if proc.poll() is None:
                    try:
                        proc.send_signal(sig)
                    except ProcessLookupError:
                        pass
            deadline = self.clock() + timeout_s
            while self.clock() < deadline and any(p.poll() is None for _, p in running):
                time.sleep(0.02)
            running = [(c, p) for c, p in running if p.poll() is None]
            if not running:
                break
            names = ", ".join(c.launch.name for c, _ in running)
            self.log.line("rovnav", f"still running after {sig.name}: {names}")
        for child in self.children:
            if child.watchdog is not None:
                child.watchdog.close()
            if child.pump is not None:
                child.pump.join(timeout=1.0)
            if child.process is not None:
                self.log.line("rovnav", f"{child.launch.name} stopped "
                              f"(code {child.process.returncode})")
