"""Thesis vs new navigation, a Monte-Carlo table and the verdict that decides the defaults.

Two variants each fly their own lockstep runs (:mod:`rovnav_lab.montecarlo`: same mission, same
seeds, same conditions, so differences are not luck of the draw):

- ``thesis``: the thesis filter's attitude, dead reckoning, the thesis's aim-at-the-waypoint
  guidance (the defaults of EstimatorParams and Gains today);
- ``new``: the ESKF attitude, the navigation filter (``position = "model"``) and line-of-sight
  guidance (ILOS by default, LOS on request).

The conditions are :mod:`rovnav_lab.navtable`'s calm, current+tether, dvl, usbl and
current-from-prior. A row of the table is one condition and variant, means over the seeds. In
current-from-prior each seed is another site, its current drawn from the navigation filter's
default prior: at one site the error / sigma ratio is fixed by that site's current, so the sigma's
honesty shows only over many sites (:data:`SITES`, 20 by default). The issue's rule: the new variant
becomes the default only when it is better on every row; :func:`verdict` computes that from the
numbers (see :data:`JUDGED`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from rovnav_lab import montecarlo as mc
from rovnav_lab import navtable

DEFAULT_MISSION = "examples/missions/lawnmower-40x30.toml"
CONDITIONS = ("calm", "current+tether", "dvl", "usbl", "current-from-prior")
SITES = 20  # current-from-prior: sites (seeds) drawn from the prior
THESIS = mc.BUILTIN_VARIANTS["thesis"]
NEW_GUIDANCE = ("ilos", "los")


def new_variant(guidance: str = "ilos") -> mc.Variant:
    """``rovnav lab montecarlo``'s ``new`` variant, with ILOS or plain LOS."""
    if guidance not in NEW_GUIDANCE:
        raise ValueError(f"guidance for the new variant must be one of {NEW_GUIDANCE}, got {guidance!r}")
    new = mc.BUILTIN_VARIANTS["new"]
    return replace(new, gains={**new.gains, "guidance": guidance})


# 2-D Gaussian: the share of errors inside the 1- and 2-sigma ellipse, and the NEES mean
COVERAGE_1 = 1.0 - math.exp(-0.5)
COVERAGE_2 = 1.0 - math.exp(-2.0)
NEES_HONEST = 2.0


# the goal bands: a coverage inside its band is honest, and one honest coverage is not
# better than another (nor than one a hair closer to the Gaussian's figure)
COVERAGE_1_BAND = (0.30, 0.50)
COVERAGE_2_BAND = (0.80, 0.92)


def _outside(band: tuple[float, float]):
    low, high = band
    return lambda v: max(low - v, v - high, 0.0)


def _nees_off(v: float) -> float:
    # a factor of 4 too confident is as bad as a factor of 4 too conservative
    return abs(math.log(v / NEES_HONEST)) if v > 0 else math.inf


PRINTED_DECIMALS = 2
# column -> (header, format, badness: smaller is better); the verdict judges these
JUDGED = {
    # a mission left unfinished is worse than one completed, whatever the errors say
    "mission_complete": ("done", "{:4.2f}", lambda v: -v),
    "final_error_pct_distance": ("final %dist", "{:11.2f}", lambda v: v),
    "position_rms_error_m": ("RMS m", "{:7.2f}", lambda v: v),
    "sigma_coverage_1": ("cov1", "{:5.2f}", _outside(COVERAGE_1_BAND)),
    "sigma_coverage_2": ("cov2", "{:5.2f}", _outside(COVERAGE_2_BAND)),
    "nees_mean": ("NEES", "{:8.2f}", _nees_off),
    "cross_track_rms_m": ("xtrack m", "{:8.2f}", lambda v: v),
    "yaw_rms_error_deg": ("yaw deg", "{:7.2f}", lambda v: v),
}
METRICS = tuple(JUDGED)


def per_site(name: str) -> bool:
    """True for a condition whose water is drawn per seed (each seed another site)."""
    return bool(navtable.CONDITIONS.get(name, {}).get("current_from_prior"))


def condition(name: str, seed: int | None = None) -> mc.Condition:
    """navtable's condition ``name`` as simulator settings (aiding ``dvl`` -> ``dvl_enabled``);
    a per-site condition needs the ``seed`` that picks its site."""
    if name not in navtable.CONDITIONS:
        raise ValueError(f"unknown condition {name!r}; known: {', '.join(navtable.CONDITIONS)}")
    cond = navtable.CONDITIONS[name]
    if cond.get("estimator"):  # a site prior is an estimator setting, not the water's
        raise ValueError(f"condition {name!r} changes the estimator; not a thesis-vs-new row")
    sim = {**cond.get("sim", {}), **{f"{k}_enabled": v for k, v in cond.get("aiding", {}).items()}}
    if per_site(name):
        if seed is None:
            raise ValueError(f"condition {name!r} draws its water per seed; give the seed")
        sim.update(navtable.prior_current(seed))
    return mc.Condition(name, sim)


def conditions(names: Sequence[str] = CONDITIONS[:4]) -> list[mc.Condition]:
    """The fixed-water conditions ``names`` (see :func:`condition`)."""
    return [condition(name) for name in names]


