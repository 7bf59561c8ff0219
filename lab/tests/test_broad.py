"""The attitude filters on real IMU data: a slice of one BROAD trial (accelerometer, gyro,
magnetometer, optical truth), scored with BROAD's metric."""

from __future__ import annotations

from pathlib import Path

import pytest

from rovnav_lab import bench_nav, broad

TRIAL = Path(broad.DEFAULT_DATA) / "02_undisturbed_slow_rotation_B.hdf5"
pytestmark = pytest.mark.skipif(not TRIAL.exists(), reason="BROAD data not available")


@pytest.fixture(scope="module")
def slice_02() -> dict:
    data = broad.load_trial(TRIAL)
    # 30 s at rest, then 45 s of slow rotations
    return broad.slice_trial(data, 0, int(75 * data["rate_hz"]))


def test_slice_has_movement(slice_02):
    assert slice_02["movement"].sum() > 5_000


@pytest.mark.parametrize("engine, bound_deg", [
    # Measured on this slice: thesis 5.2, eskf 1.0, vqf 1.1 deg. A frame or sign mistake gives
    # tens of degrees; the thesis filter's bound catches a regression of its own tuning.
    ("thesis", 8.0), ("eskf", 2.0), ("vqf", 2.0)])
def test_total_rmse_on_a_slice(slice_02, engine, bound_deg):
    r = broad.score(slice_02, broad.engine_quat(slice_02, engine))
    print(f"\n{engine}: total {r['total_rmse_deg']:.2f}, heading {r['heading_rmse_deg']:.2f}, "
          f"inclination {r['inclination_rmse_deg']:.2f} deg")
    assert r["total_rmse_deg"] < bound_deg


def test_eskf_beats_the_thesis_filter_on_the_slice(slice_02):
    thesis = broad.score(slice_02, broad.engine_quat(slice_02, "thesis"))["total_rmse_deg"]
    eskf = broad.score(slice_02, broad.engine_quat(slice_02, "eskf"))["total_rmse_deg"]
    assert eskf < 0.5 * thesis


def test_bench_table_prints_every_engine(tmp_path, capsys):
    short = tmp_path / "short.hdf5"
    import h5py

    with h5py.File(TRIAL, "r") as src, h5py.File(short, "w") as dst:
        n = int(45 * src.attrs["sampling_rate"])
        for key in ("imu_acc", "imu_gyr", "imu_mag", "movement", "opt_quat"):
            dst[key] = src[key][:n]
        dst.attrs["sampling_rate"] = src.attrs["sampling_rate"]
    assert bench_nav.main(["--table", "broad", "--broad", str(short)]) == 0
    out = capsys.readouterr().out
    assert "short" in out and "mean" in out
    for engine in broad.ENGINES:
        assert engine in out


FAST_TRIAL = Path(broad.DEFAULT_DATA) / "07_undisturbed_fast_rotation_B.hdf5"


@pytest.mark.skipif(not FAST_TRIAL.exists(), reason="BROAD data not available")
def test_eskf_follows_fast_rotations_beyond_the_adis_range():
    # 30 s at rest, then 30 s of fast rotations whose rates reach 25 rad/s (127 samples above
    # the ADIS16354's 20 rad/s with margin). Measured: 1.85 deg with BROAD's IMU range, VQF 2.07;
    # with the ADIS range those samples are refused and never integrated: 20.4 deg.
    data = broad.load_trial(FAST_TRIAL)
    fast = broad.slice_trial(data, 0, int(60 * data["rate_hz"]))
    assert (abs(fast["gyr"]) > 20.0).any(axis=1).sum() > 100
    r = broad.score(fast, broad.engine_quat(fast, "eskf"))
    print(f"\neskf fast rotation: total {r['total_rmse_deg']:.2f} deg")
    assert r["total_rmse_deg"] < 3.0
