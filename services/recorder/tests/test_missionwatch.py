"""The mission query: once per new mission, one at a time, held off after a failure."""

from __future__ import annotations

import time

from rovnav.messages import PilotStatus, encode
from rovnav.testing import wait_for
from rovnav_recorder.missionwatch import MissionWatch, mission_identity

STATUS = "rov/videoray/pilot/status"


class Sink:
    def __init__(self) -> None:
        self.missions: list[dict] = []

    def add_mission(self, vehicle: str, mission: dict, log_time_ns: int) -> bool:
        self.missions.append(mission)
        return True


def status(name: str, total: int) -> bytes:
    return encode(PilotStatus(t=0.0, seq=0, mode="idle", mission_name=name, waypoint_index=0,
                              waypoints_total=total, mission_complete=False))


def test_mission_identity_reads_only_well_formed_status():
    assert mission_identity(status("box", 4)) == ("box", 4)
    assert mission_identity(b"\xc1") is None


def test_queries_the_pilot_once_per_mission(session_factory):
    session = session_factory()
    served: list[float] = []

    def answer(query) -> None:
        from rovnav.messages import pack

        served.append(time.monotonic())
        query.reply(query.key_expr, pack({"ok": True, "name": "box", "waypoints": [
            {"x_m": 1.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 0.5}]}))

    queryable = session.declare_queryable("rov/videoray/@rpc/pilot/mission", answer)
    sink = Sink()
    watch = MissionWatch(session_factory(), sink, time.time_ns)
    time.sleep(0.3)
    for _ in range(20):
        watch.on_sample(STATUS, status("box", 1))
    assert wait_for(lambda: len(sink.missions) == 1)
    time.sleep(0.3)
    assert len(served) == 1 and watch.recorded == 1
    watch.on_sample(STATUS, status("other", 1))  # a new mission: asked again
    assert wait_for(lambda: len(sink.missions) == 2)
    queryable.undeclare()


def test_a_failed_query_is_not_repeated_for_every_status(session_factory):
    now = [0.0]
    watch = MissionWatch(session_factory(), Sink(), time.time_ns, timeout_s=0.2, retry_s=30.0,
                         monotonic=lambda: now[0])
    watch.on_sample(STATUS, status("box", 4))  # nobody serves the RPC
    assert wait_for(lambda: watch.failed == 1)
    for _ in range(50):
        watch.on_sample(STATUS, status("box", 4))
    time.sleep(0.5)
    assert watch.failed == 1
    now[0] = 31.0
    watch.on_sample(STATUS, status("box", 4))
    assert wait_for(lambda: watch.failed == 2)
