"""Rows: garbage on the CAN bus and on the ICB's RS-232 (the simulator's ``@rpc/sim/fault``),
and a silent ICB (a TCP relay between gateway and simulator that swallows both directions).

Goal for garbage: every kind is counted by the gateway, the state gap stays bounded, nothing
dies. Goal for silence: the gateway notices (link down, timeouts counted) and does not crash;
when the ICB talks again, commands are fresh at once and the link is not reopened.
"""

from __future__ import annotations

import socket
import tempfile
import threading
import time
from pathlib import Path

from rovnav.session import SessionOptions, open_session
from rovnav.testing import free_port, free_ports, listening, wait_for
from rovnav_lab.faults.rig import Up, Watch, connect
from rovnav_lab.faults.table import Row
from rovnav_lab.procs import ServiceProcess

STATE_GAP_GOAL_S = 1.0  # the unbounded case measured 1.5 s; machine noise alone reaches ~0.5 s
SILENCE_S = 3.0


def _status(watch: Watch, timeout_s: float = 10.0) -> dict:
    """The gateway's counters (asked again while it is busy reopening a link)."""
    reply = wait_for(lambda: (r := watch.rpc("gateway", "status", timeout_s=2.0)) and r.get("ok")
                     and "can" in r and r, timeout_s, period_s=0.2)
    return reply or {}


def _alive_all(up: Up, before: dict[str, int]) -> list[str]:
    after = up.service_pids()
    return sorted(m.removeprefix("rovnav_") for m, p in before.items() if after.get(m) != p)


def garbage_row(up: Up, watch: Watch, kind: str) -> Row:
    """``kind``: "can" (2000 SLCAN garbage lines + 200 malformed module frames) or "serial"
    (2000 bytes of noise in the ICB's reply stream)."""
    request = ({"can_garbage_lines": 2000, "can_bad_frames": 200} if kind == "can"
               else {"icb_garbage_bytes": 2000})
    fault = "CAN garbage 2000 lines+200 frames" if kind == "can" else "serial garbage 2000 B"
    goal = f"counted; state gap <= {STATE_GAP_GOAL_S} s; all alive"
    pids = up.service_pids()
    s0 = _status(watch)
    if not s0.get("ok"):
        return Row(fault, goal, f"gateway status unanswered: {s0}", False)
    base = watch.max_gap_s("estimator/state", time.monotonic() - 5.0, edges=False)
    t0 = time.monotonic()
    reply = watch.rpc("sim", "fault", request) or {}
    if not reply.get("ok"):
        return Row(fault, goal, f"fault refused: {reply}", False)
    time.sleep(5.0)
    gap_s = watch.max_gap_s("estimator/state", t0)
    s1 = _status(watch)
    if not s1:
        return Row(fault, goal, f"gateway status unanswered after the fault; state gap "
                                f"{gap_s:.2f} s", False)
    if kind == "can":
        delta = {k: s1["can"].get(k, 0) - s0["can"].get(k, 0)
                 for k in ("frames_garbled", "frames_corrupt", "opens")}
        counted = delta["frames_garbled"] + delta["frames_corrupt"]
        what = (f"{delta['frames_garbled']} garbled lines + {delta['frames_corrupt']} corrupt "
                f"frames counted, {delta['opens']} reopens")
    else:
        counted = s1["icb"].get("bad_replies", 0) - s0["icb"].get("bad_replies", 0)
        discarded = s1["icb"].get("bytes_discarded", 0) - s0["icb"].get("bytes_discarded", 0)
        what = f"{counted} bad replies, {discarded} B discarded"
        counted = min(counted, discarded)
    gone = _alive_all(up, pids)
    ok = counted > 0 and gap_s <= STATE_GAP_GOAL_S and not gone
    measured = f"{what}; state gap {gap_s:.2f} s (before: {base:.2f} s)" \
        + (f"; restarted: {','.join(gone)}" if gone else "; all alive")
    return Row(fault, goal, measured, ok)


