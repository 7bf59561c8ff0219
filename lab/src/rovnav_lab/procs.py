"""Run rovnav services as child processes for benchmarks and whole-system tests."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Sequence


class ServiceProcess:
    """``python -m <module> <args>`` with its output captured to a log file."""

    def __init__(self, module: str, args: Sequence[str], log_path: str,
                 env: dict | None = None):
        self.module, self.args, self.log_path = module, list(args), log_path
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.proc: subprocess.Popen | None = None
        self._log = None

    def start(self) -> "ServiceProcess":
        self._log = open(self.log_path, "ab")
        self.proc = subprocess.Popen([sys.executable, "-m", self.module, *self.args],
                                     stdout=self._log, stderr=subprocess.STDOUT, env=self.env)
        return self

    @property
    def pid(self) -> int:
        return self.proc.pid if self.proc else -1

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def kill(self) -> None:
        """SIGKILL: the harshest way a service can die."""
        if self.alive():
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(5)

    def stop(self, timeout_s: float = 5.0) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        if self._log:
            self._log.close()
            self._log = None
        return self.proc.returncode


def wait_until(predicate, timeout_s: float, period_s: float = 0.05):
    """Poll ``predicate`` until it returns something truthy (returned) or time runs out (its
    last value is returned)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()
