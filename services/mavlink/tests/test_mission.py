"""The mission protocol against the pilot's real RPC handlers: upload, download, bad items."""

from __future__ import annotations

import math

import pymap3d
import pytest
from mavtest import GCS_COMPONENT, GCS_SYSTEM, of_type, wire
from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.config import build
from rovnav_mavlink.bridge import Bridge
from rovnav_mavlink.config import MavlinkConfig

LAT0, LON0 = 47.3769, 8.5417
CFG = build(MavlinkConfig, {"origin_lat_deg": LAT0, "origin_lon_deg": LON0, "origin_alt_m": 400.0})
LINK = "udpin:127.0.0.1:1"


def item(seq, lat, lon, z, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=mav.MAV_CMD_NAV_WAYPOINT,
         p1=0.0, p2=0.0, as_int=True):
    cls = mav.MAVLink_mission_item_int_message if as_int else mav.MAVLink_mission_item_message
    x, y = (int(round(lat * 1e7)), int(round(lon * 1e7))) if as_int else (lat, lon)
    return cls(1, 1, seq, frame, command, 0, 1, p1, p2, 0.0, 0.0, x, y, z, 0)


def upload(bridge, items, now_s=0.0):
    """Play a GCS through an upload; returns everything the bridge answered."""
    out = bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, len(items), 0)), LINK, now_s)
    answers = list(out)
    for it in items:
        requests = of_type(out, "MISSION_REQUEST_INT")
        if not requests:
            break
        assert requests[-1].seq == it.seq
        out = bridge.on_message(wire(it), LINK, now_s)
        answers += out
    return answers


def download(bridge):
    out = bridge.on_message(wire(mav.MAVLink_mission_request_list_message(1, 1, 0)), LINK, 0.0)
    (count,) = of_type(out, "MISSION_COUNT")
    assert (count.target_system, count.target_component) == (GCS_SYSTEM, GCS_COMPONENT)
    items = []
    for seq in range(count.count):
        (got,) = bridge.on_message(wire(mav.MAVLink_mission_request_int_message(1, 1, seq, 0)), LINK, 0.0)
        items.append(got)
    bridge.on_message(wire(mav.MAVLink_mission_ack_message(1, 1, 0, 0)), LINK, 0.0)
    return items


def fields(m):
    return (m.seq, m.frame, m.command, m.param1, m.param2, m.x, m.y, m.z)


def offset(north_m, east_m):
    lat, lon, _ = pymap3d.ned2geodetic(north_m, east_m, 0.0, LAT0, LON0, 400.0)
    return lat, lon


def geodetic_mission():
    home = item(0, LAT0, LON0, 400.0, frame=mav.MAV_FRAME_GLOBAL_INT)
    return [home, item(1, *offset(20.0, 0.0), -2.0, p2=1.5), item(2, *offset(20.0, 15.0), -3.0),
            item(3, *offset(0.0, 15.0), -1.0, p2=2.0)]


