"""The whole system under ``rovnav up`` (simulator, gateway, estimator, pilot, MAVLink bridge)
flown by a pymavlink ground station: a mission in lat/lon uploaded, AUTO, every waypoint
reached, the mission read back identical."""

from __future__ import annotations

import os
import socket
import struct
import time

import pymap3d
import pytest

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav
from system import System, wait

pytestmark = pytest.mark.slow

LAT0, LON0 = 43.2965, 5.3698  # an origin in the harbour of Marseille


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def recv(gcs, kind, timeout_s=10.0, condition=None):
    end = time.monotonic() + timeout_s
    next_hb = 0.0
    while time.monotonic() < end:
        if time.monotonic() > next_hb:  # a GCS heartbeat each second keeps the failsafe quiet
            gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_hb = time.monotonic() + 1.0
        msg = gcs.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and (condition is None or condition(msg)):
            return msg
    raise AssertionError(f"no {kind} within {timeout_s} s")


def test_a_ground_station_flies_a_geodetic_mission_on_the_simulator():
    port = free_udp_port()
    env = {"ROVNAV_MAVLINK_ORIGIN_LAT_DEG": str(LAT0), "ROVNAV_MAVLINK_ORIGIN_LON_DEG": str(LON0)}
    sysm = System("--without", "video,console", "--seed", "3", "--gcs", f"udpin:127.0.0.1:{port}",
                  env=env).start()
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
    try:
        assert wait(lambda: gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5) is not None
                    or gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0), 60), \
            sysm.log()
        pos = recv(gcs, "GLOBAL_POSITION_INT", 60)  # the estimator runs
        assert abs(pos.lat / 1e7 - LAT0) < 1e-3 and abs(pos.lon / 1e7 - LON0) < 1e-3

        items = [mav.MAVLink_mission_item_int_message(
            1, 1, 0, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
            round(LAT0 * 1e7), round(LON0 * 1e7), 0.0)]
        for seq, (north, east) in enumerate([(1.5, 0.0), (1.5, 1.5), (0.0, 1.5)], start=1):
            lat, lon, _ = pymap3d.ned2geodetic(north, east, 0.0, LAT0, LON0, 0.0)
            items.append(mav.MAVLink_mission_item_int_message(
                1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_WAYPOINT, 0, 1,
                0, 0.5, 0, 0, round(lat * 1e7), round(lon * 1e7), -0.3))
        gcs.mav.mission_count_send(1, 1, len(items), 0)
        while True:
            msg = recv(gcs, ["MISSION_REQUEST_INT", "MISSION_ACK"])
            if msg.get_type() == "MISSION_ACK":
                break
            gcs.mav.send(items[msg.seq])
        assert msg.type == mav.MAV_MISSION_ACCEPTED, sysm.log()

        def armed():  # as QGC's Arm slider: COMPONENT_ARM_DISARM until the pre-arm checks pass
            gcs.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            return recv(gcs, "COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED

        assert wait(armed, 30), sysm.log()
        recv(gcs, "HEARTBEAT", condition=lambda m: m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                  mav.SUB_MODE_AUTO, 0, 0, 0, 0, 0)
        assert recv(gcs, "COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED
        reached = []
        while len(reached) < 3:
            reached.append(recv(gcs, "MISSION_ITEM_REACHED", 120).seq)
        assert reached == [1, 2, 3]
        recv(gcs, "HEARTBEAT", condition=lambda m: m.custom_mode == mav.SUB_MODE_ALT_HOLD)

        gcs.mav.mission_request_list_send(1, 1, 0)
        count = recv(gcs, "MISSION_COUNT")
        back = []
        for seq in range(count.count):
            gcs.mav.mission_request_int_send(1, 1, seq, 0)
            back.append(recv(gcs, "MISSION_ITEM_INT", condition=lambda m, s=seq: m.seq == s))
        gcs.mav.mission_ack_send(1, 1, 0, 0)

        def key(m):  # the float fields as the wire carries them (float32)
            f32 = [struct.unpack("<f", struct.pack("<f", v))[0] for v in (m.param1, m.param2, m.z)]
            return (m.seq, m.frame, m.command, m.x, m.y, *f32)

        assert [key(m) for m in back[1:]] == [key(m) for m in items[1:]]
    finally:
        gcs.close()
        rc = sysm.stop()
    assert rc == 0, sysm.log()
