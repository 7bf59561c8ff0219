"""Cross-track error of seeded lockstep runs with the navigation filter flying: the line-of-sight
laws hold the planned legs (truth against the plan, as ``cross_track_rms_m`` measures it)."""

from pathlib import Path

from rovnav_lab.lockstep import RunOptions, run_mission
from rovnav_lab.metrics import mission_metrics
from rovnav_pilot.mission import load_mission_file

MISSIONS = Path(__file__).resolve().parents[2] / "examples" / "missions"
CURRENT_0_15 = {"current_north_m_s": 0.106, "current_east_m_s": 0.106}  # 0.15 m/s to the NE


def _fly(guidance: str, sim: dict | None = None, aiding: dict | None = None) -> dict:
    """The line mission (15 m out to the east, a 180 deg turn, back) flown on the model filter."""
    mission = load_mission_file(MISSIONS / "line.toml")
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