def test_upload_in_lat_lon_loads_local_metres_into_the_pilot(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = upload(bridge, geodetic_mission())
    (ack,) = of_type(out, "MISSION_ACK")
    assert ack.type == mav.MAV_MISSION_ACCEPTED
    assert (ack.target_system, ack.target_component) == (GCS_SYSTEM, GCS_COMPONENT)
    wps = pilot.pilot.mission.as_dict()["waypoints"]
    assert len(wps) == 3  # item 0 (home) is not a waypoint
    # degE7 rounding is ~1 cm at most
    assert wps[0]["x_m"] == pytest.approx(20.0, abs=0.02) and wps[0]["y_m"] == pytest.approx(0.0, abs=0.02)
    assert wps[1]["y_m"] == pytest.approx(15.0, abs=0.02)
    assert [w["z_m"] for w in wps] == pytest.approx([2.0, 3.0, 1.0])
    assert [w["radius_m"] for w in wps] == pytest.approx([1.5, CFG.default_radius_m, 2.0])


def test_download_gives_back_the_uploaded_items_identical(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    sent = geodetic_mission()
    upload(bridge, sent)
    got = download(bridge)
    assert [fields(m) for m in got[1:]] == [fields(m) for m in sent[1:]]
    assert (got[0].x, got[0].y, got[0].z) == (int(LAT0 * 1e7), int(LON0 * 1e7), 400.0)


def test_a_mission_loaded_elsewhere_downloads_in_lat_lon(pilot):
    pilot("mission", {"name": "console", "waypoints": [
        {"x_m": 111.0, "y_m": 0.0, "z_m": 4.0, "radius_m": 0.5}]})
    bridge = Bridge(CFG, pilot, 0.0)
    home, wp = download(bridge)
    assert wp.frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT and wp.z == pytest.approx(-4.0)
    # 111 m north is about 0.001 deg of latitude (a degree of the meridian is ~111.2 km here)
    assert (wp.x - home.x) / 1e7 == pytest.approx(111.0 / 111_190.0, rel=2e-3)
    assert wp.y == home.y and wp.param2 == pytest.approx(0.5)


def test_local_ned_items_are_metres(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    local = mav.MAVLink_mission_item_int_message(1, 1, 1, mav.MAV_FRAME_LOCAL_NED, mav.MAV_CMD_NAV_WAYPOINT,
                                                 0, 1, 0.0, 0.0, 0.0, 0.0, 52_500, -30_000, 2.5, 0)
    out = upload(bridge, [item(0, LAT0, LON0, 0.0), local])
    assert of_type(out, "MISSION_ACK")[0].type == mav.MAV_MISSION_ACCEPTED
    (wp,) = pilot.pilot.mission.as_dict()["waypoints"]
    assert (wp["x_m"], wp["y_m"], wp["z_m"]) == pytest.approx((5.25, -3.0, 2.5))


def test_float_mission_items_are_accepted(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, 2, 0)), LINK, 0.0)
    out = bridge.on_message(wire(item(0, LAT0, LON0, 0.0, as_int=False)), LINK, 0.0)
    out = bridge.on_message(wire(item(1, *offset(5.0, 5.0), -1.0, as_int=False)), LINK, 0.0)
    assert of_type(out, "MISSION_ACK")[0].type == mav.MAV_MISSION_ACCEPTED
    (wp,) = pilot.pilot.mission.as_dict()["waypoints"]
    # float32 latitude near 47 deg resolves 4e-6 deg, about 0.4 m: why MISSION_ITEM_INT exists
    assert (wp["x_m"], wp["y_m"]) == pytest.approx((5.0, 5.0), abs=0.5)


BAD = [
    (item(1, math.nan, LON0, -1.0, as_int=False), mav.MAV_MISSION_INVALID_PARAM5_X),
    (item(1, LAT0, math.nan, -1.0, as_int=False), mav.MAV_MISSION_INVALID_PARAM6_Y),
    (item(1, LAT0, LON0, math.nan), mav.MAV_MISSION_INVALID_PARAM7),
    (item(1, LAT0, LON0, math.inf), mav.MAV_MISSION_INVALID_PARAM7),
    (item(1, 95.0, LON0, -1.0, as_int=False), mav.MAV_MISSION_INVALID_PARAM5_X),
    (item(1, LAT0, LON0, -1.0, p1=5.0), mav.MAV_MISSION_INVALID_PARAM1),
    (item(1, LAT0, LON0, -1.0, p2=-1.0), mav.MAV_MISSION_INVALID_PARAM2),
    (item(1, LAT0, LON0, -1.0, command=mav.MAV_CMD_DO_CHANGE_SPEED), mav.MAV_MISSION_UNSUPPORTED),
    (item(1, LAT0, LON0, -1.0, frame=mav.MAV_FRAME_BODY_FRD), mav.MAV_MISSION_UNSUPPORTED_FRAME),
    # the pilot's own rules: 0..58.5 m deep, radius at most 50 m
    (item(1, LAT0, LON0, -100.0), mav.MAV_MISSION_INVALID),
    (item(1, LAT0, LON0, 5.0), mav.MAV_MISSION_INVALID),  # 5 m above the surface
    (item(1, LAT0, LON0, 398.0, frame=mav.MAV_FRAME_GLOBAL_INT, p2=80.0), mav.MAV_MISSION_INVALID),
]


@pytest.mark.parametrize(("bad", "result"), BAD)
def test_bad_items_are_refused_with_a_reason_and_change_nothing(pilot, bad, result):
    pilot("mission", {"name": "before", "waypoints": [{"x_m": 1.0, "y_m": 2.0, "z_m": 1.0, "radius_m": 1.0}]})
    bridge = Bridge(CFG, pilot, 0.0)
    out = upload(bridge, [item(0, LAT0, LON0, 0.0), bad])
    (ack,) = of_type(out, "MISSION_ACK")
    assert ack.type == result
    assert "".join(t.text for t in of_type(out, "STATUSTEXT"))
    assert pilot.pilot.mission.name == "before"
    assert bridge.mission.uploads_refused == 1
    # the next upload starts afresh and works
    assert of_type(upload(bridge, geodetic_mission()), "MISSION_ACK")[0].type == mav.MAV_MISSION_ACCEPTED


def test_pilot_refusal_text_reaches_the_gcs(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = upload(bridge, [item(0, LAT0, LON0, 0.0), item(1, LAT0, LON0, -100.0)])
    chunks = of_type(out, "STATUSTEXT")
    text = "".join(t.text for t in chunks)
    assert text.startswith("pilot:") and "z_m" in text, text
    # longer than one STATUSTEXT: MAVLink 2 chunks with one id, numbered from 0
    assert len(chunks) > 1 and len({c.id for c in chunks}) == 1 and chunks[0].id != 0
    assert [c.chunk_seq for c in chunks] == list(range(len(chunks)))


@pytest.mark.parametrize("count", [0, 1, 5000])
def test_counts_without_waypoints_or_too_many_are_refused(pilot, count):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, count, 0)), LINK, 0.0)
    (ack,) = of_type(out, "MISSION_ACK")
    assert ack.type in (mav.MAV_MISSION_DENIED, mav.MAV_MISSION_NO_SPACE)
    assert not of_type(out, "MISSION_REQUEST_INT")


