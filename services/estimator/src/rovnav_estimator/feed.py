"""What the estimator's core is fed, clock-injected: thruster selection and the calibration window.

The live shell (:mod:`rovnav_estimator.service`) and the lab's lockstep runner route every
input through one :class:`EstimatorFeed`, so both make the same choices:

- **Thrusters for the dead reckoning** (:class:`ThrusterSelection`). The gateway's report of
  what it wrote to the ICB (``gateway/thrusters``, quantized, neutral when the pilot went
  silent) is the truth and is used as it arrives. The pilot's demand (``pilot/thrusters``) is a
  fallback only while the gateway has reported nothing for ``gateway_timeout_s``. With neither
  fresh, the last value is held: the ICB keeps acting on its last command when the PC stops
  sending, so that is what the vehicle does. Before any input: zero (the ICB powers up neutral).
  Non-finite values are counted in ``refused`` and dropped.
- **Calibration** (:class:`CalibrationWindow`): samples *received* in ``[start, start +
  duration)`` are kept, then :meth:`Estimator.calibrate` aligns on them with its at-rest checks.
  The request is validated here, so the RPC and the lab apply the same limits.

``now_s`` is the shell's monotonic receipt clock live and simulation time in lockstep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rovnav.errors import RequestError
from rovnav.messages import EstimatorState, NavModuleSample

from rovnav_estimator.core import Estimator

GATEWAY_TIMEOUT_S = 1.0
CALIBRATE_MIN_S = 0.05
CALIBRATE_MAX_S = 60.0
CALIBRATE_DEFAULT_S = 2.0
SOURCES = ("written", "demand", "held", "none")


def _finite_pair(port: object, starboard: object) -> tuple[float, float] | None:
    try:
        p, s = float(port), float(starboard)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return (p, s) if math.isfinite(p) and math.isfinite(s) else None


@dataclass(frozen=True)
class Thrusters:
    """The selected port/starboard (normalized, positive forward) and where they came from:
    ``written`` | ``demand`` | ``held`` (no fresh input: the last value) | ``none`` (no input yet)."""

    port: float
    starboard: float
    source: str


class ThrusterSelection:
    """Chooses the thrusters the dead reckoning assumes (see the module docstring)."""

    def __init__(self, gateway_timeout_s: float = GATEWAY_TIMEOUT_S):
        if not (math.isfinite(gateway_timeout_s) and gateway_timeout_s > 0):
            raise ValueError(f"gateway_timeout_s must be > 0, got {gateway_timeout_s!r}")
        self.gateway_timeout_s = gateway_timeout_s
        self.refused = 0
        self._written: tuple[float, float, float] | None = None  # port, starboard, received_s
        self._demand: tuple[float, float, float] | None = None
        self._last = Thrusters(0.0, 0.0, "none")

    def on_written(self, port: object, starboard: object, now_s: float) -> bool:
        """The gateway's report of what it wrote, received at ``now_s``; False if refused."""
        pair = _finite_pair(port, starboard)
        if pair is None:
            self.refused += 1
            return False
        self._written = (*pair, now_s)
        self.select(now_s)  # what is held if nothing fresh follows
        return True

    def on_demand(self, port: object, starboard: object, now_s: float) -> bool:
        """The pilot's demand, received at ``now_s``; False if refused."""
        pair = _finite_pair(port, starboard)
        if pair is None:
            self.refused += 1
            return False
        self._demand = (*pair, now_s)
        self.select(now_s)
        return True

    def _fresh(self, entry: tuple[float, float, float] | None, now_s: float) -> bool:
        return entry is not None and now_s - entry[2] <= self.gateway_timeout_s

    def select(self, now_s: float) -> Thrusters:
        """The thrusters to assume at ``now_s``."""
        if self._fresh(self._written, now_s):
            port, starboard, _ = self._written  # type: ignore[misc]
            self._keep(port, starboard, "written")
        elif self._fresh(self._demand, now_s):
            port, starboard, _ = self._demand  # type: ignore[misc]
            self._keep(port, starboard, "demand")
        elif self._last.source != "none":
            self._keep(self._last.port, self._last.starboard, "held")
        return self._last

    def _keep(self, port: float, starboard: float, source: str) -> None:
        # asked per navmodule sample: the same (frozen) selection is not built again (the
        # same float objects: identity, so even a -0.0 for a 0.0 makes a new one)
        last = self._last
        if last.port is not port or last.starboard is not starboard or last.source != source:
            self._last = Thrusters(port, starboard, source)


