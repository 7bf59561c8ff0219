"""`rovnav thrusters test`'s report, from samples as they arrive (no services needed)."""

from __future__ import annotations

import math

import pytest

from rovnav_launcher import thrusters
from rovnav_launcher.thrusters import Watch, expected_motion, summarize


@pytest.mark.parametrize("thruster, thrust, motion", [
    ("port", 0.2, "clockwise and forward"), ("port", -0.2, "anticlockwise and backward"),
    ("starboard", 0.2, "anticlockwise and forward"), ("starboard", -0.2, "clockwise and backward"),
    ("vertical", 0.2, "down"), ("vertical", -0.2, "up")])
def test_expected_motion(thruster, thrust, motion):
    assert expected_motion(thruster, thrust) == motion


def _truth(r, u, force):
    return {"x_m": u, "y_m": 0.0, "z_m": 0.0, "yaw_rad": r, "r_rad_s": r, "u_m_s": u, "w_m_s": 0.0,
            "thrusters": {"port": force, "starboard": 0.0, "vertical": 0.0},
            "thrust_n": {"port": 5.64 * force * force, "starboard": 0.0, "vertical": 0.0},
            "icb_currents": [round(force * 220), 0, 0], "icb_direction_bits": [False, False, False]}


def test_summary_takes_the_response_from_before_the_start_to_the_last_running_sample():
    w = Watch()
    w.samples = {
        # still turning anticlockwise from an earlier test when this one starts
        "sim/truth": [(0.0, _truth(-0.2, 0.0, 0.0)), (1.0, _truth(0.1, 0.1, 0.2)),
                      (2.0, _truth(0.25, 0.15, 0.2)), (2.5, _truth(0.1, 0.1, 0.0))],
        "gateway/thrusters": [(0.5, {"reason": "startup", "port": 0.0, "raw": bytes(8)}),
                              (1.5, {"reason": "demand", "port": 0.2, "starboard": 0.0, "vertical": 0.0,
                                     "raw": bytes.fromhex("23312c0000000000")})],
        "estimator/state": [(0.1, {"yaw_rad": 0.0}), (2.4, {"yaw_rad": math.radians(20)})],
    }
    report = summarize("port", 0.2, w, 0.0, 3.0)
    assert report["bytes_written"] == "23 31 2c 00 00 00 00 00"
    assert report["gateway_force"] == {"port": 0.2, "starboard": 0.0, "vertical": 0.0}
    assert report["estimated_yaw_change_deg"] == pytest.approx(20.0)
    sim = report["sim"]
    assert sim["yaw_rate_deg_s"] == pytest.approx(math.degrees(0.45))  # 0.25 - (-0.2)
    assert sim["observed_motion"] == "clockwise and forward" and sim["agrees"]
    assert report["samples"]["sim/truth"] == 4


def test_no_simulator_no_sim_section_and_bad_samples_are_counted():
    w = Watch()

    class Sample:
        class payload:  # noqa: N801 - the shape of a zenoh sample's payload
            @staticmethod
            def to_bytes():
                return b"\xc1 not msgpack"

    w.on("sim/truth")(Sample())
    assert w.bad == 1 and w.get("sim/truth") == []
    report = summarize("vertical", 0.3, w, 0.0, 1.0)
    assert "sim" not in report and report["bytes_written"] == ""


def test_cli_with_a_bad_endpoint_exits_2(capsys):
    assert thrusters.main(["test", "port", "--connect", "nonsense"]) == 2
    err = capsys.readouterr().err
    assert "rovnav thrusters:" in err and "endpoint" in err
