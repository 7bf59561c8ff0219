"""Water Linked protocols against the manufacturer's own examples (docs.waterlinked.com, "DVL
A50/A125 TCP JSON API"; the Underwater GPS API's acoustic position), not only our generator."""

from __future__ import annotations

import json
import math

import pytest
from rovnav.errors import MessageError
from rovnav.protocol import waterlinked as wl

# The velocity report example of the JSON API page, as printed ("indented for legibility").
SPEC_VELOCITY = """
{
  "time": 106.3935775756836,
  "vx": -3.713480691658333e-05,
  "vy": 5.703703573090024e-05,
  "vz": 2.4990416932269e-05,
  "fom": 0.00016016385052353144,
  "covariance": [
    [2.4471841442164077e-08, -3.3937477272871774e-09, -1.6659699175747278e-09],
    [-3.3937477272871774e-09, 1.4654466085062268e-08, 4.0409570134514183e-10],
    [-1.6659699175747278e-09, 4.0409570134514183e-10, 1.5971971523143225e-09]
  ],
  "altitude": 0.4949815273284912,
  "transducers": [
    {"id": 0, "velocity": 0.00010825289791682735, "distance": 0.5568000078201294,
     "rssi": -30.494251251220703, "nsd": -88.73271179199219, "beam_valid": true},
    {"id": 1, "velocity": -1.4719001228513662e-05, "distance": 0.5663999915122986,
     "rssi": -31.095735549926758, "nsd": -89.5116958618164, "beam_valid": true},
    {"id": 2, "velocity": 2.7863150535267778e-05, "distance": 0.537600040435791,
     "rssi": -27.180519104003906, "nsd": -96.98075103759766, "beam_valid": true},
    {"id": 3, "velocity": 1.9419496311456896e-05, "distance": 0.5472000241279602,
     "rssi": -28.006759643554688, "nsd": -88.32147216796875, "beam_valid": true}
  ],
  "velocity_valid": true,
  "status": 0,
  "tracking_mode": "bottom",
  "format": "json_v3.2",
  "type": "velocity",
  "time_of_validity": 1638191471563017,
  "time_of_transmission": 1638191471752336
}
"""

SPEC_DEAD_RECKONING = """
{
  "ts": 49056.809,
  "x": 12.43563613697886467,
  "y": 64.617631152402609587,
  "z": 1.767641898933798075,
  "std": 0.001959984190762043,
  "roll": 0.6173566579818726,
  "pitch": 0.6173566579818726,
  "yaw": 0.6173566579818726,
  "type": "position_local",
  "status": 0,
  "format": "json_v3.1"
}
"""

SPEC_RESPONSE = ('{"response_to":"reset_dead_reckoning","success": true,"error_message": "",'
                 '"result": null,"format": "json_v3.1","type": "response"}')

# The acoustic position's fields as the API's swagger names them, and the newer release's extras.
UGPS_REPLY = ('{"position_valid": true, "receiver_distance": [21.5, 21.9, 22.1, 21.7], '
              '"receiver_nsd": [-90.1, -91.0, -89.5, -90.7], "receiver_rssi": [-40.2, -41.1, '
              '-39.9, -40.8], "receiver_valid": [true, true, true, true], "std": 1.3, '
              '"temp": 11.5, "x": 12.25, "y": -3.5, "z": 8.0}')


def on_the_wire(printed: str) -> bytes:
    """The device sends each report on one line: the printed example without its layout."""
    return "".join(printed.split()).encode() + b"\n"


def test_the_specs_velocity_example_parses_with_its_units():
    r = wl.parse_dvl_velocity(wl.loads_object(on_the_wire(SPEC_VELOCITY)))
    assert r.vx_m_s == pytest.approx(-3.713480691658333e-05)
    assert r.vz_m_s == pytest.approx(2.4990416932269e-05)
    assert r.fom_m_s == pytest.approx(0.00016016385052353144)
    assert r.altitude_m == pytest.approx(0.4949815273284912)
    assert r.velocity_valid is True and r.status == 0 and r.format == "json_v3.2"
    # Unix microseconds -> seconds; the example's report left 189 ms after its ping
    assert r.time_of_validity_s == pytest.approx(1638191471.563017)
    assert r.time_of_transmission_s - r.time_of_validity_s == pytest.approx(0.189319, abs=1e-6)
    assert r.time_since_last_ms == pytest.approx(106.3935775756836)
    assert [t["id"] for t in r.transducers] == [0, 1, 2, 3]
    assert r.covariance[0][0] == pytest.approx(2.4471841442164077e-08)


