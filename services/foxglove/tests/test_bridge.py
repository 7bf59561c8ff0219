"""The live bridge through a real Zenoh router, read by a plain WebSocket client (the
``websockets`` package, not the SDK) speaking the Foxglove WebSocket protocol: serverInfo,
advertise, subscribe, binary message data (github.com/foxglove/ws-protocol, docs/spec.md).

With ``--protocol websocket.v1`` the client offers only the spec's subprotocol name
``foxglove.websocket.v1`` (what Lichtblick sent before it learned the new name); with the
default foxglove-sdk server it offers only ``foxglove.sdk.v1`` (the SDK refuses the old name).
The messages are the same."""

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

SUBPROTOCOL = {"sdk": "foxglove.sdk.v1", "websocket.v1": "foxglove.websocket.v1"}
STATE = "rov/videoray/estimator/state"
POSE = "rov/videoray/foxglove/pose"
MESSAGE_DATA = 0x01  # server binary opcode


async def subscribe_and_receive(url: str, subprotocol: str, topic: str, timeout_s: float = 20.0):
    """Connect, wait for the channel of ``topic`` to be advertised, subscribe, and return
    (the advertised channel, the first message's log time and payload)."""
    # proxy=None: a loopback server, whatever proxy the environment names
    async with websockets.connect(url, subprotocols=[subprotocol], proxy=None) as ws:
        assert ws.subprotocol == subprotocol
        channels: dict[str, dict] = {}
        server_info = None
        deadline = time.monotonic() + timeout_s
        while topic not in channels or POSE not in channels:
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
@pytest.mark.parametrize("protocol", ["sdk", "websocket.v1"])
def test_foxglove_client_subscribes_and_receives_a_state(zenoh_router, session_factory, protocol):
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "rovnav_foxglove", "--port", str(port),
                             "--protocol", protocol, "--connect", zenoh_router],
                            stdout=subprocess.PIPE,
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
            subscribe_and_receive(f"ws://127.0.0.1:{port}", SUBPROTOCOL[protocol], STATE))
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
    pose = channels[POSE]
    assert pose["schemaName"] == "foxglove.PoseInFrame"
