"""BROAD trials through the estimator (either attitude filter) and through VQF, scored with the
publication's error metrics.

BROAD (Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021; CC BY 4.0) gives accelerometer
(m/s^2), gyroscope (rad/s) and magnetometer (uT) at 285.7 Hz, an optical reference orientation
``opt_quat`` (IMU frame relative to an ENU earth frame, already aligned to the magnetic heading)
and a ``movement`` mask.

Frames (BROAD's are not ours):

- BROAD IMU frame I: z up when lying flat (the accelerometer reads +9.81 on z at rest). Our
  BODY is z down, so BODY = I rotated by pi about x: v_body = [v_x, -v_y, -v_z] for the
  accelerometer, gyroscope and magnetometer alike. This keeps the specific-force convention of
  docs/api.md (at rest, level: [0, 0, -9.81]).
- Earth: our T frame is NED (x north, y east, z down); BROAD's is ENU. v_ENU = M v_NED with
  M = [[0, 1, 0], [1, 0, 0], [0, 0, -1]].
- Estimated orientation for the metrics: q(ENU <- I) = q(M) * q(NED <- BODY) * q(Rx(pi)).

The thesis filter expects an OS4000-T (tilt-compensated heading). BROAD has only a raw
magnetometer, so the heading fed to it is the magnetometer levelled with the estimator's latest
roll and pitch (before the filter is aligned: the accelerometer's tilt). The ESKF takes the raw
field instead (the sample's ``extra["mag_body"]``) and checks it for disturbances itself.
VQF (Laidig and Seel 2023, the same group's filter, ``pip install vqf``) runs offline on the
whole trial in IMU coordinates with its default parameters.

Metrics, as the BROAD publication defines them: the error quaternion in earth coordinates
q_e = q_est * q_ref^-1; total error 2 acos|w|, heading error 2 atan|z / w|, inclination error
2 acos sqrt(w^2 + z^2); RMSE over the movement samples (reference NaNs ignored). The reference is
aligned to the magnetometer's north by the dataset, so the published numbers remove no extra
offset; ``*_offset_removed`` additionally removes the mean heading offset (what a 6D comparison
or an uncalibrated declination would need) and is reported for information.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from rovnav.config import updated
from rovnav.errors import RequestError
from rovnav.messages import NavModuleSample

from rovnav_estimator.core import Estimator
from rovnav_estimator.model import tilt_compensated_heading, tilt_from_specific_force
from rovnav_estimator.params import EstimatorParams

# BROAD (Laidig et al., 2021) as laid out beside the checkout: <repo>/../shared/data/broad;
# ROVNAV_BROAD_DIR points elsewhere.
DEFAULT_DATA = os.environ.get("ROVNAV_BROAD_DIR") or str(
    Path(__file__).resolve().parents[3].parent / "shared" / "data" / "broad")
BODY_FROM_IMU = np.array([1.0, -1.0, -1.0])  # Rx(pi), applied component-wise
Q_ENU_FROM_NED = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])  # pi about (x+y)/sqrt 2
Q_BODY_FROM_IMU = np.array([0.0, 1.0, 0.0, 0.0])  # pi about x
SURFACE_ADC = 147  # about one atmosphere through the pressure chain; depth is not evaluated


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of [w, x, y, z] quaternions, row-wise for (N, 4) arrays."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, float) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_euler_zyx(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """q(T <- BODY) = qz(yaw) qy(pitch) qx(roll), (N, 4)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack([cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                     cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr], axis=-1)


