"""MAVProxy, a ground station nobody here wrote, against the bridge: it loads a QGC WPL 110
waypoint file in lat/lon, switches to AUTO, sees every waypoint reached, and saves the mission
it downloads back."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pymap3d
from pymavlink import mavutil, mavwp
import pytest
from test_links import LAT0, LON0, Vehicle, free_udp_port

MAVPROXY = shutil.which("mavproxy.py") or str(Path(sys.executable).with_name("mavproxy.py"))

pytestmark = pytest.mark.skipif(not Path(MAVPROXY).exists(), reason="MAVProxy is not installed")


def wpl(points) -> str:
    """QGC WPL 110: index, current, frame, command, p1..p4, lat, lon, alt, autocontinue."""
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{LAT0:.8f}\t{LON0:.8f}\t0.000000\t1"]
    for i, (north, east, depth) in enumerate(points, start=1):
        lat, lon, _ = pymap3d.ned2geodetic(north, east, 0.0, LAT0, LON0, 0.0)
        lines.append(f"{i}\t0\t3\t16\t0\t1.5\t0\t0\t{lat:.8f}\t{lon:.8f}\t{-depth:.6f}\t1")
    return "\n".join(lines) + "\n"


class MavProxy:
    def __init__(self, master: str, workdir: Path, out: str):
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            [sys.executable, MAVPROXY, f"--master={master}", f"--out={out}", "--mav20",
             "--source-system=255",
             f"--state-basedir={workdir}", f"--logfile={workdir / 'mav.tlog'}",
             "--default-modules=wp,mode,cmdlong,log,link,signing,arm"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            cwd=workdir)
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self):
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def wait_for(self, text: str, timeout_s: float = 15.0, start: int = 0, whole: bool = False) -> int:
        """Index of the first line from ``start`` containing ``text`` (``whole``: the line is
        ``text`` after MAVProxy's ``MODE>`` prompt)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for i, line in enumerate(self.lines[start:], start):
                if (line.rpartition("> ")[2] == text) if whole else (text in line):
                    return i
            time.sleep(0.05)
        raise AssertionError(f"MAVProxy did not print {text!r}:\n" + "\n".join(self.lines[-40:]))

    def close(self):
        if self.proc.poll() is not None:
            return
        try:
            self.send("exit")
            self.proc.wait(5)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait(5)


def test_mavproxy_uploads_flies_and_downloads(zenoh_router, tmp_path):
    port = free_udp_port()
    vehicle = Vehicle(zenoh_router, f"udpin:127.0.0.1:{port}")
    points = [(15.0, 0.0, 1.0), (15.0, 10.0, 2.0), (0.0, 10.0, 1.5)]
    (tmp_path / "mission.txt").write_text(wpl(points))
    # MAVProxy forwards what it receives to --out, as it does for a second GCS: listen there
    out_port = free_udp_port()
    forwarded = mavutil.mavlink_connection(f"udpin:127.0.0.1:{out_port}")
    reached: list[int] = []
    listening = threading.Event()

    def listen():
        while not listening.is_set():
            m = forwarded.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.2)
            if m is not None:
                reached.append(m.seq)

    listener = threading.Thread(target=listen, daemon=True)
    listener.start()
    proxy = MavProxy(f"udpout:127.0.0.1:{port}", tmp_path, f"udpout:127.0.0.1:{out_port}")
    try:
        proxy.wait_for("Detected vehicle 1:1")
        proxy.send("wp load mission.txt")
        proxy.wait_for("Sent all 4 waypoints")
        proxy.wait_for("mission: 3 waypoints loaded")  # the bridge's STATUSTEXT after its ACK
        waypoints = vehicle.pilot.mission.as_dict()["waypoints"]
        got = [v for w in waypoints for v in (w["x_m"], w["y_m"], w["z_m"])]
        assert got == pytest.approx([v for p in points for v in p], abs=0.02)
        assert all(w["radius_m"] == pytest.approx(1.5) for w in waypoints)

        where = [0.0, 0.0, 0.0]
        stop = threading.Event()

        def estimator():  # the vehicle's state at 20 Hz, wherever the test puts it
            while not stop.is_set():
                vehicle.publish_state(*where)
                time.sleep(0.05)

        feeder = threading.Thread(target=estimator, daemon=True)
        feeder.start()
        mark = len(proxy.lines)
        proxy.send("arm throttle")  # MAVProxy's COMPONENT_ARM_DISARM; its heartbeats keep it armed
        proxy.wait_for("ARMED", start=mark)
        assert vehicle.pilot.arming.armed
        proxy.send("mode AUTO")
        proxy.wait_for("Mode AUTO", start=mark)
        for n, point in enumerate(points, start=1):
            proxy.wait_for(f"waypoint {n}", start=mark, whole=True)  # MAVProxy's word for MISSION_CURRENT
            where[:] = point  # arrive: the pilot decides that the waypoint is reached
        proxy.wait_for("holding", start=mark)  # the pilot holds after the last waypoint
        stop.set()
        feeder.join(2)

        proxy.send("wp save back.txt")
        proxy.wait_for("Saved 4 waypoints to back.txt")
        sent, back = mavwp.MAVWPLoader(), mavwp.MAVWPLoader()
        sent.load(str(tmp_path / "mission.txt"))
        back.load(str(tmp_path / "back.txt"))
        assert back.count() == sent.count() == 4
        for i in range(1, 4):  # MAVProxy saves lat/lon with 6 decimals (0.1 m)
            a, b = sent.wp(i), back.wp(i)
            fields = ("command", "frame", "param1", "param2", "z")
            assert [getattr(b, f) for f in fields] == [getattr(a, f) for f in fields]
            assert (b.x, b.y) == pytest.approx((a.x, a.y), abs=1e-6)
        assert reached == [1, 2, 3]
    finally:
        listening.set()
        listener.join(2)
        forwarded.close()
        proxy.close()
        vehicle.close()