class CalibrationWindow:
    """Collects the samples received during ``duration_s`` from ``start_s``."""

    def __init__(self, duration_s: float, start_s: float, reset_position: bool = True):
        if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) \
                or not math.isfinite(duration_s):
            raise RequestError(f"duration_s must be a finite number, got {duration_s!r}")
        if not CALIBRATE_MIN_S <= duration_s <= CALIBRATE_MAX_S:
            raise RequestError(f"duration_s must be in [{CALIBRATE_MIN_S}, {CALIBRATE_MAX_S}] s, "
                               f"got {duration_s}")
        if not isinstance(reset_position, bool):
            raise RequestError(f"reset_position must be true or false, got {reset_position!r}")
        self.duration_s = float(duration_s)
        self.start_s = start_s
        self.end_s = start_s + self.duration_s
        self.reset_position = reset_position
        self.samples: list[NavModuleSample] = []

    @classmethod
    def from_request(cls, request: dict | None, now_s: float) -> CalibrationWindow:
        """The ``calibrate`` RPC's request (``duration_s``, ``reset_position``), checked."""
        request = request or {}
        if not isinstance(request, dict):
            raise RequestError(f"calibrate request must be a map, got {type(request).__name__}")
        return cls(request.get("duration_s", CALIBRATE_DEFAULT_S), now_s,
                   request.get("reset_position", True))

    def offer(self, sample: NavModuleSample, now_s: float) -> None:
        if self.start_s <= now_s < self.end_s:
            self.samples.append(sample)

    def closed(self, now_s: float) -> bool:
        return now_s >= self.end_s


class EstimatorFeed:
    """Routes samples, thrusters and calibration into one :class:`Estimator`. Not thread-safe:
    the live shell holds a lock around every call."""

    def __init__(self, estimator: Estimator, gateway_timeout_s: float = GATEWAY_TIMEOUT_S):
        self.estimator = estimator
        self.thrusters = ThrusterSelection(gateway_timeout_s)
        self.running = True
        self.window: CalibrationWindow | None = None
        self.samples_taken = 0  # navmodule samples the core integrated (published or not)
        self._next_state_t: float | None = None  # sample time the next state is due (state_rate_hz)

    # --- inputs --------------------------------------------------------------------------
    def on_navmodule(self, sample: NavModuleSample, now_s: float) -> EstimatorState | None:
        """One sample received at ``now_s``: the state to publish, or None (stopped, the core
        refused the sample and counted it, or no state is due under ``state_rate_hz``)."""
        if self.window is not None:
            self.window.offer(sample, now_s)
        if not self.running:
            return None
        selected = self._apply_thrusters(now_s)
        if not self.estimator.step(sample):
            return None
        self.samples_taken += 1
        rate_hz = self.estimator.params.state_rate_hz
        if rate_hz > 0.0:
            t = float(sample.t)
            if self._next_state_t is not None and t < self._next_state_t:
                return None  # integrated; the next state due carries it
            # due times on a fixed grid, so the rate is state_rate_hz on average; after a gap
            # (or a change of rate) the grid restarts from this sample
            step = 1.0 / rate_hz
            due = t + step if self._next_state_t is None else self._next_state_t + step
            self._next_state_t = due if t < due <= t + step else t + step
        state = self.estimator.state()
        state.thrusters_source = selected.source
        state.samples_taken = self.samples_taken
        return state

    def on_navmodule_batch(self, batch: list[tuple[NavModuleSample, float]]) -> list[EstimatorState]:
        """Every ``(sample, received_s)`` drained in one wake-up, in order; the states due."""
        out = []
        for sample, now_s in batch:
            state = self.on_navmodule(sample, now_s)
            if state is not None:
                out.append(state)
        return out

    def on_written(self, port: object, starboard: object, now_s: float) -> None:
        """``gateway/thrusters`` received at ``now_s``."""
        if self.thrusters.on_written(port, starboard, now_s):
            self._apply_thrusters(now_s)

    def on_demand(self, port: object, starboard: object, now_s: float) -> None:
        """``pilot/thrusters`` received at ``now_s``."""
        if self.thrusters.on_demand(port, starboard, now_s):
            self._apply_thrusters(now_s)

    def _apply_thrusters(self, now_s: float) -> Thrusters:
        selected = self.thrusters.select(now_s)
        self.estimator.set_thrusters(selected.port, selected.starboard)
        return selected

    # --- calibration ---------------------------------------------------------------------
    def begin_calibration(self, request: dict | None, now_s: float) -> CalibrationWindow:
        """Open a window from the ``calibrate`` request; RequestError if it is bad or another
        calibration is running (nothing changes then)."""
        if self.window is not None:
            raise RequestError("a calibration is already running")
        self.window = CalibrationWindow.from_request(request, now_s)
        return self.window

    def calibration_due(self, now_s: float) -> bool:
        return self.window is not None and self.window.closed(now_s)

    def finish_calibration(self) -> dict:
        """Calibrate on the window's samples (the core's at-rest checks apply) and close it;
        the RPC's reply fields, or RequestError (the window is closed either way)."""
        if self.window is None:
            raise RequestError("no calibration is running")
        window, self.window = self.window, None
        return self.estimator.calibrate(window.samples, reset_position=window.reset_position)

    def cancel_calibration(self) -> None:
        self.window = None
