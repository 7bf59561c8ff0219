"""``make bench``: throughput and latency figures of the live pipeline, printed.

1. CAN: navigation-module triplets fed through the simulator's SLCAN device (TCP) into the
   sensor gateway (python-can ``slcan``), Zenoh, and the estimator, each service its own process
   as deployed. At 905/s (the 250 kbit/s bus limit) and 3 620/s (1 Mbit/s), alone and with two
   busy processes beside the pipeline, then with ``state_rate_hz`` = 100 (3 620/s also with the
   busy processes), and at the highest rate the pipeline sustains, each for ``--seconds``:
   states delivered, samples the estimator did not integrate (its ``samples_taken``), the
   estimator's and the gateway's CPU share, and latency p50/p99 from frame receipt at the
   gateway (the sample's ``t``) to ``estimator/state`` arriving at a subscriber. "lost" is
   states that never arrived when there is a state per sample, and samples the estimator never
   integrated under ``state_rate_hz`` (fewer states is the point there). Last, every row
   against issue 8's goal: which meet it and how the others miss.
2. RS-232: the gateway's exchange rate against the simulated ICB (9600 baud timing), against
   the 64/s limit.
3. Console: state updates delivered to 5 concurrent browsers (WebSocket clients), added latency.
4. Video: frames per second end to end from the simulator's camera through the video service.
5. Estimator: microseconds per sample in one process, the old way and the new way side by side
   (:mod:`rovnav_lab.estimator_bench`).
6. CPU: the gateway's decoder, the lockstep world, a whole lockstep mission run (simulated
   seconds per CPU second; ``--only lockstep`` alone) and the camera renderer in one process
   (:mod:`rovnav_lab.cpu_bench`): the speed figures that tests do not assert.

Machines are shared and noisy: read the ratios (achieved / offered) more than the absolutes.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import IO, cast

import msgpack
import zenoh

from rovnav import rpc
from rovnav.errors import LinkError
from rovnav.messages import IcbStatus, decode
from rovnav.protocol import navmodule as nm
from rovnav.protocol import rovcom
from rovnav.session import SessionOptions, open_session
from rovnav.testing import free_port, wait_for
from rovnav_lab import console_bench, cpu_bench, estimator_bench, video_bench
from rovnav_lab.estimator_bench import ProcessCpu, busy_processes
from rovnav_lab.procs import ServiceProcess
from rovnav_sim.icb_device import IcbDevice
from rovnav_sim.icb_server import IcbServer
from rovnav_sim.slcan_server import SlcanServer


BUSY_PROCESSES = 2  # spinning processes beside the pipeline in the loaded runs
STATE_RATE_HZ = 100.0  # the estimator's state rate in the decimated runs
# issue 8's goal for the CAN rows: nothing lost, frame->state p99, the estimator's share at 905/s
GOAL_P99_MS = 5.0
GOAL_ESTIMATOR_CPU_PCT_905 = 25.0


def _triplet(i: int) -> list[tuple[int, bytes]]:
    tr = nm.RawTriplet(seq=i % nm.SEQ_MODULO, accel_counts=[3, -5, 2162], gyro_counts=[2, -1, 4],
                       imu_new_data=True, imu_alarm=False, heading_tenths=(i // 90) % 3600,
                       temperature_tenths=205, pressure_adc=150, compass_fresh=i % 90 == 0,
                       compass_valid=True, gyro_range_code=0)
    return nm.encode_triplet(tr)


class Feeder(threading.Thread):
    """Sends triplets through the SLCAN device at ``rate_hz`` for ``seconds`` (paced in 1 ms
    batches so the offered rate is exact on average)."""

    def __init__(self, server: SlcanServer, rate_hz: float, seconds: float):
        super().__init__(daemon=True)
        self.server, self.rate_hz, self.seconds = server, rate_hz, seconds
        self.sent = 0
        self.frames = [_triplet(i) for i in range(16 * 90)]

    def run(self) -> None:
        t0 = time.perf_counter()
        while True:
            elapsed = time.perf_counter() - t0
            if elapsed >= self.seconds:
                break
            due = int(elapsed * self.rate_hz)
            while self.sent < due:
                for fid, data in self.frames[self.sent % len(self.frames)]:
                    self.server.send_frame(fid, data)
                self.sent += 1
            time.sleep(0.001)


class Pipeline:
    """The deployed topology: ``rovnav up --only gateway,estimator`` (router in the
    launcher's process, each service its own process) against this process's SLCAN and ICB
    devices; latency is measured by a probe in yet another process."""

    def __init__(self, logdir: Path):
        self.logdir = logdir
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.slcan = SlcanServer("127.0.0.1", free_port(), on_frame=lambda fid, d: None).start()
        # the simulator's own ICB behaviour (computer-control entry, polling, resync)
        self._icb_device = IcbDevice(lambda: (90.0, 0.5))
        self._t0 = time.monotonic()
        self.icb = IcbServer("127.0.0.1", free_port(), self._icb_receive,
                             on_connect=lambda: self._icb_device.power_on(self._now())).start()
        self.up = ServiceProcess("rovnav_launcher", [
            "up", "--only", "gateway,estimator", "--listen", self.endpoint,
            "--can-port", str(self.slcan.port), "--icb-port", str(self.icb.port),
            "--camera-port", str(free_port()), "--http-port", str(free_port())],
            str(logdir / "rovnav-up.log"))
        self.session: zenoh.Session | None = None
        self.icb_status: IcbStatus | None = None
        self._cpu: dict[str, ProcessCpu] = {}
        self.state_rate_hz = 0.0

    def _now(self) -> float:
        return time.monotonic() - self._t0

    def _icb_receive(self, data: bytes) -> bytes:
        return self._icb_device.receive(self._now(), data)

    def _on_icb(self, sample) -> None:
        try:
            self.icb_status = decode(IcbStatus, sample.payload.to_bytes())
        except ValueError:
            pass

    def start(self) -> None:
        self.up.start()
        if not wait_for(lambda: self.slcan.connected, 60):
            raise RuntimeError(f"the gateway did not open the SLCAN device (see {self.logdir})")
        session = open_session(SessionOptions(mode="client", connect=[self.endpoint]), wait=True)
        self.session = session
        self._sub = session.declare_subscriber("rov/videoray/gateway/icb", self._on_icb)
        self._last_state_at = time.monotonic()
        self._states = 0
        self._state_sub = session.declare_subscriber("rov/videoray/estimator/state", self._on_state)

    def _on_state(self, sample) -> None:
        self._last_state_at = time.monotonic()
        self._last_payload = sample.payload.to_bytes()  # decoded only when asked (taken())
        self._states += 1

    def taken(self) -> int:
        """The latest state's ``samples_taken`` (-1: none, or an estimator without it)."""
        raw = getattr(self, "_last_payload", None)
        value = -1 if raw is None else msgpack.unpackb(raw, raw=False).get("samples_taken", -1)
        return value if isinstance(value, int) else -1

    def integrated_count(self, timeout_s: float = 10.0) -> int:
        """Every sample the estimator has integrated so far, by its own ``samples_taken``
        (-1: unknown). With ``state_rate_hz`` a state carries the samples since the previous one,
        so the latest state may not count the last few; but after a pause longer than the state
        period the next sample's state is published at once (the estimator restarts its grid).
        So: let the pipeline fall quiet, send one marker triplet, and read its state's count
        (the marker included)."""
        self.drain(quiet_s=0.3)
        states = self._states
        for fid, data in _triplet(0):
            self.slcan.send_frame(fid, data)
        if not wait_for(lambda: self._states > states, timeout_s):
            return -1
        return self.taken()

    def drain(self, quiet_s: float = 1.0, timeout_s: float = 60.0) -> None:
        """Wait until no state has arrived for ``quiet_s``: a run that overloaded the pipeline
        leaves a backlog that must not be counted in the next one."""
        wait_for(lambda: time.monotonic() - self._last_state_at > quiet_s, timeout_s)

    def set_state_rate(self, state_rate_hz: float) -> bool:
        """The estimator's ``state_rate_hz`` through its ``params`` RPC (0: a state per sample);
        False if the estimator refused (one without the parameter)."""
        if self.session is None:
            raise RuntimeError("the pipeline is not started")
        try:
            reply = rpc.call(self.session, "rov/videoray/@rpc/estimator/params",
                             {"state_rate_hz": state_rate_hz}, timeout_s=10.0)
        except LinkError:
            return False
        if "error" in reply:
            return False
        self.state_rate_hz = state_rate_hz
        return True

    def _cpu_s(self) -> dict[str, float]:
        for name in ("estimator", "gateway", "router"):
            if self._cpu.get(name) is None or self._cpu[name].pid is None:
                self._cpu[name] = ProcessCpu(self.up.pid, None if name == "router" else f"rovnav_{name}")
        return {name: c.seconds() for name, c in self._cpu.items()}

    def run_can(self, rate_hz: float, seconds: float) -> dict:
        self.drain()
        # warm up so the estimator is aligned and every subscription is in place
        warm = Feeder(self.slcan, min(rate_hz, 200.0), 1.5)
        warm.start()
        warm.join()
        taken_before = self.integrated_count()  # (its marker sample comes before the probe's)
        probe = subprocess.Popen([sys.executable, "-m", "rovnav_lab.probe", self.endpoint,
                                  str(seconds + 1.5)], stdout=subprocess.PIPE, text=True)
        probe_out = cast(IO[str], probe.stdout)  # stdout=PIPE
        probe_out.readline()  # {"ready": true}
        time.sleep(0.5)
        feeder = Feeder(self.slcan, rate_hz, seconds)
        cpu0, wall0 = self._cpu_s(), time.monotonic()
        feeder.start()
        feeder.join()
        stats = json.loads(probe_out.readline())
        cpu1, wall1 = self._cpu_s(), time.monotonic()
        probe.wait(10)
        state = stats["state"]
        # samples the estimator integrated while the probe listened, by its own count (with
        # state_rate_hz the last state is up to one state period before the run's end, so up to
        # offered/state_rate_hz samples integrated in time are not counted in it yet)
        last = state.get("samples_taken_last", -1)
        taken = last - taken_before if last >= 0 and taken_before >= 0 else -1
        share = {f"{k}_cpu_pct": 100.0 * (cpu1[k] - cpu0[k]) / (wall1 - wall0) for k in cpu0}
        # late is not lost: once the backlog has drained, what did the estimator integrate?
        self.drain(quiet_s=1.0)
        taken_after = self.integrated_count() - 1  # (its own marker is not the run's)
        never = feeder.sent - (taken_after - taken_before) \
            if taken_before >= 0 and taken_after >= 0 else -1
        decimated = self.state_rate_hz > 0.0
        # a state per sample: a sample is lost when its state never arrived; with state_rate_hz
        # fewer states are the point, and a sample is lost when the estimator never integrated it
        lost = never if decimated else max(0, feeder.sent - state["n"])
        return {"offered_hz": rate_hz, "sent": feeder.sent, "delivered": state["n"],
                "state_rate_hz": self.state_rate_hz,
                "received_hz": state["n"] / seconds, "lost": lost,
                "integrated": taken,
                "not_integrated": max(0, feeder.sent - taken) if taken >= 0 else -1,
                "never_integrated": never, **share,
                "latency_p50_ms": state.get("p50_ms", math.nan),
                "latency_p99_ms": state.get("p99_ms", math.nan),
                "latency_max_ms": state.get("max_ms", math.nan),
                "gateway_internal_p99_ms": stats["gateway_internal"].get("p99_ms", math.nan),
                "navmodule_p99_ms": stats["navmodule"].get("p99_ms", math.nan),
                "estimator_publish_p99_ms": stats["estimator_internal"].get("p99_ms", math.nan),
                "seq_gaps": state.get("seq_gaps", 0),
                "timer_jitter_p99_ms": stats["timer_jitter"].get("p99_ms", math.nan),
                "timer_jitter_max_ms": stats["timer_jitter"].get("max_ms", math.nan)}

    def close(self) -> None:
        if self.session is not None:
            self._sub.undeclare()
            self._state_sub.undeclare()
            self.session.close()
        self.up.stop(15)
        self.slcan.stop()
        self.icb.stop()


def find_max_rate(pipe: Pipeline, probe_s: float) -> tuple[float, list[dict]]:
    """Double the offered rate from 905/s while nothing is lost; then bisect once."""
    trials, good, bad = [], 905.0, None
    rate = 1810.0
    while rate <= 16000:
        r = pipe.run_can(rate, probe_s)
        trials.append(r)
        if r["lost"] <= 0.001 * r["sent"]:
            good, rate = rate, rate * 2
        else:
            bad = rate
            break
    if bad is not None:
        mid = (good + bad) / 2
        r = pipe.run_can(mid, probe_s)
        trials.append(r)
        if r["lost"] <= 0.001 * r["sent"]:
            good = mid
    return good, trials


def fmt_can(r: dict) -> str:
    # with state_rate_hz, "lost" is samples never integrated: fewer states are by design
    lost_what = "never integrated" if r.get("state_rate_hz", 0.0) > 0.0 else "states"
    return (f"offered {r['offered_hz']:5.0f}/s states {r['received_hz']:7.1f}/s "
            f"lost {r['lost']:5d} of {r['sent']:6d} ({lost_what}), "
            f"not integrated in time {r['not_integrated']:5d}, never {r['never_integrated']:5d} | "
            f"CPU estimator {r['estimator_cpu_pct']:4.1f} %, gateway {r['gateway_cpu_pct']:4.1f} %, "
            f"router {r['router_cpu_pct']:4.1f} % of a core | frame->state p50 {r['latency_p50_ms']:5.2f} "
            f"p99 {r['latency_p99_ms']:6.2f} max {r['latency_max_ms']:6.1f} ms | p99 inside "
            f"gateway {r['gateway_internal_p99_ms']:.2f}, to estimator publish "
            f"{r['estimator_publish_p99_ms']:.2f} ms | machine noise: 1 ms sleep late by p99 "
            f"{r['timer_jitter_p99_ms']:.2f}, max {r['timer_jitter_max_ms']:.1f} ms")


def goal_misses(r: dict) -> list[str]:
    """How one CAN row misses issue 8's goal (empty: it meets it): 0 lost, frame->state p99
    under 5 ms, and at 905/s the estimator under 25 % of a core."""
    misses = []
    if r["lost"] != 0:
        misses.append("lost unknown" if r["lost"] < 0 else f"lost {r['lost']}")
    if not r["latency_p99_ms"] < GOAL_P99_MS:  # (NaN: no state arrived, a miss)
        misses.append(f"p99 {r['latency_p99_ms']:.2f} ms >= {GOAL_P99_MS:.0f}")
    if r["offered_hz"] <= 905.0 and not r["estimator_cpu_pct"] < GOAL_ESTIMATOR_CPU_PCT_905:
        misses.append(f"estimator {r['estimator_cpu_pct']:.1f} % >= {GOAL_ESTIMATOR_CPU_PCT_905:.0f} %")
    return misses


def print_goal_summary(rows: list[tuple[str, dict]]) -> None:
    print(f"CAN against the goal (0 lost, frame->state p99 < {GOAL_P99_MS:.0f} ms, estimator < "
          f"{GOAL_ESTIMATOR_CPU_PCT_905:.0f} % of a core at 905/s):", flush=True)
    for name, r in rows:
        misses = goal_misses(r)
        verdict = "meets" if not misses else "misses: " + ", ".join(misses)
        print(f"  {name:<44} {verdict}", flush=True)
    met = sum(not goal_misses(r) for _, r in rows)
    print(f"  {met} of {len(rows)} rows meet the goal", flush=True)


def bench_can_and_icb(seconds: float, probe_s: float, logdir: Path) -> dict:
    pipe = Pipeline(logdir)
    out: dict = {}
    try:
        pipe.start()
        rows: list[tuple[str, dict]] = []

        def row(key: str, name: str, rate: float) -> None:
            r = out[key] = pipe.run_can(rate, seconds)
            rows.append((name, r))
            print(f"{name}, {seconds:.0f} s: {fmt_can(r)}", flush=True)

        for rate in (905.0, 3620.0):  # the 250 kbit/s bus limit and 1 Mbit/s CAN
            row(f"can_{rate:.0f}", f"CAN {rate:.0f}/s", rate)
        with busy_processes(BUSY_PROCESSES):
            for rate in (905.0, 3620.0):
                row(f"can_{rate:.0f}_busy", f"CAN {rate:.0f}/s, {BUSY_PROCESSES} busy processes beside",
                    rate)
        if pipe.set_state_rate(STATE_RATE_HZ):
            hz = f"state_rate_hz {STATE_RATE_HZ:.0f}"
            for rate in (905.0, 3620.0):
                row(f"can_{rate:.0f}_states_{STATE_RATE_HZ:.0f}hz", f"CAN {rate:.0f}/s, {hz}", rate)
            with busy_processes(BUSY_PROCESSES):
                row(f"can_3620_states_{STATE_RATE_HZ:.0f}hz_busy",
                    f"CAN 3620/s, {hz}, {BUSY_PROCESSES} busy beside", 3620.0)
        pipe.set_state_rate(0.0)
        max_rate, trials = find_max_rate(pipe, probe_s)
        for t in trials:
            print(f"  probe {probe_s:.0f} s:      {fmt_can(t)}", flush=True)
        rmax = pipe.run_can(max_rate, seconds)
        print(f"CAN max {max_rate:.0f}/s, {seconds:.0f} s: {fmt_can(rmax)}", flush=True)
        out["can_max"] = rmax
        print_goal_summary(rows)
        wait_for(lambda: pipe.icb_status is not None, 5)
        icb = pipe.icb_status
        rate = icb.exchange_rate_hz if icb else math.nan
        print(f"RS-232: {rate:.1f} exchanges/s against the {rovcom.MAX_EXCHANGE_RATE_HZ:.1f}/s "
              f"limit of 9600 baud ({rate / rovcom.MAX_EXCHANGE_RATE_HZ:.0%})", flush=True)
        out["icb_exchange_rate_hz"] = rate
    finally:
        pipe.close()
    return out


def _figures(r: dict) -> str:
    """The scalar entries of a result, floats rounded, as one JSON line."""
    return json.dumps({k: (round(v, 2) if isinstance(v, float) else v) for k, v in r.items()
                       if not isinstance(v, (list, dict))})


def bench_console(seconds: float) -> dict:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))
    try:
        r = console_bench.measure(endpoint, browsers=5, seconds=seconds)
    finally:
        router.close()
    print(f"console: 5 browsers, {_figures(r)}", flush=True)
    return r


