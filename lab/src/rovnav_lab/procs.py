"""Run rovnav services as child processes for benchmarks and whole-system tests."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from typing import IO, Sequence

from rovnav.testing import wait_for as wait_until  # noqa: F401 - the name older tests import


class ServiceProcess:
    """``python -m <module> <args>`` with its output captured to a log file."""

    def __init__(self, module: str, args: Sequence[str], log_path: str,
                 env: dict | None = None):
        self.module, self.args, self.log_path = module, list(args), log_path
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.proc: subprocess.Popen | None = None
        self._log: IO[bytes] | None = None

    def start(self) -> ServiceProcess:
        self._log = open(self.log_path, "ab")  # noqa: SIM115 - closed in stop()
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
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(5)

    def stop(self, timeout_s: float = 5.0) -> int | None:
        if self.proc is None:
            return None
        returncode = stop_process(self.proc, timeout_s)
        if self._log:
            self._log.close()
            self._log = None
        return returncode


def stop_process(proc: subprocess.Popen, timeout_s: float, kill_group: bool = False) -> int | None:
    """Stop ``proc`` as a user would: SIGINT, up to ``timeout_s`` for it to exit, then SIGKILL
    (to its whole process group with ``kill_group``: ``proc`` must lead its own session, as with
    ``start_new_session=True``) and up to 5 s more. Returns its exit code (None if it is still
    running then); a process that has already exited is left alone."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            if kill_group:
                os.killpg(proc.pid, signal.SIGKILL)
            else:
                proc.kill()
            proc.wait(5)
    return proc.returncode
