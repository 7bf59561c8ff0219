"""A client on another host (run inside a network namespace): JSON commands in, JSON out.

    python netns_agent.py ENDPOINT [--pki DIR --name NAME]

Prints ``{"ready": true}`` once its session is open (``{"ready": false, "error": ...}`` when
the router will not have it), then answers one JSON line per command line:

    {"cmd": "watch", "suffixes": [...], "keep": N}
    {"cmd": "latest", "suffix": S}                 -> {"value": ..., "age_s": ...}
    {"cmd": "history", "suffix": S, "since": T}    -> {"samples": [[t_monotonic, value], ...]}
    {"cmd": "rpc", "service": S, "name": N, "request": {...}, "timeout_s": T}
                                                   -> {"reply": ...} or {"error": ...}
    {"cmd": "put", "suffix": S, "value": {...}, "times": N, "period_s": P}
    {"cmd": "heartbeat", "operator": NAME}         puts operator/heartbeat at 1 Hz from now on
    {"cmd": "alive"}                               -> {"alive": [...]}

Monotonic times are the machine's (CLOCK_MONOTONIC is shared by every namespace).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import msgpack

sys.path.insert(0, str(Path(__file__).resolve().parent))
from apiclient import ApiClient  # noqa: E402 - this folder is not a package


def tls_section(pki_dir: str | None, name: str | None) -> dict | None:
    if not pki_dir:
        return None
    root = Path(pki_dir)
    tls: dict = {"root_ca_certificate": str(root / "ca.crt")}
    if name:
        tls.update(connect_certificate=str(root / f"{name}.crt"),
                   connect_private_key=str(root / f"{name}.key"), enable_mtls=True)
    return tls


def answer(client: ApiClient, msg: dict) -> dict:
    cmd = msg.get("cmd")
    if cmd == "watch":
        client.watch(*msg["suffixes"], keep=int(msg.get("keep", 0)))
        return {"ok": True}
    if cmd == "latest":
        return {"value": client.get(msg["suffix"]), "age_s": client.age_s(msg["suffix"])}
    if cmd == "history":
        with client._lock:
            hist = list(client.history.get(msg["suffix"], []))
        return {"samples": [[t, v] for t, v in hist if t >= float(msg.get("since", 0.0))]}
    if cmd == "rpc":
        try:
            reply = client.rpc(msg["service"], msg["name"], msg.get("request"),
                               timeout_s=float(msg.get("timeout_s", 5.0)))
        except TimeoutError as err:
            return {"error": str(err)}
        return {"reply": reply}
    if cmd == "put":
        payload = msgpack.packb(msg["value"], use_bin_type=True)
        for _ in range(int(msg.get("times", 1))):
            client.session.put(f"{client.prefix}/{msg['suffix']}", payload)
            time.sleep(float(msg.get("period_s", 0.0)))
        return {"ok": True}
    if cmd == "heartbeat":  # the operator's 1 Hz heartbeat while it commands (arming)
        client.heartbeat(str(msg.get("operator", "")))  # the shared one: t, seq, operator
        return {"ok": True}
    if cmd == "alive":
        return {"alive": sorted(client.alive())}
    return {"error": f"unknown command {cmd!r}"}


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("endpoint")
    parser.add_argument("--pki")
    parser.add_argument("--name")
    args = parser.parse_args()
    try:
        client = ApiClient(args.endpoint, tls=tls_section(args.pki, args.name))
    except Exception as err:  # noqa: BLE001 - the refusal is the answer the test wants
        print(json.dumps({"ready": False, "error": str(err).split(" at /")[0]}), flush=True)
        return 1
    print(json.dumps({"ready": True}), flush=True)
    try:
        for line in sys.stdin:
            if line.strip():
                print(json.dumps(answer(client, json.loads(line))), flush=True)
    finally:
        client.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
