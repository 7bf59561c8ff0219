"""The whole system under ``rovnav up``, driven by a client that knows only docs/api.md."""

from __future__ import annotations

import math
import os
import signal
import time

import pytest

from apiclient import ApiClient
from system import System
from rovnav.testing import wait_for

pytestmark = pytest.mark.slow

SERVICES = {"sim", "gateway", "estimator", "pilot"}


@pytest.fixture(scope="module")
def system():
    sysm = System("--without", "video,console", "--seed", "3").start()
    client = None
    try:
        client = wait_for(lambda: _try_client(sysm.endpoint), 30)
        assert client is not None, sysm.log()
        client.watch("estimator/state", "pilot/status", "sim/truth", "gateway/thrusters",
                     "gateway/navmodule")
        assert wait_for(lambda: SERVICES <= client.alive(), 60), sysm.log()
        assert wait_for(lambda: client.age_s("estimator/state") < 0.5, 30), sysm.log()
        assert client.arm()["ok"], (client.arm(timeout_s=0), sysm.log())
        yield sysm, client
    finally:
        if client is not None:
            client.close()
        rc = sysm.stop()
        assert rc == 0, sysm.log()


def _try_client(endpoint):
    try:
        return ApiClient(endpoint)
    except Exception:  # noqa: BLE001 - the router is not listening yet
        return None


def _mode_or_none(client):
    try:
        return client.rpc("pilot", "mode", timeout_s=1.0).get("mode")
    except TimeoutError:
        return None


def _mission(name, *points, radius_m=0.5):
    return {"name": name, "waypoints": [{"x_m": x, "y_m": y, "z_m": z, "radius_m": radius_m}
                                        for x, y, z in points]}


BAD_MISSIONS = [
    ({"name": "empty", "waypoints": []}, "waypoint"),
    (_mission("nan", (1.0, math.nan, 0.3)), "finite"),
    ({"name": "text", "waypoints": [{"x_m": "north", "y_m": 0, "z_m": 0.3, "radius_m": 0.5}]}, "number"),
    (_mission("neg", (1.0, 0.0, 0.3), radius_m=-1.0), "radius"),
    (_mission("deep", (1.0, 0.0, 60.0)), "z_m"),
    ({"waypoints": "none"}, ""),
]


def test_states_flow_at_the_module_rate_with_documented_fields(system):
    _, client = system
    state = client.get("estimator/state")
    for field in ("t", "seq", "roll_rad", "pitch_rad", "yaw_rad", "x_m", "y_m", "z_m"):
        assert field in state
    truth = client.get("sim/truth")
    assert set(truth["thrusters"]) >= {"port", "starboard", "vertical"}
    seq0, sim0 = client.get("estimator/state")["seq"], client.get("sim/truth")["sim_t_s"]
    time.sleep(2.0)
    seq1, sim1 = client.get("estimator/state")["seq"], client.get("sim/truth")["sim_t_s"]
    # the module's default 100 Hz, per simulated second: a loaded machine slows the simulator
    # and the pipeline together, so wall time is not the clock to count in
    rate = (seq1 - seq0) / (sim1 - sim0)
    assert 70 <= rate <= 130, (seq1 - seq0, sim1 - sim0)
    assert abs(state["roll_rad"] - truth["roll_rad"]) < math.radians(3)


def test_bad_missions_are_refused_and_change_nothing(system):
    _, client = system
    good = _mission("keep-me", (0.5, 0.0, 0.3))
    assert client.rpc("pilot", "mission", good)["ok"] is True
    for bad, word in BAD_MISSIONS:
        reply = client.rpc("pilot", "mission", bad)
        assert reply["ok"] is False, bad
        assert isinstance(reply["error"], str) and word in reply["error"], reply
        current = client.rpc("pilot", "mission")
        assert current["ok"] is True and current["name"] == "keep-me"
    assert client.rpc("pilot", "mode", {"mode": "warp"})["ok"] is False
    assert client.rpc("pilot", "mode")["mode"] == "idle"


def test_outside_client_flies_a_mission_to_completion(system):
    _, client = system
    mission = _mission("api-square", (1.5, 0.0, 0.3), (1.5, 1.5, 0.3), (0.0, 1.5, 0.3))
    reply = client.rpc("pilot", "mission", mission)
    assert reply["ok"] is True and reply["waypoints_total"] == 3
    assert client.rpc("pilot", "mode", {"mode": "auto"}) == {"ok": True, "mode": "auto"}
    seen = set()

    def progressed():
        status = client.get("pilot/status")
        seen.add(status["waypoint_index"])
        return status["mission_complete"]

    assert wait_for(progressed, 120), (client.get("pilot/status"), sorted(seen))
    assert {0, 1, 2} <= seen
    status = client.get("pilot/status")
    assert status["mode"] == "hold" and status["waypoint_index"] == 3
    truth = client.get("sim/truth")
    assert math.hypot(truth["x_m"], truth["y_m"] - 1.5) < 2.0  # dead reckoning, roughly there


