"""Navigation metrics, the [sim] table, aiding in lockstep runs and the NEES consistency check."""

import math
from pathlib import Path

import numpy as np
import pytest
from rovnav.errors import ConfigError

from rovnav_lab.lockstep import RunOptions, run_mission, shadow_log
from rovnav_lab.metrics import mission_metrics, path_length_m, position_nees, uncertainty_metrics
from rovnav_lab.mission import sim_table
from rovnav_lab.nees import ensemble_nees, run_nees
from rovnav_pilot.mission import load_mission_file

MISSIONS = Path(__file__).resolve().parents[2] / "examples" / "missions"


def test_nees_and_coverage_of_a_known_gaussian():
    rng = np.random.default_rng(0)
    n = 20000
    pxx, pxy, pyy = 4.0, 1.0, 1.0
    e = rng.multivariate_normal([0, 0], [[pxx, pxy], [pxy, pyy]], n)
    log = {"est_x_m": e[:, 0], "est_y_m": e[:, 1], "true_x_m": np.zeros(n), "true_y_m": np.zeros(n),
           "est_pxx_m2": np.full(n, pxx), "est_pxy_m2": np.full(n, pxy), "est_pyy_m2": np.full(n, pyy)}
    m = uncertainty_metrics(log)
    assert m["nees_mean"] == pytest.approx(2.0, abs=0.05)
    assert m["sigma_coverage_1"] == pytest.approx(1 - math.exp(-0.5), abs=0.01)  # 39.3 %
    assert m["sigma_coverage_2"] == pytest.approx(1 - math.exp(-2.0), abs=0.01)  # 86.5 %
    # twice too confident: NEES 4x
    small = {k: log[k] / 4 for k in ("est_pxx_m2", "est_pxy_m2", "est_pyy_m2")}
    assert uncertainty_metrics({**log, **small})["nees_mean"] == pytest.approx(8.0, abs=0.2)
    assert np.isnan(position_nees(np.ones(1), np.ones(1), np.zeros(1), np.zeros(1), np.zeros(1))[0])


def test_prior_sites_draw_their_current_from_the_filters_prior():
    from rovnav_estimator.params import EstimatorParams
    from rovnav_lab import navtable

    draws = np.array([[c["current_north_m_s"], c["current_east_m_s"]]
                      for c in (navtable.prior_current(s) for s in range(400))])
    sigma0 = EstimatorParams().nav_current_sigma0_m_s
    assert draws.std(axis=0) == pytest.approx([sigma0, sigma0], rel=0.1)
    assert np.abs(draws.mean(axis=0)).max() < 3 * sigma0 / math.sqrt(400)
    assert navtable.prior_current(7) == navtable.prior_current(7)  # a seed is a site
    assert navtable.prior_current(7) != navtable.prior_current(8)


def test_ensemble_nees_band_is_the_chi_square_one():
    rng = np.random.default_rng(1)
    honest = [rng.chisquare(2, 500) for _ in range(5)]
    r = ensemble_nees(honest)
    assert r.band == pytest.approx((0.647, 4.096), abs=0.01)  # chi2(10)/5 at 2.5 % and 97.5 %
    assert r.share_in_band == pytest.approx(0.95, abs=0.03) and r.nees_mean == pytest.approx(2.0, abs=0.1)
    assert ensemble_nees([h * 3 for h in honest]).share_in_band < 0.6


def test_path_length():
    assert path_length_m(np.array([0.0, 3.0, 3.0]), np.array([0.0, 4.0, 0.0])) == pytest.approx(9.0)


