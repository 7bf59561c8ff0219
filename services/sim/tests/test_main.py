"""The service end to end on a loopback Zenoh router: truth at 20 Hz, RPCs, token, shutdown."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import SimTruth, decode
from rovnav.testing import free_port


@pytest.fixture
def sim_process(zenoh_router, port):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "rovnav_sim", "--connect", zenoh_router, "--can-port", "0",
         "--icb-port", str(port), "--camera-port", str(free_port()), "--seed", "3",
         "--log-level", "WARNING"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    yield proc
    if proc.poll() is None:
        proc.kill()
        proc.wait(5)


def test_truth_rpcs_liveliness_and_clean_shutdown(sim_process, session_factory):
    session = session_factory()
    keys = VehicleKeys()
    got: list[SimTruth] = []
    lock = threading.Lock()

    def on_sample(sample):
        with lock:
            got.append(decode(SimTruth, sample.payload.to_bytes()))

    sub = session.declare_subscriber(keys.sim_truth, on_sample)
    try:
        end = time.monotonic() + 40.0  # a loaded machine starts a process slowly
        while time.monotonic() < end and len(got) < 25:
            time.sleep(0.05)
        assert len(got) >= 25, sim_process.stderr.read1().decode() if sim_process.poll() else ""
        with lock:
            first = got[-1]
        n0, t0 = len(got), time.monotonic()
        time.sleep(1.0)
        with lock:
            newer = got[n0:]
        window_s = time.monotonic() - t0
        # truth keeps coming in simulated-time order, never faster than its 20 Hz (a loaded
        # machine may make it slower: no lower bound on the rate)
        assert 1 <= len(newer) <= 20 * window_s + 2
        sim_t = [s.sim_t_s for s in newer]
        assert sim_t == sorted(sim_t) and len(set(sim_t)) == len(sim_t)
        assert first.z_m >= 0.0 and first.sim_t_s > 0.0 and first.extra == {}

        alive = list(session.liveliness().get(keys.alive("sim"), timeout=2.0))
        assert any(r.ok is not None for r in alive)

        reply = rpc.call(session, keys.rpc("sim", "environment"),
                         {"current_north_m_s": 0.3, "tether_length_m": 10.0})
        assert reply["ok"] and reply["environment"]["current_north_m_s"] == 0.3
        bad = rpc.call(session, keys.rpc("sim", "environment"), {"current_north_m_s": float("nan")})
        assert not bad["ok"] and "finite" in bad["error"]
        bad = rpc.call(session, keys.rpc("sim", "environment"), {"warp": 1})
        assert not bad["ok"] and "unknown" in bad["error"]
        assert rpc.call(session, keys.rpc("sim", "environment"))["environment"]["tether_length_m"] == 10.0

        assert rpc.call(session, keys.rpc("sim", "reset"), {"x_m": 5.0, "y_m": -3.0, "z_m": 2.0,
                                                            "yaw_rad": 1.0})["ok"]
        assert not rpc.call(session, keys.rpc("sim", "reset"), {"z_m": -4.0})["ok"]
        time.sleep(0.3)
        with lock:
            last = got[-1]
        assert last.x_m == pytest.approx(5.0, abs=0.5) and last.yaw_rad == pytest.approx(1.0, abs=0.01)
        assert last.current_north_m_s == 0.3

        fault = keys.rpc("sim", "fault")
        reply = rpc.call(session, fault, {"can_bad_frames": 2, "icb_garbage_bytes": 5})
        assert reply["ok"] and reply["injected"] == {"can_garbage_lines": 0, "can_bad_frames": 2,
                                                     "icb_garbage_bytes": 5}
        assert reply["receivers"] == {"can_adapters": 0, "icb": False}  # nobody connected
        for bad in ({"can_bad_frames": -1}, {"can_garbage_lines": 10001}, {"icb": 1}, {}):
            refused = rpc.call(session, fault, bad)
            assert not refused["ok"] and refused["error"], bad
    finally:
        sub.undeclare()
    sim_process.send_signal(signal.SIGINT)
    assert sim_process.wait(10) == 0


def test_bad_config_stops_startup_with_a_message(python_exe):
    out = subprocess.run([python_exe, "-m", "rovnav_sim", "--set", "navmodule_rate_hz=5000"],
                         capture_output=True, timeout=30)
    assert out.returncode == 2 and b"navmodule_rate_hz" in out.stderr
