"""Builders shared by the pilot tests (as fixtures: test folders are not importable packages)."""

from __future__ import annotations

import pytest

from rovnav.messages import EstimatorState
from rovnav_pilot.arming import Arming
from rovnav_pilot.mission import Mission, Waypoint
from rovnav_pilot.pilot import Pilot


def _state(x_m: float = 0.0, y_m: float = 0.0, z_m: float = 0.0, yaw_rad: float = 0.0,
           t: float = 0.0) -> EstimatorState:
    return EstimatorState(t=t, seq=0, roll_rad=0.0, pitch_rad=0.0, yaw_rad=yaw_rad,
                          x_m=x_m, y_m=y_m, z_m=z_m, aligned=True)


def _mission(*points: tuple[float, float], z_m: float = 1.0, radius_m: float = 0.5,
             name: str = "test") -> Mission:
    return Mission(name, tuple(Waypoint(x, y, z_m, radius_m) for x, y in points))


@pytest.fixture
def make_state():
    """``make_state(x_m, y_m, z_m, yaw_rad)`` -> EstimatorState."""
    return _state


@pytest.fixture
def make_mission():
    """``make_mission((x, y), ..., z_m=1, radius_m=0.5)`` -> Mission."""
    return _mission


def _armed_pilot(**kwargs) -> Pilot:
    """A pilot armed at once with no pre-arm checks and no operator timeout (ArduSub's
    ARMING_CHECK = 0, FS_GCS_ENABLE = 0): for tests of what an armed pilot does. The checks and
    failsafes themselves are test_arming's."""
    pilot = Pilot(arming=Arming(0.0, checks=()), **kwargs)
    pilot.arm(0.0, "test")
    return pilot


@pytest.fixture
def armed_pilot():
    """``armed_pilot(gains=...)`` -> an armed Pilot (no pre-arm checks, no heartbeat timeout)."""
    return _armed_pilot
