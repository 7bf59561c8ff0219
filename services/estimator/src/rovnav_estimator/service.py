"""The estimator's Zenoh side: route samples into the core, publish states, answer RPCs.

:class:`EstimatorService` holds no algorithm; it serialises access to the :class:`Estimator`
(subscriber and queryable callbacks run on Zenoh's threads) and implements the RPCs of
docs/api.md. :func:`wire` declares its subscriptions, publisher and queryables on a shell.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Callable

from rovnav.errors import ConfigError, RequestError
from rovnav.messages import EstimatorState, NavModuleSample, ThrusterDemand, ThrustersWritten
from rovnav.service import ServiceShell

from rovnav_estimator.core import Estimator

CALIBRATE_MIN_S = 0.05
CALIBRATE_MAX_S = 60.0


def _number(request: dict, name: str, default: float | None = None) -> float:
    value = request.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{name} must be a finite number, got {value!r}")
    return float(value)


class EstimatorService:
    """Thread-safe glue between Zenoh callbacks and one :class:`Estimator`.

    ``publish(state)`` is called for every accepted navmodule sample while running.
    ``gateway_timeout_s``: pilot thrusters are used only when the gateway published none for
    this long (the gateway's own report of what it wrote is preferred).
    """

    def __init__(self, estimator: Estimator, publish: Callable[[EstimatorState], None],
                 gateway_timeout_s: float = 1.0, clock: Callable[[], float] = time.monotonic):
        self.estimator = estimator
        self.publish = publish
        self.gateway_timeout_s = gateway_timeout_s
        self.clock = clock
        self.running = True
        self._lock = threading.Lock()
        self._gateway_seen_at: float | None = None
        self._collecting: list[NavModuleSample] | None = None
        self._calibrating = threading.Lock()  # one calibration at a time

    # --- subscriptions -------------------------------------------------------------------
    def on_navmodule(self, sample: NavModuleSample, _key: str = "") -> None:
        with self._lock:
            if self._collecting is not None:
                self._collecting.append(sample)
            if not self.running:
                return
            before = self.estimator.samples_dropped
            state = self.estimator.update(sample)
            if self.estimator.samples_dropped != before:
                return  # refused (counted in the core): nothing new to say
        self.publish(state)

    def on_gateway_thrusters(self, msg: ThrustersWritten, _key: str = "") -> None:
        with self._lock:
            self._gateway_seen_at = self.clock()
            self.estimator.set_thrusters(msg.port, msg.starboard)

    def on_pilot_thrusters(self, msg: ThrusterDemand, _key: str = "") -> None:
        with self._lock:
            seen = self._gateway_seen_at
            if seen is None or self.clock() - seen > self.gateway_timeout_s:
                self.estimator.set_thrusters(msg.port, msg.starboard)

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
                self.running = running
            return {"running": self.running}

    def handle_position(self, request: dict | None) -> dict:
        if not request:
            with self._lock:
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
        request = request or {}
        duration_s = _number(request, "duration_s", 2.0)
        if not CALIBRATE_MIN_S <= duration_s <= CALIBRATE_MAX_S:
            raise RequestError(f"duration_s must be in [{CALIBRATE_MIN_S}, {CALIBRATE_MAX_S}] s, "
                               f"got {duration_s}")
        reset = request.get("reset_position", True)
        if not isinstance(reset, bool):
            raise RequestError(f"reset_position must be true or false, got {reset!r}")
        if not self._calibrating.acquire(blocking=False):
            raise RequestError("a calibration is already running")
        try:
            with self._lock:
                self._collecting = []
            wait(duration_s)
            with self._lock:
                samples, self._collecting = self._collecting or [], None
                return self.estimator.calibrate(samples, reset_position=reset)
        finally:
            with self._lock:
                self._collecting = None
            self._calibrating.release()


def wire(shell: ServiceShell, estimator: Estimator, gateway_timeout_s: float = 1.0) -> EstimatorService:
    """Declare the estimator's publisher, subscriptions and RPCs on ``shell``."""
    pub = shell.publisher(shell.keys.estimator_state, stamp_publish_time=True)
    service = EstimatorService(estimator, pub.put, gateway_timeout_s=gateway_timeout_s)
    keys = shell.keys
    shell.subscribe(keys.navmodule, NavModuleSample, service.on_navmodule)
    shell.subscribe(keys.gateway_thrusters, ThrustersWritten, service.on_gateway_thrusters)
    shell.subscribe(keys.pilot_thrusters, ThrusterDemand, service.on_pilot_thrusters)
    shell.rpc("params", service.handle_params)
    shell.rpc("run", service.handle_run)
    shell.rpc("position", service.handle_position)
    shell.rpc("calibrate", lambda req: service.handle_calibrate(req, wait=shell.stop_event.wait))
    return service
