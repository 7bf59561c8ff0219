"""``rovnav thrusters test port|starboard|vertical --thrust 0.2 --seconds 2``: a motor test.

Arms the vehicle first (the pilot's ``arm``, waiting up to ``--arm-wait`` s for the pre-arm
checks; an operator heartbeat runs for the whole test) and disarms again after it if it was
not armed before; then calls the pilot's ``motor_test`` RPC (refused unless the pilot is
idle; thrust in [-0.5, 0.5], seconds in (0, 5]), watches ``pilot/status`` until the test
ends, and reports what happened: the bytes the gateway wrote (``gateway/thrusters``), the
heading change the estimator saw (``estimator/state``) and, on the simulator
(``sim/truth``), the force each thruster made and the motion that resulted. It says whether
the motion is the one the demand asks for (port forward turns clockwise, starboard forward
anticlockwise, vertical positive goes down).

Exit code 0 when the test ran to its end, 1 when it was refused or aborted, 2 when nobody
answered or the arguments are wrong.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from typing import Any

from rovnav import rpc
from rovnav.errors import ConfigError, LinkError, MessageError
from rovnav.keys import VehicleKeys
from rovnav.messages import unpack
from rovnav.operator import Heartbeat, arm, disarm
from rovnav.session import add_session_args, open_session, options_from

RPC_TIMEOUT_S = 3.0
END_SLACK_S = 3.0  # after the test's own duration, how long to wait for the pilot to end it
MOVED_RAD_S = math.radians(2.0)  # a yaw rate below this is "did not turn"
MOVED_M_S = 0.02
NAMES = ("gateway/thrusters", "sim/truth", "estimator/state", "pilot/status")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rovnav thrusters", description="Thruster bring-up commands.")
    sub = p.add_subparsers(dest="action", required=True)
    test = sub.add_parser("test", help="run one thruster alone (the pilot must be idle)")
    add_session_args(test)
    test.add_argument("thruster", choices=("port", "starboard", "vertical"))
    test.add_argument("--thrust", type=float, default=0.2,
                      help="normalized force, +forward (+down for vertical), in [-0.5, 0.5]; default 0.2")
    test.add_argument("--seconds", type=float, default=2.0, help="duration, (0, 5] s; default 2")
    test.add_argument("--json", action="store_true", help="print the report as JSON")
    test.add_argument("--arm-wait", type=float, default=10.0, metavar="S",
                      help="how long to retry arming while a pre-arm check fails (default 10 s)")
    return p


class Watch:
    """Samples received during the test, stamped with this process's monotonic clock."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.samples: dict[str, list[tuple[float, dict]]] = {}
        self.bad = 0

    def on(self, name: str):
        def callback(sample: Any) -> None:
            try:
                value = unpack(sample.payload.to_bytes())
            except MessageError:
                value = None
            with self.lock:
                if not isinstance(value, dict):
                    self.bad += 1
                    return
                self.samples.setdefault(name, []).append((time.monotonic(), value))
        return callback

    def get(self, name: str) -> list[tuple[float, dict]]:
        with self.lock:
            return list(self.samples.get(name, []))


def _during(samples: list[tuple[float, dict]], start_s: float, end_s: float) -> list[dict]:
    return [v for t, v in samples if start_s <= t <= end_s]


def expected_motion(thruster: str, thrust: float) -> str:
    """What a positive-force test should do, in the words of the report."""
    sign = 1 if thrust > 0 else -1
    if thruster == "vertical":
        return "down" if sign > 0 else "up"
    clockwise = (thruster == "port") == (sign > 0)
    return ("clockwise" if clockwise else "anticlockwise") + (" and forward" if sign > 0 else " and backward")


def summarize(thruster: str, thrust: float, watch: Watch, start_s: float, end_s: float) -> dict:
    """The report's numbers from the samples received between ``start_s`` and ``end_s``."""
    report: dict[str, Any] = {"thruster": thruster, "thrust": thrust,
                              "expected_motion": expected_motion(thruster, thrust)}
    written = [w for w in _during(watch.get("gateway/thrusters"), start_s, end_s)
               if w.get("reason") == "demand" and abs(float(w.get(thruster, 0.0))) > 0.0]
    if written:
        raws = [bytes(w["raw"]).hex(" ") for w in written if isinstance(w.get("raw"), bytes)]
        last = written[-1]
        report["bytes_written"] = max(set(raws), key=raws.count) if raws else ""
        report["gateway_force"] = {k: last.get(k) for k in ("port", "starboard", "vertical")}
    else:
        report["bytes_written"] = ""
    states = _during(watch.get("estimator/state"), start_s, end_s)
    if len(states) >= 2:
        report["estimated_yaw_change_deg"] = math.degrees(states[-1]["yaw_rad"] - states[0]["yaw_rad"])
    truths = _during(watch.get("sim/truth"), start_s, end_s)
    running = [t for t in truths if abs(float(t.get("thrusters", {}).get(thruster, 0.0))) > 0.0]
    if running:
        # the response: from before the thruster started to its last moment running (a
        # vehicle still moving from an earlier test is not taken for this one's doing)
        before, end = truths[0], running[-1]
        report["sim"] = {
            "thrust_n": end.get("thrust_n", {}),
            "received": {"currents": end.get("icb_currents"),
                         "direction_bits": end.get("icb_direction_bits")},
            "yaw_rate_deg_s": math.degrees(end["r_rad_s"] - before["r_rad_s"]),
            "yaw_change_deg": math.degrees(end["yaw_rad"] - before["yaw_rad"]),
            "speed_m_s": end["u_m_s"] - before["u_m_s"], "heave_m_s": end["w_m_s"] - before["w_m_s"],
            "moved_m": math.dist((before["x_m"], before["y_m"], before["z_m"]),
                                 (end["x_m"], end["y_m"], end["z_m"])),
        }
        report["sim"]["observed_motion"] = observed_motion(thruster, report["sim"])
        report["sim"]["agrees"] = report["sim"]["observed_motion"] == report["expected_motion"]
    report["samples"] = {name: len(_during(watch.get(name), start_s, end_s)) for name in NAMES}
    return report


