"""The simulated DVL A50 and Underwater GPS on their real interfaces (TCP JSON, HTTP)."""

from __future__ import annotations

import json
import math
import socket
import time
import urllib.error
import urllib.request

import pytest
from rovnav.protocol import waterlinked as wl
from rovnav_sim.aiding import DvlMeasurement, UsblMeasurement
from rovnav_sim.aiding_servers import DvlServer, UgpsServer, UgpsState
from rovnav_sim.dvl_device import DvlDevice


def measurement(valid: bool = True, vx: float = 0.4, t: float = 10.0) -> DvlMeasurement:
    return DvlMeasurement(vx, -0.1, 0.02, valid, 0.006, 8.0 if valid else -1.0, t, {})


def test_velocity_line_is_one_protocol_line_with_the_specs_fields_and_units():
    dev = DvlDevice()
    line = dev.velocity_line(measurement(), validity_unix_s=1700000000.25,
                             transmission_unix_s=1700000000.44)
    assert line.endswith(b"\n") and line.count(b"\n") == 1
    obj = json.loads(line)
    assert obj["type"] == "velocity" and obj["format"].startswith("json_v3")
    assert obj["time_of_validity"] == 1700000000250000  # Unix microseconds
    assert obj["time_of_transmission"] == 1700000000440000
    r = wl.parse_dvl_velocity(obj)
    assert (r.vx_m_s, r.vy_m_s, r.vz_m_s, r.fom_m_s, r.altitude_m) == (0.4, -0.1, 0.02, 0.006, 8.0)
    assert [t["id"] for t in obj["transducers"]] == [0, 1, 2, 3]
    # each beam sees the velocity along its own axis; the four together give back the velocity
    beams = [t["velocity"] for t in obj["transducers"]]
    st = math.sin(math.radians(22.5))
    assert (beams[0] - beams[2]) / (2 * st) == pytest.approx((0.4 - 0.1) / math.sqrt(2))
    invalid = json.loads(dev.velocity_line(measurement(False), 1.0, 1.2))
    assert invalid["velocity_valid"] is False
    assert not any(t["beam_valid"] for t in invalid["transducers"])


def test_dead_reckoning_integrates_valid_velocities_and_resets_on_command():
    dev = DvlDevice()
    for k in range(11):  # 1 s at 10 Hz, 0.4 m/s forward, heading unchanged
        dev.integrate(measurement(t=10.0 + 0.1 * k), yaw_rad=0.3, t_s=10.0 + 0.1 * k)
    obj = json.loads(dev.dead_reckoning_line(1000.0, 0.0, 0.0, 0.3))
    p = wl.parse_dvl_position(obj)
    assert p.x_m == pytest.approx(0.4) and p.y_m == pytest.approx(-0.1) and p.yaw_deg == 0.0
    assert dev.dead_reckoning_line(1000.1, 0.0, 0.0, 0.3) is None  # 5 Hz
    reply = json.loads(dev.command(b'{"command": "reset_dead_reckoning"}'))
    assert reply == {"response_to": "reset_dead_reckoning", "success": True, "error_message": "",
                     "result": None, "format": wl.DVL_FORMAT, "type": "response"}
    dev.integrate(measurement(t=12.0), yaw_rad=1.0, t_s=12.0)
    assert dev.dr.x_m == 0.0 and dev.dr.yaw0_rad == 1.0


def test_commands_answer_like_the_device():
    dev = DvlDevice()
    cfg = json.loads(dev.command(b'{"command":"get_config"}'))
    assert cfg["success"] and cfg["result"]["range_mode"] == "auto"
    ok = json.loads(dev.command(b'{"command":"set_config","parameters":{"speed_of_sound":1480}}'))
    assert ok["success"] and dev.config.speed_of_sound == 1480
    for bad in (b'{"command":"set_config","parameters":{"warp":1}}', b'{"command":"fly"}',
                b"not json", b'{"parameters":{}}'):
        reply = json.loads(dev.command(bad))
        assert reply["success"] is False and reply["error_message"]
    assert dev.config.speed_of_sound == 1480


def read_lines(sock: socket.socket, n: int, timeout_s: float = 5.0) -> list[bytes]:
    buf, end = b"", time.monotonic() + timeout_s
    sock.settimeout(0.2)
    while buf.count(b"\n") < n and time.monotonic() < end:
        try:
            buf += sock.recv(65536)
        except TimeoutError:
            pass
    return buf.split(b"\n")[:n]


def test_dvl_server_sends_reports_to_every_client_and_answers_commands(port):
    server = DvlServer("127.0.0.1", port).start()
    try:
        a = socket.create_connection(("127.0.0.1", port))
        b = socket.create_connection(("127.0.0.1", port))
        deadline = time.monotonic() + 3.0
        while len(server._server.clients()) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        line = server.device.velocity_line(measurement(), 1.0, 1.2)
        assert server.broadcast(line) == 2
        assert read_lines(a, 1) == [line.rstrip(b"\n")] == read_lines(b, 1)
        a.sendall(b'{"command":"calibr')  # a command split across writes
        a.sendall(b'ate_gyro"}\n')
        (reply,) = read_lines(a, 1)
        assert json.loads(reply)["response_to"] == "calibrate_gyro"
        a.close()
        b.close()
    finally:
        server.stop()


def get(url: str) -> tuple[int, dict]:
    try:
        with urllib.request.urlopen(url, timeout=3.0) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read())


def test_ugps_server_serves_the_acoustic_frame_and_500_before_a_fix(port):
    state = UgpsState(topside_x_m=5.0, topside_y_m=-2.0, heading_deg=90.0)
    server = UgpsServer("127.0.0.1", port, state).start()
    base = f"http://127.0.0.1:{port}"
    try:
        assert get(base + wl.UGPS_RAW_PATH)[0] == 500  # no locator heard yet
        assert get(base + "/api/v1/nothing")[0] == 404
        state.update(UsblMeasurement(x_m=5.0, y_m=8.0, z_m=3.0, sigma_m=1.2, measured_t=0.0,
                                     valid=True, extra={}))
        code, raw = get(base + wl.UGPS_RAW_PATH)
        assert code == 200
        p = wl.parse_ugps_position(raw)
        # 10 m east of a topside facing east: 10 m along its forward mark
        assert (p.x_m, p.y_m, p.z_m, p.std_m) == pytest.approx((10.0, 0.0, 3.0, 1.2), abs=1e-9)
        code, filtered = get(base + wl.UGPS_FILTERED_PATH)
        assert code == 200 and filtered["x"] == pytest.approx(10.0)
        state.update(UsblMeasurement(5.0, 18.0, 3.0, 1.2, 1.0, True, {}))
        assert get(base + wl.UGPS_RAW_PATH)[1]["x"] == pytest.approx(20.0)
        assert 10.0 < get(base + wl.UGPS_FILTERED_PATH)[1]["x"] < 20.0  # smoothed
    finally:
        server.stop()
