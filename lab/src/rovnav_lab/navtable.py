"""The navigation benchmark: conditions x position filters x seeds on one mission, in parallel.

    python -m rovnav_lab.navtable [--mission examples/missions/lawnmower-40x30.toml]
        [--seeds 0 1 2 3 4] [--jobs 2] [--duration 600] [--fly model|thesis] [--out DIR]

Conditions: calm; current 0.18 m/s (towards the north-east) with 76 m of tether paid out; DVL
(calm); USBL (calm); and the calm and current runs again with the filter told the site's
current prior (``*-prior``: 0 for still water, 0.15 m/s per axis for the current); and
``current-from-prior``, where each seed is another site whose current is drawn from the
filter's default prior (coverage over many seeds is then the honest test of the sigma). With ``--out`` an
interrupted table resumes: runs whose metrics are there are not run again.
Filters: ``position = "thesis"`` (dead reckoning) and ``"model"`` (the navigation filter). One
run per condition and seed: the pilot flies with ``--fly``'s estimate (default ``model``) and
the other filter runs beside it on the same samples, thrust and aiding (a lockstep shadow), so
both are judged on the same trajectory. Prints one row per
condition and filter with the seeds' mean (and worst) final error in % of the distance
travelled, position RMS error, sigma coverage at 1 and 2 sigma (2-D Gaussian: 39 % / 86 %) and
the NEES mean (2 when honest); ``--out`` also writes each run's metrics and error time series.
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from rovnav_lab.lockstep import RunOptions, run_mission, shadow_log
from rovnav_lab.metrics import mission_metrics
from rovnav_estimator.params import EstimatorParams
from rovnav_pilot.mission import load_mission_file

CURRENT_M_S = 0.18
CURRENT_SIM = {"current_north_m_s": CURRENT_M_S / math.sqrt(2),
               "current_east_m_s": CURRENT_M_S / math.sqrt(2), "tether_length_m": 76.0}
# "site prior" rows: the operator tells the filter what the water may do (docs/operator-guide.md)
STILL_WATER = {"nav_current_sigma0_m_s": 0.0, "nav_q_current_m2_s3": 0.0}
CURRENT_SITE = {"nav_current_sigma0_m_s": 0.15}
CONDITIONS: dict[str, dict] = {
    "calm": {},
    "calm-still-prior": {"estimator": STILL_WATER},
    "current+tether": {"sim": CURRENT_SIM},
    "current-site-prior": {"sim": CURRENT_SIM, "estimator": CURRENT_SITE},
    "dvl": {"aiding": {"dvl": True}},
    "usbl": {"aiding": {"usbl": True}},
    # each seed is another site: its current drawn from the filter's own default prior, the one
    # test of the sigma that a single site cannot give (on one site error / sigma is |c| / sigma0)
    "current-from-prior": {"current_from_prior": True},
}
PRIOR_DRAW_SEED = 90_000  # the sites' generator, apart from the simulator's seeds
FILTERS: dict[str, dict] = {"thesis": {"position": "thesis"}, "model": {"position": "model"}}
COLUMNS = ("final_error_pct_distance", "position_rms_error_m", "sigma_coverage_1",
           "sigma_coverage_2", "nees_mean", "cross_track_rms_m")


def prior_current(seed: int) -> dict:
    """Simulator current for seed ``seed``: north and east each N(0, sigma0^2), sigma0 the
    navigation filter's default ``nav_current_sigma0_m_s``."""
    sigma0 = EstimatorParams().nav_current_sigma0_m_s
    north, east = np.random.default_rng(PRIOR_DRAW_SEED + seed).normal(0.0, sigma0, 2)
    return {"current_north_m_s": float(north), "current_east_m_s": float(east)}


