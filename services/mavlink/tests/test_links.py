"""The bridge on real links: pymavlink as the ground station on loopback UDP and TCP, Zenoh on a
loopback router, the pilot's real node behind it and estimator states published on Zenoh."""

from __future__ import annotations

import hashlib
import os
import socket
import threading
import time

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink import mavutil, mavwp
from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.config import build
from rovnav.errors import ConfigError
from rovnav.messages import EstimatorState
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav_mavlink.config import MavlinkConfig
from rovnav_mavlink.link import load_signing_key, open_links
from rovnav_mavlink.service import MavlinkService
from rovnav_pilot.arming import Arming
from rovnav_pilot.node import PilotNode
from rovnav_pilot.pilot import Pilot

LAT0, LON0 = 59.9139, 10.7522


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]

ESTIMATOR_CHECKS = ("estimator_state", "estimator_finite", "estimator_aligned")


class Vehicle:
    """Pilot node + bridge on one Zenoh router, each on its own thread."""

    def __init__(self, router: str, endpoints: str, **settings):
        opts = SessionOptions(mode="client", connect=[router])
        self.pilot_shell = ServiceShell("pilot", opts)
        # no gateway in this rig: the pre-arm checks are the estimator's only
        self.pilot = Pilot(arming=Arming(checks=ESTIMATOR_CHECKS))
        self.node = PilotNode(self.pilot_shell, self.pilot)
        self.cfg = build(MavlinkConfig, {"endpoints": endpoints, "origin_lat_deg": LAT0,
                                         "origin_lon_deg": LON0, **settings})
        key = load_signing_key(self.cfg.signing_key_file) if self.cfg.signing_key_file else None
        links = open_links(tuple(endpoints.split(",")), 1, 1, key, self.cfg.allow_unsigned)
        self.shell = ServiceShell("mavlink", opts, announce=False)
        self.service = MavlinkService(self.shell, self.cfg, links)
        # the estimator's states come from an estimator, as in the system (the registry says so)
        self.estimator_shell = ServiceShell("estimator", opts)
        self.state_pub = self.estimator_shell.publisher(self.estimator_shell.keys.estimator_state)
        self.threads = [threading.Thread(target=self.node.run, daemon=True),
                        threading.Thread(target=self.service.run, daemon=True)]
        for t in self.threads:
            t.start()

    def publish_state(self, x=0.0, y=0.0, z=0.0):
        self.state_pub.put(EstimatorState(t=time.time(), seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0,
                                          x_m=x, y_m=y, z_m=z, aligned=True))

    def arm(self, gcs):
        """Arm as a ground station does: its HEARTBEAT, then COMPONENT_ARM_DISARM 1, with a
        fresh state for the pre-arm checks; the vehicle's HEARTBEAT then says armed."""
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        self.publish_state()
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait_msg(gcs, "COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED
        wait_msg(gcs, "HEARTBEAT", condition=lambda m: m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)

    def close(self):
        self.shell.stop_event.set()
        self.pilot_shell.stop_event.set()
        for t in self.threads:
            t.join(5)
        self.shell.close()
        self.estimator_shell.close()
        self.pilot_shell.close()


@pytest.fixture
def udp_vehicle(zenoh_router):
    port = free_udp_port()
    vehicle = Vehicle(zenoh_router, f"udpin:127.0.0.1:{port}")
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
    try:
        yield vehicle, gcs
    finally:
        gcs.close()
        vehicle.close()


def wait_msg(gcs, kind, timeout_s=5.0, condition=None, heartbeat=True):
    """The next ``kind`` message (a GCS heartbeat goes out each second meanwhile)."""
    end = time.monotonic() + timeout_s
    next_hb = 0.0
    while time.monotonic() < end:
        if heartbeat and time.monotonic() > next_hb:
            gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_hb = time.monotonic() + 1.0
        msg = gcs.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and (condition is None or condition(msg)):
            return msg
    raise AssertionError(f"no {kind} within {timeout_s} s")


def test_a_gcs_sees_a_submarine_where_the_state_says(udp_vehicle):
    vehicle, gcs = udp_vehicle
    hb = wait_msg(gcs, "HEARTBEAT")
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_SUBMARINE, mav.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert hb.get_srcSystem() == 1 and hb.get_msgbuf()[0] == 0xFD  # MAVLink 2
    vehicle.publish_state(x=100.0, y=-50.0, z=3.0)
    pos = wait_msg(gcs, "GLOBAL_POSITION_INT")
    assert pos.relative_alt == -3000 and pos.lat > LAT0 * 1e7 and pos.lon < LON0 * 1e7
    gcs.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN,
                              0, 0, 0, 0, 0, 0)
    origin = wait_msg(gcs, "GPS_GLOBAL_ORIGIN")
    assert origin.latitude == round(LAT0 * 1e7)