def bench_video(seconds: float) -> dict:
    r = video_bench.measure_fps("sim", seconds)
    print(f"video: sim camera -> video service -> Zenoh: {_figures(r)}", flush=True)
    return r


def bench_estimator() -> dict:
    r = estimator_bench.in_process()
    print("estimator, us per sample in one process (best of 3): decode generic "
          f"{r['decode_generic_us']:.1f} -> msgspec {r['decode_msgspec_us']:.1f}; thesis filter "
          f"step filterpy {r['thesis_filterpy_us']:.1f} -> floats {r['thesis_floats_us']:.1f}; "
          f"encode state {r['encode_state_us']:.1f}", flush=True)
    print(f"  Estimator.update (state per sample) thesis {r['update_thesis_us']:.1f}, eskf+model "
          f"{r['update_eskf_model_us']:.1f}; Estimator.step (state_rate_hz) thesis "
          f"{r['step_thesis_us']:.1f}, eskf+model {r['step_eskf_model_us']:.1f}", flush=True)
    print(f"  the same in CPU time of the thread (best of 5): update thesis "
          f"{r['update_thesis_cpu_us']:.1f}, eskf+model {r['update_eskf_model_cpu_us']:.1f}; step "
          f"thesis {r['step_thesis_cpu_us']:.1f}, eskf+model {r['step_eskf_model_cpu_us']:.1f}",
          flush=True)
    return r


