"""Start the whole system with ``rovnav up`` on free loopback ports, for whole-system tests; or
just the simulator and the sensor gateway as processes, for tests of the chain between them."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

from rovnav_lab.procs import ServiceProcess, stop_process
from rovnav.testing import free_port, free_ports, listening, wait_for
from rovnav.testing import wait_for as wait  # noqa: F401 - the name older system tests import


def start_sim_and_gateway(router: str, log_dir: Path,
                          wait_icb: bool = False) -> tuple[int, list[ServiceProcess]]:
    """The simulator on free device ports, then, once its CAN port listens (and with
    ``wait_icb`` its ICB port too; 20 s at most), the sensor gateway on its CAN and RS-232
    ports; both connect to ``router`` and log to ``log_dir``/``sim.log``, ``gateway.log``.
    Returns the CAN port and ``[sim, gateway]``, for the caller to stop; on failure the
    simulator is stopped here."""
    can_port, icb_port, camera_port = free_ports(3)
    common = ["--connect", router]
    sim = ServiceProcess("rovnav_sim", [*common, "--can-port", str(can_port), "--icb-port",
                                        str(icb_port), "--camera-port", str(camera_port)],
                         str(log_dir / "sim.log")).start()
    try:
        assert wait_for(lambda: listening(can_port) and (not wait_icb or listening(icb_port)), 20), \
            (log_dir / "sim.log").read_text()
        gateway = ServiceProcess("rovnav_gateway", [
            *common, "--can-interface", "slcan", "--can-channel", f"socket://127.0.0.1:{can_port}",
            "--can-bitrate", "250000", "--can-option", "sleep_after_open=0",
            "--serial", f"socket://127.0.0.1:{icb_port}"], str(log_dir / "gateway.log")).start()
    except BaseException:
        sim.stop()
        raise
    return can_port, [sim, gateway]


class System:
    """``rovnav up`` as a child process; its output is kept in ``lines``."""

    def __init__(self, *extra: str, env: dict | None = None):
        self.router_port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.router_port}"
        self.http_port = free_port()
        self.args = ["--listen", self.endpoint, "--can-port", str(free_port()),
                     "--icb-port", str(free_port()), "--camera-port", str(free_port()),
                     "--http-port", str(self.http_port),
                     # the MAVLink bridge sends to a port of its own, not QGC's 14550
                     "--gcs", f"udpout:127.0.0.1:{free_port()}", *extra]
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.lines: list[str] = []
        self.proc: subprocess.Popen | None = None

    def start(self) -> System:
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
        # the launcher leads its own session: a kill takes its services down with it
        return stop_process(self.proc, timeout_s, kill_group=True)

