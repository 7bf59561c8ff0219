"""The thesis's chapter-7 tank experiments, re-run on the simulator in lockstep.

Each experiment is what the thesis did, with its own figure to compare against (section 7.2,
discussed in 7.3):

* stationary: the vehicle at rest for 10 minutes; the filtered roll and pitch "only vary within
  a range of +-2.0e-3", "the yaw angle experiences a large drift of 0.15 rad in 10 minutes";
* depth: the module held at 0.20, 0.50, 0.70, 0.90 m read 0.21, 0.49, 0.70, 0.92 m;
* heading: a 90 degree yaw step with Kp = 0.30 and Ki = 0 / 0.10 / 0.25: "a constant error of
  about 32.4 deg" from the cable, then no constant error but marginally stable, then growing
  oscillations;
* square: the 2.5 m square search pattern with cable pull (Fig. 7.10: edges too short or too
  long, the vehicle pulled sideways), here with the overhead-camera tracker's track (App. C)
  rendered from the true track and tracked, overlaid on the estimate as in the thesis.

Every experiment runs once per estimator variant: the seed estimator (the thesis's tuning,
pinned here so it stays the thesis's whatever the defaults become) and the default one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rovnav.messages import NavModuleSample
from rovnav.protocol import rovcom
from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams
from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_gateway.thrust_link import ThrustLink
from rovnav_lab.lockstep import TICK_S, RunOptions, run_mission
from rovnav_lab.metrics import rms, wrap_pi
from rovnav_pilot.mission import Mission, Waypoint, load_mission_file
from rovnav_sim.config import SimConfig
from rovnav_sim.world import World

# The thesis's filter (section 5.4), pinned: eq. 2.7 rates, no accelerometer gate.
SEED_ESTIMATOR = {"q_diag": [0.015] * 6, "r_diag": [0.135, 0.135, 0.5],
                  "bias_time_constant_s": 5.0, "gyro_transform": "thesis", "accel_gate_m_s2": 0.0}
VARIANTS = {"seed": SEED_ESTIMATOR, "default": {}}
DEPTHS_M = (0.20, 0.50, 0.70, 0.90)
THESIS_DEPTHS_M = (0.21, 0.49, 0.70, 0.92)
HEADING_KI = (0.0, 0.10, 0.25)
THESIS_HEADING = {0.0: "constant error 32.4 deg", 0.10: "no constant error, marginally stable",
                  0.25: "growing oscillations"}
CABLE_M = 20.0  # tether in the water in the tank runs: enough pull to show (thesis: "cable pull")
SQUARE_MISSION = Path(__file__).resolve().parents[3] / "examples" / "missions" / "thesis-square.toml"


class Rig:
    """The sensing half of :mod:`rovnav_lab.lockstep`'s chain (world, gateway decoder,
    estimator) for the experiments at rest, where no pilot flies: the gateway's thrust link
    sends neutral on the ICB wire, as it does with no demand."""

    def __init__(self, seed: int, estimator: dict, sim: dict | None = None):
        self.world = World(SimConfig(seed=seed, **(sim or {})), seed=seed)
        self.decoder = NavModuleDecoder()
        self.estimator = Estimator(EstimatorParams())
        if estimator:
            self.estimator.set_params(estimator)
        self.link = ThrustLink()
        self.state: Any = None
        self.t = 0.0
        self._next_exchange = 0.0
        self.rows: list[tuple[float, ...]] = []

    def run(self, duration_s: float, log_period_s: float = 0.1, calib: list | None = None,
            pin_z_m: float | None = None) -> None:
        """Advance ``duration_s``; ``pin_z_m`` holds the vehicle at rest at that depth (a hand
        holding the module on a pole, as the thesis's depth test did)."""
        end, next_log = self.t + duration_s, self.t
        while self.t < end:
            if pin_z_m is not None:
                self.world.reset_pose(z_m=pin_z_m)
            for frame_t, frame_id, data in self.world.step(TICK_S):
                msg = self.decoder.feed(frame_id, data, frame_t)
                if isinstance(msg, NavModuleSample):
                    if calib is not None:
                        calib.append(msg)
                    self.state = self.estimator.update(msg)
            self.t = self.world.t
            if self.t >= self._next_exchange:
                raw = rovcom.encode_command(self.link.decide(self.t).command)
                self.world.icb_exchange(raw)
                written = self.link.thrust_map.force_from_bytes(raw)  # force, as the gateway reports
                self.estimator.set_thrusters(written.port, written.starboard)
                self._next_exchange += rovcom.EXCHANGE_S  # one RS-232 exchange
            if self.t >= next_log and self.state is not None:
                tr, s = self.world.truth(), self.state
                self.rows.append((self.t, tr["z_m"], tr["yaw_rad"], s.roll_rad, s.pitch_rad,
                                  s.yaw_rad, s.z_m))
                next_log += log_period_s

    def calibrate(self, seconds: float = 3.0) -> None:
        """At rest at the surface, as an operator does before a run."""
        calib: list = []
        self.run(seconds, calib=calib)
        self.estimator.calibrate(calib)
        self.rows.clear()

    def log(self) -> dict[str, np.ndarray]:
        names = ("t_s", "true_z_m", "true_yaw_rad", "est_roll_rad", "est_pitch_rad",
                 "est_yaw_rad", "est_z_m")
        cols: list[Any] = list(zip(*self.rows)) if self.rows else [[] for _ in names]
        return {n: np.asarray(c, float) for n, c in zip(names, cols)}


@dataclass
class Outcome:
    """One experiment under one variant: the figures for the table and the series to plot."""

    figures: dict[str, float]
    series: dict[str, Any] = field(default_factory=dict)


def stationary(estimator: dict, seed: int, duration_s: float = 600.0) -> Outcome:
    rig = Rig(seed, estimator)
    rig.calibrate()
    rig.run(duration_s)
    log = rig.log()
    yaw = wrap_pi(log["est_yaw_rad"] - log["est_yaw_rad"][0])
    roll = log["est_roll_rad"] - np.mean(log["est_roll_rad"])
    pitch = log["est_pitch_rad"] - np.mean(log["est_pitch_rad"])
    return Outcome({"yaw_drift_rad": float(abs(yaw[-1])),
                    "yaw_max_drift_rad": float(np.max(np.abs(yaw))),
                    "roll_half_range_rad": float(np.ptp(roll) / 2),
                    "pitch_half_range_rad": float(np.ptp(pitch) / 2)},
                   {"t_s": log["t_s"] - log["t_s"][0], "yaw_rad": yaw, "roll_rad": roll, "pitch_rad": pitch})


def depth_steps(estimator: dict, seed: int, hold_s: float = 20.0) -> Outcome:
    """The module held at each known depth ("lowered to four known depths", thesis 7.2), the
    estimate read as the thesis read its sensor: the mean over the last half of the hold."""
    figures: dict[str, float] = {}
    series: dict[str, Any] = {"true_m": [], "est_m": []}
    for depth in DEPTHS_M:
        rig = Rig(seed, estimator)
        rig.calibrate()
        rig.run(hold_s, pin_z_m=depth)
        log = rig.log()
        half = log["t_s"] >= log["t_s"][0] + hold_s / 2
        est, true = float(np.mean(log["est_z_m"][half])), float(np.mean(log["true_z_m"][half]))
        figures[f"{depth:.2f}"] = est
        figures[f"{depth:.2f}_true"] = true
        series["true_m"].append(true)
        series["est_m"].append(est)
    return Outcome(figures, series)


def heading_step(estimator: dict, seed: int, ki: float, duration_s: float = 60.0) -> Outcome:
    """A 90 degree step: a far waypoint due east with zero surge, so the pilot only turns;
    the tether's pull is what holds the vehicle off the setpoint (thesis 7.3)."""
    mission = Mission("heading-step", (Waypoint(0.0, 50.0, 0.3, 1.0),))
    result = run_mission(mission, RunOptions(
        seed=seed, max_duration_s=duration_s, estimator_overrides=estimator,
        sim_overrides={"tether_length_m": CABLE_M, "current_north_m_s": 0.05},
        gains={"yaw_kp": 0.30, "yaw_ki": ki, "surge": 0.0}))
    log = result.log
    err_deg = np.degrees(wrap_pi(math.pi / 2 - log["true_yaw_rad"]))
    last = log["t_s"] >= log["t_s"][-1] - duration_s / 3
    tail = err_deg[last]
    return Outcome({"steady_error_deg": float(np.mean(tail)),
                    "oscillation_deg": float(np.ptp(tail) / 2),
                    "final_third_rms_deg": rms(tail)},
                   {"t_s": log["t_s"], "yaw_deg": np.degrees(log["true_yaw_rad"]),
                    "thr_port": log["thr_port"], "thr_starboard": log["thr_starboard"]})


def square(estimator: dict, seed: int, track_camera: bool = True,
           mission_file: Path = SQUARE_MISSION) -> Outcome:
    """The 2.5 m square with cable pull; the true track is filmed by the simulated overhead
    camera and tracked (App. C), as the thesis's Fig. 7.10 shows it."""
    mission = load_mission_file(mission_file)
    result = run_mission(mission, RunOptions(
        seed=seed, estimator_overrides=estimator,
        sim_overrides={"tether_length_m": CABLE_M, "current_east_m_s": 0.03}))
    log = result.log
    pos_err = np.hypot(log["est_x_m"] - log["true_x_m"], log["est_y_m"] - log["true_y_m"])
    figures = {"final_error_m": float(pos_err[-1]), "max_error_m": float(pos_err.max()),
               "complete": float(result.mission_complete), "duration_s": result.duration_s}
    series: dict[str, Any] = {"log": log, "planned_xy": result.planned_xy}
    if track_camera:
        from rovnav_lab.chapter7_camera import film_and_track

        tracked, tracker_rms = film_and_track(log, plane_z_m=mission.waypoints[0].z_m)
        series["tracked_xy"] = tracked
        figures["tracker_rms_m"] = tracker_rms
        figures["tracked_final_error_m"] = float(math.hypot(
            log["est_x_m"][-1] - tracked[-1, 0], log["est_y_m"][-1] - tracked[-1, 1]))
    return Outcome(figures, series)