def test_upload_fly_and_download_over_udp(udp_vehicle):
    vehicle, gcs = udp_vehicle
    wait_msg(gcs, "HEARTBEAT")
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    home = mav.MAVLink_mission_item_int_message(1, 1, 0, mav.MAV_FRAME_GLOBAL_INT, 16, 0, 1, 0, 0, 0, 0,
                                                round(LAT0 * 1e7), round(LON0 * 1e7), 0.0)
    loader.add(home)
    for seq, (dlat, dlon, z) in enumerate([(2e-4, 0, -1.0), (2e-4, 3e-4, -2.0)], start=1):
        loader.add(mav.MAVLink_mission_item_int_message(
            1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, 0, 1, 0, 2.0, 0, 0,
            round((LAT0 + dlat) * 1e7), round((LON0 + dlon) * 1e7), z))
    gcs.mav.mission_count_send(1, 1, loader.count(), 0)
    while True:
        msg = wait_msg(gcs, ["MISSION_REQUEST_INT", "MISSION_ACK"])
        if msg.get_type() == "MISSION_ACK":
            break
        gcs.mav.send(loader.wp(msg.seq))
    assert msg.type == mav.MAV_MISSION_ACCEPTED
    waypoints = vehicle.pilot.mission.as_dict()["waypoints"]
    assert len(waypoints) == 2 and waypoints[1]["z_m"] == pytest.approx(2.0)

    vehicle.arm(gcs)
    vehicle.publish_state()
    gcs.mav.command_long_send(1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = wait_msg(gcs, "COMMAND_ACK")
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    hb = wait_msg(gcs, "HEARTBEAT", condition=lambda m: m.custom_mode == mav.SUB_MODE_AUTO)
    assert hb.base_mode & mav.MAV_MODE_FLAG_AUTO_ENABLED
    reached = []
    for wp in waypoints:  # the vehicle "arrives": the pilot decides what is reached
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        for _ in range(10):
            vehicle.publish_state(wp["x_m"], wp["y_m"], wp["z_m"])
            time.sleep(0.05)
        reached.append(wait_msg(gcs, "MISSION_ITEM_REACHED").seq)
    assert reached == [1, 2]

    gcs.mav.mission_request_list_send(1, 1, 0)
    count = wait_msg(gcs, "MISSION_COUNT")
    got = []
    for seq in range(count.count):
        gcs.mav.mission_request_int_send(1, 1, seq, 0)
        got.append(wait_msg(gcs, "MISSION_ITEM_INT", condition=lambda m, s=seq: m.seq == s))
    gcs.mav.mission_ack_send(1, 1, 0, 0)

    def key(m):
        return (m.seq, m.frame, m.command, m.param2, m.x, m.y, m.z)

    assert [key(m) for m in got[1:]] == [key(loader.wp(i)) for i in range(1, loader.count())]


def test_sticks_over_udp_reach_the_thrusters(udp_vehicle):
    vehicle, gcs = udp_vehicle
    wait_msg(gcs, "HEARTBEAT")
    vehicle.arm(gcs)
    gcs.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, mav.SUB_MODE_MANUAL, 0, 0, 0, 0, 0)
    assert wait_msg(gcs, "COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED
    wait_msg(gcs, "HEARTBEAT", condition=lambda m: m.custom_mode == mav.SUB_MODE_MANUAL)
    for _ in range(10):
        gcs.mav.manual_control_send(1, 800, 0, 500, 0, 0)
        time.sleep(0.03)
    end = time.monotonic() + 3
    while vehicle.service.bridge.commands.manual_forwarded == 0 and time.monotonic() < end:
        time.sleep(0.05)
    assert vehicle.service.bridge.commands.manual_forwarded > 0
    with vehicle.node.lock:
        demand, _ = vehicle.pilot.step(time.monotonic())
    assert demand.port > 0.0 and demand.starboard > 0.0


def test_signed_link_refuses_unsigned_commands(zenoh_router, tmp_path):
    port = free_udp_port()
    key_file = tmp_path / "key"
    key_file.write_text("a long shared passphrase\n")
    vehicle = Vehicle(zenoh_router, f"udpin:127.0.0.1:{port}", signing_key_file=str(key_file))
    unsigned = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=254, source_component=190)
    signed = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
    signed.setup_signing(hashlib.sha256(b"a long shared passphrase").digest(), sign_outgoing=True)
    try:
        for _ in range(3):
            unsigned.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, mav.SUB_MODE_MANUAL,
                                           0, 0, 0, 0, 0)
            time.sleep(0.2)
        assert vehicle.pilot.mode == "idle"
        signed.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, mav.SUB_MODE_MANUAL, 0, 0, 0, 0, 0)
        ack = wait_msg(signed, "COMMAND_ACK")
        assert ack.result == mav.MAV_RESULT_ACCEPTED and vehicle.pilot.mode == "manual"
        assert ack.get_signed()  # the vehicle signs what it sends
    finally:
        unsigned.close()
        signed.close()
        vehicle.close()


def test_tcp_server_link(zenoh_router, port):
    vehicle = Vehicle(zenoh_router, f"tcpin:127.0.0.1:{port}")
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
    try:
        hb = wait_msg(gcs, "HEARTBEAT")
        assert hb.type == mav.MAV_TYPE_SUBMARINE
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)
        assert wait_msg(gcs, "COMMAND_ACK").result == mav.MAV_RESULT_ACCEPTED  # disarm: always
    finally:
        gcs.close()
        vehicle.close()


def test_signing_key_file_forms(tmp_path):
    hex_key = tmp_path / "hex"
    hex_key.write_text("00" * 31 + "ff")
    assert load_signing_key(str(hex_key)) == bytes(31) + b"\xff"
    empty = tmp_path / "empty"
    empty.write_text("  \n")
    with pytest.raises(ConfigError):
        load_signing_key(str(empty))
    with pytest.raises(ConfigError):
        load_signing_key(str(tmp_path / "missing"))
