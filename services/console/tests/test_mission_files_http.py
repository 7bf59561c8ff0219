"""Every shipped mission file loads through the console's HTTP API, in the pilot's own terms."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from rovnav.mission.document import read_mission_file
from rovnav_console.app import create_app
from rovnav_console.auth import OperatorAuth
from rovnav_console.bridge import Bridge
from rovnav_console.fanout import Hub
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.rpcs import PilotRpcs

MISSIONS = Path(__file__).resolve().parents[3] / "examples" / "missions"
SITE = {"lat_deg": 47.36, "lon_deg": 8.541}


class NoSession:
    def declare_subscriber(self, key, callback):  # the mission endpoints subscribe nothing
        raise AssertionError(f"unexpected subscription to {key}")


@pytest.fixture
def client():
    bridge = Bridge(session=NoSession(), vehicle="videoray", hub=Hub())  # type: ignore[arg-type]
    with TestClient(create_app(bridge, OperatorAuth("pw"))) as c:
        yield c


@pytest.mark.parametrize("name", sorted(p.name for p in MISSIONS.iterdir()))
def test_every_example_parses_and_the_pilot_takes_it(client, name):
    r = client.post("/api/mission/parse", json={"text": (MISSIONS / name).read_text(),
                                                 "filename": name})
    assert r.status_code == 200, r.text
    mission = r.json()["mission"]
    want = read_mission_file(MISSIONS / name).mission()
    assert mission["name"] == want.name == Path(name).stem
    assert len(mission["waypoints"]) == len(want.waypoints)
    rpcs = PilotRpcs(Pilot(), threading.Lock(), lambda: 0.0)
    assert rpcs.mission(mission) == {"name": want.name, "waypoints_total": len(want.waypoints)}


def test_plan_placed_with_the_vehicle_origin_when_given(client):
    text = (MISSIONS / "lake-square.plan").read_text()
    own = client.post("/api/mission/parse", json={"text": text, "filename": "lake-square.plan"})
    south = {"lat_deg": 47.36 - 10.0 / 111_195, "lon_deg": 8.541}  # about 10 m south of the home
    moved = client.post("/api/mission/parse", json={"text": text, "filename": "lake-square.plan",
                                                     "origin": south})
    a, b = own.json()["mission"]["waypoints"][0], moved.json()["mission"]["waypoints"][0]
    assert b["x_m"] - a["x_m"] == pytest.approx(10.0, abs=0.05)


def test_plan_and_wpl_export_and_read_back(client):
    mission = {"name": "m", "waypoints": [{"x_m": 5, "y_m": 2, "z_m": 1.5, "radius_m": 0.7}]}
    for fmt, marker in (("plan", '"fileType": "Plan"'), ("wpl", "QGC WPL 110")):
        out = client.post("/api/mission/format", json={"mission": mission, "format": fmt,
                                                        "origin": SITE})
        assert out.status_code == 200 and marker in out.text
        back = client.post("/api/mission/parse", json={"text": out.text, "filename": f"m.{fmt}",
                                                        "origin": SITE})
        wp = back.json()["mission"]["waypoints"][0]
        assert (wp["x_m"], wp["y_m"]) == pytest.approx((5.0, 2.0), abs=1e-3)
        assert (wp["z_m"], wp["radius_m"]) == (1.5, 0.7)
    no_origin = client.post("/api/mission/format", json={"mission": mission, "format": "plan"})
    assert no_origin.status_code == 400 and "origin" in no_origin.json()["error"]
    bad = client.post("/api/mission/parse", json={"text": '{"fileType": "Plan", "mission": {"items": []}}',
                                                  "filename": "x.plan"})
    assert bad.status_code == 400 and "no mission items" in bad.json()["error"]
