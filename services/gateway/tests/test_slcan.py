"""The CAN side through python-can's real ``slcan`` interface over ``socket://`` to a fake
Lawicel device, the path the simulator and some USB adapters use; including the device going away."""

from __future__ import annotations

import random

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys
from rovnav.protocol import navmodule as nm
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions

from rovnav_gateway.can_link import bus_overrides
from rovnav_gateway.gateway import SERVICE, Gateway
from rovnav_gateway.testing import FakeSlcan, wait_for

KEYS = VehicleKeys()


def triplet(seq: int):
    return nm.encode_triplet(nm.RawTriplet(
        seq=seq % 16, accel_counts=[0, 0, 2162], gyro_counts=[0, 0, 0], imu_new_data=True, imu_alarm=False,
        heading_tenths=1800, temperature_tenths=150, pressure_adc=147, compass_fresh=True,
        compass_valid=True, gyro_range_code=1))


def test_slcan_over_tcp_with_reconnect(zenoh_router, session_factory):
    device = FakeSlcan()

    def on_frame(frame_id, data):  # the module answers commands
        sig = nm.decode(frame_id, data)
        device.send_frame(*nm.encode_ack(sig["TOKEN"], frame_id, "accepted", 0))

    device.on_frame = on_frame
    kwargs = bus_overrides("slcan", device.channel, 250000, ["sleep_after_open=0"])
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, kwargs, None, can_retry_s=0.1).start()
    client = session_factory()
    try:
        assert wait_for(lambda: device.is_open and gw.can.connected, timeout_s=5)
        assert "S5" in device.commands  # 250 kbit/s
        for seq in range(20):
            for fid, data in triplet(seq):
                device.send_frame(fid, data)
        assert wait_for(lambda: gw.decoder.assembler.completed == 20)
        reply = rpc.call(client, KEYS.rpc(SERVICE, "navmodule"), {"command": "reset"})
        assert reply["ok"] and reply["result"] == "accepted"

        device.hang_up.set()  # the TCP device goes away and comes back
        assert wait_for(lambda: device.connections == 2 and device.is_open, timeout_s=5)
        assert wait_for(lambda: gw.can.connected)
        for seq in range(20, 25):
            for fid, data in triplet(seq):
                device.send_frame(fid, data)
        assert wait_for(lambda: gw.decoder.assembler.completed == 25)
        assert gw.can.opens == 2 and gw.can.failures >= 1
        status = rpc.call(client, KEYS.rpc(SERVICE, "status"))
        assert status["can"]["frames_sent"] == 1 and status["can"]["acks"] == 1
    finally:
        gw.stop()
        shell.close()
        device.close()


def test_can_option_parsing():
    from rovnav.errors import ConfigError

    assert bus_overrides(None, None, None, ["sleep_after_open=0", "fd=true", "x=1.5", "y=abc"]) == {
        "sleep_after_open": 0, "fd": True, "x": 1.5, "y": "abc"}
    with pytest.raises(ConfigError):
        bus_overrides(None, None, None, ["nonsense"])


def garbage_lines(n: int, seed: int = 7) -> bytes:
    """``n`` lines of SLCAN noise ending in CR, of the four kinds the simulator injects: raw bytes
    (no frame letter first, often not UTF-8), an id that is not hex, a bad DLC, data not hex."""
    rng = random.Random(seed)
    noise = bytes(b for b in range(256) if b not in (0x07, 0x0A, 0x0D))
    first = bytes(b for b in noise if b not in b"tTzZ")  # as the simulator: no frame, no ack
    out = []
    for _ in range(n):
        kind = rng.randrange(4)
        if kind == 0:
            body = bytes([rng.choice(first)]) + bytes(rng.choice(noise) for _ in range(rng.randint(0, 29)))
        elif kind == 1:
            body = b"t1G%d" % rng.randint(0, 8) + b"0000"
        elif kind == 2:
            body = rng.choice([b"t101", b"t10", b"t", b"t101X" + b"00" * 6])
        else:
            body = b"t1036" + b"GHIJKLMNOPQR"
        out.append(body + b"\r")
    return b"".join(out)


def test_every_garbage_line_is_counted_and_the_link_stays_open(zenoh_router, session_factory):
    device = FakeSlcan()
    kwargs = bus_overrides("slcan", device.channel, 250000, ["sleep_after_open=0"])
    shell = ServiceShell(SERVICE, SessionOptions(connect=[zenoh_router]))
    gw = Gateway(shell, kwargs, None, can_retry_s=0.1).start()
    client = session_factory()
    try:
        assert wait_for(lambda: device.is_open and gw.can.connected, timeout_s=5)
        device.send_raw(garbage_lines(2000))
        for seq in range(10):  # frames behind the noise still arrive, on the same connection
            device.send_frames(triplet(seq))
        assert wait_for(lambda: gw.decoder.assembler.completed == 10, timeout_s=10)
        status = rpc.call(client, KEYS.rpc(SERVICE, "status"))
        assert status["can"]["frames_garbled"] == 2000, status["can"]
        assert status["can"]["opens"] == 1 and status["can"]["failures"] == 0
    finally:
        gw.stop()
        shell.close()
        device.close()


@pytest.mark.parametrize("line, valid", [
    ("t1016000102030405\r", True), ("t1010\r", True), ("T000001018AABBCCDD00112233\r", True),
    ("r1013\r", True), ("t1016000102030405ABCD\r", True), ("\r", True), ("\a", True),
    ("z\r", True), ("V1013\r", True), ("d1018" + "00" * 8 + "\r", True),
    ("t\r", False), ("t10\r", False), ("t101\r", False), ("t1G30000\r", False),
    ("t1036GHIJKLMNOPQR\r", False), ("t10160001\r", False), ("t1019" + "00" * 9 + "\r", False),
    ("#junk\r", False), ("V\x01\r", False), ("Vzz\r", False), ("F0A\r", True), ("N12ab\r", True),
])
def test_slcan_line_check(line, valid):
    from rovnav_gateway.slcan_bus import line_is_valid
    assert line_is_valid(line) is valid
