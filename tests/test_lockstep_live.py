"""Lockstep is the live system without the network: one mission, one seed, flown both ways.

Live: ``rovnav up`` (simulator, gateway, estimator, pilot as processes on Zenoh), driven as an
operator would: upload the mission, ``calibrate`` for 3 s at rest, ``mode auto``. The true track
comes from ``sim/truth``. Lockstep: :func:`rovnav_lab.lockstep.run_mission` with the same seed,
idling for as long as the live simulator had run before the calibration, so both draw the same
sensor noise. Both tracks start at the pilot's first AUTO step (live: the first
``pilot/thrusters`` with mode ``auto``, mapped to simulated time through ``sim/truth``).

The live run is at 1x. The simulator has a ``--speed`` factor, but the other services keep wall
time (the estimator integrates over the gateway's receipt times, the pilot and the gateway time
out in wall seconds), so a sped-up simulator would no longer be the system being compared.

What is left between the two is scheduling: receipt-time jitter on the samples, Zenoh latency,
when the pilot's ticks fall relative to the ICB exchanges, the operator's RPC round trips.
Measured on a shared 2-core machine (load 6-12): time-aligned RMS 2-4 cm, path RMS < 3 cm,
yaw RMS < 0.03 rad, durations within 0.1 s. The tolerances below are about twice that. A
lockstep run whose glue differs from the services' (here: the pilot at 5 Hz instead of 20)
falls outside them (measured 9-17 cm, 0.09-0.14 rad).

A loaded machine can stall a service for longer than the system's own timeouts (the pilot
stops the thrusters when the state is 0.5 s old): that is another flight, which lockstep has
no reason to reproduce. Such a live flight is measured, printed and flown again (``HEALTHY``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from apiclient import ApiClient
from rovnav_lab.compare import track_difference
from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_pilot.mission import load_mission_file
from rovnav.testing import wait_for
from system import System

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
MISSION = REPO / "examples" / "missions" / "thesis-square.toml"
SEED = 0
CALIBRATE_S = 3.0
SERVICES = {"sim", "gateway", "estimator", "pilot"}
# At equal times a live run may lag by what duration_diff_s allows: 0.35 s at the mission's
# 0.3 m/s is 0.1 m, so the equal-time bound is the looser one; the path bound stays tight.
TOLERANCES = {"time_rms_m": 0.12, "path_rms_m": 0.05, "final_m": 0.15, "duration_diff_s": 0.35,
              "yaw_rms_rad": 0.05}
# A live flight counts only if no service stalled for long (the state goes stale at 0.5 s).
HEALTHY = {"state_gap_max_s": 0.25, "demand_gap_max_s": 0.25, "state_age_max_s": 0.45,
           "sim_time_lost_s": 0.05}
LIVE_ATTEMPTS = 3


@dataclass
class Flight:
    """A flight's true track, times in simulated seconds since the first AUTO step."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    idle_s: float  # simulated time before the calibration began


def _client(endpoint: str) -> ApiClient | None:
    try:
        return ApiClient(endpoint)
    except Exception:  # noqa: BLE001 - the router is not listening yet
        return None


def _fly_live(mission) -> tuple[Flight, dict]:
    """One live flight, and how smoothly the machine ran it (see :func:`_disturbances`)."""
    sysm = System("--without", "video,console", "--seed", str(SEED)).start()
    client = None
    try:
        client = wait_for(lambda: _client(sysm.endpoint), 30)
        assert client is not None, sysm.log()
        client.watch("sim/truth", "pilot/thrusters", "pilot/status", "estimator/state", keep=20000)
        assert wait_for(lambda: SERVICES <= client.alive(), 60), sysm.log()
        assert wait_for(lambda: client.age_s("estimator/state") < 0.5, 30), sysm.log()
        assert client.rpc("pilot", "mission", mission.as_dict())["ok"]
        idle_s = client.get("sim/truth")["sim_t_s"]
        reply = client.rpc("estimator", "calibrate", {"duration_s": CALIBRATE_S}, timeout_s=15)
        assert reply["ok"], reply
        assert client.arm()["ok"], sysm.log()  # armed first: AUTO's first step then flies
        assert client.rpc("pilot", "mode", {"mode": "auto"})["mode"] == "auto"
        assert wait_for(lambda: (client.get("pilot/status") or {}).get("mission_complete"), 120), \
            (client.get("pilot/status"), sysm.log())
        time.sleep(0.3)  # the completing step's truth is in
        history = {k: [v for _, v in h] for k, h in client.history.items()}
    finally:
        if client is not None:
            client.close()
        rc = sysm.stop()
    assert rc == 0, sysm.log()
    truth, demands = history["sim/truth"], history["pilot/thrusters"]
    # Wall time -> simulated time through the simulator's own stamps (both on this host's clock).
    wall = np.array([v["t"] for v in truth])
    sim_t = np.array([v["sim_t_s"] for v in truth])
    auto_wall = [d["t"] for d in demands if d["mode"] == "auto"]
    assert auto_wall, "the pilot never stepped in AUTO"
    end_wall = [d["t"] for d in demands if d["mode"] == "hold" and d["t"] > auto_wall[0]]
    assert end_wall, "the pilot never completed the mission"
    t0, t_end = np.interp([auto_wall[0], end_wall[0]], wall, sim_t)
    keep = (sim_t >= t0) & (sim_t <= t_end) & np.r_[True, np.diff(sim_t) > 0]
    pick = lambda name: np.array([v[name] for v in truth])[keep]  # noqa: E731
    flight = Flight(sim_t[keep] - t0, pick("x_m"), pick("y_m"), pick("yaw_rad"), idle_s)
    return flight, _disturbances(history, auto_wall[0], end_wall[0], t_end - t0)


