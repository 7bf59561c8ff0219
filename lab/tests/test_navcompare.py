"""bench-nav's Monte-Carlo table: thesis vs new, its rows and the verdict that decides the defaults."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rovnav_lab import bench_nav, navcompare, navtable
from rovnav_lab import montecarlo as mc

REPO = Path(__file__).resolve().parents[2]
MISSION = str(REPO / "examples" / "missions" / "lawnmower-40x30.toml")


def _row(condition: str, variant: str, **metrics: float) -> dict:
    honest = {"final_error_pct_distance": 5.0, "position_rms_error_m": 1.0,
              "sigma_coverage_1": 0.39, "sigma_coverage_2": 0.86, "nees_mean": 2.0,
              "cross_track_rms_m": 0.3, "yaw_rms_error_deg": 1.0}
    return {"mission": "m", "condition": condition, "variant": variant, "runs": 1,
            "mission_complete": 1.0, **honest, **metrics}


def test_verdict_yes_only_when_new_is_no_worse_anywhere_and_better_somewhere():
    rows = [_row("calm", "thesis"), _row("calm", "new", final_error_pct_distance=1.0),
            _row("dvl", "thesis", nees_mean=20.0), _row("dvl", "new", nees_mean=2.5)]
    assert navcompare.verdict(rows) == (True, {})
    assert navcompare.verdict_line(rows) == "new better on every row: yes"
    # coverage is judged by its distance from the Gaussian's, not by size: 1.00 is not better
    rows[1]["sigma_coverage_1"] = 1.0
    # NEES by ratio to 2: 0.5 (4x conservative) is as far as 8 (4x overconfident), 9 is worse
    rows[2]["nees_mean"], rows[3]["nees_mean"] = 8.0, 9.0
    ok, failing = navcompare.verdict(rows)
    assert not ok and failing == {"calm": ["cov1"], "dvl": ["NEES"]}
    assert navcompare.verdict_line(rows) == \
        "new better on every row: no (rows where not: calm: cov1; dvl: NEES)"


def test_verdict_equal_rows_missing_variants_and_missing_metrics_are_not_better():
    equal = [_row("calm", "thesis"), _row("calm", "new")]
    assert navcompare.verdict(equal) == (False, {"calm": ["no column better"]})
    assert navcompare.verdict([_row("usbl", "thesis")]) == (False, {"usbl": ["missing new"]})
    assert navcompare.verdict([]) == (False, {})
    # a metric the new variant lacks counts against it; one neither has is not judged
    rows = [_row("calm", "thesis", yaw_rms_error_deg=math.nan, nees_mean=3.0),
            _row("calm", "new", yaw_rms_error_deg=math.nan, nees_mean=math.nan,
                 final_error_pct_distance=1.0)]
    assert navcompare.verdict(rows) == (False, {"calm": ["NEES"]})
    rows[1]["nees_mean"] = 2.0
    assert navcompare.verdict(rows) == (True, {})
    # inside the goal band, coverages are equally honest; outside, the nearer one is better;
    # what the table prints as equal is equal
    rows[0]["sigma_coverage_1"], rows[1]["sigma_coverage_1"] = 0.38, 0.44
    assert navcompare.verdict(rows) == (True, {})
    rows[0]["sigma_coverage_2"], rows[1]["sigma_coverage_2"] = 0.9996, 0.9999
    assert navcompare.verdict(rows) == (True, {})
    rows[0]["sigma_coverage_2"], rows[1]["sigma_coverage_2"] = 0.95, 1.0
    assert navcompare.verdict(rows) == (False, {"calm": ["cov2"]})
    rows[1]["sigma_coverage_2"] = 0.86
    # a mission the new variant leaves unfinished counts against it, however small its errors
    rows[1]["mission_complete"] = 0.4
    assert navcompare.verdict(rows) == (False, {"calm": ["done"]})


def test_conditions_are_navtables_as_simulator_settings_and_variants_spelled_out():
    calm, current, dvl, usbl = navcompare.conditions()
    assert calm.sim == {} and dvl.sim == {"dvl_enabled": True} and usbl.sim == {"usbl_enabled": True}
    assert current.sim["tether_length_m"] == 76.0
    assert math.hypot(current.sim["current_north_m_s"], current.sim["current_east_m_s"]) == \
        pytest.approx(0.18)
    with pytest.raises(ValueError, match="estimator"):
        navcompare.conditions(["calm-still-prior"])
    with pytest.raises(ValueError, match="per seed"):
        navcompare.conditions(["current-from-prior"])
    # each seed another site, its current the filter's default prior drawn for that seed
    site3, site4 = (navcompare.condition("current-from-prior", s) for s in (3, 4))
    assert site3.name == site4.name == "current-from-prior"
    assert site3.sim == navtable.prior_current(3) and site3.sim != site4.sim
    assert navcompare.per_site("current-from-prior") and not navcompare.per_site("calm")
    with pytest.raises(ValueError, match="guidance"):
        navcompare.new_variant("thesis")
    los = navcompare.new_variant("los")
    assert los.estimator == {"attitude": "eskf", "position": "model"} and los.gains == {"guidance": "los"}
    assert navcompare.new_variant() == mc.BUILTIN_VARIANTS["new"]  # rovnav lab montecarlo's "new"
    assert navcompare.THESIS.estimator == {"attitude": "thesis", "position": "thesis"}


@pytest.mark.slow
def test_bench_nav_prints_the_tiny_table_and_its_verdict(capsys, monkeypatch):
    summaries: list[list[dict]] = []
    run = navcompare.run

    def keep(*args, **kwargs):
        summaries.append(run(*args, **kwargs))
        return summaries[-1]

    monkeypatch.setattr(navcompare, "run", keep)
    assert bench_nav.main(["--table", "montecarlo", "--mission", MISSION, "--seeds", "1",
                           "--duration", "20", "--jobs", "2", "--sites", "1"]) == 0
    (summary,) = summaries
    assert [(r["condition"], r["variant"]) for r in summary] == [
        (c, v) for c in navcompare.CONDITIONS for v in ("thesis", "new")]
    by = {(r["condition"], r["variant"]): r for r in summary}
    for r in summary:
        assert r["runs"] == 1 and all(math.isfinite(r[c]) for c in navcompare.JUDGED)
    # each variant flew its own runs: the ESKF's yaw and the thesis filter's differ, and the
    # thesis's dead reckoning ignores the DVL while the navigation filter uses it
    assert by[("calm", "new")]["yaw_rms_error_deg"] != by[("calm", "thesis")]["yaw_rms_error_deg"]
    assert by[("dvl", "thesis")]["position_rms_error_m"] == \
        by[("calm", "thesis")]["position_rms_error_m"]
    assert by[("dvl", "new")]["position_rms_error_m"] < by[("calm", "new")]["position_rms_error_m"]

    out = capsys.readouterr().out.splitlines()
    rows = [line.split() for line in out if line.split()[:1] and line.split()[0] in navcompare.CONDITIONS]
    assert [r[:2] for r in rows] == [[c, v] for c in navcompare.CONDITIONS for v in ("thesis", "new")]
    assert float(rows[0][4]) == pytest.approx(by[("calm", "thesis")]["final_error_pct_distance"], abs=0.01)
    assert out[-2] == navcompare.verdict_line(summary)  # the printed verdict is the numbers'
