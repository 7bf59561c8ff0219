"""The CPU benchmark measures what it says: every frame decoded, the world stepped, frames drawn."""

from __future__ import annotations

from rovnav_lab.cpu_bench import measure_lockstep, measure_render, run_decode, triplet_frames


def test_decode_counts_every_triplet_and_publishes_each():
    published = []
    result = run_decode(triplet_frames(300), publish=published.append)
    assert result.triplets == 300 and len(published) == 300
    assert [s.module_seq for s in published[:18]] == list(range(16)) + [0, 1]  # in order
    assert result.us_per_triplet > 0


def test_lockstep_figure_counts_the_world_frames():
    r = measure_lockstep(sim_s=2.0)
    assert r["frames"] == 3 * 200 + 1  # hello, then 100 triplets/s of three frames
    assert r["wall_s"] >= 0 and r["x_real_time"] > 0


def test_render_figure_is_for_a_pal_frame():
    r = measure_render(frames=1)
    assert (r["width"], r["height"]) == (720, 576) and r["cpu_ms_per_frame"] > 0