class MuteRelay:
    """TCP relay ``listen_port`` -> ``target_port``; while ``mute`` is set, bytes in both
    directions are read and dropped (a line that went silent without hanging up)."""

    def __init__(self, target_port: int):
        self.target_port, self.port = target_port, free_port()
        self.mute = threading.Event()
        self._server = socket.create_server(("127.0.0.1", self.port))
        self._closed = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while not self._closed:
            try:
                client, _ = self._server.accept()
            except OSError:
                return
            upstream = socket.create_connection(("127.0.0.1", self.target_port))
            for a, b in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    def _pump(self, src: socket.socket, dst: socket.socket) -> None:
        try:
            while data := src.recv(4096):
                if not self.mute.is_set():
                    dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.close()
                except OSError:
                    pass

    def close(self) -> None:
        self._closed = True
        self._server.close()


def icb_silence_row() -> Row:
    fault, goal = f"ICB silent {SILENCE_S:.0f} s", \
        "seen <= 1 s (link down); no crash; fresh <= 2 s after, no reopen"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))
    logs = Path(tempfile.mkdtemp(prefix="rovnav-faults-"))
    can_port, icb_port, camera_port = free_ports(3)
    procs: list[ServiceProcess] = []
    relay = None
    watch = None
    try:
        procs.append(ServiceProcess("rovnav_sim", [
            "--connect", endpoint, "--can-port", str(can_port), "--icb-port", str(icb_port),
            "--camera-port", str(camera_port)], str(logs / "sim.log")).start())
        if not wait_for(lambda: listening(can_port) and listening(icb_port), 30):
            return Row(fault, goal, "simulator never listened", False)
        relay = MuteRelay(icb_port)
        procs.append(ServiceProcess("rovnav_gateway", [
            "--connect", endpoint, "--can-interface", "slcan", "--can-channel",
            f"socket://127.0.0.1:{can_port}", "--can-bitrate", "250000", "--can-option",
            "sleep_after_open=0", "--serial", f"socket://127.0.0.1:{relay.port}"],
            str(logs / "gateway.log")).start())
        watch = connect(endpoint)
        if not wait_for(lambda: watch.get("gateway/icb").get("link_ok"), 30, period_s=0.1):
            return Row(fault, goal, "ICB link never up", False)
        opens0 = (_status(watch).get("icb") or {}).get("opens")
        timeouts0 = watch.get("gateway/icb").get("timeouts", 0)
        t0 = time.monotonic()
        relay.mute.set()
        seen = wait_for(lambda: not watch.get("gateway/icb").get("link_ok", True), 2.0,
                        period_s=0.02)
        seen_s = time.monotonic() - t0
        time.sleep(max(0.0, SILENCE_S - (time.monotonic() - t0)))
        timeouts = watch.get("gateway/icb").get("timeouts", 0) - timeouts0
        relay.mute.clear()
        t1 = time.monotonic()
        fresh = wait_for(lambda: watch.get("gateway/icb").get("link_ok")
                         and (watch.get("gateway/icb").get("command_age_s") or 9.0) < 0.5,
                         5.0, period_s=0.02)
        fresh_s = time.monotonic() - t1
        opens1 = (_status(watch).get("icb") or {}).get("opens")
        alive = all(p.alive() for p in procs)
        ok = bool(seen) and seen_s <= 1.0 and alive and bool(fresh) and fresh_s <= 2.0 \
            and opens1 == opens0
        measured = (f"link down after {seen_s:.2f} s, {timeouts} timeouts; " if seen
                    else "link never reported down; ") \
            + (f"fresh {fresh_s:.2f} s after" if fresh else "never fresh again") \
            + f"; opens {opens0}->{opens1}; " + ("alive" if alive else "a process died")
        return Row(fault, goal, measured, ok)
    finally:
        if watch is not None:
            watch.close()
        for p in reversed(procs):
            p.stop()
        if relay is not None:
            relay.close()
        router.close()
