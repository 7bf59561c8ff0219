"""Row: the soak. A mission loop (a square, again and again) for ``soak_s`` on the whole
system: states stay fresh, no service's memory grows beyond a bound, nothing logs an error or
restarts."""

from __future__ import annotations

import time

from rovnav.testing import wait_for
from rovnav_lab.faults.rig import Up, Watch, fly, rss_kib, square_mission
from rovnav_lab.faults.table import Row

STATE_GAP_GOAL_S = 1.0
RSS_GROWTH_GOAL_MIB = 40.0
WARMUP_S = 20.0
ERROR_MARKS = ("Traceback", " ERROR ", "CRITICAL", "exited with", "restarting")


def soak_row(up: Up, watch: Watch, soak_s: float) -> Row:
    fault = f"soak {soak_s / 60:.1f} min mission loop"
    goal = (f"states gap <= {STATE_GAP_GOAL_S} s; RSS growth <= {RSS_GROWTH_GOAL_MIB:.0f} MiB"
            " per service; no errors, no restarts")
    pids = up.service_pids()
    lines0 = len(up.lines)
    t0 = time.monotonic()
    missions, refused = 0, 0
    rss0: dict[str, int] = {}
    gap_s = 0.0
    while time.monotonic() - t0 < soak_s:
        # gaps are measured one mission at a time: the watch keeps the last arrivals only
        lap0 = time.monotonic()
        if not rss0 and time.monotonic() - t0 >= min(WARMUP_S, soak_s / 4):
            rss0 = {m: rss_kib(p) for m, p in pids.items()}  # after imports and caches settle
        watch.rpc("pilot", "mode", {"mode": "idle"})
        if not fly(watch, square_mission(), 10.0):
            refused += 1
            time.sleep(1.0)
            gap_s = max(gap_s, watch.max_gap_s("estimator/state", lap0))
            continue
        left = soak_s - (time.monotonic() - t0)
        if wait_for(lambda: watch.get("pilot/status").get("mission_complete"), max(left, 0.1),
                    period_s=0.25):
            missions += 1
        gap_s = max(gap_s, watch.max_gap_s("estimator/state", lap0))
    rss1 = {m: rss_kib(p) for m, p in pids.items()}
    growth = {m.removeprefix("rovnav_"): (rss1.get(m, 0) - rss0.get(m, 0)) / 1024.0
              for m in pids}
    worst = max(growth.items(), key=lambda kv: kv[1], default=("none", 0.0))
    after = up.service_pids()
    moved = sorted(m.removeprefix("rovnav_") for m, p in pids.items() if after.get(m) != p)
    new_lines = list(up.lines)[lines0:]
    errors = [ln for ln in new_lines if any(mark in ln for mark in ERROR_MARKS)]
    ok = (gap_s <= STATE_GAP_GOAL_S and worst[1] <= RSS_GROWTH_GOAL_MIB and not errors
          and not moved and missions >= 1 and refused == 0)
    measured = (f"{missions} missions, {refused} refused; state gap max {gap_s:.2f} s; "
                f"RSS growth max {worst[1]:.1f} MiB ({worst[0]}); {len(errors)} error lines"
                + (f" e.g. {errors[0][:60]!r}" if errors else "")
                + (f"; restarted: {','.join(moved)}" if moved else ""))
    return Row(fault, goal, measured, ok)