def test_the_specs_dead_reckoning_and_response_examples_parse():
    obj = wl.loads_object(on_the_wire(SPEC_DEAD_RECKONING))
    assert wl.report_type(obj) == "position_local"
    p = wl.parse_dvl_position(obj)
    assert (p.ts_s, p.x_m, p.std_m, p.yaw_deg) == pytest.approx(
        (49056.809, 12.43563613697886467, 0.001959984190762043, 0.6173566579818726))
    assert wl.report_type(wl.loads_object(SPEC_RESPONSE)) == "response"


def test_our_velocity_report_has_the_specs_fields_and_reads_back():
    spec_fields = set(json.loads(SPEC_VELOCITY))
    report = wl.parse_dvl_velocity(wl.loads_object(on_the_wire(SPEC_VELOCITY)))
    line = wl.dvl_line(wl.dvl_velocity_json(report))
    assert line.endswith(b"\n") and line.count(b"\n") == 1
    ours = json.loads(line)
    assert set(ours) == spec_fields
    assert ours["time_of_validity"] == 1638191471563017  # integer microseconds, as the device
    assert wl.parse_dvl_velocity(ours) == report
    dr = json.loads(wl.dvl_line(wl.dvl_position_json(wl.parse_dvl_position(
        json.loads(SPEC_DEAD_RECKONING)))))
    assert set(dr) == set(json.loads(SPEC_DEAD_RECKONING))


def test_ugps_acoustic_position_reads_the_apis_fields():
    p = wl.parse_ugps_position(wl.loads_object(UGPS_REPLY))
    assert (p.x_m, p.y_m, p.z_m, p.std_m, p.temp_c) == (12.25, -3.5, 8.0, 1.3, 11.5)
    assert p.position_valid and len(p.receivers["receiver_distance"]) == 4
    old = wl.parse_ugps_position({"std": 2.0, "temp": 10.0, "x": 1, "y": 2, "z": 3})
    assert old.position_valid  # releases without position_valid
    assert json.loads(json.dumps(wl.ugps_position_json(p))) == json.loads(UGPS_REPLY)


@pytest.mark.parametrize("line", [
    b"garbage\x00\xff", b"", b"[1, 2, 3]", b'"velocity"',
    on_the_wire(SPEC_VELOCITY)[:200],  # truncated mid-object
    on_the_wire(SPEC_VELOCITY).replace(b'"vx":-3.713480691658333e-05', b'"vx":NaN'),
    on_the_wire(SPEC_VELOCITY).replace(b'"vy":5.703703573090024e-05', b'"vy":Infinity'),
    on_the_wire(SPEC_VELOCITY).replace(b'"vz":2.4990416932269e-05', b'"vz":"0.1"'),
    on_the_wire(SPEC_VELOCITY).replace(b'"velocity_valid":true', b'"velocity_valid":1'),
    on_the_wire(SPEC_VELOCITY).replace(b'"fom":0.00016016385052353144,', b""),
    on_the_wire(SPEC_VELOCITY).replace(b'"time_of_validity":1638191471563017', b'"time_of_validity":1e999'),
])
def test_malformed_velocity_lines_raise_message_error(line):
    with pytest.raises(MessageError):
        wl.parse_dvl_velocity(wl.loads_object(line))


@pytest.mark.parametrize("body", [b"", b"<html>500</html>", b'{"x": 1, "y": 2, "z": 3}',
                                  b'{"x": NaN, "y": 2, "z": 3, "std": 1, "temp": 10}',
                                  b'{"x": 1, "y": 2, "z": 3, "std": 1, "position_valid": "yes"}'])
def test_malformed_ugps_replies_raise_message_error(body):
    with pytest.raises(MessageError):
        wl.parse_ugps_position(wl.loads_object(body))


def test_report_type_is_required():
    with pytest.raises(MessageError):
        wl.report_type({"vx": 0.0})
    assert math.isfinite(wl.parse_dvl_velocity(json.loads(on_the_wire(SPEC_VELOCITY)))
                         .time_of_validity_s)
