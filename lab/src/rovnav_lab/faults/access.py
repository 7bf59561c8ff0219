"""Rows: the router restarted under a running system (``rovnav router`` apart from
``rovnav up --no-router``), and a rogue client without a certificate against a TLS router
(a PKI made with ``rovnav pki``)."""

from __future__ import annotations

import json
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import zenoh

from rovnav.testing import free_port, listening, wait_for
from rovnav_lab.faults.rig import Up, Watch, connect, rovnav_cmd
from rovnav_lab.faults.table import Row
from rovnav_lab.procs import stop_process

ROUTER_DOWN_S = 2.0


def _router(*args: str) -> subprocess.Popen:
    return subprocess.Popen([rovnav_cmd(), "router", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def router_restart_row() -> Row:
    fault = f"router kill -9, back after {ROUTER_DOWN_S:.0f} s"
    goal = "services reconnect, states fresh <= 20 s, none restarted"
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = _router("--listen", endpoint)
    up = Up("--no-router", "--without", "video,console,mavlink", endpoint=endpoint).start()
    watch: Watch | None = None
    try:
        watch = first = connect(endpoint)
        if not wait_for(lambda: first.age_s("estimator/state") < 0.5, 90, period_s=0.2):
            return Row(fault, goal, "system never came up", False)
        pids = up.service_pids()
        router.send_signal(signal.SIGKILL)
        router.wait(5)
        watch.close()
        watch = None
        time.sleep(ROUTER_DOWN_S)
        router = _router("--listen", endpoint)
        t0 = time.monotonic()
        if not wait_for(lambda: listening(port), 10):
            return Row(fault, goal, "router did not restart", False)
        watch = second = connect(endpoint)
        fresh = wait_for(lambda: second.age_s("estimator/state") < 0.5
                         and second.age_s("sim/truth") < 0.5, 20, period_s=0.1)
        back_s = time.monotonic() - t0
        after = up.service_pids()
        moved = sorted(m.removeprefix("rovnav_") for m, p in pids.items() if after.get(m) != p)
        ok = bool(fresh) and not moved
        measured = (f"states fresh {back_s:.1f} s after the restart" if fresh
                    else "states never fresh again") + \
            (f"; restarted: {','.join(moved)}" if moved else "; no service restarted")
        return Row(fault, goal, measured, ok)
    finally:
        if watch is not None:
            watch.close()
        up.stop()
        stop_process(router, 5.0)


def _zenoh(conf: dict) -> zenoh.Session:
    return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


def rogue_client_row() -> Row:
    fault = "rogue client, no certificate"
    goal = "refused by the TLS router (TLS and plain); operator certificate admitted"
    folder = Path(tempfile.mkdtemp(prefix="rovnav-faults-pki-"))
    run = [rovnav_cmd(), "pki"]
    subprocess.run([*run, "init", str(folder)], check=True, capture_output=True)
    subprocess.run([*run, "issue", "alice", "--role", "operator", "--dir", str(folder)],
                   check=True, capture_output=True)
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    router = _router("--pki", str(folder), "--listen", endpoint)
    try:
        if not wait_for(lambda: listening(port), 20):
            return Row(fault, goal, "TLS router never listened", False)
        outcomes = {}
        bare = {"mode": "client", "scouting": {"multicast": {"enabled": False}}}
        attempts = {
            "TLS, trusts the CA": {**bare, "connect": {"endpoints": [endpoint]},
                                   "transport": {"link": {"tls": {
                                       "root_ca_certificate": str(folder / "ca.crt")}}}},
            "plain TCP": {**bare, "connect": {"endpoints": [endpoint.replace("tls/", "tcp/")]}},
        }
        for name, conf in attempts.items():
            try:
                _zenoh(conf).close()
                outcomes[name] = "CONNECTED"
            except zenoh.ZError:
                outcomes[name] = "refused"
        conf_file = folder / "alice.json5"
        subprocess.run([*run, "client-config", "alice", "--connect", endpoint, "--dir",
                        str(folder), "--out", str(conf_file)], check=True, capture_output=True)
        try:
            zenoh.open(zenoh.Config.from_file(str(conf_file))).close()
            outcomes["operator alice"] = "admitted"
        except zenoh.ZError as err:
            outcomes["operator alice"] = f"refused ({err})"
        ok = all(v == "refused" for k, v in outcomes.items() if k != "operator alice") \
            and outcomes["operator alice"] == "admitted"
        return Row(fault, goal, "; ".join(f"{k}: {v}" for k, v in outcomes.items()), ok)
    finally:
        stop_process(router, 5.0)
