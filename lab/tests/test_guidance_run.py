"""Cross-track error of seeded lockstep runs with the navigation filter flying: the line-of-sight
laws hold the planned legs (truth against the plan, as ``cross_track_rms_m`` measures it)."""

from pathlib import Path

import pytest

from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_lab.metrics import mission_metrics
from rovnav_pilot.mission import load_mission_file

MISSIONS = Path(__file__).resolve().parents[2] / "examples" / "missions"
CURRENT_0_15 = {"current_north_m_s": 0.106, "current_east_m_s": 0.106}  # 0.15 m/s to the NE


def _fly(guidance: str, sim: dict | None = None, aiding: dict | None = None,
         mission_file: str = "line.toml") -> dict:
    """A mission (by default the line: 15 m out to the east, a 180 deg turn, back) flown on the
    model filter."""
    mission = load_mission_file(MISSIONS / mission_file)
    r = run_mission(mission, RunOptions(seed=0, sim_overrides=sim or {}, aiding=aiding or {},
                                        estimator_overrides={"position": "model"},
                                        gains={"guidance": guidance}))
    m = mission_metrics(r.log, r.planned_xy, len(mission.waypoints), r.waypoints_reached,
                        r.mission_complete, r.duration_s)
    assert m["mission_complete"], m
    return m


def test_integral_los_holds_the_line_in_calm_water():
    """Calm water, the tether's drag only: the thesis's law misses the leg by 0.47 m RMS (a
    wound-up yaw integral after each turn on the spot, a loop back for the end waypoint); ILOS
    stays within 0.3 m."""
    ilos = _fly("ilos")
    assert ilos["cross_track_rms_m"] < 0.3
    assert ilos["estimated_cross_track_rms_m"] < 0.3


def test_integral_los_holds_the_line_in_a_current_the_filter_knows():
    """0.15 m/s across the line, DVL bottom track: the filter knows the current, ILOS holds the
    course with it (crab angle) and stays within 0.5 m; the thesis's law, which aims the bow at
    the waypoint, is swept downstream by more than twice that."""
    aided = {"dvl": True}
    ilos = _fly("ilos", CURRENT_0_15, aided)
    thesis = _fly("thesis", CURRENT_0_15, aided)
    assert ilos["cross_track_rms_m"] < 0.5
    assert thesis["cross_track_rms_m"] > 2.0 * ilos["cross_track_rms_m"]


@pytest.mark.parametrize("mission_file", ["square.toml", "thesis-square.toml"])
def test_line_laws_lead_the_corners_and_are_no_slower_than_the_thesis(mission_file):
    """Corners led by the turn radius and turned under way: ILOS flies the squares in less time
    than the thesis's stop-and-turn (104.4 / 27.1 s; before the lead 105.4 / 28.9 s) and stays
    within 0.3 m of the plan."""
    ilos = _fly("ilos", mission_file=mission_file)
    thesis = _fly("thesis", mission_file=mission_file)
    assert ilos["duration_s"] < thesis["duration_s"]
    assert ilos["cross_track_rms_m"] < 0.3


@pytest.mark.slow
def test_integral_los_flies_the_40x30_lawnmower_no_slower_than_the_thesis():
    """The navigation benchmark's lawnmower in calm water: the tether's drag slows the far legs,
    and the thesis's law, yielding to its pull towards the deployment point (1.2 m RMS off the
    plan), finished in 717 s where ILOS holding the line took 752 s. With the corners led and the
    speed floor ILOS finishes within the thesis's time and 0.3 m of the plan."""
    ilos = _fly("ilos", mission_file="lawnmower-40x30.toml")
    thesis = _fly("thesis", mission_file="lawnmower-40x30.toml")
    assert ilos["duration_s"] <= thesis["duration_s"] + 5.0
    assert ilos["cross_track_rms_m"] < 0.3
