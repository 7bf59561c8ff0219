"""Single-process CPU figures: the gateway's decoder, the lockstep world, the simulated camera.

These are the speed claims that unit tests must not make on a shared machine (a test asserts
what is computed; here we measure how fast):

- **decode**: navigation-module frames through the gateway's :class:`NavModuleDecoder`, in
  microseconds per triplet and as a multiple of the 905 triplets/s bus limit.
- **lockstep**: simulated seconds of the world (plant, sensors, the real firmware) per wall
  second; a 10-minute mission should take well under a minute (20x real time or more).
- **mission**: a whole lockstep mission run (the world plus the gateway, estimator and pilot
  cores and glue), 120 simulated seconds of ``lawnmower-40x30``, in simulated seconds per CPU
  second: 50x or more makes Monte-Carlo tables routine (``--only lockstep`` runs it alone).
- **render**: CPU milliseconds per 720x576 camera frame, against the 40 ms PAL frame period.

    frames = triplet_frames(905)
    result = run_decode(frames, publish=None)        # decode only
    result = run_decode(frames, publish=pub.put)     # decode + Zenoh publish

Run it alone with ``python -m rovnav_lab.cpu_bench``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from rovnav.messages import NavModuleSample
from rovnav.protocol import navmodule as nm
from rovnav_gateway.navmodule_core import NavModuleDecoder

BUS_LIMIT_TRIPLETS_S = 905.0
PAL_FRAME_MS = 40.0


def triplet_frames(n_triplets: int, rate_hz: float = 905.0) -> list[tuple[int, bytes, float]]:
    """``(frame_id, data, t)`` for ``n_triplets`` at-rest samples, ``t`` spaced at ``rate_hz``."""
    out: list[tuple[int, bytes, float]] = []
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
        if isinstance(out, NavModuleSample):  # acks are not counted
            n += 1
            if publish is not None:
                publish(out)
    return DecodeResult(triplets=n, elapsed_s=time.perf_counter() - t0)


def measure_decode(n_triplets: int = 9050) -> dict:
    """Decode-only speed over ``n_triplets`` (default: 10 s of the bus limit)."""
    r = run_decode(triplet_frames(n_triplets))
    return {"triplets": r.triplets, "us_per_triplet": round(r.us_per_triplet, 2),
            "x_bus_limit": round(r.triplets_per_s / BUS_LIMIT_TRIPLETS_S, 1)}


def measure_lockstep(sim_s: float = 120.0, step_s: float = 0.05) -> dict:
    """Wall time of ``sim_s`` of the world at rest, stepped as the lockstep runner steps it."""
    from rovnav_sim.config import SimConfig
    from rovnav_sim.world import World

    world = World(SimConfig())
    frames = 0
    t0 = time.perf_counter()
    while world.t < sim_s - 1e-6:
        frames += len(world.step(step_s))
    wall_s = time.perf_counter() - t0
    return {"sim_s": sim_s, "wall_s": round(wall_s, 2), "frames": frames,
            "x_real_time": round(sim_s / wall_s, 1) if wall_s > 0 else float("inf")}


MISSION_FILE = Path(__file__).resolve().parents[3] / "examples" / "missions" / "lawnmower-40x30.toml"
MISSION_SIM_S = 120.0
LOCKSTEP_GOAL_X = 50.0  # issue 8: Monte-Carlo tables over seeds x missions x conditions


def measure_mission(sim_s: float = MISSION_SIM_S, seed: int = 0, repeats: int = 3,
                    mission_file: Path = MISSION_FILE) -> dict:
    """A whole lockstep mission run (``rovnav mission run``: world with the firmware, gateway
    decoder and ICB exchange, estimator and pilot with the services' glue), ``sim_s`` simulated
    seconds of the lawnmower: simulated seconds per CPU second of this process (CPU time, so
    other processes on a shared machine count less than in wall time; best of ``repeats``)."""
    from rovnav.mission.document import load_mission_file
    from rovnav_lab.lockstep import RunOptions, run_mission

    mission = load_mission_file(mission_file)
    opts = RunOptions(seed=seed, max_duration_s=sim_s)
    best_cpu_s, wall_s, simulated_s = math.inf, 0.0, 0.0
    for _ in range(max(1, repeats)):
        c0, w0 = time.process_time(), time.perf_counter()
        result = run_mission(mission, opts)
        cpu_s = time.process_time() - c0
        if cpu_s < best_cpu_s:
            best_cpu_s, wall_s = cpu_s, time.perf_counter() - w0
            simulated_s = float(result.log["t_s"][-1])
    return {"mission": mission_file.stem, "sim_s": round(simulated_s, 1),
            "cpu_s": round(best_cpu_s, 2), "wall_s": round(wall_s, 2),
            "x_real_time": round(simulated_s / best_cpu_s, 1) if best_cpu_s > 0 else math.inf,
            "goal_x": LOCKSTEP_GOAL_X}


def measure_render(frames: int = 10) -> dict:
    """CPU ms per frame of the simulator's 720x576 camera (process time: load does not count)."""
    from rovnav_sim.camera import CameraRenderer

    renderer = CameraRenderer()
    pose = {"x_m": 0.0, "y_m": 0.0, "z_m": 1.5, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0}
    renderer.render(pose)  # the first frame builds the texture
    t0 = time.process_time()
    for i in range(frames):
        renderer.render(dict(pose, yaw_rad=0.01 * i))
    cpu_ms = 1000.0 * (time.process_time() - t0) / frames
    return {"width": renderer.camera.width, "height": renderer.camera.height,
            "cpu_ms_per_frame": round(cpu_ms, 2), "of_pal_period": round(cpu_ms / PAL_FRAME_MS, 2)}


def measure() -> dict:
    return {"decode": measure_decode(), "lockstep": measure_lockstep(), "mission": measure_mission(),
            "render": measure_render()}


def main() -> int:
    print(json.dumps(measure(), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
