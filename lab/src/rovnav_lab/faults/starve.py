"""Row: CPU starvation. Four busy processes per core beside the whole system while it flies a
square: the mission completes (or the pilot holds safely with the wire neutral), and no
command older than 0.5 s reaches the vehicle.

A command's age at the vehicle: the simulated ICB takes it into force at ``icb_command_t``
(``sim/truth``, with its bytes ``icb_command_hex``); the newest pilot demand before then
(``pilot/thrusters``, stamped ``t`` by the pilot) that the gateway's own thrust map encodes to
those thruster currents (within one wire step) says when its content was made. Neutral
commands are always safe and are not aged; a non-neutral command no demand of the last 5 s
encodes to counts as unmatched (a failure: nobody asked for it).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

from rovnav.protocol import rovcom
from rovnav.testing import wait_for
from rovnav.vehicle import load_vehicle
from rovnav_gateway.thrust_map import ThrustMap
from rovnav_lab.faults.rig import Watch, fly, is_neutral, square_mission
from rovnav_lab.faults.table import Row

MAX_AGE_S = 0.5
HOGS_PER_CORE = 4
HOG = ("import sys, time\nend = time.monotonic() + float(sys.argv[1])\n"
       "while time.monotonic() < end: pass\n")


def command_ages(watch: Watch, since: float) -> tuple[list[float], int]:
    """Ages (s) of the distinct non-neutral commands applied since monotonic ``since``, and
    how many no recent demand encodes to (within one wire step per thruster: a demand on a
    rounding edge may land on either side)."""
    thrust_map = ThrustMap(load_vehicle())
    with watch.lock:
        demands = list(watch.demands)
    encoded = [(d[0], _wire(thrust_map.encode(*d[1:]).hex())) for d in demands
               if all(isinstance(v, (int, float)) and math.isfinite(v) for v in d)]
    applied, seen = [], set()
    for _, _, _, icb_t, hex_ in watch.truths_since(since):
        if icb_t and (icb_t, hex_) not in seen:
            seen.add((icb_t, hex_))
            applied.append((icb_t, hex_))
    ages, unmatched = [], 0
    for icb_t, hex_ in applied:
        wire = _wire(hex_)
        if wire is None or all(abs(v) < 0.5 for v in wire):
            continue  # neutral (or no command yet): always safe
        made = [t for t, w in encoded if w is not None and icb_t - 5.0 <= t <= icb_t + 0.01
                and all(abs(a - b) <= 1.0 for a, b in zip(w, wire))]
        if not made:
            unmatched += 1
            continue
        ages.append(max(0.0, icb_t - max(made)))
    return ages, unmatched


def _wire(hex_: str) -> tuple[float, float, float] | None:
    """The three thruster currents of a command in signed wire steps (None if not one)."""
    try:
        cmd = rovcom.decode_command(bytes.fromhex(hex_))
    except (ValueError, rovcom.ProtocolError):
        return None
    return (cmd.port * rovcom.THRUST_MAX, cmd.starboard * rovcom.THRUST_MAX,
            cmd.vertical * rovcom.THRUST_MAX)


def starvation_row(watch: Watch, hog_s: float = 40.0, mission_s: float = 150.0) -> Row:
    ncpu = os.cpu_count() or 1
    n = HOGS_PER_CORE * ncpu
    fault = f"CPU starvation: {n} busy processes, {hog_s:.0f} s"
    goal = f"mission completes or holds safely; commands <= {MAX_AGE_S} s old"
    watch.rpc("pilot", "mode", {"mode": "idle"})
    if not fly(watch, square_mission(), 30.0):
        return Row(fault, goal, "AUTO refused before the load", False)
    t0 = time.monotonic()
    hogs = [subprocess.Popen([sys.executable, "-c", HOG, str(hog_s)]) for _ in range(n)]
    try:
        time.sleep(hog_s)
    finally:
        for hog in hogs:  # bounded by themselves; killed in case they are not done
            if hog.poll() is None:
                hog.kill()
            hog.wait(5)
    ages, unmatched = command_ages(watch, t0)

    def settled() -> str:
        status = watch.get("pilot/status")
        if status.get("mission_complete"):
            return "mission complete"
        if status.get("mode") in ("hold", "idle") and is_neutral(
                watch.get("sim/truth").get("thrusters", {})):
            return f"holding ({status.get('mode')}, wire neutral)"
        return ""
    outcome = wait_for(settled, max(0.0, mission_s - (time.monotonic() - t0)), period_s=0.2)
    status = watch.get("pilot/status")
    oldest = max(ages, default=0.0)
    ok = bool(outcome) and oldest <= MAX_AGE_S and unmatched == 0 and len(ages) > 20
    measured = (f"{outcome or 'not done: mode ' + str(status.get('mode'))}; {len(ages)} commands"
                f" applied under load, oldest {oldest:.3f} s, {unmatched} unmatched")
    watch.rpc("pilot", "mode", {"mode": "idle"})
    return Row(fault, goal, measured, ok)