def run(mission_file: str = DEFAULT_MISSION, seeds: Sequence[int] = range(5),
        duration_s: float = 1200.0, workers: int | None = None,
        condition_names: Sequence[str] = CONDITIONS, guidance: str = "ilos",
        sites: Sequence[int] = range(SITES)) -> list[dict]:
    """Every condition x variant x seed (``sites`` for a per-site condition), in worker
    processes -> the summary rows."""
    variants = (THESIS, new_variant(guidance))
    jobs = [mc.Job(mission_file, condition(name, s), v, s, duration_s)
            for name in condition_names for v in variants
            for s in (sites if per_site(name) else seeds)]
    return mc.summarize(mc.run_all(jobs, workers), METRICS)


def _worse(new: dict, thesis: dict) -> tuple[list[str], bool]:
    """The judged columns where ``new`` is worse than ``thesis``, and whether any is better.
    A metric missing (NaN) on one side only counts against that side; on both, it is not judged.
    Values are compared as the table prints them (two decimals): what the reader sees as equal
    is equal."""
    worse, better = [], False
    for col, (header, _, badness) in JUDGED.items():
        a, b = (round(float(r.get(col, math.nan)), PRINTED_DECIMALS) for r in (new, thesis))
        if math.isnan(a) and math.isnan(b):
            continue
        bad_new = math.inf if math.isnan(a) else badness(a)
        bad_thesis = math.inf if math.isnan(b) else badness(b)
        if bad_new > bad_thesis:
            worse.append(header)
        elif bad_new < bad_thesis:
            better = True
    return worse, better


def verdict(summary: list[dict]) -> tuple[bool, dict[str, list[str]]]:
    """(new better on every row, {condition: the columns where it is not}).

    A row is a condition: new is better there when it is no worse than thesis on every judged
    column (errors smaller; coverage inside the goal bands 30-50 % / 80-92 % or closer to them;
    NEES closer to 2 by ratio) and better on at least one. A condition that lacks either
    variant is not better."""
    by = {(r["condition"], r["variant"]): r for r in summary}
    failing: dict[str, list[str]] = {}
    for cond in dict.fromkeys(r["condition"] for r in summary):
        new, thesis = by.get((cond, "new")), by.get((cond, "thesis"))
        if new is None or thesis is None:
            failing[cond] = ["missing " + ("new" if new is None else "thesis")]
            continue
        worse, better = _worse(new, thesis)
        if worse or not better:
            failing[cond] = worse or ["no column better"]
    return (bool(summary) and not failing), failing


def verdict_line(summary: list[dict]) -> str:
    ok, failing = verdict(summary)
    if ok:
        return "new better on every row: yes"
    where = "; ".join(f"{c}: {', '.join(cols)}" for c, cols in failing.items())
    return f"new better on every row: no (rows where not: {where or 'no rows'})"


def table(summary: list[dict]) -> str:
    """Thesis and new side by side per condition; the new row names the columns where it is worse."""
    head = f"{'condition':18s} {'variant':7s} {'runs':>4s} " + " ".join(
        f"{h:>{len(fmt.format(0.0))}s}" for h, fmt, _ in JUDGED.values()) + "  worse than thesis"
    lines = [head, "-" * len(head)]
    by = {(r["condition"], r["variant"]): r for r in summary}
    for cond in dict.fromkeys(r["condition"] for r in summary):
        for variant in ("thesis", "new"):
            r = by.get((cond, variant))
            if r is None:
                continue
            cells = " ".join(fmt.format(r.get(col, math.nan)) for col, (_, fmt, _) in JUDGED.items())
            note = ""
            if variant == "new" and (cond, "thesis") in by:
                worse, better = _worse(r, by[(cond, "thesis")])
                note = "  " + (", ".join(worse) if worse else "-" if better else "(equal)")
            lines.append(f"{cond:18s} {variant:7s} {r['runs']:4d} {cells}{note}")
    return "\n".join(lines)


def _span(seeds: Sequence[int]) -> str:
    seeds = list(seeds)
    consecutive = len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    return f"{seeds[0]}-{seeds[-1]}" if consecutive else ",".join(map(str, seeds))


def legend(guidance: str, seeds: Sequence[int], duration_s: float, mission_file: str,
           sites: Sequence[int] = ()) -> str:
    site_note = (f"; current-from-prior: sites {_span(sites)}, each its current drawn from the "
                 "filter's default prior" if sites else "")
    return (f"thesis: attitude thesis, position thesis, guidance thesis; new: attitude eskf, "
            f"position model, guidance {guidance}\n"
            f"{mission_file}, seeds {_span(seeds)}{site_note}; {duration_s:.0f} s of AUTO at most "
            "per run; each variant flies its own runs; means over the seeds\n"
            "done: share of runs that completed the mission (more is better); judged at the printed "
            f"precision: errors smaller, cov1/cov2 inside {COVERAGE_1_BAND[0]:.2f}-"
            f"{COVERAGE_1_BAND[1]:.2f} / {COVERAGE_2_BAND[0]:.2f}-{COVERAGE_2_BAND[1]:.2f} "
            f"(Gaussian {COVERAGE_1:.2f} / {COVERAGE_2:.2f}) or closer to it, NEES closer to 2 by "
            "ratio")
