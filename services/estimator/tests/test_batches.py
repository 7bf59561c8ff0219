"""The estimator's hot stream over Zenoh on loopback: drained in batches, nothing lost."""

from __future__ import annotations

import time

import zenoh

from rovnav.keys import VehicleKeys
from rovnav.messages import EstimatorState, decode, encode
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions
from rovnav.testing import wait_for

from rovnav_estimator import Estimator, EstimatorParams
from rovnav_estimator.service import wire

KEYS = VehicleKeys("videoray")


def _run(session_factory, zenoh_router, samples, last_taken, **params):
    shell = ServiceShell("estimator", SessionOptions(connect=[zenoh_router]), session=session_factory())
    # the samples carry made-up times from 0 s: the clock gate would refuse them all
    wire(shell, Estimator(EstimatorParams(align_window_s=0.1, **params)), max_clock_offset_s=None)
    batcher = next(d for d in shell._declared if hasattr(d, "batches"))
    client = session_factory()
    states: list[EstimatorState] = []
    sub = client.declare_subscriber(KEYS.estimator_state,
                                    lambda s: states.append(decode(EstimatorState, s.payload.to_bytes())))
    time.sleep(0.3)
    try:
        # BLOCK: this test is about the estimator keeping every sample, not Zenoh's congestion
        pub = client.declare_publisher(KEYS.navmodule,
                                       congestion_control=zenoh.CongestionControl.BLOCK)
        pub.put(b"\xc1 not msgpack")
        for s in samples:  # as fast as the client can: the estimator falls behind, then drains
            pub.put(encode(s))
        ok = wait_for(lambda: states and states[-1].samples_taken >= last_taken, 30)
        assert ok, (len(states), batcher.samples, batcher.batches)
        time.sleep(0.2)
        return states, batcher, dict(shell.dropped)
    finally:
        sub.undeclare()
        shell.close()


def test_a_burst_is_integrated_whole_and_in_order(session_factory, zenoh_router, rest_samples):
    samples = rest_samples(3000, rate_hz=905.0)
    states, batcher, dropped = _run(session_factory, zenoh_router, samples, 3000)
    # every sample integrated, in order (the states out may meet Zenoh's congestion control)
    taken = [s.samples_taken for s in states]
    assert taken[-1] == 3000 and taken == sorted(set(taken))
    times = {s.t: i + 1 for i, s in enumerate(samples)}
    assert all(times[s.source_t] == s.samples_taken for s in states)
    assert batcher.samples == 3000 and 1 <= batcher.batches <= 3000
    assert dropped == {KEYS.navmodule: 1}  # the garbage, counted by the shell


def test_at_a_state_rate_every_sample_still_counts(session_factory, zenoh_router, rest_samples):
    samples = rest_samples(1810, rate_hz=905.0)  # 2 s of samples
    # the last state due at 50/s is within the last 20 ms (19 samples at 905/s)
    states, batcher, _ = _run(session_factory, zenoh_router, samples, 1810 - 19, state_rate_hz=50.0)
    assert 99 <= len(states) <= 101 and batcher.samples == 1810