def _disturbances(history: dict, start_wall: float, end_wall: float, sim_span_s: float) -> dict:
    """Stalls during the flight that lockstep cannot have: gaps in the estimator's states (by
    the samples' gateway stamps) and in the pilot's demands, the pilot's worst state age, and
    simulated time lost against wall time."""
    def max_gap(times):
        t = np.array([x for x in times if start_wall <= x <= end_wall])
        return float(np.diff(t).max()) if t.size > 1 else math.inf
    return {
        "state_gap_max_s": max_gap(v["source_t"] for v in history["estimator/state"]),
        "demand_gap_max_s": max_gap(v["t"] for v in history["pilot/thrusters"]),
        "state_age_max_s": max((v["state_age_s"] for v in history["pilot/status"]
                                if v["mode"] == "auto"), default=math.inf),
        "sim_time_lost_s": (end_wall - start_wall) - sim_span_s,
    }


def _fly_lockstep(mission, idle_s: float, **overrides) -> Flight:
    result = run_mission(mission, RunOptions(seed=SEED, idle_s=idle_s, calibrate_s=CALIBRATE_S,
                                             **overrides))
    assert result.mission_complete
    log = result.log
    t0 = result.first_auto_step_t_s
    keep = log["t_s"] >= t0
    return Flight(log["t_s"][keep] - t0, log["true_x_m"][keep], log["true_y_m"][keep],
                  log["true_yaw_rad"][keep], idle_s)


def _figures(a: Flight, b: Flight) -> dict:
    figures = track_difference(a.t_s, a.x_m, a.y_m, b.t_s, b.x_m, b.y_m)
    end = min(a.t_s[-1], b.t_s[-1])
    grid = np.arange(0.0, end, 0.1)
    d_yaw = np.interp(grid, a.t_s, a.yaw_rad) - np.interp(grid, b.t_s, b.yaw_rad)
    figures["yaw_rms_rad"] = float(np.sqrt(np.mean(d_yaw ** 2)))
    return figures


def _outside(figures: dict) -> list[str]:
    return [name for name, limit in TOLERANCES.items() if abs(figures[name]) > limit]


def _show(label: str, figures: dict) -> None:
    shown = ", ".join(f"{k} {v:.3f}" for k, v in figures.items())
    print(f"\n{label}: {shown}")


@pytest.fixture(scope="module")
def flights():
    """The first of up to ``LIVE_ATTEMPTS`` live flights that ran undisturbed, and its lockstep
    twin. If the machine stalled the services in every attempt the test is skipped: a stale-
    state stop or a lost stretch of simulated time is a different flight, not a glue fault."""
    mission = load_mission_file(MISSION)
    seen = []
    for _ in range(LIVE_ATTEMPTS):
        live, health = _fly_live(mission)
        shown = ", ".join(f"{k} {v:.3f}" for k, v in health.items())
        print(f"\nlive flight (idle {live.idle_s:.2f} s): {shown}")
        if all(health[k] <= limit for k, limit in HEALTHY.items()):
            return mission, live, _fly_lockstep(mission, live.idle_s)
        seen.append(health)
    pytest.skip(f"every live flight was stalled by the machine's load: {seen}")


def test_live_and_lockstep_fly_the_same_track(flights):
    _, live, lockstep = flights
    figures = _figures(live, lockstep)
    _show(f"live vs lockstep (seed {SEED}, idle {live.idle_s:.2f} s)", figures)
    assert live.t_s[-1] > 20.0  # the whole square was flown
    assert not _outside(figures), (figures, TOLERANCES)


def test_lockstep_with_another_pilot_rate_is_told_apart(flights):
    """The comparison can fail: lockstep glue that differs from the pilot's 20 Hz is caught."""
    mission, live, _ = flights
    figures = _figures(live, _fly_lockstep(mission, live.idle_s, pilot_rate_hz=5.0))
    _show("live vs lockstep with the pilot at 5 Hz", figures)
    assert _outside(figures), (figures, TOLERANCES)
