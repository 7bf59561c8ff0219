"""The ICB exchange cannot fall behind: simulator and sensor gateway as processes, a demand that
encodes when it was sent, and the simulator's own record of what its ICB took into force.

The demand's lights level is a sawtooth of the wall clock (lights: no direction bit, no thrust
curve, one byte 0..200 on the wire, 50 ms of send time per step), so the command bytes the
simulated ICB applied (``sim/truth.icb_command_hex``, taken in force at ``icb_command_t``: when
they completed on the simulated line, so the simulator's own lateness under load is not counted
against the link) say when the demand they carry was sent. The simulator is stalled (SIGSTOP
2 s) or the machine loaded (busy processes); throughout, every command the vehicle flies must be
younger than 0.5 s when applied, the first one after the stall must be the demand current then,
and the gateway must not reopen its port. Truth is sampled at 20 Hz, so a stale command would
have to stay in force for less than 50 ms to be missed; the old queueing link applied stale
commands for seconds after a stall, and 0.5-0.7 s old ones under the load below.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import msgpack
import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.messages import unpack
from rovnav.protocol import rovcom
from rovnav.testing import wait_for
from system import start_sim_and_gateway

pytestmark = pytest.mark.slow

KEYS = VehicleKeys()
PERIOD_S = 10.0  # lights 0 -> 1 over this, then again: one wire step is 50 ms of send time
STEP_S = PERIOD_S / rovcom.LIGHTS_MAX
MAX_AGE_S = 0.5
PILOT_PERIOD_S = 0.05


class SawtoothPilot:
    """Publishes ``pilot/thrusters`` at 20 Hz, thrusters neutral, lights the sawtooth."""

    def __init__(self, session):
        self.pub = session.declare_publisher(KEYS.pilot_thrusters)
        self.t0 = time.time()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def lights_at(self, t: float) -> float:
        return ((t - self.t0) % PERIOD_S) / PERIOD_S

    def age_at(self, applied_t: float, lights_byte: int) -> float:
        """How long before ``applied_t`` the newest demand encoding to ``lights_byte`` was sent
        (at least; ages above PERIOD_S - 1 s would alias, far beyond what is tested)."""
        sent_latest = (lights_byte + 0.5) * STEP_S
        return (((applied_t - self.t0) - sent_latest + 1.0) % PERIOD_S) - 1.0

    def start(self) -> SawtoothPilot:
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.time()
            self.pub.put(msgpack.packb({"t": now, "seq": 0, "port": 0.0, "starboard": 0.0,
                                        "vertical": 0.0, "lights": self.lights_at(now),
                                        "mode": "manual"}))
            self._stop.wait(PILOT_PERIOD_S)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(1)


class Applied:
    """Distinct commands the simulated ICB applied: (icb_command_t, lights byte), from truth."""

    def __init__(self, session):
        self.lock = threading.Lock()
        self.rows: list[tuple[float, int]] = []
        self.icb: dict = {}
        self.subs = [session.declare_subscriber(KEYS.sim_truth, self._on_truth),
                     session.declare_subscriber(KEYS.icb, self._on_icb)]

    def _on_truth(self, sample) -> None:
        truth = unpack(sample.payload.to_bytes())
        raw = bytes.fromhex(truth.get("icb_command_hex", ""))
        if len(raw) != rovcom.COMMAND_LEN or not truth.get("icb_command_t"):
            return
        row = (truth["icb_command_t"], raw[5])
        with self.lock:
            if not self.rows or self.rows[-1] != row:
                self.rows.append(row)

    def _on_icb(self, sample) -> None:
        with self.lock:
            self.icb = unpack(sample.payload.to_bytes())

    def since(self, t: float) -> list[tuple[float, int]]:
        with self.lock:
            return [r for r in self.rows if r[0] >= t]


def stale_applications(applied: list[tuple[float, int]], pilot: SawtoothPilot) -> list[str]:
    """Commands that were more than MAX_AGE_S old when the ICB took them into force."""
    return [f"lights byte {lights} applied {pilot.age_at(t, lights):.2f} s after it was sent"
            for t, lights in applied if pilot.age_at(t, lights) > MAX_AGE_S]


def logs(tmp_path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(tmp_path.glob("*.log")))


@pytest.fixture
def rig(zenoh_router, session_factory, tmp_path):
    _, (sim, gateway) = start_sim_and_gateway(zenoh_router, tmp_path, wait_icb=True)
    pilot = None
    try:
        client = session_factory()
        applied = Applied(client)
        pilot = SawtoothPilot(client).start()
        assert wait_for(lambda: len(applied.since(time.time() - 0.5)) > 3, 30), logs(tmp_path)
        yield {"sim": sim, "gateway": gateway, "client": client, "applied": applied,
               "pilot": pilot, "tmp": tmp_path}
    finally:
        if pilot is not None:
            pilot.stop()
        if sim.alive():
            os.kill(sim.pid, signal.SIGCONT)  # never leave it stopped
        gateway.stop()
        sim.stop()


def gateway_opens(client) -> int:
    return rpc.call(client, KEYS.rpc("gateway", "status"))["icb"]["opens"]


def test_a_stalled_simulator_resumes_on_the_current_demand(rig):
    applied, pilot, sim, tmp = rig["applied"], rig["pilot"], rig["sim"], rig["tmp"]
    start = time.time()
    time.sleep(1.0)
    assert gateway_opens(rig["client"]) == 1
    os.kill(sim.pid, signal.SIGSTOP)
    stopped_t = time.time()
    time.sleep(2.0)  # the gateway times out and writes the latest demand every 50 ms meanwhile
    os.kill(sim.pid, signal.SIGCONT)
    resumed_t = time.time()
    assert wait_for(lambda: applied.since(resumed_t), 5), logs(tmp)
    time.sleep(1.5)
    after = applied.since(resumed_t)
    # the first command on the wire afterwards carries the demand current at the resume: it
    # was sent after the stall began (the ones written during the stall are superseded)
    first_t, first_lights = after[0]
    first_age_s = pilot.age_at(first_t, first_lights)
    assert first_age_s <= min(MAX_AGE_S, first_t - stopped_t), (after[:5], stopped_t, resumed_t)
    stale = stale_applications(applied.since(start), pilot)
    assert stale == [], f"{stale}\n{logs(tmp)}"
    # a slow peer is not a failed port: no reopen, and the gateway says the link is fresh again
    assert gateway_opens(rig["client"]) == 1, logs(tmp)
    assert wait_for(lambda: (applied.icb.get("command_age_s") or 9.0) < MAX_AGE_S, 3), applied.icb
    assert applied.icb.get("timeouts", 0) > 0  # the stall was seen


HOG = ("import sys, time\nend = time.monotonic() + float(sys.argv[1])\n"
       "while time.monotonic() < end: pass\n")


def test_the_vehicle_never_flies_old_commands_under_cpu_load(rig):
    applied, pilot, tmp = rig["applied"], rig["pilot"], rig["tmp"]
    hog_s = 8.0
    # The simulator's main thread yields to the hogs (niceness is per thread on Linux): its ICB
    # threads then wait for it, so the peer is slow and the gateway's replies time out, as when
    # the link fell behind. (The old queueing link applied 0.5-0.7 s old commands here.)
    os.setpriority(os.PRIO_PROCESS, rig["sim"].pid, 10)
    hogs = [subprocess.Popen([sys.executable, "-c", HOG, str(hog_s)]) for _ in range(3)]
    try:
        start = time.time()
        time.sleep(hog_s)
    finally:
        for hog in hogs:  # bounded by themselves; killed in case they are not done
            if hog.poll() is None:
                hog.kill()
            hog.wait(5)
    time.sleep(0.5)
    during = applied.since(start)
    ages = [pilot.age_at(t, lights) for t, lights in during]
    print(f"under load: {len(during)} commands applied, oldest {max(ages, default=0):.3f} s, "
          f"gateway timeouts {applied.icb.get('timeouts')}")
    assert len(during) > 20, logs(tmp)  # the link kept running
    stale = stale_applications(during, pilot)
    assert stale == [], f"{stale}\n{logs(tmp)}"
    assert gateway_opens(rig["client"]) == 1, logs(tmp)
    assert rig["sim"].alive() and rig["gateway"].alive()
