"""`make bench`'s CAN rows: what "lost" means in each kind of row, and the verdict against
issue 8's goal (0 lost, frame->state p99 < 5 ms, the estimator < 25 % of a core at 905/s)."""

from __future__ import annotations

import math

from rovnav_lab.bench import fmt_can, goal_misses, print_goal_summary


def row(**over) -> dict:
    r = {"offered_hz": 905.0, "sent": 18099, "delivered": 18099, "state_rate_hz": 0.0,
         "received_hz": 905.0, "lost": 0, "integrated": 18099, "not_integrated": 0,
         "never_integrated": 0, "estimator_cpu_pct": 20.0, "gateway_cpu_pct": 15.0,
         "router_cpu_pct": 10.0, "latency_p50_ms": 0.6, "latency_p99_ms": 1.2,
         "latency_max_ms": 4.0, "gateway_internal_p99_ms": 0.1, "navmodule_p99_ms": 0.3,
         "estimator_publish_p99_ms": 0.9, "seq_gaps": 0, "timer_jitter_p99_ms": 0.3,
         "timer_jitter_max_ms": 2.0}
    r.update(over)
    return r


def test_a_row_inside_every_bound_meets_the_goal():
    assert goal_misses(row()) == []
    assert goal_misses(row(offered_hz=3620.0, estimator_cpu_pct=60.0)) == []  # share: 905/s only


def test_each_bound_is_a_miss_of_its_own():
    assert goal_misses(row(lost=3)) == ["lost 3"]
    assert goal_misses(row(lost=-1)) == ["lost unknown"]
    assert goal_misses(row(latency_p99_ms=5.0)) == ["p99 5.00 ms >= 5"]
    assert goal_misses(row(latency_p99_ms=math.nan)) == ["p99 nan ms >= 5"]
    assert goal_misses(row(estimator_cpu_pct=25.0)) == ["estimator 25.0 % >= 25 %"]


def test_state_rate_rows_say_lost_is_samples_never_integrated():
    text = fmt_can(row(state_rate_hz=100.0, received_hz=100.0, delivered=2000, lost=0))
    assert "lost     0 of  18099 (never integrated)" in text
    assert "(states)" in fmt_can(row())


def test_the_summary_names_every_row_and_counts_those_that_meet(capsys):
    print_goal_summary([("CAN 905/s", row()), ("CAN 3620/s", row(offered_hz=3620.0, lost=12))])
    out = capsys.readouterr().out
    assert "CAN 905/s" in out and "meets" in out and "misses: lost 12" in out
    assert "1 of 2 rows meet the goal" in out
