"""Simulated aiding devices -> their drivers -> Zenoh, on loopback: the simulator serves a DVL A50
(TCP JSON) and an Underwater GPS (HTTP); the dvl and usbl services read them like the real ones."""

from __future__ import annotations

import itertools
import math
import threading

import pytest
from rovnav.keys import VehicleKeys
from rovnav.messages import DvlVelocity, UsblFix, decode
from rovnav.testing import free_ports, listening, wait_for
from system import ServiceProcess

pytestmark = pytest.mark.slow


def test_sim_devices_reach_zenoh_through_the_drivers(zenoh_router, session_factory, tmp_path):
    can, icb, camera, dvl_port, ugps_port = free_ports(5)
    common = ["--connect", zenoh_router]
    procs = [ServiceProcess("rovnav_sim", [
        *common, "--can-port", str(can), "--icb-port", str(icb), "--camera-port", str(camera),
        "--dvl-port", str(dvl_port), "--ugps-port", str(ugps_port), "--seed", "4",
        "--set", "dvl_enabled=true", "--set", "usbl_enabled=true", "--set", "start_z_m=5",
        "--set", "start_x_m=30", "--set", "start_y_m=40", "--set", "current_east_m_s=0.1",
        "--log-level", "WARNING"], str(tmp_path / "sim.log")).start()]
    got: dict[str, list] = {"dvl": [], "usbl": []}
    lock = threading.Lock()
    keys = VehicleKeys()
    session = session_factory()

    def on(kind, cls):
        def cb(sample):
            with lock:
                got[kind].append(decode(cls, sample.payload.to_bytes()))
        return cb

    subs = [session.declare_subscriber(keys.dvl_velocity, on("dvl", DvlVelocity)),
            session.declare_subscriber(keys.usbl_fix, on("usbl", UsblFix))]
    try:
        assert wait_for(lambda: listening(dvl_port) and listening(ugps_port), 30), \
            (tmp_path / "sim.log").read_text()
        procs.append(ServiceProcess("rovnav_dvl", [*common, "--host", "127.0.0.1", "--port",
                                                   str(dvl_port)], str(tmp_path / "dvl.log")).start())
        procs.append(ServiceProcess("rovnav_usbl", [*common, "--url", f"http://127.0.0.1:{ugps_port}",
                                                    "--latency-s", "0.65"],
                                    str(tmp_path / "usbl.log")).start())
        assert wait_for(lambda: len(got["usbl"]) >= 4 and len(got["dvl"]) >= 20, 40), \
            ({k: len(v) for k, v in got.items()}, (tmp_path / "dvl.log").read_text(),
             (tmp_path / "usbl.log").read_text())
        with lock:
            dvl, usbl = list(got["dvl"]), list(got["usbl"])
        valid = [m for m in dvl if m.valid]
        assert len(valid) >= 0.8 * len(dvl)
        for m in valid:
            # carried east by the current while heading north: starboard, about 0.1 m/s
            assert abs(m.vx_m_s) < 0.1 and -0.05 < m.vy_m_s < 0.2 and abs(m.vz_m_s) < 0.1
            assert m.altitude_m == pytest.approx(15.0, abs=1.0)
            assert 0.0 < m.t - m.measured_t < 1.0 and 0.0 < m.fom_m_s < 0.02
        assert [m.seq for m in dvl] == list(range(dvl[0].seq, dvl[0].seq + len(dvl)))
        for fix in usbl:
            # 50 m slant range: 1.5 m sigma; within an outlier's reach of the true position
            assert fix.valid and fix.sigma_m == pytest.approx(1.5, abs=0.1)
            assert math.hypot(fix.x_m - 30.0, fix.y_m - 40.0) < 27.0
            assert fix.measured_t < fix.t
        times = [f.t for f in usbl]
        assert all(0.5 < b - a < 2.6 for a, b in itertools.pairwise(times))  # ~1 Hz, 5 % lost
    finally:
        for s in subs:
            s.undeclare()
        for p in reversed(procs):
            p.stop()