def test_a_lost_item_is_asked_again_then_the_upload_is_cancelled(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, 2, 0)), LINK, 0.0)
    retries = []
    t = 0.0
    for _ in range(20):
        t += 1.1
        retries += [m for _, m in bridge.tick(t) if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_ACK")]
    assert [m.get_type() for m in retries] == ["MISSION_REQUEST_INT"] * 5 + ["MISSION_ACK"]
    assert retries[-1].type == mav.MAV_MISSION_OPERATION_CANCELLED
    assert pilot.pilot.mission is None


def test_out_of_order_items_are_asked_again_and_repeats_dropped(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    mission = geodetic_mission()
    bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, 4, 0)), LINK, 0.0)
    bridge.on_message(wire(mission[0]), LINK, 0.0)
    (again,) = bridge.on_message(wire(mission[2]), LINK, 0.0)
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 1
    assert bridge.on_message(wire(mission[0]), LINK, 0.0) == []


def test_fence_and_rally_are_empty(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    for mtype in (mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY):
        (count,) = bridge.on_message(wire(mav.MAVLink_mission_request_list_message(1, 1, mtype)), LINK, 0.0)
        assert count.count == 0 and count.mission_type == mtype
        (ack,) = bridge.on_message(wire(mav.MAVLink_mission_count_message(1, 1, 3, mtype)), LINK, 0.0)
        assert ack.type == mav.MAV_MISSION_UNSUPPORTED


def test_messages_for_another_system_are_ignored(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    assert bridge.on_message(wire(mav.MAVLink_mission_count_message(7, 1, 3, 0)), LINK, 0.0) == []
    assert bridge.ignored == 1
