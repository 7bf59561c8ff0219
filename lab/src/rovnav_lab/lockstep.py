"""Deterministic lockstep mission runs: the live system without the network, advanced by one
simulated clock instead of wall time and Zenoh.

    World (plant, sensors, navigation module) --CAN frames--> NavModuleDecoder (gateway core)
      --NavModuleSample--> EstimatorFeed + Estimator --EstimatorState--> PilotTicker + Pilot
      --ThrusterDemand--> IcbExchange (the gateway's RS-232 step: ThrustLink's command, one in
      flight, neutral first) --byte stream through IcbLine (the simulator's 9600-baud line)-->
      World's ICB --7-byte replies back--> IcbExchange
      ... and gateway/thrusters (what was written, every 0.1 s) back to the EstimatorFeed

Not only the cores are the live ones: so is the services' glue. The pilot's cadence, status
decimation and stop are :class:`PilotTicker`'s, its mode switch is the ``mode`` RPC handler;
the estimator's thruster selection and calibration window are :class:`EstimatorFeed`'s; the
same objects run inside ``rovnav-pilot`` and ``rovnav-estimator``. The bytes on both wires go
through the real codecs (DBC frames, ROVCOM). Runs are seeded and reproducible, and much faster
than real time; ``tests/test_lockstep_live.py`` flies a mission both ways and compares the tracks.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field, replace

import numpy as np

from rovnav.messages import DvlVelocity, NavModuleSample, UsblFix
from rovnav.protocol import rovcom
from rovnav_estimator.core import Estimator
from rovnav_estimator.feed import EstimatorFeed
from rovnav_estimator.params import EstimatorParams
from rovnav_gateway.icb_exchange import IcbExchange
from rovnav_gateway.icb_link import PUBLISH_PERIOD_S
from rovnav_gateway.navmodule_core import NavModuleDecoder
from rovnav_gateway.thrust_link import ThrustLink
from rovnav_gateway.thrust_map import ForceCommand
from rovnav_pilot.mission import Mission
from rovnav_pilot.pilot import Pilot
from rovnav_pilot.arming import Arming, GatewayReading
from rovnav_pilot.rpcs import PilotRpcs
from rovnav_pilot.ticker import CONTROL_RATE_HZ, STATUS_RATE_HZ, PilotTicker
from rovnav_sim.aiding import as_message
from rovnav_sim.config import SimConfig
from rovnav_sim.icb_line import IcbLine
from rovnav_sim.world import World

TICK_S = 0.005  # lockstep resolution: finer than every period below
LOG_PERIOD_S = 0.1


@dataclass
class RunOptions:
    seed: int = 0
    idle_s: float = 0.0  # at rest before the calibration starts (e.g. a live run's start-up)
    calibrate_s: float = 3.0  # at rest at the surface before AUTO, as an operator would
    pilot_rate_hz: float = CONTROL_RATE_HZ  # the pilot's --rate-hz
    max_duration_s: float | None = None  # default: from the mission's length
    sim_overrides: dict = field(default_factory=dict)  # SimConfig fields
    estimator_overrides: dict = field(default_factory=dict)  # EstimatorParams changes
    gains: dict = field(default_factory=dict)  # pilot gains changes
    aiding: dict = field(default_factory=dict)  # {"dvl": bool, "usbl": bool}: the sim's sensors
    # name -> EstimatorParams changes: estimators run beside the one the pilot flies with, fed
    # the same samples, thrust and aiding; logged as "<name>:est_x_m" etc. (see SHADOW_NAMES)
    shadows: dict = field(default_factory=dict)


@dataclass
class RunResult:
    mission: Mission
    log: dict  # name -> np.ndarray, sampled every LOG_PERIOD_S
    planned_xy: np.ndarray  # start point, then the waypoints (N+1, 2)
    waypoints_reached: int
    mission_complete: bool
    duration_s: float  # from AUTO to completion (or to the time limit)
    counters: dict
    auto_t_s: float | None = None  # when the mode switched to AUTO (simulated s)
    first_auto_step_t_s: float | None = None  # the pilot's first step in AUTO


def default_time_limit_s(mission: Mission, start_xy=(0.0, 0.0)) -> float:
    """Generous: path length at 0.15 m/s plus 20 s per waypoint."""
    pts = [start_xy] + [(w.x_m, w.y_m) for w in mission.waypoints]
    length = sum(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:]))
    return 60.0 + length / 0.15 + 20.0 * len(mission.waypoints)


class _Log:
    NAMES = ("t_s", "true_x_m", "true_y_m", "true_z_m", "true_roll_rad", "true_pitch_rad",
             "true_yaw_rad", "est_x_m", "est_y_m", "est_z_m", "est_roll_rad", "est_pitch_rad",
             "est_yaw_rad", "raw_roll_rad", "raw_pitch_rad", "raw_yaw_rad", "est_sigma_m",
             "setpoint_z_m", "setpoint_yaw_rad", "waypoint_index", "thr_port", "thr_starboard",
             "thr_vertical", "est_pxx_m2", "est_pxy_m2", "est_pyy_m2", "est_current_n_m_s",
             "est_current_e_m_s", "true_current_n_m_s", "true_current_e_m_s", "position_lost")

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(self, t, truth, state, status, cmd) -> None:
        self.rows.append((
            t, truth["x_m"], truth["y_m"], truth["z_m"], truth["roll_rad"], truth["pitch_rad"],
            truth["yaw_rad"], state.x_m, state.y_m, state.z_m, state.roll_rad, state.pitch_rad,
            state.yaw_rad, state.roll_unfiltered_rad, state.pitch_unfiltered_rad,
            state.yaw_unfiltered_rad, state.position_sigma_m, status.depth_setpoint_m,
            status.yaw_setpoint_rad, status.waypoint_index, cmd.port, cmd.starboard, cmd.vertical,
            *state.position_cov_m2, state.current_north_m_s, state.current_east_m_s,
            truth["current_north_m_s"], truth["current_east_m_s"],
            float(status.position_lost)))

    def arrays(self) -> dict:
        cols: list = list(zip(*self.rows)) if self.rows else [[] for _ in self.NAMES]
        return {name: np.asarray(col, dtype=float) for name, col in zip(self.NAMES, cols)}


class _GatewayIcb:
    """The gateway's RS-232 side as ``IcbLink`` runs it: :class:`IcbExchange` (the command
    :class:`ThrustLink` decides, one in flight, neutral first) over the simulator's 9600-baud line
    model to the World's ICB and its replies back; and the ``gateway/thrusters`` report (what was
    written, after quantization) every ``PUBLISH_PERIOD_S``, as ``IcbLink`` publishes it."""

    def __init__(self, world: World, link: ThrustLink):
        self.exchange = IcbExchange(link)
        self.line = IcbLine(world.icb_receive, on_overrun=world.icb.overrun)
        self.thrust_map = link.thrust_map
        self.written = link.thrust_map.to_force(rovcom.NEUTRAL)
        self._next_publish_s = 0.0
        self._forces: dict[bytes, ForceCommand] = {}  # force_from_bytes is pure: once per command

    def _force(self, written: bytes) -> ForceCommand:
        force = self._forces.get(written)
        if force is None:
            force = self._forces[written] = self.thrust_map.force_from_bytes(written)
        return force

    def step(self, t: float) -> ForceCommand | None:
        """One step of the link thread at ``t``; the report when one is published."""
        # no OS buffers here, so a timeout's discard_pending has nothing to reset
        step = self.exchange.step(t, b"".join(self.line.advance(t)))
        if step.write is not None:
            self.line.arrive(t, step.write)
            # force terms, after quantization, as the gateway reports it
            self.written = self._force(step.write)
        if t < self._next_publish_s:
            return None
        self._next_publish_s = t + PUBLISH_PERIOD_S
        return self.written

    def counters(self, t: float) -> dict:
        return {**self.exchange.core.counters(t), "bytes_overrun": self.line.bytes_overrun}


SHADOW_NAMES = ("est_x_m", "est_y_m", "est_sigma_m", "est_pxx_m2", "est_pxy_m2", "est_pyy_m2",
                "est_current_n_m_s", "est_current_e_m_s")


def _shadow_row(state) -> tuple:
    return (state.x_m, state.y_m, state.position_sigma_m, *state.position_cov_m2,
            state.current_north_m_s, state.current_east_m_s)


def shadow_log(log: dict, name: str) -> dict:
    """``log`` with the est_* position columns replaced by shadow estimator ``name``'s."""
    return {**log, **{k: log[f"{name}:{k}"] for k in SHADOW_NAMES}}