def test_sim_table_is_read_and_checked(tmp_path):
    sim, aiding = sim_table(MISSIONS / "lawnmower-40x30-current.toml")
    assert sim == {"current_north_m_s": 0.127, "current_east_m_s": 0.127, "tether_length_m": 76.0}
    assert aiding == {}
    bad = tmp_path / "bad.toml"
    head = '[mission]\nname="x"\n[pattern]\ntype="line"\nz_m=1\nradius_m=1\nlength_m=5\n'
    bad.write_text(head + '[sim]\nwarp_drive = 1\n')
    with pytest.raises(ConfigError, match="warp_drive"):
        sim_table(bad)
    bad.write_text(head + '[sim]\ndvl = "yes"\n')
    with pytest.raises(ConfigError, match="dvl"):
        sim_table(bad)


def test_usbl_aided_model_filter_beats_dead_reckoning_in_a_current():
    """60 s of a lawnmower in a 0.15 m/s current: the model filter with USBL fixes stays close and
    learns the current; the thesis dead reckoning beside it (same fixes) does not learn it."""
    mission = load_mission_file(MISSIONS / "lawnmower-40x30.toml")
    r = run_mission(mission, RunOptions(
        seed=0, max_duration_s=90.0, sim_overrides={"current_east_m_s": 0.15},
        aiding={"usbl": True}, estimator_overrides={"position": "model"},
        shadows={"thesis": {"position": "thesis"}}))
    m = mission_metrics(r.log, r.planned_xy, 12, r.waypoints_reached, r.mission_complete, r.duration_s)
    assert m["position_rms_error_m"] < 1.5
    assert r.log["est_current_e_m_s"][-1] == pytest.approx(0.15, abs=0.06)
    assert r.counters["navfilter"]["usbl_used"] >= 70
    thesis = shadow_log(r.log, "thesis")
    assert not np.any(thesis["est_current_e_m_s"])


def test_pilot_holds_when_the_position_can_no_longer_be_trusted():
    """The current mission (limit 5 m) flown on the model filter told of a 0.2 m/s site: the
    sigma passes the limit within a minute and the pilot stops the mission there."""
    mission = load_mission_file(MISSIONS / "lawnmower-40x30-current.toml")
    sim, _ = sim_table(MISSIONS / "lawnmower-40x30-current.toml")
    r = run_mission(mission, RunOptions(seed=0, max_duration_s=60.0, sim_overrides=sim,
                                        estimator_overrides={"position": "model",
                                                             "nav_current_sigma0_m_s": 0.2}))
    lost = r.log["position_lost"] > 0
    sigma = r.log["est_sigma_m"]
    assert lost[-1] and not lost[0] and not r.mission_complete
    first = int(np.argmax(lost))
    assert sigma[first] > 5.0 and sigma[first - 1] <= 5.0
    held = slice(first + 3, None)  # thrust written a few exchanges later
    assert np.all(lost[held])
    assert np.all(np.abs(r.log["thr_port"][held] + r.log["thr_starboard"][held]) < 0.05)  # no surge


@pytest.mark.slow
def test_nees_of_seeded_calm_runs_is_in_the_chi_square_band():
    """The ensemble NEES (5 seeds, 2 dof each) of the model filter on 120 s of the lawnmower."""
    r = run_nees(str(MISSIONS / "lawnmower-40x30.toml"), [0, 1, 2, 3, 4], 120.0, "calm",
                 {"nav_current_sigma0_m_s": 0.0})
    assert r.band[0] <= r.nees_mean <= r.band[1], r


@pytest.mark.slow
def test_default_current_prior_is_not_overconfident_in_a_current():
    """0.18 m/s current, 76 m of tether, the filter told nothing about the site: the default
    current prior must cover it (with 0.1 m/s per axis the NEES was 5.9 and no sample lay
    within 2 sigma). A constant current keeps error/sigma constant, so the 1-sigma coverage of
    one site says how typical the site is; the NEES and the 2-sigma coverage are checked."""
    r = run_nees(str(MISSIONS / "lawnmower-40x30.toml"), [0, 1, 2], 120.0, "current+tether")
    assert r.band[0] <= r.nees_mean <= r.band[1], r
    assert r.coverage_2 >= 0.8, r
