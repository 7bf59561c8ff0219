"""The CAN side through python-can's real ``slcan`` interface over ``socket://`` to a fake
Lawicel device, the path the simulator and some USB adapters use; including the device going away."""

from __future__ import annotations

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
