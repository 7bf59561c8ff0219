"""The estimator over Zenoh on loopback: states per sample, RPCs, thruster fallback, main()."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import (DvlVelocity, EstimatorState, ThrusterDemand, ThrustersWritten, UsblFix,
                             decode, encode)
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.service import EstimatorService, wire
from rovnav.testing import wait_for

KEYS = VehicleKeys("videoray")


@pytest.fixture
def running(session_factory, zenoh_router):
    """An estimator wired on its own session; yields (client session, states list, service)."""
    shell = ServiceShell("estimator", SessionOptions(connect=[zenoh_router]), session=session_factory())
    # the synthetic samples start at t = 0, not at the wall clock: no clock gate here
    service = wire(shell, Estimator(EstimatorParams(align_window_s=0.1)), max_clock_offset_s=None)
    client = session_factory()
    states: list[EstimatorState] = []
    sub = client.declare_subscriber(KEYS.estimator_state,
                                    lambda s: states.append(decode(EstimatorState, s.payload.to_bytes())))
    time.sleep(0.3)  # let the declarations reach the router
    yield client, states, service
    sub.undeclare()
    shell.close()


def publish(client, samples, period_s=0.0):
    pub = client.declare_publisher(KEYS.navmodule)
    for s in samples:
        pub.put(encode(s))
        if period_s:
            time.sleep(period_s)
    pub.undeclare()


def test_one_state_per_sample_and_garbage_dropped(running, rest_samples):
    client, states, service = running
    client.put(KEYS.navmodule, b"\xc1 not msgpack")
    publish(client, rest_samples(50, heading_deg=45.0))
    assert wait_for(lambda: len(states) >= 50)
    time.sleep(0.1)
    assert len(states) == 50
    last = states[-1]
    assert last.source_t == pytest.approx(0.49) and last.t == last.source_t
    assert [s.seq for s in states] == list(range(50))
    assert math.degrees(last.yaw_rad) == pytest.approx(45.0, abs=5.0)
    assert not last.calibrated


def test_params_rpc_validates(running):
    client, _, service = running
    before = rpc.call(client, KEYS.rpc("estimator", "params"))["params"]
    for bad in ({"q_diag": [0.01] * 5}, {"r_diag": [0.1, float("nan"), 0.1]}, {"bias_time_constant_s": -1.0},
                {"nope": 1}):
        reply = rpc.call(client, KEYS.rpc("estimator", "params"), bad)
        assert reply["ok"] is False and reply["error"]
    # repr: an unset origin is NaN, which == never matches
    assert repr(rpc.call(client, KEYS.rpc("estimator", "params"))["params"]) == repr(before)
    reply = rpc.call(client, KEYS.rpc("estimator", "params"), {"q_diag": 0.01, "surge_speed_m_s": 0.8})
    assert reply["ok"] and reply["params"]["q_diag"] == [0.01] * 6
    assert service.estimator.params.surge_speed_m_s == 0.8


def test_run_position_and_calibrate_rpcs(running, rest_samples):
    client, states, service = running
    key = KEYS.rpc("estimator", "calibrate")
    # Nothing arrives while collecting: a clear refusal.
    reply = rpc.call(client, key, {"duration_s": 0.1})
    assert reply["ok"] is False and "no usable" in reply["error"]
    assert rpc.call(client, key, {"duration_s": -1})["ok"] is False
    # A vehicle turning steadily during the collection is refused too.
    feeder = threading.Thread(target=publish, args=(client, rest_samples(60, gyro_body_rad_s=(0, 0, 0.4))),
                              kwargs={"period_s": 0.01})
    feeder.start()
    reply = rpc.call(client, key, {"duration_s": 0.4})
    feeder.join()
    assert reply["ok"] is False and "not at rest" in reply["error"]
    # At rest: accepted, calibrated from then on.
    feeder = threading.Thread(target=publish, args=(client, rest_samples(60, t0=10.0, heading_deg=90.0)),
                              kwargs={"period_s": 0.01})
    feeder.start()
    reply = rpc.call(client, key, {"duration_s": 0.4, "reset_position": True})
    feeder.join()
    assert reply["ok"], reply
    assert reply["samples"] > 10 and math.degrees(reply["yaw_rad"]) % 360 == pytest.approx(90.0, abs=2.0)
    assert wait_for(lambda: states and states[-1].calibrated)

    assert rpc.call(client, KEYS.rpc("estimator", "position"), {"x_m": 5.0, "y_m": "x"})["ok"] is False
    assert rpc.call(client, KEYS.rpc("estimator", "position"), {"x_m": 5.0, "y_m": 2.0})["ok"]
    assert service.estimator.position.x_m == 5.0

    assert rpc.call(client, KEYS.rpc("estimator", "run"), {"running": "no"})["ok"] is False
    assert rpc.call(client, KEYS.rpc("estimator", "run"), {"running": False}) == {"ok": True,
                                                                                   "running": False}
    n = len(states)
    publish(client, rest_samples(10, t0=20.0))
    time.sleep(0.3)
    assert len(states) == n  # a stopped estimator publishes nothing
    rpc.call(client, KEYS.rpc("estimator", "run"), {"running": True})
    publish(client, rest_samples(5, t0=30.0))
    assert wait_for(lambda: len(states) == n + 5)


def test_out_of_range_and_garbage_requests_change_nothing_over_the_wire(running):
    client, _states, service = running
    before = service.estimator.params_dict()
    for key, request, field in (("params", {"q_diag": 1e308}, "q_diag"),
                                ("position", {"x_m": 1e308, "y_m": 0.0}, "x_m"),
                                ("calibrate", {"garbage": [1, 2]}, "garbage")):
        reply = rpc.call(client, KEYS.rpc("estimator", key), request)
        assert reply["ok"] is False and field in reply["error"], reply
    assert repr(service.estimator.params_dict()) == repr(before) and service.feed.window is None
    assert (service.estimator.position.x_m, service.estimator.position.y_m) == (0.0, 0.0)
    assert repr(rpc.call(client, KEYS.rpc("estimator", "params"), {})["params"]) == repr(before)  # a read


def test_aiding_keys_reach_the_navigation_filter(running, rest_samples):
    client, states, service = running
    params = {"position": "model", "nav_q_position_m2_s": 100.0}
    assert rpc.call(client, KEYS.rpc("estimator", "params"), params)["ok"]
    publish(client, rest_samples(50))  # an uncertain filter: 100 m^2/s on the position
    assert wait_for(lambda: len(states) >= 50)
    t = states[-1].t
    # a fix by RPC now, then an acoustic fix measured 0.2 s earlier: both must survive the
    # re-run of the history
    fix = {"x_m": 3.0, "y_m": -2.0, "sigma_m": 5.0}
    assert rpc.call(client, KEYS.rpc("estimator", "position"), fix)["ok"]
    client.put(KEYS.usbl_fix, encode(UsblFix(t, 0, 3.0, -2.0, 1.0, 0.5, t - 0.2, True)))
    client.put(KEYS.dvl_velocity, encode(DvlVelocity(t, 0, 0.0, 0.0, 0.0, True, 0.01, 4.0, t)))
    client.put(KEYS.dvl_velocity, encode(DvlVelocity(t, 1, 0.0, 0.0, 0.0, False, 0.01, 0.0, t)))
    client.put(KEYS.usbl_fix, b"\xc1 garbage")
    counters = service.estimator.nav.counters
    assert wait_for(lambda: counters().get("dvl_invalid") == 1 and counters().get("dvl_used") == 1)
    assert counters()["usbl_used"] == 1
    reply = rpc.call(client, KEYS.rpc("estimator", "position"))
    assert reply["x_m"] == pytest.approx(3.0, abs=0.5) and reply["sigma_m"] < 5.0
    assert counters()["rpc_fix_used"] == 1


def test_calibrate_blocks_neither_samples_nor_other_rpcs(running, rest_samples):
    """A calibration collects for seconds in the shell's RPC pool: meanwhile states keep coming
    out for every sample, ``params`` answers and a second ``calibrate`` is refused at once
    (on Zenoh's callback thread it would wait behind the first)."""
    client, states, service = running
    result = {}
    calib = threading.Thread(target=lambda: result.update(
        rpc.call(client, KEYS.rpc("estimator", "calibrate"), {"duration_s": 2.0}, timeout_s=6.0)))
    calib.start()
    assert wait_for(lambda: service.feed.window is not None)  # collecting
    n = len(states)
    publish(client, rest_samples(30, t0=5.0), period_s=0.01)
    assert wait_for(lambda: len(states) >= n + 30, timeout_s=1.5)
    asked = time.monotonic()
    assert rpc.call(client, KEYS.rpc("estimator", "params"), timeout_s=1.0)["ok"]
    second = rpc.call(client, KEYS.rpc("estimator", "calibrate"), {"duration_s": 0.1}, timeout_s=1.0)
    answered_s = time.monotonic() - asked
    assert second["ok"] is False and "already running" in second["error"]
    assert calib.is_alive(), "the calibration should still be collecting"
    calib.join()
    assert result["ok"], result
    assert result["samples"] == 30
    print(f"params and a refused calibrate answered in {answered_s * 1000:.0f} ms during a 2 s "
          "calibration")


def test_gateway_thrusters_preferred_over_pilot():
    clock = [0.0]
    service = EstimatorService(Estimator(EstimatorParams()), publish=lambda s: None,
                               gateway_timeout_s=1.0, clock=lambda: clock[0])
    pilot = ThrusterDemand(t=0, seq=0, port=0.4, starboard=0.4, vertical=0.0)
    service.on_pilot_thrusters(pilot)  # no gateway yet: the pilot's demand is used
    assert service.estimator.speed_m_s == pytest.approx(0.4)
    service.on_gateway_thrusters(ThrustersWritten(t=0, seq=0, port=0.0, starboard=0.0, vertical=0.0,
                                                  lights=0.0, raw=b"\x00" * 8, reason="stale"))
    service.on_pilot_thrusters(pilot)  # gateway fresh: ignored
    assert service.estimator.speed_m_s == 0.0
    clock[0] = 2.0
    service.on_pilot_thrusters(pilot)  # gateway silent for 2 s: fall back
    assert service.estimator.speed_m_s == pytest.approx(0.4)


def test_main_runs_and_stops_on_sigterm(zenoh_router, session_factory):
    client = session_factory()
    alive = []
    sub = client.liveliness().declare_subscriber(KEYS.alive("estimator"),
                                                 lambda s: alive.append(str(s.kind)), history=True)
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_estimator", "--connect", zenoh_router,
                             "--set", "surge_speed_m_s=0.9"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env={**os.environ})
    try:
        assert wait_for(lambda: alive, timeout_s=8.0), "no liveliness token from the estimator"
        reply = rpc.call(client, KEYS.rpc("estimator", "params"), timeout_s=3.0)
        assert reply["params"]["surge_speed_m_s"] == 0.9
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=10)
        sub.undeclare()
    assert proc.returncode == 0, out.decode(errors="replace")


def test_main_refuses_bad_config():
    from rovnav_estimator.main import main
    assert main(["--set", "r_diag=0.1,0.1"]) == 2
    assert main(["--set", "bias_time_constant_s=nan"]) == 2
