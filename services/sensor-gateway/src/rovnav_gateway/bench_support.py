"""Helpers for benchmarks: canned navigation-module frames and a timed decode(+publish) loop.

    frames = triplet_frames(905)
    result = run_decode(frames, publish=None)        # decode only
    result = run_decode(frames, publish=pub.put)     # decode + Zenoh publish
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

from rovnav.messages import NavModuleSample
from rovnav.protocol import navmodule as nm

from rovnav_gateway.navmodule_core import NavModuleDecoder


def triplet_frames(n_triplets: int, rate_hz: float = 905.0) -> list[tuple[int, bytes, float]]:
    """``(frame_id, data, t)`` for ``n_triplets`` at-rest samples, ``t`` spaced at ``rate_hz``."""
    out = []
    for i in range(n_triplets):
        tr = nm.RawTriplet(seq=i % nm.SEQ_MODULO, accel_counts=[3, -5, 2162], gyro_counts=[1, -2, 3],
                           imu_new_data=True, imu_alarm=False, heading_tenths=(i * 7) % 3600,
                           temperature_tenths=205, pressure_adc=150, compass_fresh=i % 90 == 0,
                           compass_valid=True, gyro_range_code=0)
        t = i / rate_hz
        out.extend((fid, data, t) for fid, data in nm.encode_triplet(tr))
    return out


@dataclass
class DecodeResult:
    triplets: int
    elapsed_s: float

    @property
    def us_per_triplet(self) -> float:
        return self.elapsed_s / max(1, self.triplets) * 1e6

    @property
    def triplets_per_s(self) -> float:
        return self.triplets / self.elapsed_s if self.elapsed_s > 0 else float("inf")

    @property
    def frames_per_s(self) -> float:
        return 3 * self.triplets_per_s


def run_decode(frames: list[tuple[int, bytes, float]],
               publish: Callable[[NavModuleSample], None] | None = None,
               decoder: NavModuleDecoder | None = None) -> DecodeResult:
    """Feed every frame through a decoder (and ``publish`` each sample); wall time measured."""
    decoder = decoder or NavModuleDecoder()
    feed = decoder.feed
    n = 0
    t0 = time.perf_counter()
    for fid, data, t in frames:
        out = feed(fid, data, t)
        if out is not None:
            n += 1
            if publish is not None:
                publish(out)
    return DecodeResult(triplets=n, elapsed_s=time.perf_counter() - t0)
