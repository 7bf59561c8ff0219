"""The live bridge through a real Zenoh router, read by a plain WebSocket client (the
``websockets`` package, not the SDK) speaking the Foxglove WebSocket protocol: serverInfo,
advertise, subscribe, binary message data (github.com/foxglove/ws-protocol, docs/spec.md).

The client offers both subprotocol names: ``foxglove.websocket.v1`` (the spec's, which
Lichtblick sends) and ``foxglove.sdk.v1`` (what foxglove-sdk >= 0.16 servers accept; same
messages)."""

from __future__ import annotations

import asyncio
import json
import struct
import subprocess
import sys
import threading
import time

import jsonschema
import pytest
import websockets

from rovnav.messages import EstimatorState, encode
from rovnav.testing import free_port, listening, wait_for

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]
STATE = "rov/videoray/estimator/state"
MESSAGE_DATA = 0x01  # server binary opcode


async def subscribe_and_receive(url: str, topic: str, timeout_s: float = 20.0):
    """Connect, wait for the channel of ``topic`` to be advertised, subscribe, and return
    (the advertised channel, the first message's log time and payload)."""
    # proxy=None: a loopback server, whatever proxy the environment names
    async with websockets.connect(url, subprotocols=SUBPROTOCOLS, proxy=None) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        channels: dict[str, dict] = {}
        server_info = None
        deadline = time.monotonic() + timeout_s
        while topic not in channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), deadline - time.monotonic()))
            if msg["op"] == "serverInfo":
                server_info = msg
            elif msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        assert server_info is not None and server_info["name"] == "rovnav"
        channel = channels[topic]
        await ws.send(json.dumps({"op": "subscribe",
                                  "subscriptions": [{"id": 7, "channelId": channel["id"]}]}))
        while True:
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
                assert sub_id == 7
                return channels, log_time, frame[13:]


@pytest.mark.timeout(90)
def test_foxglove_client_subscribes_and_receives_a_state(zenoh_router, session_factory):
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_foxglove", "--port", str(port),
                             "--connect", zenoh_router], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    stop = threading.Event()
    try:
        assert wait_for(lambda: listening(port), 30), proc.stdout.read() if proc.poll() else ""
        session = session_factory()
        pub = session.declare_publisher(STATE)

        def publish() -> None:
            i = 0
            while not stop.is_set():
                pub.put(encode(EstimatorState(t=time.time(), seq=i, roll_rad=0.0, pitch_rad=0.1,
                                              yaw_rad=1.0, x_m=2.0, y_m=3.0, z_m=1.5)))
                i += 1
                stop.wait(0.05)

        threading.Thread(target=publish, daemon=True).start()
        channels, log_time, payload = asyncio.run(
            subscribe_and_receive(f"ws://127.0.0.1:{port}", STATE))
    finally:
        stop.set()
        proc.terminate()
        proc.wait(10)
    state = channels[STATE]
    assert state["encoding"] == "json" and state["schemaName"] == "rovnav.messages.EstimatorState"
    doc = json.loads(payload)
    jsonschema.validate(doc, json.loads(state["schema"]))
    assert doc["x_m"] == 2.0 and doc["pitch_rad"] == 0.1
    assert abs(log_time / 1e9 - time.time()) < 60
    pose = channels["rov/videoray/foxglove/pose"]
    assert pose["schemaName"] == "foxglove.PoseInFrame"
