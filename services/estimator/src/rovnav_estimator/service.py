"""The estimator's Zenoh side: route samples into the core, publish states, answer RPCs.

:class:`EstimatorService` holds no algorithm; it serialises access to the :class:`Estimator`
(subscriber and queryable callbacks run on Zenoh's threads) and implements the RPCs of
docs/api.md. :func:`wire` declares its subscriptions, publisher and queryables on a shell.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Callable


from rovnav.bounds import ClockGate
from rovnav.errors import ConfigError, RequestError
from rovnav.messages import (DvlVelocity, EstimatorState, NavModuleSample, ThrusterDemand,
                             TrackerPosition,
                             ThrustersWritten, UsblFix)
from rovnav.service import ServiceShell

from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams
from rovnav_estimator.decoder import NavModuleDecoder
from rovnav_estimator.feed import (CALIBRATE_MAX_S, CALIBRATE_MIN_S, GATEWAY_TIMEOUT_S,
                                   EstimatorFeed)
from rovnav_estimator.origin import with_geodetic

log = logging.getLogger("rovnav.estimator")

__all__ = ["CALIBRATE_MAX_S", "CALIBRATE_MIN_S", "MAX_CLOCK_OFFSET_S", "EstimatorService", "wire"]

# A navmodule sample stamped further than this from our wall clock is refused and counted
# ("clock_offset"): one sample from the far future would otherwise stop every later one (the core
# needs increasing time). Hosts must keep their clocks within this of each other (chrony/NTP).
MAX_CLOCK_OFFSET_S = 2.0


def _number(request: dict, name: str, default: float | None = None) -> float:
    value = request.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{name} must be a finite number, got {value!r}")
    return float(value)


class EstimatorService:
    """Thread-safe glue between Zenoh callbacks and one :class:`EstimatorFeed`.

    ``publish(state)`` is called for every accepted navmodule sample while running. Which
    thrusters the dead reckoning uses, and how calibration samples are collected, are the
    feed's rules (shared with the lab's lockstep runs); ``clock`` is the receipt clock.
    ``max_clock_offset_s`` (None: off) gates navmodule samples on their ``t`` against ``wall()``.
    """

    def __init__(self, estimator: Estimator, publish: Callable[[EstimatorState], None],
                 gateway_timeout_s: float = GATEWAY_TIMEOUT_S,
                 clock: Callable[[], float] = time.monotonic,
                 max_clock_offset_s: float | None = MAX_CLOCK_OFFSET_S,
                 wall: Callable[[], float] = time.time):
        self.feed = EstimatorFeed(estimator, gateway_timeout_s)
        self.estimator = estimator
        self.publish = publish
        self.clock = clock
        self.clock_gate = None if max_clock_offset_s is None else ClockGate(max_clock_offset_s, wall)
        self._lock = threading.Lock()
        self._resets_logged = 0

    @property
    def running(self) -> bool:
        return self.feed.running

    # --- subscriptions -------------------------------------------------------------------
    def on_navmodule(self, sample: NavModuleSample, _key: str = "") -> None:
        self.on_navmodule_batch([(sample, self.clock())])

    def on_navmodule_batch(self, batch: list[tuple[NavModuleSample, float]]) -> None:
        """Every sample drained in one wake-up (``(sample, received_s)``, in order): samples
        whose time is far from this host's clock are refused and counted, the rest go to the
        feed under one lock, then the states due are published."""
        if self.clock_gate is not None:
            gate = self.clock_gate
            kept = [(sample, now_s) for sample, now_s in batch if gate.accepts(sample.t)]
            refused = len(batch) - len(kept)
            if refused:
                with self._lock:
                    self.estimator.dropped["clock_offset"] += refused
            batch = kept
        if not batch:
            return
        with self._lock:
            states = self.feed.on_navmodule_batch(batch)
        for state in states:
            if state.resets != self._resets_logged:
                self._resets_logged = state.resets
                log.warning("estimator state was %s: re-aligning (%d re-alignments so far)",
                            state.reset_reason, state.resets)
            self.publish(state)

    def on_gateway_thrusters(self, msg: ThrustersWritten, _key: str = "") -> None:
        with self._lock:
            self.feed.on_written(msg.port, msg.starboard, self.clock())

    def on_pilot_thrusters(self, msg: ThrusterDemand, _key: str = "") -> None:
        with self._lock:
            self.feed.on_demand(msg.port, msg.starboard, self.clock())

    def on_dvl(self, msg: DvlVelocity, _key: str = "") -> None:
        with self._lock:
            self.estimator.on_dvl(msg)  # refused ones are counted in the core

    def on_usbl(self, msg: UsblFix, _key: str = "") -> None:
        with self._lock:
            self.estimator.on_usbl(msg)

    def on_tracker(self, msg: TrackerPosition, _key: str = "") -> None:
        with self._lock:
            self.estimator.on_tracker(msg)  # used only with tracker_fixes; refusals counted

    # --- RPCs ----------------------------------------------------------------------------
    def handle_params(self, request: dict | None) -> dict:
        with self._lock:
            if request:
                try:
                    self.estimator.set_params(request)
                except ConfigError as err:
                    raise RequestError(str(err)) from err
            return {"params": self.estimator.params_dict()}

    def handle_run(self, request: dict | None) -> dict:
        with self._lock:
            if request:
                running = request.get("running")
                if not isinstance(running, bool):
                    raise RequestError(f"running must be true or false, got {running!r}")
                self.feed.running = running
            return {"running": self.feed.running}

    def handle_position(self, request: dict | None) -> dict:
        if not request:
            with self._lock:
                if self.estimator.params.position == "model":
                    f = self.estimator.nav.state_fields()
                    return {"x_m": f["x_m"], "y_m": f["y_m"], "sigma_m": f["position_sigma_m"]}
                pos = self.estimator.position
                return {"x_m": pos.x_m, "y_m": pos.y_m}
        x_m, y_m = _number(request, "x_m"), _number(request, "y_m")
        sigma_m = _number(request, "sigma_m", 0.0)
        if sigma_m < 0.0:
            raise RequestError(f"sigma_m must be >= 0, got {sigma_m}")
        with self._lock:
            self.estimator.fix_position(x_m, y_m, sigma_m)
        return {}

    def handle_calibrate(self, request: dict | None, wait: Callable[[float], object] = time.sleep) -> dict:
        """Collect ``duration_s`` of live samples (blocking this RPC only), then calibrate."""
        with self._lock:
            window = self.feed.begin_calibration(request, self.clock())
        try:
            wait(max(0.0, window.end_s - self.clock()))
            with self._lock:
                return self.feed.finish_calibration()
        finally:
            with self._lock:
                if self.feed.window is window:
                    self.feed.cancel_calibration()


def wire(shell: ServiceShell, estimator: Estimator,
         gateway_timeout_s: float = GATEWAY_TIMEOUT_S,
         max_clock_offset_s: float | None = MAX_CLOCK_OFFSET_S) -> EstimatorService:
    """Declare the estimator's publisher, subscriptions and RPCs on ``shell``."""
    # Zenoh's default DROP, not BLOCK: a router forwarding BLOCK states to a slow subscriber
    # (a console over a lossy link) would stall for every other link, the pilot's included
    pub = shell.publisher(shell.keys.estimator_state, stamp_publish_time=True)

    def publish(state: EstimatorState) -> None:
        # the origin is read per state: a params RPC may set it at the dive site
        pub.put(with_geodetic(state, service.estimator.params.origin()))

    service = EstimatorService(estimator, publish, gateway_timeout_s=gateway_timeout_s,
                               max_clock_offset_s=max_clock_offset_s)
    keys = shell.keys
    # the hot stream (905-3 620/s): drained in batches, decoded by msgspec
    shell.subscribe_batches(keys.navmodule, NavModuleDecoder().decode, service.on_navmodule_batch)
    shell.subscribe(keys.gateway_thrusters, ThrustersWritten, service.on_gateway_thrusters)
    shell.subscribe(keys.pilot_thrusters, ThrusterDemand, service.on_pilot_thrusters)
    shell.subscribe(keys.dvl_velocity, DvlVelocity, service.on_dvl)
    shell.subscribe(keys.usbl_fix, UsblFix, service.on_usbl)
    shell.subscribe(keys.tracker_position, TrackerPosition, service.on_tracker)
    shell.rpc("params", service.handle_params, config=EstimatorParams)
    shell.rpc("run", service.handle_run)
    shell.rpc("position", service.handle_position)
    shell.rpc("calibrate", lambda req: service.handle_calibrate(req, wait=shell.stop_event.wait))
    return service