def test_killing_the_estimator_stops_the_thrusters_and_a_restart_resumes(system):
    sysm, client = system
    long_line = _mission("long", (30.0, 0.0, 0.5))
    assert client.rpc("pilot", "mission", long_line)["ok"]
    assert client.rpc("pilot", "mode", {"mode": "auto"})["ok"]

    def moving():
        th = client.get("sim/truth")["thrusters"]
        return abs(th["port"]) + abs(th["starboard"]) > 0.2

    assert wait_for(moving, 20), client.get("sim/truth")
    pids = sysm.service_pids()
    killed = pids["rovnav_estimator"]
    os.kill(killed, signal.SIGKILL)

    def neutral_on_the_wire():
        th = client.get("sim/truth")["thrusters"]
        return all(abs(v) < 1e-6 for v in th.values()) and client.age_s("sim/truth") < 0.2

    # neutral follows (how soon after the 0.5 s staleness is clock-driven logic tested in the
    # pilot's and the gateway's unit tests; on a shared machine wall time is not)
    assert wait_for(neutral_on_the_wire, 10.0, period_s=0.01)
    status = client.get("pilot/status")
    assert wait_for(lambda: client.get("pilot/status")["state_stale"], 2)
    # the launcher restarts the estimator; nothing else restarts
    assert wait_for(lambda: client.age_s("estimator/state") < 0.3, 30), sysm.log()
    after = sysm.service_pids()
    assert after["rovnav_estimator"] != killed
    for module in ("rovnav_sim", "rovnav_gateway", "rovnav_pilot"):
        assert after[module] == pids[module], module
    # a restarted estimator re-aligns: its first states say so, and the pilot disarmed on them
    # (ArduSub's EKF failsafe); the operator arms again once the pre-arm checks pass
    assert wait_for(lambda: not client.get("pilot/status")["armed"], 10)
    assert "estimator unhealthy" in client.get("pilot/status")["arming_reason"]
    assert client.arm()["ok"], sysm.log()
    assert wait_for(moving, 10), "AUTO did not resume with fresh states"
    assert client.rpc("pilot", "mode", {"mode": "idle"})["ok"]
    del status


@pytest.mark.parametrize("module", ["rovnav_pilot", "rovnav_gateway", "rovnav_sim"])
def test_every_service_can_be_killed_and_the_system_recovers(system, module):
    sysm, client = system
    assert client.rpc("pilot", "mission", _mission("long", (30.0, 0.0, 0.5)))["ok"]
    # the previous case's restart may still leave the pilot a state older than 0.5 s for a
    # moment: AUTO must be accepted as soon as the states are fresh again
    assert wait_for(lambda: client.rpc("pilot", "mode", {"mode": "auto"})["ok"], 10), sysm.log()
    assert client.arm()["ok"], sysm.log()  # after the previous case's restart
    if module == "rovnav_gateway":
        # thrust on the wire (the ICB's currents), so a neutral after the kill is a new write
        assert wait_for(lambda: any(client.get("sim/truth")["icb_currents"]), 20), \
            client.get("pilot/status")
    pids = sysm.service_pids()
    killed_at = time.time()
    os.kill(pids[module], signal.SIGKILL)
    if module == "rovnav_gateway":
        # the ICB keeps the last command: only the next gateway can stop the thrusters, and it
        # writes neutral before anything else, restarted at once by the launcher. The sim says
        # when each command completed on its simulated line (icb_command_t, wall clock).
        def neutral_written():
            truth = client.get("sim/truth")
            return (truth["icb_command_t"] > killed_at and not any(truth["icb_currents"])
                    and truth["icb_command_t"])

        written_t = wait_for(neutral_written, 10.0, period_s=0.01)
        assert written_t, (client.get("sim/truth"), sysm.log())
        print(f"gateway kill -9 -> first neutral on the ICB wire after {written_t - killed_at:.2f} s")
        assert written_t - killed_at < 1.0, sysm.log()
    if module == "rovnav_pilot":
        # no demand for 0.5 s: the gateway writes neutral, and the sim's ICB receives it
        def neutral():
            th = client.get("sim/truth")["thrusters"]
            return all(abs(v) < 1e-6 for v in th.values()) and client.age_s("sim/truth") < 0.2

        assert wait_for(neutral, 10.0, period_s=0.01)
    assert wait_for(lambda: sysm.service_pids().get(module, pids[module]) != pids[module], 20), sysm.log()
    # the restarted service rejoins and the data flows again end to end
    assert wait_for(lambda: client.age_s("estimator/state") < 0.3 and client.age_s("sim/truth") < 0.3,
                40), sysm.log()
    others = {m: p for m, p in pids.items() if m != module}
    after = sysm.service_pids()
    for m, pid in others.items():
        assert after.get(m) == pid, f"{m} restarted too"
    if module == "rovnav_pilot":
        mode = wait_for(lambda: _mode_or_none(client), 10)
        assert mode == "idle"  # a restarted pilot starts safe, not in AUTO
        assert client.get("pilot/status")["armed"] is False  # and disarmed
    assert client.rpc("pilot", "mode", {"mode": "idle"})["ok"]
