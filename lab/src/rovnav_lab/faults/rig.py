"""A whole system under ``rovnav up`` on free loopback ports, and a client that watches it.

The client is plain zenoh plus msgpack: it keeps the latest sample of each watched key, the
arrival times (for gaps) and, for ``sim/truth``, every distinct command the ICB applied.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path

import msgpack
import zenoh

from rovnav.keys import VehicleKeys
from rovnav.operator import Heartbeat
from rovnav.testing import free_port, wait_for
from rovnav_lab.procs import stop_process

VEHICLE = "videoray"
WATCHED = ("estimator/state", "pilot/status", "sim/truth", "gateway/thrusters", "gateway/icb",
           "gateway/navmodule", "pilot/thrusters")


def rovnav_cmd() -> str:
    return str(Path(sys.executable).with_name("rovnav"))


class Watch:
    """Latest samples, arrival times and applied ICB commands of one vehicle."""

    def __init__(self, endpoint: str, keep: int = 20000, tls: dict | None = None):
        conf = {"mode": "client", "connect": {"endpoints": [endpoint]},
                "scouting": {"multicast": {"enabled": False}}}
        if tls:
            conf["transport"] = {"link": {"tls": tls}}
        self.session = zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))
        self.prefix = f"rov/{VEHICLE}"
        self.lock = threading.Lock()
        self.latest: dict[str, dict] = {}
        self.arrivals: dict[str, deque] = {k: deque(maxlen=keep) for k in WATCHED}
        # (arrival monotonic, truth t, thrusters dict, icb_command_t, icb_command_hex)
        self.truths: deque = deque(maxlen=keep)
        # pilot/thrusters demands: (pilot's wall t, port, starboard, vertical, lights)
        self.demands: deque = deque(maxlen=keep)
        self.subs = [self.session.declare_subscriber(f"{self.prefix}/{k}", self._on(k))
                     for k in WATCHED]
        # the table commands the vehicle as an operator does: without heartbeats the pilot
        # disarms after its operator timeout (ArduSub's FS_GCS)
        self.heartbeat = Heartbeat(self.session, VehicleKeys(VEHICLE), "faults").start()

    def _on(self, suffix: str):
        def cb(sample) -> None:
            try:
                value = msgpack.unpackb(sample.payload.to_bytes(), raw=False)
            except Exception:  # noqa: BLE001 - a foreign payload is not ours to crash on
                return
            now = time.monotonic()
            with self.lock:
                self.latest[suffix] = value
                self.arrivals[suffix].append(now)
                if suffix == "sim/truth":
                    self.truths.append((now, value.get("t", 0.0), value.get("thrusters", {}),
                                        value.get("icb_command_t", 0.0),
                                        value.get("icb_command_hex", "")))
                elif suffix == "pilot/thrusters":
                    self.demands.append(tuple(value.get(k, 0.0) for k in (
                        "t", "port", "starboard", "vertical", "lights")))
        return cb

    def get(self, suffix: str) -> dict:
        with self.lock:
            return dict(self.latest.get(suffix) or {})

    def age_s(self, suffix: str) -> float:
        with self.lock:
            times = self.arrivals[suffix]
            return time.monotonic() - times[-1] if times else float("inf")

    def max_gap_s(self, suffix: str, since: float, until: float | None = None,
                  edges: bool = True) -> float:
        """Longest interval without a sample of ``suffix`` between monotonic ``since`` and
        ``until`` (now); with ``edges`` the stretches before the first and after the last
        sample count too."""
        until = time.monotonic() if until is None else until
        with self.lock:
            times = [t for t in self.arrivals[suffix] if since <= t <= until]
        points = [since, *times, until] if edges else times
        if len(points) < 2:
            return until - since
        return max(b - a for a, b in zip(points, points[1:]))

    def truths_since(self, since: float) -> list[tuple]:
        with self.lock:
            return [r for r in self.truths if r[0] >= since]

    def thrusting(self) -> bool:
        th = self.get("sim/truth").get("thrusters", {})
        return sum(abs(v) for v in th.values()) > 0.1 and self.age_s("sim/truth") < 0.3

    def rpc(self, service: str, name: str, request: dict | None = None,
            timeout_s: float = 5.0, raw: bytes | None = None) -> dict | None:
        """The first reply map, or None when nobody answered in ``timeout_s``."""
        kwargs: dict = {"timeout": timeout_s}
        if raw is not None:
            kwargs["payload"] = raw
        elif request is not None:
            kwargs["payload"] = msgpack.packb(request, use_bin_type=True)
        for reply in self.session.get(f"{self.prefix}/@rpc/{service}/{name}", **kwargs):
            if reply.ok is None:
                continue
            data = reply.ok.payload.to_bytes()
            try:
                return json.loads(data) if data[:1] == b"{" else msgpack.unpackb(data, raw=False)
            except Exception as err:  # noqa: BLE001 - an undecodable reply is a finding
                return {"ok": None, "error": f"undecodable reply: {err}"}
        return None

    def alive(self) -> set[str]:
        replies = self.session.liveliness().get(f"{self.prefix}/@alive/*", timeout=2.0)
        return {str(r.ok.key_expr).rsplit("/", 1)[-1] for r in replies if r.ok}

    def close(self) -> None:
        self.heartbeat.stop()
        for s in self.subs:
            s.undeclare()
        self.session.close()


def is_neutral(thrusters: dict) -> bool:
    return bool(thrusters) and all(abs(thrusters.get(k, 0.0)) < 1e-6
                                   for k in ("port", "starboard", "vertical"))


class Up:
    """``rovnav up`` on free ports as a child in its own session; output kept in ``lines``."""

    def __init__(self, *extra: str, endpoint: str | None = None):
        self.endpoint = endpoint or f"tcp/127.0.0.1:{free_port()}"
        ports = {k: free_port() for k in ("can", "icb", "camera", "dvl", "ugps", "overhead",
                                           "http")}
        self.args = ["--listen", self.endpoint, "--seed", "3",
                     "--can-port", str(ports["can"]), "--icb-port", str(ports["icb"]),
                     "--camera-port", str(ports["camera"]), "--dvl-port", str(ports["dvl"]),
                     "--ugps-port", str(ports["ugps"]), "--overhead-port", str(ports["overhead"]),
                     "--http-port", str(ports["http"]),
                     "--gcs", f"udpout:127.0.0.1:{free_port()}", *extra]
        self.lines: deque = deque(maxlen=5000)
        self.proc: subprocess.Popen | None = None

    def start(self) -> Up:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen([rovnav_cmd(), "up", *self.args], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, env=env,
                                     start_new_session=True)
        threading.Thread(target=self._pump, daemon=True).start()
        return self

    def _pump(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def service_pids(self) -> dict[str, int]:
        """PIDs of this system's services by module (``rovnav_pilot``), found through /proc."""
        return pids_connected_to(self.endpoint)

    def stop(self, timeout_s: float = 20.0) -> None:
        if self.proc is not None:
            stop_process(self.proc, timeout_s, kill_group=True)
        for pid in pids_connected_to(self.endpoint).values():  # orphans of a killed launcher
            kill_quietly(pid)


