"""The estimator's speed figures for ``make bench``: per sample in-process, and CPU per process.

- :func:`in_process`: microseconds per navmodule sample for the generic schema decoder and the
  msgspec one; the thesis filter step through filterpy's 6-state matrices (as it ran before)
  and through :class:`rovnav_estimator.thesis_filter.ThesisFilter`; ``Estimator.update`` (state
  built per sample) and ``Estimator.step`` (integrated only, as with ``state_rate_hz``) for the
  thesis filter and for ESKF + navigation filter; the state's encoding. Same machine, one run.
- :class:`ProcessCpu`: CPU seconds of a child process (``/proc/<pid>/stat``), found among the
  descendants of the launcher by its module name, so other processes on a shared machine are
  never mistaken for ours.
- :func:`busy_processes`: ``n`` processes that spin on a core each, beside the pipeline.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from typing import Callable, Iterator

import numpy as np

from rovnav.messages import NavModuleSample, decode, encode
from rovnav_estimator.model import input_matrix, measurement_matrix, transition_matrix

CLOCK_TICKS_S = os.sysconf("SC_CLK_TCK")


def _samples(n: int, rate_hz: float = 905.0) -> list[NavModuleSample]:
    return [NavModuleSample(
        t=i / rate_hz, seq=i, accel_body_m_s2=[0.01, -0.02, -9.81],
        gyro_body_rad_s=[0.001, -0.002, 0.003], heading_deg=float((i // 90) % 360),
        temperature_c=20.5, pressure_adc=150, pressure_pa=101325.0, compass_fresh=i % 90 == 0,
        compass_valid=True, publish_t=1.0e9 + i / rate_hz) for i in range(n)]


def _us_per(fn: Callable[[], object], n: int, repeats: int = 3,
            clock: Callable[[], float] = time.perf_counter) -> float:
    """Best of ``repeats`` (the shared machine's noise only ever adds), us per item. With
    ``clock=time.thread_time``: this thread's CPU time, which other processes on a busy
    machine do not inflate (caches shared with them still do)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best / n * 1e6


def _filterpy_thesis(n: int) -> Callable[[], None]:
    """The thesis step as it ran through filterpy before: predict + update with 6x6 matrices."""
    from filterpy.kalman import KalmanFilter

    kf = KalmanFilter(dim_x=6, dim_z=3, dim_u=3)
    kf.P = np.eye(6) * 0.05
    q, r, h = np.diag([0.015] * 6), np.diag([0.135, 0.135, 0.5]), measurement_matrix(True, False)
    dt = 1.0 / 905.0

    def run() -> None:
        for _ in range(n):
            u = np.array([0.001, -0.002, 0.003])
            kf.predict(u=u.reshape(3, 1), B=input_matrix(dt), F=transition_matrix(dt, (5.0,) * 3), Q=q)
            kf.update(np.array([0.01, -0.02, 0.0]).reshape(3, 1), R=r, H=h)
    return run


def _float_thesis(n: int) -> Callable[[], None]:
    from rovnav_estimator.thesis_filter import ThesisFilter

    f = ThesisFilter()
    f.reset([0.0] * 6, [0.05] * 6)
    q, dt = [0.015] * 6, 1.0 / 905.0

    def run() -> None:
        for _ in range(n):
            f.predict((0.001, -0.002, 0.003), dt, 5.0, q)
            f.update_angle(0, 0.01, 0.135)
            f.update_angle(1, -0.02, 0.135)
    return run


def in_process(n: int = 4000) -> dict:
    """Microseconds per sample of each stage (see the module docstring)."""
    # imported here: ProcessCpu and busy_processes also serve a bench of an older estimator
    from rovnav_estimator.core import Estimator
    from rovnav_estimator.decoder import NavModuleDecoder
    from rovnav_estimator.params import EstimatorParams

    samples = _samples(n)
    raws = [encode(s) for s in samples]
    fast = NavModuleDecoder()
    out = {"decode_generic_us": _us_per(lambda: [decode(NavModuleSample, r) for r in raws], n),
           "decode_msgspec_us": _us_per(lambda: [fast.decode(r) for r in raws], n),
           "thesis_filterpy_us": _us_per(_filterpy_thesis(n), n),
           "thesis_floats_us": _us_per(_float_thesis(n), n)}
    configs = (("thesis", EstimatorParams()),
               ("eskf_model", EstimatorParams(attitude="eskf", position="model")))
    for name, params in configs:
        # a fresh estimator per repeat: time must increase from sample to sample
        def update_all(p: EstimatorParams = params) -> None:
            est = Estimator(p)
            for s in samples:
                est.update(s)

        def step_all(p: EstimatorParams = params) -> None:
            est = Estimator(p)
            for s in samples:
                est.step(s)

        out[f"update_{name}_us"] = _us_per(update_all, n)
        out[f"step_{name}_us"] = _us_per(step_all, n)
        out[f"update_{name}_cpu_us"] = _us_per(update_all, n, 5, time.thread_time)
        out[f"step_{name}_cpu_us"] = _us_per(step_all, n, 5, time.thread_time)
    est = Estimator(EstimatorParams())
    states = [est.update(s) for s in samples]
    out["encode_state_us"] = _us_per(lambda: [encode(s) for s in states], n)
    return out


class ProcessCpu:
    """CPU seconds (user + system) of the launcher's child running ``-m <module>``."""

    def __init__(self, root_pid: int, module: str | None):
        """``module`` None: the root process itself (the launcher, with the Zenoh router)."""
        self.pid = root_pid if module is None else _descendant(root_pid, module)

    def seconds(self) -> float:
        if self.pid is None:
            return float("nan")
        try:
            with open(f"/proc/{self.pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            return float("nan")
        return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS_S  # utime, stime


def _descendant(root_pid: int, module: str) -> int | None:
    parents: dict[int, int] = {}
    commands: dict[int, list[str]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                parents[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                commands[int(entry)] = f.read().decode(errors="replace").split("\0")
        except (OSError, ValueError, IndexError):
            continue
    for pid, argv in commands.items():
        if module not in argv:
            continue
        ancestor = parents.get(pid)
        while ancestor and ancestor != root_pid:
            ancestor = parents.get(ancestor)
        if ancestor == root_pid:
            return pid
    return None


@contextlib.contextmanager
def busy_processes(n: int) -> Iterator[list[subprocess.Popen]]:
    """``n`` processes spinning on the CPU for as long as the block runs (then stopped)."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield procs
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(5)
