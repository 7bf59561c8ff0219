"""The bridge core: telemetry from rovnav samples, commands and sticks onto the pilot, failsafe."""

from __future__ import annotations

import math

import pytest
from mavtest import GCS_SYSTEM, PilotBackend, of_type, wire
from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav.config import build
from rovnav.messages import EstimatorState, PilotStatus
from rovnav_mavlink.bridge import Bridge
from rovnav_mavlink.config import MavlinkConfig
from rovnav_mavlink.modes import CUSTOM_MODES

CFG = build(MavlinkConfig, {"origin_lat_deg": 45.0, "origin_lon_deg": -63.0, "fs_gcs_timeout_s": 3.0})
LINK = "udpin:127.0.0.1:1"
WP = {"x_m": 10.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 1.0}


def state(x=0.0, y=0.0, z=0.0, yaw=0.0, sigma=0.0):
    return EstimatorState(t=0.0, seq=0, roll_rad=0.1, pitch_rad=-0.05, yaw_rad=yaw, x_m=x, y_m=y, z_m=z,
                          position_sigma_m=sigma, speed_m_s=0.3)


def status(mode="idle", index=0, total=0, reason="", name="m", complete=False, armed=False):
    return PilotStatus(t=0.0, seq=0, mode=mode, mission_name=name, waypoint_index=index,
                       waypoints_total=total, mission_complete=complete, reason=reason, state_stale=False,
                       armed=armed)


def sent(bridge, now_s):
    return [m for _, m in bridge.tick(now_s)]


def command(cmd, *params):
    p = [*params, *[0.0] * (7 - len(params))]
    return wire(mav.MAVLink_command_long_message(1, 1, cmd, 0, *p))