def pids_connected_to(endpoint: str) -> dict[str, int]:
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        args = [c.decode(errors="replace") for c in cmd if c]
        if "-m" in args and endpoint in args:
            out[args[args.index("-m") + 1]] = int(entry)
    return out


def rss_kib(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def kill_quietly(pid: int, sig: int = 9) -> None:
    try:
        os.kill(pid, 18)  # SIGCONT first: never leave a stopped process behind
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


def connect(endpoint: str, timeout_s: float = 30.0) -> Watch:
    def attempt() -> Watch | None:
        try:
            return Watch(endpoint)
        except Exception:  # noqa: BLE001 - the router is not listening yet
            return None
    watch = wait_for(attempt, timeout_s, period_s=0.5)
    if watch is None:
        raise RuntimeError(f"no router at {endpoint}")
    return watch


def long_mission() -> dict:
    return {"name": "faults-long", "waypoints": [
        {"x_m": 30.0, "y_m": 0.0, "z_m": 0.5, "radius_m": 0.5}]}


def square_mission(side_m: float = 1.5) -> dict:
    pts = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    return {"name": "faults-square", "waypoints": [
        {"x_m": x, "y_m": y, "z_m": 0.3, "radius_m": 0.5} for x, y in pts]}


def fly(watch: Watch, mission: dict, timeout_s: float = 30.0) -> bool:
    """Load ``mission``, arm (heartbeats run from the watch), AUTO; True once
    AUTO was accepted."""
    def accepted() -> bool:
        if not (watch.rpc("pilot", "mission", mission) or {}).get("ok"):
            return False
        # the pre-arm checks pass once the pilot has read the gateway's status (1/s)
        if not (watch.rpc("pilot", "arm", {"operator": "faults"}, timeout_s=2.0) or {}).get("ok"):
            return False
        return bool((watch.rpc("pilot", "mode", {"mode": "auto"}) or {}).get("ok"))
    if not wait_for(accepted, timeout_s, period_s=0.5):
        return False
    # the status published before AUTO may still say the previous mission was complete
    return bool(wait_for(lambda: watch.get("pilot/status").get("mode") == "auto"
                         and not watch.get("pilot/status").get("mission_complete"), 5.0))


def start_system(*extra: str, timeout_s: float = 90.0) -> tuple[Up, Watch]:
    """``rovnav up`` (console, MAVLink, video included unless ``--without``) with states
    flowing; stopped again on failure."""
    up = Up(*extra).start()
    try:
        try:
            watch = connect(up.endpoint)
        except RuntimeError as err:
            raise RuntimeError(f"{err}:\n" + "\n".join(list(up.lines)[-20:])) from err
        if not wait_for(lambda: watch.age_s("estimator/state") < 0.5
                        and watch.age_s("sim/truth") < 0.5, timeout_s, period_s=0.2):
            watch.close()
            raise RuntimeError("states never flowed:\n" + "\n".join(list(up.lines)[-40:]))
        return up, watch
    except BaseException:
        up.stop()
        raise
