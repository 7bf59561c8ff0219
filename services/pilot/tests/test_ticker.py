"""The pilot's cadence on an injected clock: grid, catch-up, status decimation, stop."""

import pytest

from rovnav_pilot.ticker import PilotTicker


def drive(ticker, until_s, dt_s=0.001, t0=0.0):
    """Poll the ticker as lockstep does (every ``dt_s``); the times it stepped at."""
    ticker.start(t0)
    steps = []
    n = round((until_s - t0) / dt_s)
    for i in range(n + 1):
        t = t0 + i * dt_s
        if ticker.due(t):
            ticker.tick(t)
            steps.append(t)
    return steps


def test_steps_on_a_fixed_grid_at_the_rate(armed_pilot):
    steps = drive(PilotTicker(armed_pilot(), rate_hz=20.0), 0.999)
    assert len(steps) == 20  # 0.00, 0.05, ..., 0.95 (each on the first poll at or after)
    assert all(0.049 <= b - a <= 0.051 for a, b in zip(steps, steps[1:]))
    # a late step does not shift the grid: the next one is still on it
    ticker = PilotTicker(armed_pilot(), rate_hz=20.0)
    ticker.start(0.0)
    ticker.tick(0.0)
    ticker.tick(0.07)  # 20 ms late
    assert ticker.delay_s(0.07) == pytest.approx(0.03)


def test_after_a_stall_the_grid_restarts_instead_of_bursting(armed_pilot):
    ticker = PilotTicker(armed_pilot(), rate_hz=20.0)
    ticker.start(0.0)
    ticker.tick(0.0)
    # paused 1 s: one step at once, then the period again, never a burst of 20
    assert ticker.delay_s(1.0) == 0.0
    assert ticker.steps_skipped == 19
    ticker.tick(1.0)
    assert ticker.delay_s(1.0) == pytest.approx(0.05)
    # up to one period late is caught up on the grid (no restart)
    ticker.tick(1.09)
    assert ticker.delay_s(1.09) == pytest.approx(0.01) and ticker.steps_skipped == 19


def test_status_is_published_every_nth_step_and_the_demand_every_step(armed_pilot):
    ticker = PilotTicker(armed_pilot(), rate_hz=20.0, status_rate_hz=5.0)
    ticks = [ticker.tick(i * 0.05) for i in range(9)]
    assert [t.publish_status for t in ticks] == [True, False, False, False] * 2 + [True]
    assert all(t.demand is not None and t.status is not None for t in ticks)


def test_stop_leaves_the_pilot_idle_with_a_neutral_demand(armed_pilot, make_mission, make_state):
    pilot = armed_pilot()
    pilot.set_mission(make_mission((10.0, 0.0)))
    pilot.on_state(make_state(), 0.0)
    pilot.set_mode("auto", 0.0)
    ticker = PilotTicker(pilot)
    assert ticker.tick(0.0).demand.vertical != 0.0  # diving to 1 m
    last = ticker.stop(0.05)
    assert pilot.mode == "idle" and last.publish_status and last.status.mode == "idle"
    d = last.demand
    assert (d.port, d.starboard, d.vertical) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("rate_hz, status_hz", [(0.0, 0.1), (float("nan"), 1.0), (20.0, 40.0),
                                                (True, 1.0)])
def test_bad_rates_are_refused(armed_pilot, rate_hz, status_hz):
    with pytest.raises(ValueError):
        PilotTicker(armed_pilot(), rate_hz=rate_hz, status_rate_hz=status_hz)
