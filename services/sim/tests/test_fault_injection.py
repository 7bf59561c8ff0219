"""The ``fault`` RPC: request checking, and the noise it puts on each link (live shell)."""

import random
import socket
import time

import can
import pytest
import serial

from rovnav.errors import RequestError
from rovnav.protocol import navmodule as nm
from rovnav.protocol import rovcom

from rovnav_sim.faults import MAX_COUNT, parse_fault_request
from rovnav_sim.slcan import parse_frame
from rovnav_sim.slcan_server import MODULE_FRAME_LENGTHS, bad_frame, garbage_line


def test_request_checking():
    assert parse_fault_request({"can_bad_frames": 3}) == {
        "can_garbage_lines": 0, "can_bad_frames": 3, "icb_garbage_bytes": 0}
    assert parse_fault_request({"can_garbage_lines": MAX_COUNT, "icb_garbage_bytes": 0})[
        "can_garbage_lines"] == MAX_COUNT
    for bad in (None, {}, [], {"can_bad_frames": -1}, {"can_bad_frames": MAX_COUNT + 1},
                {"can_bad_frames": 1.5}, {"can_bad_frames": True}, {"can_bad_frames": "3"},
                {"icb_garbage": 3}):
        with pytest.raises(RequestError):
            parse_fault_request(bad)


def test_garbage_lines_and_bad_frames_are_what_they_claim():
    rng = random.Random(1)
    for _ in range(500):
        line = garbage_line(rng)
        assert line.endswith(b"\r") and line.count(b"\r") == 1 and b"\a" not in line
        with pytest.raises(ValueError):
            parse_frame(line[:-1])
        frame_id, data = bad_frame(rng)
        assert len(data) <= 8 and len(data) != MODULE_FRAME_LENGTHS[frame_id]


def read_lines(raw: socket.socket, n: int, timeout_s: float = 2.0) -> list[bytes]:
    buf = b""
    end = time.monotonic() + timeout_s
    while buf.count(b"\r") < n and time.monotonic() < end:
        try:
            buf += raw.recv(65536)
        except TimeoutError:
            pass
    return buf.split(b"\r")


def test_can_faults_reach_every_open_adapter_and_the_module_runs_on(live):
    with socket.create_connection(("127.0.0.1", live.can.port), timeout=0.2) as raw, \
            socket.create_connection(("127.0.0.1", live.can.port), timeout=0.2) as closed:
        raw.sendall(b"O\r")
        read_lines(raw, 10)
        reply = live.handle_fault({"can_garbage_lines": 50, "can_bad_frames": 40})
        assert reply["injected"] == {"can_garbage_lines": 50, "can_bad_frames": 40,
                                     "icb_garbage_bytes": 0}
        assert reply["receivers"] == {"can_adapters": 1, "icb": False}
        lines = read_lines(raw, 400)
        bad, good = 0, 0
        for line in lines:
            try:
                frame_id, data = parse_frame(line)
            except ValueError:
                bad += 1
                continue
            if frame_id in MODULE_FRAME_LENGTHS and len(data) != MODULE_FRAME_LENGTHS[frame_id]:
                bad += 1
            else:
                good += 1
        assert bad >= 90 and good > 100  # the module's own frames keep coming between them
        with pytest.raises(socket.timeout):
            closed.recv(100)  # a closed adapter hears nothing, noise included
    assert live.can.counters()["injected_lines"] == 50


def test_icb_garbage_then_the_exchange_resynchronises(live):
    with serial.serial_for_url(f"socket://127.0.0.1:{live.icb.port}", timeout=1.0) as port:
        port.write(rovcom.encode_command(rovcom.NEUTRAL))
        assert len(port.read(7)) == 7
        reply = live.handle_fault({"icb_garbage_bytes": 100})
        assert reply["receivers"]["icb"] is True
        assert len(port.read(100)) == 100
        port.write(rovcom.encode_command(rovcom.NEUTRAL))
        assert rovcom.decode_reply(port.read(7)).depth_raw > 0


def test_python_can_sees_the_bad_frames_as_module_frames(live):
    bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{live.can.port}",
                  bitrate=250000, sleep_after_open=0)
    try:
        assert bus.recv(1.0) is not None
        live.handle_fault({"can_bad_frames": 30})
        asm = nm.TripletAssembler()
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            msg = bus.recv(0.05)
            if msg is not None:
                asm.feed(msg.arbitration_id, bytes(msg.data), msg.timestamp)
        assert asm.frames_corrupt >= 10  # the triplet ids among the 30 (the rest: ACK/HELLO)
        assert asm.completed >= 50
    finally:
        bus.shutdown()