def broad_errors_deg(q_est: np.ndarray, q_ref: np.ndarray, movement: np.ndarray) -> dict:
    """BROAD's total/heading/inclination RMSE (deg) over ``movement`` samples."""
    q_est = q_est / np.linalg.norm(q_est, axis=1)[:, None]
    q_ref = q_ref / np.linalg.norm(q_ref, axis=1)[:, None]
    e = quat_multiply(q_est, quat_conjugate(q_ref))
    w, z = e[:, 0], e[:, 3]
    total = 2 * np.arccos(np.clip(np.abs(w), 0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        heading = 2 * np.arctan(np.abs(z / w))
    incl = 2 * np.arccos(np.clip(np.sqrt(w ** 2 + z ** 2), 0, 1))

    def rmse(v: np.ndarray) -> float:
        return float(np.degrees(np.sqrt(np.nanmean(v[movement] ** 2))))

    return {"total_rmse_deg": rmse(total), "heading_rmse_deg": rmse(heading),
            "inclination_rmse_deg": rmse(incl)}


def remove_heading_offset(q_est: np.ndarray, q_ref: np.ndarray, movement: np.ndarray) -> np.ndarray:
    """q_est rotated about the earth's vertical by minus its mean heading error."""
    e = quat_multiply(q_est, quat_conjugate(q_ref))
    e = e * np.sign(e[:, :1] + 1e-300)  # same hemisphere, so the angle is the short way
    angle = 2 * np.arctan2(e[:, 3], e[:, 0])
    ok = movement & np.isfinite(angle)
    offset = math.atan2(np.sin(angle[ok]).mean(), np.cos(angle[ok]).mean())
    q_fix = np.array([math.cos(-offset / 2), 0.0, 0.0, math.sin(-offset / 2)])
    return quat_multiply(q_fix, q_est)


def load_trial(path: str | Path) -> dict:
    import h5py  # a lab dependency (extra "lab"); the service never needs it

    with h5py.File(path, "r") as f:
        return {"acc": f["imu_acc"][:], "gyr": f["imu_gyr"][:], "mag": f["imu_mag"][:],
                "movement": f["movement"][:].astype(bool), "opt_quat": f["opt_quat"][:],
                "rate_hz": float(f.attrs["sampling_rate"])}


# BROAD's IMU reads up to 2000 deg/s and 16 g (trial 07 turns at 25 rad/s, trial 24's taps
# reach 155 m/s^2): the estimator's default range is the ADIS16354's, which would refuse those
# samples as impossible and leave the fastest turns unintegrated. Both filters get this range.
BROAD_IMU = {"imu_gyro_range_rad_s": math.radians(2000.0), "imu_accel_range_m_s2": 16 * 9.81}

# The ESKF's noise densities for BROAD's IMU (tuned on these trials, as VQF's defaults were
# tuned on BROAD); everything else is the estimator's default.
# BROAD's hand-held motions are violent (3-8 g, 25 rad/s): the specific force is averaged in the
# T frame over 3 s before each accelerometer update, where the translations' accelerations
# cancel (mean = change of velocity / 3 s), instead of the per-sample norm test the ROV uses.
BROAD_ESKF = {**BROAD_IMU, "attitude": "eskf", "eskf_accel_noise_m_s2_sqrt_hz": 0.15,
              "eskf_accel_window_s": 3.0, "eskf_accel_dynamic_s": 0.0,
              "eskf_accel_reject_m_s2": 100.0, "eskf_heading_noise_rad_sqrt_hz": 0.02,
              "eskf_gyro_bias_walk_rad_s2_sqrt_hz": 5e-5, "eskf_rest_s": 1.5}


def slice_trial(data: dict, start: int, stop: int) -> dict:
    """Samples [start, stop) of a trial (for short tests)."""
    return {k: (v[start:stop] if isinstance(v, np.ndarray) else v) for k, v in data.items()}


def run_estimator(data: dict, params: EstimatorParams | None = None,
                  calibrate_s: float = 1.0, stats: dict | None = None) -> np.ndarray:
    """Feed a trial through the estimator; returns [roll, pitch, yaw] per sample (N, 3) rad.
    ``stats``, if given, receives ``update_us``: CPU time per ``Estimator.update`` call."""
    est = Estimator(params or EstimatorParams())
    raw_mag = est.params.attitude == "eskf"
    acc = data["acc"] * BODY_FROM_IMU
    gyr = data["gyr"] * BODY_FROM_IMU
    mag = data["mag"] * BODY_FROM_IMU
    dt = 1.0 / data["rate_hz"]

    def sample(i: int, roll: float, pitch: float) -> NavModuleSample:
        heading = math.degrees(tilt_compensated_heading(mag[i], roll, pitch)) % 360.0
        extra = {"mag_body": mag[i].tolist()} if raw_mag and np.all(np.isfinite(mag[i])) else {}
        return NavModuleSample(t=i * dt, seq=i, accel_body_m_s2=acc[i].tolist(),
                               gyro_body_rad_s=gyr[i].tolist(), heading_deg=heading,
                               temperature_c=20.0, pressure_adc=SURFACE_ADC,
                               pressure_pa=0.0, compass_valid=True, compass_fresh=True,
                               extra=extra)

    n_cal = int(calibrate_s * data["rate_hz"])
    first = [sample(i, *tilt_from_specific_force(acc[i])) for i in range(n_cal)]
    try:
        est.calibrate(first)  # the trials start at rest; if not, the coarse auto-alignment runs
    except RequestError:
        pass
    out = np.zeros((len(acc), 3))
    roll, pitch = tilt_from_specific_force(acc[0])
    start = time.process_time()
    for i in range(len(acc)):
        st = est.update(sample(i, roll, pitch))
        roll, pitch = st.roll_rad, st.pitch_rad
        out[i] = (st.roll_rad, st.pitch_rad, st.yaw_rad)
    spent = time.process_time() - start
    if stats is not None:
        # CPU time of the updates: the loop's, minus that of building the same samples and
        # storing the same rows again (a clock read per update would cost more than one here)
        start = time.process_time()
        prev = np.vstack([out[:1], out[:-1]])
        scratch = np.zeros_like(out)
        for i in range(len(acc)):
            sample(i, float(prev[i, 0]), float(prev[i, 1]))
            scratch[i] = (prev[i, 0], prev[i, 1], prev[i, 2])
        stats["update_us"] = 1e6 * (spent - (time.process_time() - start)) / max(1, len(acc))
    return out


def estimator_quat(data: dict, params: EstimatorParams | None = None,
                   stats: dict | None = None) -> np.ndarray:
    """q(ENU <- IMU) per sample (N, 4) from the estimator (``stats``: see run_estimator)."""
    rpy = run_estimator(data, params, stats=stats)
    q_nb = quat_from_euler_zyx(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    return quat_multiply(quat_multiply(Q_ENU_FROM_NED, q_nb), Q_BODY_FROM_IMU)


def vqf_quat(data: dict) -> np.ndarray:
    """q(ENU <- IMU) per sample (N, 4) from VQF (9D, default parameters)."""
    from vqf import offlineVQF  # a lab dependency, the reference for the comparison

    def c(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=float)

    out = offlineVQF(c(data["gyr"]), c(data["acc"]), c(data["mag"]), 1.0 / data["rate_hz"])
    return np.asarray(out["quat9D"])


ENGINES = ("thesis", "eskf", "vqf")


def engine_quat(data: dict, engine: str, stats: dict | None = None) -> np.ndarray:
    """Orientation of one trial by ``engine``: 'thesis' and 'eskf' through the estimator (the
    ESKF with :data:`BROAD_ESKF`), 'vqf' through the vqf package. ``stats`` receives
    ``update_us``, CPU time per sample."""
    if engine == "vqf":
        start = time.process_time()
        q = vqf_quat(data)
        if stats is not None:
            stats["update_us"] = 1e6 * (time.process_time() - start) / max(1, len(q))
        return q
    if engine == "thesis":
        return estimator_quat(data, updated(EstimatorParams(), BROAD_IMU), stats)
    if engine == "eskf":
        return estimator_quat(data, updated(EstimatorParams(), BROAD_ESKF), stats)
    raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")


def score(data: dict, q_est: np.ndarray, trial: str = "") -> dict:
    """BROAD's metrics for an orientation (N, 4), plus the heading-offset-removed variants."""
    q_ref, movement = data["opt_quat"], data["movement"]
    result = {"trial": trial, "samples": int(len(q_est)),
              "movement_samples": int(movement.sum()), **broad_errors_deg(q_est, q_ref, movement)}
    fixed = broad_errors_deg(remove_heading_offset(q_est, q_ref, movement), q_ref, movement)
    result.update({f"{k}_offset_removed": v for k, v in fixed.items()})
    return result


def evaluate(path: str | Path, params: EstimatorParams | None = None) -> dict:
    """Total, heading and inclination RMSE (deg) of the estimator on one BROAD trial."""
    data = load_trial(path)
    return score(data, estimator_quat(data, params), Path(path).stem)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rovnav_lab.broad",
                                     description="Estimator RMSE on BROAD trials (HDF5 files).")
    parser.add_argument("paths", nargs="*", help=f"trial files (default: all in {DEFAULT_DATA})")
    parser.add_argument("--json", action="store_true", help="print one JSON object per trial")
    args = parser.parse_args(argv)
    paths = args.paths or sorted(glob.glob(f"{DEFAULT_DATA}/*.hdf5"))
    if not paths:
        print("no BROAD trials found", file=sys.stderr)
        return 1
    totals = []
    for path in paths:
        r = evaluate(path, updated(EstimatorParams(), BROAD_IMU))
        totals.append(r["total_rmse_deg"])
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{r['trial']:<48} total {r['total_rmse_deg']:6.2f}  heading {r['heading_rmse_deg']:6.2f}  "
                  f"inclination {r['inclination_rmse_deg']:6.2f} deg  (offset removed: total "
                  f"{r['total_rmse_deg_offset_removed']:6.2f})")
    print(f"mean total RMSE over {len(totals)} trials: {np.mean(totals):.2f} deg "
          f"(BROAD case study, tuned Madgwick over all trials: 4.96 deg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