def observed_motion(thruster: str, sim: dict) -> str:
    if thruster == "vertical":
        w = sim["heave_m_s"]
        return "none" if abs(w) < MOVED_M_S else "down" if w > 0 else "up"
    r, u = math.radians(sim["yaw_rate_deg_s"]), sim["speed_m_s"]
    if abs(r) < MOVED_RAD_S:
        return "none"
    turn = "clockwise" if r > 0 else "anticlockwise"
    return turn + ("" if abs(u) < MOVED_M_S else " and forward" if u > 0 else " and backward")


def print_report(report: dict, out=sys.stdout) -> None:
    print(f"motor test: {report['thruster']} at {report['thrust']:+.2f}: "
          f"{report.get('outcome', '?')}", file=out)
    print(f"  bytes written: {report['bytes_written'] or '(none seen on gateway/thrusters)'}", file=out)
    if "gateway_force" in report:
        f = report["gateway_force"]
        print(f"  gateway force: port {f['port']:+.2f}  starboard {f['starboard']:+.2f}  "
              f"vertical {f['vertical']:+.2f}", file=out)
    if "estimated_yaw_change_deg" in report:
        print(f"  heading change (estimator): {report['estimated_yaw_change_deg']:+.1f} deg", file=out)
    print(f"  expected motion: {report['expected_motion']}", file=out)
    sim = report.get("sim")
    if sim:
        n = sim["thrust_n"]
        print("  simulator force: " + "  ".join(f"{k} {v:+.2f} N" for k, v in n.items()), file=out)
        print(f"  simulator response: yaw rate {sim['yaw_rate_deg_s']:+.1f} deg/s, speed "
              f"{sim['speed_m_s']:+.2f} m/s, heave {sim['heave_m_s']:+.2f} m/s, "
              f"moved {sim['moved_m']:.2f} m: "
              f"{sim['observed_motion']} ({'as expected' if sim['agrees'] else 'NOT as expected'})", file=out)


def run_test(session, keys: VehicleKeys, thruster: str, thrust: float, seconds: float) -> tuple[int, dict]:
    watch = Watch()
    subs = [session.declare_subscriber(getattr(keys, attr), watch.on(name)) for attr, name in (
        ("gateway_thrusters", "gateway/thrusters"), ("sim_truth", "sim/truth"),
        ("estimator_state", "estimator/state"), ("pilot_status", "pilot/status"))]
    try:
        time.sleep(0.3)  # a little of the before, for the yaw and position baselines
        start_s = time.monotonic()
        reply = rpc.call(session, keys.rpc("pilot", "motor_test"),
                         {"thruster": thruster, "thrust": thrust, "seconds": seconds}, RPC_TIMEOUT_S)
        if not reply.get("ok"):
            return 1, {"thruster": thruster, "thrust": thrust, "outcome": "refused",
                       "error": reply.get("error", "")}
        test_id = (reply.get("motor_test") or {}).get("id")
        outcome = ""
        deadline = start_s + seconds + END_SLACK_S
        while not outcome and time.monotonic() < deadline:
            time.sleep(0.1)
            for _, status in watch.get("pilot/status")[-3:]:
                test = status.get("extra", {}).get("motor_test") or status.get("motor_test")
                if isinstance(test, dict) and test.get("id") == test_id and test.get("outcome"):
                    outcome = test["outcome"]
        end_s = time.monotonic()
        report = summarize(thruster, thrust, watch, start_s, end_s)
        report["outcome"] = outcome or "no end seen on pilot/status"
        return (0 if outcome == "done" else 1), report
    finally:
        for sub in subs:
            sub.undeclare()


OPERATOR = "cli"


def _armed(session, keys: VehicleKeys) -> bool:
    """Whether the pilot says it is armed (its next status within a second)."""
    seen: list[dict] = []
    sub = session.declare_subscriber(keys.pilot_status, lambda s: seen.append(_map(s)))
    try:
        deadline = time.monotonic() + 1.0
        while not seen and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        sub.undeclare()
    return bool(seen and seen[0].get("armed"))


def _map(sample) -> dict:
    try:
        value = unpack(sample.payload.to_bytes())
    except MessageError:
        return {}
    return value if isinstance(value, dict) else {}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        opts = options_from(args)
        session = open_session(opts)
    except (ConfigError, LinkError) as err:
        print(f"rovnav thrusters: {err}", file=sys.stderr)
        return 2
    keys = VehicleKeys(opts.vehicle)
    try:
        with Heartbeat(session, keys, OPERATOR):
            was_armed = _armed(session, keys)
            armed = arm(session, keys, OPERATOR, wait_s=max(0.0, args.arm_wait))
            if not armed.get("ok"):
                code, report = 1, {"thruster": args.thruster, "thrust": args.thrust,
                                   "outcome": "refused", "error": f"arm: {armed.get('error', '')}"}
            else:
                try:
                    code, report = run_test(session, keys, args.thruster, args.thrust, args.seconds)
                finally:
                    if not was_armed:
                        disarm(session, keys)
    except LinkError as err:
        print(f"rovnav thrusters: {err} (is the pilot running?)", file=sys.stderr)
        return 2
    finally:
        session.close()
    if args.json:
        print(json.dumps(report, indent=2))
    elif report.get("outcome") == "refused":
        print(f"rovnav thrusters: motor test refused: {report['error']}", file=sys.stderr)
    else:
        print_report(report)
    return code
