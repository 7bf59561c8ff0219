"""Start the whole system with ``rovnav up`` on free loopback ports, for whole-system tests."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from rovnav_lab.procs import wait_until as wait  # noqa: F401  (re-exported for the tests)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class System:
    """``rovnav up`` as a child process; its output is kept in ``lines``."""

    def __init__(self, *extra: str, env: dict | None = None):
        self.router_port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.router_port}"
        self.http_port = free_port()
        self.args = ["--listen", self.endpoint, "--can-port", str(free_port()),
                     "--icb-port", str(free_port()), "--camera-port", str(free_port()),
                     "--http-port", str(self.http_port), *extra]
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.lines: list[str] = []
        self.proc: subprocess.Popen | None = None

    def start(self) -> "System":
        rovnav = Path(sys.executable).with_name("rovnav")
        self.proc = subprocess.Popen([str(rovnav), "up", *self.args], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, env=self.env,
                                     start_new_session=True)
        threading.Thread(target=self._pump, daemon=True).start()
        return self

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def service_pids(self) -> dict[str, int]:
        """PIDs of this system's service processes, by module (found through /proc)."""
        out = {}
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                cmd = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            args = [c.decode(errors="replace") for c in cmd if c]
            if "-m" in args and self.endpoint in args:
                module = args[args.index("-m") + 1]
                out[module] = int(entry)
        return out

    def log(self) -> str:
        return "\n".join(self.lines[-200:])

    def stop(self, timeout_s: float = 20.0) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        return self.proc.returncode

