"""The filter on real IMU data: one BROAD trial (accelerometer, gyro, magnetometer, mocap truth)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("h5py")

from rovnav_estimator.broad_eval import evaluate  # noqa: E402

TRIAL = Path("/work/shared/data/broad/02_undisturbed_slow_rotation_B.hdf5")
MADGWICK_TUNED_TOTAL_DEG = 4.96  # BROAD case study, average over all 39 trials


@pytest.mark.skipif(not TRIAL.exists(), reason="BROAD data not available")
def test_slow_rotation_trial_with_thesis_tuning():
    r = evaluate(TRIAL)
    print(f"\n{r['trial']}: total {r['total_rmse_deg']:.2f} deg, heading {r['heading_rmse_deg']:.2f} deg, "
          f"inclination {r['inclination_rmse_deg']:.2f} deg over {r['movement_samples']} movement samples "
          f"(tuned Madgwick over all trials: {MADGWICK_TUNED_TOTAL_DEG} deg)")
    # Measured 8.9 / 8.2 / 3.5 deg with the thesis's tuning; a frame or sign mistake gives tens
    # of degrees, so these bounds catch regressions without pinning the exact value.
    assert r["total_rmse_deg"] < 12.0
    assert r["inclination_rmse_deg"] < 6.0
    assert r["heading_rmse_deg"] < 11.0
    assert r["movement_samples"] > 10_000