def _aiding_source(world: World, opts: RunOptions):
    """``poll(t)`` -> the aiding messages the World's DVL and USBL reported since the last
    poll, as their drivers publish them. Before the calibration the vehicle is at rest at the
    origin: aiding is used from AUTO on, as an operator would start the USBL track."""
    seq = [0]
    start_s = opts.idle_s + opts.calibrate_s

    if world.dvl is None and world.usbl is None:
        return lambda t: []  # nothing to report, ever (checked 200 times a simulated second)

    def poll(t: float) -> list:
        due = world.poll_aiding()
        if t < start_s:
            return []
        out = []
        for m in due:
            out.append(as_message(m, t, seq[0]))
            seq[0] += 1
        return out
    return poll


def run_mission(mission: Mission, options: RunOptions | None = None) -> RunResult:
    """Fly ``mission`` from the origin and return the log and outcome (no files written).

    At rest for ``idle_s``, then a ``calibrate`` of ``calibrate_s`` as the operator would ask
    for, then the ``mode`` RPC's switch to AUTO until the mission completes or time runs out.
    """
    opts = options or RunOptions()
    aiding = {f"{k}_enabled": True for k in ("dvl", "usbl") if opts.aiding.get(k)}
    world = World(SimConfig(**{"seed": opts.seed, **aiding, **opts.sim_overrides}), seed=opts.seed)
    decoder = NavModuleDecoder()
    link = ThrustLink()
    icb = _GatewayIcb(world, link)
    estimator = Estimator(EstimatorParams())
    if opts.estimator_overrides:
        estimator.set_params(opts.estimator_overrides)
    feed = EstimatorFeed(estimator)
    shadows = {name: Estimator(EstimatorParams()) for name in opts.shadows}
    for name, changes in opts.shadows.items():
        shadows[name].set_params(changes)
    shadow_feeds = {name: EstimatorFeed(est) for name, est in shadows.items()}
    feeds = [feed, *shadow_feeds.values()]
    shadow_rows: dict[str, list[tuple]] = {name: [] for name in shadows}
    shadow_state: dict = {}
    poll_aiding = _aiding_source(world, opts)
    # The pre-arm checks run on the rig's own gateway cores, read once a simulated second as the
    # live pilot polls the gateway's status; no operator sits at a lockstep run, so the
    # heartbeat failsafe is off (FS_GCS_ENABLE = 0).
    pilot = Pilot(arming=Arming(0.0))
    next_gateway_read_s = 0.0
    if opts.gains:
        pilot.set_gains(opts.gains)
    pilot.set_mission(mission)
    ticker = PilotTicker(pilot, opts.pilot_rate_hz, min(STATUS_RATE_HZ, opts.pilot_rate_hz))
    pilot_rpcs = PilotRpcs(pilot, threading.Lock(), clock=lambda: world.t)
    start_xy = (world.truth()["x_m"], world.truth()["y_m"])
    limit_s = opts.max_duration_s or default_time_limit_s(mission, start_xy)

    log = _Log()
    state = None
    status = None
    calibration_started = False
    auto_t: float | None = None
    first_auto_step_t: float | None = None
    complete_t: float | None = None
    next_log = 0.0
    ticker.start(0.0)
    t = 0.0
    end_t = opts.idle_s + opts.calibrate_s + limit_s
    while t < end_t:
        if not calibration_started and t >= opts.idle_s:
            for f in feeds:
                f.begin_calibration({"duration_s": opts.calibrate_s}, t)
            calibration_started = True
        for frame_t, frame_id, data in world.step(TICK_S):
            msg = decoder.feed(frame_id, data, frame_t)
            if not isinstance(msg, NavModuleSample):
                continue
            published = feed.on_navmodule(msg, frame_t)
            for name, f in shadow_feeds.items():
                shadow_state[name] = f.on_navmodule(msg, frame_t) or shadow_state.get(name)
            if published is not None:
                state = published
                pilot.on_state(state, frame_t)
        t = world.t
        for aid in poll_aiding(t):
            for est in (estimator, *shadows.values()):
                if isinstance(aid, DvlVelocity):
                    est.on_dvl(aid)
                elif isinstance(aid, UsblFix):
                    est.on_usbl(aid)
        if feed.calibration_due(t):
            for f in shadow_feeds.values():
                f.finish_calibration()
            feed.finish_calibration()
            pilot_rpcs.mode({"mode": "auto"})
            pilot_rpcs.arm({"operator": "lab"})
            auto_t = t
        if t >= next_gateway_read_s:
            pilot.arming.on_gateway(GatewayReading.from_status(
                {"can": decoder.counters(), "icb": icb.counters(t)}, t))
            next_gateway_read_s = t + 1.0
        if ticker.due(t):
            tick = ticker.tick(t)
            status = tick.status  # the run's observer reads every step's, published or not
            if first_auto_step_t is None and tick.demand.mode == "auto":
                first_auto_step_t = t
            link.on_demand(tick.demand, t)
            for f in feeds:
                f.on_demand(tick.demand.port, tick.demand.starboard, t)
        report = icb.step(t)
        if report is not None:
            for f in feeds:
                f.on_written(report.port, report.starboard, t)
        if t >= next_log and state is not None and status is not None:
            log.add(t, world.truth(), state, status, icb.written)
            for name in shadows:
                shadow_rows[name].append(_shadow_row(shadow_state.get(name) or state))
            next_log += LOG_PERIOD_S
        if status is not None and status.mission_complete and complete_t is None:
            complete_t = t
            break
    link.on_demand(ticker.stop(t).demand, t)  # as the pilot leaves it: idle, neutral

    arrays = log.arrays()
    for name, rows in shadow_rows.items():
        cols: list = list(zip(*rows)) if rows else [[] for _ in SHADOW_NAMES]
        arrays.update({f"{name}:{k}": np.asarray(c, dtype=float) for k, c in zip(SHADOW_NAMES, cols)})
    planned = np.array([start_xy] + [(w.x_m, w.y_m) for w in mission.waypoints])
    finished_at = complete_t if complete_t is not None else t
    return RunResult(
        mission=mission, log=arrays, planned_xy=planned,
        waypoints_reached=int(status.waypoint_index) if status else 0,
        mission_complete=complete_t is not None,
        duration_s=finished_at - (auto_t if auto_t is not None else 0.0),
        counters={"gateway": decoder.counters(), "thrust_link": link.counters(),
                  "icb": icb.counters(t),
                  "estimator_dropped": dict(estimator.dropped),
                  "estimator_thrusters_refused": feed.thrusters.refused,
                  "navfilter": estimator.nav.counters(),
                  "pilot_steps": ticker.steps, "pilot_steps_skipped": ticker.steps_skipped},
        auto_t_s=auto_t, first_auto_step_t_s=first_auto_step_t,
    )


def with_seed(options: RunOptions, seed: int) -> RunOptions:
    return replace(options, seed=seed)
