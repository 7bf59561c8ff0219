"""Rows: kill -9 and SIGSTOP (3 s) of each service of ``rovnav up``, and kill -9 of the
launcher itself.

Before each row the vehicle flies AUTO on a long leg (thrusters on). A service in the command
chain (gateway, estimator, pilot) that dies or freezes must leave the thrusters on the wire
(the simulator's ICB, ``sim/truth``) neutral within 1 s; every service must come back (a new
process after kill -9, the same one after SIGSTOP) with states flowing again, and no other
service may restart. A frozen gateway is the exception that proves the rule: the ICB keeps the
last command, so only a watchdog helps; ``rovnav up``'s (as systemd's ``WatchdogSec``) kills it
after 1 s without a ping and a new gateway writes neutral first, so its goal is 2 s and its
pid changes.
"""

from __future__ import annotations

import os
import signal
import time

from rovnav.testing import wait_for
from rovnav_lab.faults.rig import (Up, Watch, connect, fly, is_neutral, kill_quietly,
                                   pids_connected_to)
from rovnav_lab.faults.table import Row

SERVICES = ("sim", "gateway", "estimator", "pilot", "video", "console", "mavlink")
CHAIN = ("gateway", "estimator", "pilot")
NEUTRAL_GOAL_S = 1.0
WATCHDOG_GOAL_S = 2.0  # a frozen gateway: the watchdog's 1 s, then a new gateway's neutral
STOP_S = 3.0
RECOVER_S = 40.0
AWAY = {"name": "faults-away", "waypoints": [{"x_m": 200.0, "y_m": 0.0, "z_m": 0.5,
                                              "radius_m": 0.5}]}


def thrusting_in_auto(watch: Watch) -> bool:
    """AUTO on a long leg with thrust on the wire (20 s at most)."""
    return fly(watch, AWAY, 20.0) and bool(wait_for(watch.thrusting, 20.0, period_s=0.05))


def neutral_after(watch: Watch, t0_wall: float, timeout_s: float) -> float | None:
    """Seconds from ``t0_wall`` to the first simulator truth (its own time stamp) showing
    neutral thrusters, or None within ``timeout_s``."""
    since = time.monotonic() - 0.5

    def first() -> float | None:
        for _, truth_t, thrusters, _, _ in watch.truths_since(since):
            if truth_t >= t0_wall and is_neutral(thrusters):
                return truth_t - t0_wall
        return None
    return wait_for(first, timeout_s, period_s=0.02)


def service_row(up: Up, watch: Watch, service: str, how: str) -> Row:
    module = f"rovnav_{service}"
    chain = service in CHAIN
    watchdogged = how == "stop" and service == "gateway"
    neutral_goal_s = WATCHDOG_GOAL_S if watchdogged else NEUTRAL_GOAL_S
    goal = (f"wire neutral <= {neutral_goal_s:g} s; " if chain else "") + \
        ("a new one" if watchdogged else "back") + ", states fresh <= 40 s; others kept"
    fault = f"{'kill -9' if how == 'kill' else 'SIGSTOP 3 s'} {service}"
    if not thrusting_in_auto(watch):
        return Row(fault, goal, "vehicle not thrusting in AUTO before the fault", False)
    pids = up.service_pids()
    if module not in pids:
        return Row(fault, goal, f"{module} not running", False)
    pid = pids[module]
    t0_wall, t0 = time.time(), time.monotonic()
    os.kill(pid, signal.SIGKILL if how == "kill" else signal.SIGSTOP)
    notes, ok = [], True
    try:
        if chain:
            neutral_s = neutral_after(watch, t0_wall, STOP_S if how == "stop" else 20.0)
            ok &= neutral_s is not None and neutral_s <= neutral_goal_s
            notes.append("wire neutral never" if neutral_s is None
                         else f"wire neutral {neutral_s:.2f} s")
        if how == "stop":
            time.sleep(max(0.0, STOP_S - (time.monotonic() - t0)))
    finally:
        if how == "stop":
            try:
                os.kill(pid, signal.SIGCONT)
            except ProcessLookupError:
                pass  # the watchdog killed it

    def back() -> bool:
        now = up.service_pids().get(module)
        replaced = how == "kill" or watchdogged
        restarted = now is not None and (now != pid if replaced else now == pid)
        return restarted and watch.age_s("estimator/state") < 0.5 and watch.age_s("sim/truth") < 0.5
    came_back = bool(wait_for(back, RECOVER_S, period_s=0.1))
    back_s = time.monotonic() - t0
    ok &= came_back
    notes.append(f"back, states fresh {back_s:.1f} s after" if came_back else "never back")
    after = up.service_pids()
    moved = sorted(m.removeprefix("rovnav_") for m, p in pids.items()
                   if m != module and after.get(m) != p)
    ok &= not moved
    notes.append(f"restarted too: {','.join(moved)}" if moved else "others kept")
    return Row(fault, goal, "; ".join(notes), ok)


def rows(up: Up, watch: Watch, services=SERVICES, hows=("kill", "stop")) -> list[Row]:
    out = []
    for service in services:
        for how in hows:
            out.append(service_row(up, watch, service, how))
    return out


def launcher_row() -> Row:
    """kill -9 of ``rovnav up`` alone: every child must go with it (within 3 s)."""
    goal = "all children gone <= 3 s"
    up = Up("--without", "video,console,mavlink").start()
    try:
        watch = connect(up.endpoint)
        watch_ok = wait_for(lambda: watch.age_s("estimator/state") < 0.5, 90, period_s=0.2)
        watch.close()
        if not watch_ok:
            return Row("kill -9 launcher", goal, "system never came up", False)
        children = up.service_pids()
        assert up.proc is not None
        os.kill(up.proc.pid, signal.SIGKILL)
        t0 = time.monotonic()
        gone = wait_for(lambda: not pids_connected_to(up.endpoint), 3.0, period_s=0.05)
        left = pids_connected_to(up.endpoint)
        measured = (f"{len(children)} children gone in {time.monotonic() - t0:.2f} s" if gone
                    else f"{len(left)}/{len(children)} left running after 3 s: "
                         + ",".join(m.removeprefix("rovnav_") for m in sorted(left)))
        return Row("kill -9 launcher", goal, measured, bool(gone))
    finally:
        for pid in pids_connected_to(up.endpoint).values():
            kill_quietly(pid)
        up.stop()