def _print_mission(m: dict) -> None:
    print(f"lockstep mission: {m['sim_s']:.0f} s of {m['mission']} (world, firmware, gateway, "
          f"estimator, pilot) in {m['cpu_s']:.2f} CPU s ({m['wall_s']:.1f} s wall): "
          f"{m['x_real_time']:.1f} simulated s per CPU s (goal {m['goal_x']:.0f}x)", flush=True)


def bench_lockstep() -> dict:
    r = cpu_bench.measure_mission()
    _print_mission(r)
    return r


def bench_cpu() -> dict:
    r = cpu_bench.measure()
    d, ls, rn = r["decode"], r["lockstep"], r["render"]
    print(f"decode: {d['us_per_triplet']:.1f} us per triplet ({d['x_bus_limit']:.0f}x the 905/s bus limit)",
          flush=True)
    print(f"lockstep: {ls['sim_s']:.0f} s of world with the firmware in {ls['wall_s']:.1f} s "
          f"({ls['x_real_time']:.0f}x real time)", flush=True)
    _print_mission(r["mission"])
    print(f"render: {rn['width']}x{rn['height']} camera frame {rn['cpu_ms_per_frame']:.1f} ms of CPU "
          f"({rn['of_pal_period']:.0%} of the 40 ms PAL period)", flush=True)
    return r


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="rovnav-bench", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=60.0, help="duration of each CAN run")
    p.add_argument("--probe-seconds", type=float, default=8.0, help="duration of each rate probe")
    p.add_argument("--only", choices=("can", "estimator", "console", "video", "cpu", "lockstep"),
                   action="append", help="run only these parts (repeatable; lockstep: the mission "
                   "run of the cpu part alone)")
    p.add_argument("--json", type=Path, help="also write the figures here")
    args = p.parse_args(argv)
    only = set(args.only or ("can", "estimator", "console", "video", "cpu"))
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="rovnav-bench-") as tmp:
        if "estimator" in only:
            results["estimator"] = bench_estimator()
        if "can" in only:
            results.update(bench_can_and_icb(args.seconds, args.probe_seconds, Path(tmp)))
        if "console" in only:
            results["console"] = bench_console(min(args.seconds, 10.0))
        if "video" in only:
            results["video"] = bench_video(min(args.seconds, 10.0))
        if "cpu" in only:
            results["cpu"] = bench_cpu()
        elif "lockstep" in only:
            results["lockstep"] = bench_lockstep()
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