def one_run(job: tuple[str, str, str, int, float, dict, str | None]) -> list[dict]:
    mission_file, condition, fly, seed, duration_s, extra_est, out = job
    mission = load_mission_file(mission_file)
    cond = CONDITIONS[condition]
    others = [f for f in FILTERS if f != fly]
    done = [Path(out, f"{condition}-{f}-{seed}.json") for f in FILTERS] if out else []
    if done and all(p.exists() for p in done):  # resume an interrupted table
        return [json.loads(p.read_text()) for p in done]
    sim = {**cond.get("sim", {}), **(prior_current(seed) if cond.get("current_from_prior") else {})}
    options = RunOptions(seed=seed, max_duration_s=duration_s, sim_overrides=sim,
                         aiding=cond.get("aiding", {}),
                         estimator_overrides={**FILTERS[fly], **cond.get("estimator", {}),
                                              **extra_est},
                         shadows={f: {**FILTERS[f], **cond.get("estimator", {}), **extra_est}
                                  for f in others})
    result = run_mission(mission, options)
    rows = []
    for filt in FILTERS:
        log = result.log if filt == fly else shadow_log(result.log, filt)
        m = mission_metrics(log, result.planned_xy, len(mission.waypoints),
                            result.waypoints_reached, result.mission_complete, result.duration_s)
        m.update(condition=condition, filter=filt, flown_by=fly, seed=seed)
        rows.append(m)
        if out:
            d = Path(out)
            d.mkdir(parents=True, exist_ok=True)
            stem = f"{condition}-{filt}-{seed}"
            (d / f"{stem}.json").write_text(json.dumps({**m, "counters": result.counters},
                                                       indent=1, default=str))
            np.savez_compressed(d / f"{stem}.npz", **{k: log[k] for k in (
                "t_s", "true_x_m", "true_y_m", "est_x_m", "est_y_m", "est_sigma_m", "est_pxx_m2",
                "est_pxy_m2", "est_pyy_m2", "est_current_n_m_s", "est_current_e_m_s")})
    return rows


def table(results: list[dict]) -> str:
    head = f"{'condition':19s} {'filter':7s} {'final %dist':>17s} {'RMS m':>6s} " \
           f"{'cov1':>5s} {'cov2':>5s} {'NEES':>8s} {'xtrack m':>8s}  seeds"
    lines = [head, "-" * len(head)]
    for cond in CONDITIONS:
        for filt in FILTERS:
            rows = [r for r in results if r["condition"] == cond and r["filter"] == filt]
            if not rows:
                continue
            seeds = ",".join(str(r["seed"]) for r in sorted(rows, key=lambda r: r["seed"]))
            v = {c: np.array([r[c] for r in rows], float) for c in COLUMNS}
            fe = v["final_error_pct_distance"]
            lines.append(
                f"{cond:19s} {filt:7s} {np.nanmean(fe):7.2f} (max {np.nanmax(fe):5.2f}) "
                f"{np.nanmean(v['position_rms_error_m']):6.2f} "
                f"{np.nanmean(v['sigma_coverage_1']):5.2f} {np.nanmean(v['sigma_coverage_2']):5.2f} "
                f"{np.nanmean(v['nees_mean']):8.2f} {np.nanmean(v['cross_track_rms_m']):8.2f}  {seeds}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rovnav_lab.navtable", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mission", default="examples/missions/lawnmower-40x30.toml")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--prior-seeds", type=int, nargs="+", default=None,
                   help="seeds for the *-prior rows (default: --seeds)")
    p.add_argument("--conditions", nargs="+", default=list(CONDITIONS), choices=list(CONDITIONS))
    p.add_argument("--fly", default="model", choices=list(FILTERS),
                   help="the filter the pilot flies with (the other runs beside it)")
    p.add_argument("--duration", type=float, default=600.0, help="AUTO time per run (s)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default=None, help="folder for per-run metrics and time series")
    p.add_argument("--report-only", action="store_true",
                   help="print the table of the runs already in --out, run nothing")
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                   help="estimator parameter for every run, value as JSON")
    args = p.parse_args(argv)
    extra = {k: json.loads(v) for k, _, v in (s.partition("=") for s in args.set)}
    if args.report_only:
        if not args.out:
            p.error("--report-only needs --out")
        rows = [json.loads(f.read_text()) for f in sorted(Path(args.out).glob("*.json"))]
        print(table(rows))
        return 0
    jobs = [(args.mission, c, args.fly, s, args.duration, extra, args.out)
            for c in args.conditions if not c.endswith("-prior") for s in args.seeds]
    jobs += [(args.mission, c, args.fly, s, args.duration, extra, args.out)
             for c in args.conditions if c.endswith("-prior")
             for s in (args.prior_seeds if args.prior_seeds is not None else args.seeds)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = [row for rows in pool.map(one_run, jobs) for row in rows]
    print(table(results))
    if args.out:
        Path(args.out, "table.txt").write_text(table(results) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