def test_telemetry_of_a_state(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    # one arc-minute of latitude north at 45 deg is 1852.3 m on WGS-84 (the nautical mile's origin)
    bridge.on_state(state(x=1852.3, y=0.0, z=2.5, yaw=3 * math.pi, sigma=1.25), 0.0)
    bridge.on_status(status("hold", armed=True), 0.0)
    out = sent(bridge, 0.0)
    (pos,) = of_type(out, "GLOBAL_POSITION_INT")
    assert (pos.lat / 1e7 - 45.0) * 60 == pytest.approx(1.0, abs=2e-4)
    assert pos.lon == -630000000
    assert pos.relative_alt == -2500 and pos.alt == -2500  # origin at sea level
    assert pos.hdg == 18000
    (att,) = of_type(out, "ATTITUDE")
    assert (att.roll, att.pitch) == pytest.approx((0.1, -0.05)) and abs(att.yaw) == pytest.approx(math.pi)
    (local,) = of_type(out, "LOCAL_POSITION_NED")
    assert (local.x, local.y, local.z) == pytest.approx((1852.3, 0.0, 2.5))
    (hud,) = of_type(out, "VFR_HUD")
    assert hud.alt == pytest.approx(-2.5) and hud.heading == 180
    (sigma,) = of_type(out, "NAMED_VALUE_FLOAT")
    assert sigma.name == "POS_SIGMA" and sigma.value == pytest.approx(1.25)
    (hb,) = of_type(out, "HEARTBEAT")
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_SUBMARINE, mav.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert hb.custom_mode == mav.SUB_MODE_ALT_HOLD and hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    (origin,) = of_type(out, "GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == (450000000, -630000000)
    assert of_type(out, "SYS_STATUS") and of_type(out, "HOME_POSITION")


def test_no_state_no_position_and_heartbeat_says_critical(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = sent(bridge, 0.0)
    assert not of_type(out, "ATTITUDE") and not of_type(out, "GLOBAL_POSITION_INT")
    (hb,) = of_type(out, "HEARTBEAT")
    assert hb.system_status == mav.MAV_STATE_CRITICAL
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED


def test_periods_are_kept(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    counts = {"ATTITUDE": 0, "HEARTBEAT": 0}
    for i in range(100):  # 1 s at 100 ticks/s
        now = i * 0.01
        bridge.on_state(state(), now)
        bridge.on_status(status(), now)
        for m in sent(bridge, now):
            if m.get_type() in counts:
                counts[m.get_type()] += 1
    assert counts == {"ATTITUDE": 10, "HEARTBEAT": 1}


def test_reason_changes_are_status_texts_once(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    texts = []
    for reason in ("state stale", "state stale", "turning to waypoint 2"):  # a tick between each
        bridge.on_status(status(reason=reason), 0.0)
        texts += [m.text for m in of_type(sent(bridge, 0.0), "STATUSTEXT")]
    assert texts == ["state stale", "turning to waypoint 2"]


def test_waypoints_reached_are_reported_in_order(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    reached = []
    for index in (0, 0, 1, 3, 4):  # a status can skip a waypoint (two reached between samples)
        bridge.on_status(status("auto", index, 4, complete=index == 4), 0.0)
        reached += [m.seq for m in of_type(sent(bridge, 0.0), "MISSION_ITEM_REACHED")]
    assert reached == [1, 2, 3, 4]
    bridge.on_status(status("auto", 0, 4), 0.0)  # restarted: nothing reached
    bridge.on_status(status("auto", 0, 2, name="other"), 0.0)
    assert not of_type(sent(bridge, 0.0), "MISSION_ITEM_REACHED")


def test_mission_current_is_item_being_flown(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_status(status("auto", 1, 3), 0.0)
    (cur,) = of_type(sent(bridge, 0.0), "MISSION_CURRENT")
    assert (cur.seq, cur.total, cur.mission_state) == (2, 4, mav.MISSION_STATE_ACTIVE)


@pytest.mark.parametrize("mode", ["manual", "hold", "idle"])
def test_set_mode_maps_custom_modes(pilot, mode):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_DO_SET_MODE, 1, CUSTOM_MODES[mode]), LINK, 0.0)
    (ack,) = of_type(out, "COMMAND_ACK")
    assert (ack.command, ack.result, ack.target_system) == (mav.MAV_CMD_DO_SET_MODE, mav.MAV_RESULT_ACCEPTED,
                                                           GCS_SYSTEM)
    assert pilot.pilot.mode == mode


def test_auto_without_a_mission_fails_with_the_pilots_words(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_MISSION_START), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_FAILED
    assert of_type(out, "STATUSTEXT")[0].text.startswith("pilot:")
    assert pilot.pilot.mode == "idle"


def test_mission_start_flies_auto(pilot):
    pilot("mission", {"name": "m", "waypoints": [WP]})
    pilot.pilot.on_state(state(), 0.0)  # AUTO needs a fresh state
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_MISSION_START), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    assert pilot.pilot.mode == "auto"


@pytest.mark.parametrize("custom", [0, 7, 1e9, math.nan])
def test_unknown_custom_modes_are_denied(pilot, custom):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_DO_SET_MODE, 1, custom), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_DENIED
    assert pilot.pilot.mode == "idle"


def test_set_mode_message(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_message(wire(mav.MAVLink_set_mode_message(1, 1, mav.SUB_MODE_MANUAL)), LINK, 0.0)
    assert pilot.pilot.mode == "manual"


def test_arm_disarm_is_the_pilots_arm_and_disarm(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    # the pilot's real pre-arm checks: no estimator state yet
    out = bridge.on_message(command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_FAILED
    assert of_type(out, "STATUSTEXT")[0].text.startswith("PreArm: estimator_state")
    assert not pilot.pilot.arming.armed
    pilot.pilot.arming.checks = ()  # ArduSub's ARMING_CHECK = 0
    out = bridge.on_message(command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    assert pilot.pilot.arming.armed and pilot.pilot.arming.operator == f"mavlink:{GCS_SYSTEM}"
    out = bridge.on_message(command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    assert not pilot.pilot.arming.armed


def test_the_heartbeat_armed_flag_is_the_pilots(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_status(status("auto", armed=False), 0.0)
    (hb,) = of_type(sent(bridge, 0.0), "HEARTBEAT")
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == mav.SUB_MODE_AUTO
    bridge.on_status(status("idle", armed=True), 1.0)
    (hb,) = of_type(sent(bridge, 1.0), "HEARTBEAT")
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED


def test_operator_heartbeat_while_gcs_heartbeats_arrive(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    assert bridge.operator_heartbeat(0.0) is None  # no ground station yet
    gcs_hb = wire(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    bridge.on_message(gcs_hb, LINK, 1.0)
    assert bridge.operator_heartbeat(1.0) == f"mavlink:{GCS_SYSTEM}"
    assert bridge.operator_heartbeat(1.5) is None  # once a second
    assert bridge.operator_heartbeat(2.0) == f"mavlink:{GCS_SYSTEM}"
    assert bridge.operator_heartbeat(3.4) is not None  # 2.4 s after the GCS's last
    assert bridge.operator_heartbeat(4.5) is None  # the GCS went quiet: no more vouching


def test_unknown_commands_are_acknowledged_unsupported(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_NAV_TAKEOFF), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_UNSUPPORTED


def test_autopilot_version_on_request(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
                            LINK, 0.0)
    (version,) = of_type(out, "AUTOPILOT_VERSION")
    assert version.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT


def test_motor_test_maps_onto_the_pilot_rpc():
    requests = []
    backend = PilotBackend({"motor_test": lambda r: requests.append(r) or {}})
    bridge = Bridge(CFG, backend, 0.0)
    out = bridge.on_message(command(mav.MAV_CMD_DO_MOTOR_TEST, 2, mav.MOTOR_TEST_THROTTLE_PERCENT, 70, 3),
                            LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    bridge.on_message(command(mav.MAV_CMD_DO_MOTOR_TEST, 3, mav.MOTOR_TEST_THROTTLE_PWM, 1300, 1), LINK, 0.0)
    assert requests == [{"thruster": "starboard", "thrust": pytest.approx(0.4), "seconds": 3.0},
                        {"thruster": "vertical", "thrust": pytest.approx(-0.5), "seconds": 1.0}]


def test_motor_test_refused_or_missing_is_failed(pilot):
    bridge = Bridge(CFG, pilot, 0.0)  # the pilot refuses: it is not armed
    out = bridge.on_message(command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 60, 1), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_FAILED
    assert "pilot: motor test needs the vehicle armed" in of_type(out, "STATUSTEXT")[0].text
    older = PilotBackend()
    older.handlers.pop("motor_test")  # an older pilot: the RPC times out
    out = Bridge(CFG, older, 0.0).on_message(command(mav.MAV_CMD_DO_MOTOR_TEST, 1, 0, 60, 1), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_FAILED
    assert "motor_test" in of_type(out, "STATUSTEXT")[0].text
    out = bridge.on_message(command(mav.MAV_CMD_DO_MOTOR_TEST, 9, 0, 60, 1), LINK, 0.0)
    assert of_type(out, "COMMAND_ACK")[0].result == mav.MAV_RESULT_DENIED


def _manual(x=0, y=0, z=500, r=0):
    return wire(mav.MAVLink_manual_control_message(1, x, y, z, r, 0))


def test_sticks_fly_manual_as_ardusub_maps_them(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    pilot.pilot.arming.checks = ()  # MANUAL needs no estimator: arm with no pre-arm checks
    bridge.on_message(command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1), LINK, 0.0)
    bridge.on_message(command(mav.MAV_CMD_DO_SET_MODE, 1, mav.SUB_MODE_MANUAL), LINK, 0.0)
    bridge.on_status(status("manual"), 0.0)
    bridge.on_message(_manual(x=500, z=1000, r=-250), LINK, 0.0)
    assert pilot.calls[-1] == ("manual", {"surge": 0.5, "yaw": -0.25, "heave": -1.0})  # z up: heave up
    demand, _ = pilot.pilot.step(0.05)
    assert demand.vertical != 0.0 and demand.port != 0.0
    assert bridge.commands.manual_forwarded == 1


def test_sticks_are_ignored_outside_manual_and_out_of_range(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    bridge.on_status(status("hold"), 0.0)
    bridge.on_message(_manual(x=1000), LINK, 0.0)
    bridge.on_status(status("manual"), 0.0)
    bridge.on_message(_manual(x=5000), LINK, 0.0)
    assert bridge.commands.manual_ignored == 2 and not any(n == "manual" for n, _ in pilot.calls)


def test_gcs_failsafe_holds_when_heartbeats_stop(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    gcs_hb = wire(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    bridge.on_message(command(mav.MAV_CMD_DO_SET_MODE, 1, mav.SUB_MODE_MANUAL), LINK, 0.0)
    t = 0.0
    while t < 10.0:  # heartbeats at 1 Hz keep it flying
        bridge.on_message(gcs_hb, LINK, t)
        bridge.on_status(status("manual"), t)
        sent(bridge, t)
        t += 0.5
    assert pilot.pilot.mode == "manual" and bridge.failsafes == 0
    texts = []
    while t < 14.5:  # silence
        bridge.on_status(status(pilot.pilot.mode), t)
        texts += [m.text for m in of_type(sent(bridge, t), "STATUSTEXT")]
        t += 0.5
    assert pilot.pilot.mode == "hold" and bridge.failsafes == 1
    assert "GCS failsafe: hold" in texts


def test_failsafe_leaves_a_mode_set_by_someone_else(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    pilot("mode", {"mode": "manual"})  # the console, say
    for i in range(20):
        bridge.on_status(status("manual"), i * 0.5)
        sent(bridge, i * 0.5)
    assert bridge.failsafes == 0 and pilot.pilot.mode == "manual"


def test_failsafe_action_idle():
    backend = PilotBackend()
    cfg = build(MavlinkConfig, {"fs_gcs_timeout_s": 1.0, "fs_gcs_action": "idle"})
    bridge = Bridge(cfg, backend, 0.0)
    bridge.on_message(command(mav.MAV_CMD_DO_SET_MODE, 1, mav.SUB_MODE_MANUAL), LINK, 0.0)
    sent(bridge, 0.5)
    assert backend.pilot.mode == "manual"
    sent(bridge, 1.2)
    assert backend.pilot.mode == "idle"


@pytest.mark.parametrize("junk", [math.nan, math.inf, -math.inf, 1e30, -1.0])
@pytest.mark.parametrize("cmd", [mav.MAV_CMD_DO_SET_MODE, mav.MAV_CMD_MISSION_START,
                                 mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_DO_MOTOR_TEST,
                                 mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_GET_HOME_POSITION])
def test_junk_parameters_get_one_ack_and_move_nothing(cmd, junk):
    backend = PilotBackend({"motor_test": lambda r: {}})
    bridge = Bridge(CFG, backend, 0.0)
    out = bridge.on_message(command(cmd, *[junk] * 7), LINK, 0.0)
    (ack,) = of_type(out, "COMMAND_ACK")
    assert ack.command == cmd
    assert backend.pilot.mode == "idle" or cmd == mav.MAV_CMD_MISSION_START
    assert not any(name == "motor_test" for name, _ in backend.calls)


def test_command_int_is_handled_like_command_long(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    msg = wire(mav.MAVLink_command_int_message(1, 1, 0, mav.MAV_CMD_DO_SET_MODE, 0, 0, 1,
                                               mav.SUB_MODE_MANUAL, 0, 0, 0, 0, 0))
    assert of_type(bridge.on_message(msg, LINK, 0.0), "COMMAND_ACK")[0].result == mav.MAV_RESULT_ACCEPTED
    assert pilot.pilot.mode == "manual"


def test_clear_all_is_denied_and_keeps_the_mission(pilot):
    pilot("mission", {"name": "keep", "waypoints": [WP]})
    bridge = Bridge(CFG, pilot, 0.0)
    out = bridge.on_message(wire(mav.MAVLink_mission_clear_all_message(1, 1, 0)), LINK, 0.0)
    assert of_type(out, "MISSION_ACK")[0].type == mav.MAV_MISSION_DENIED
    assert pilot.pilot.mission.name == "keep"


def test_flapping_reasons_are_rate_limited(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    texts = []
    for k in range(100):  # 10 s of a status at 10 Hz whose reason flaps every sample
        now = k * 0.1
        bridge.on_status(status(reason="position lost: holding" if k % 2 else "auto"), now)
        texts += [m.text for m in of_type(sent(bridge, now), "STATUSTEXT")]
    assert texts == ["auto", "position lost: holding"]  # each once in its 10 s
    bridge.on_status(status(reason="auto"), 10.5)
    assert [m.text for m in of_type(sent(bridge, 10.5), "STATUSTEXT")] == ["auto"]
    assert bridge.statustext_dropped == 98  # every flap in between, superseded unsent


def test_the_last_reason_of_a_quick_run_is_told_once_the_limit_allows(pilot):
    bridge = Bridge(CFG, pilot, 0.0)
    reasons = ["heading to waypoint 1", "heading to waypoint 2", "heading to waypoint 3",
               "heading to waypoint 4", "mission complete: holding depth and heading"]
    texts = []
    for k, reason in enumerate(reasons):
        bridge.on_status(status(reason=reason), k * 0.1)
        texts += [m.text for m in of_type(sent(bridge, k * 0.1), "STATUSTEXT")]
    assert texts == reasons[:3]  # the burst; waypoint 4 was superseded while held
    for k in range(5, 40):
        texts += [m.text for m in of_type(sent(bridge, k * 0.1), "STATUSTEXT")]
    assert texts[-1] == "mission complete: holding depth and heading" and len(texts) == 4


def test_many_different_reasons_at_once_are_a_burst_then_a_trickle():
    from rovnav_mavlink.textlimit import TextLimiter
    limiter = TextLimiter(repeat_s=10.0, rate_per_s=0.5, burst=3)
    assert [limiter.allow(f"r{k}", 0.0) for k in range(5)] == [True, True, True, False, False]
    assert not limiter.allow("r5", 1.0) and limiter.allow("r6", 2.0)
    assert not limiter.allow("r6", 9.0) and limiter.allow("r6", 12.0)  # the same text: 10 s apart
