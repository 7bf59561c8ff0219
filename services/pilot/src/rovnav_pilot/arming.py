"""Arming, as ArduSub does it: no thrust until an operator arms, and disarm on every doubt.

Clock-injected, no I/O. The pilot starts disarmed (every start, so a restarted pilot never
resumes thrusting by itself). :meth:`Arming.arm` runs the pre-arm checks and is refused with the
first failing check named; the vehicle is disarmed by an operator's ``disarm``, by an unhealthy
estimator (a non-finite state, a filter that stopped being aligned) and by the loss of the
operator's heartbeat (``rov/<v>/operator/heartbeat``) for ``operator_timeout_s``, ArduSub's
FS_GCS_TIMEOUT (0 turns that failsafe off, like FS_GCS_ENABLE = 0).

Pre-arm checks, in order (each names itself in a refusal):

- ``estimator_state``: a state arrived within the pilot's 0.5 s stale limit;
- ``estimator_finite``: that state's pose, attitude and position sigma are finite, and no
  non-finite state was refused in the last ``estimator_clean_s``;
- ``estimator_aligned``: its filter runs (coarse alignment or calibration); with
  ``require_calibration`` the estimator's ``calibrate`` RPC must have run (``calibrated``);
- ``icb_link``: the gateway's RS-232 link to the ICB answers (``link_ok`` in its status);
- ``can_drop_rate``: navigation-module triplets arrive and at most ``max_can_drop_fraction`` of
  them were lost between the last two gateway status readings.

``checks`` chooses which run (all by default), as ArduSub's ARMING_CHECK; with none the arm
command is still needed (bench tests, the lab's lockstep rigs without a gateway).

Gateway readings come from the gateway's ``status`` RPC reply (``can``/``icb`` counters) polled
by the shell; a reading older than ``gateway_fresh_s`` counts as none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterator, Mapping

from rovnav.errors import RequestError
from rovnav.messages import EstimatorState

OPERATOR_TIMEOUT_S = 5.0  # ArduSub FS_GCS_TIMEOUT's default
MAX_CAN_DROP_FRACTION = 0.05
GATEWAY_FRESH_S = 3.0
ESTIMATOR_CLEAN_S = 1.0
CHECKS = ("estimator_state", "estimator_finite", "estimator_aligned", "icb_link", "can_drop_rate")


class ArmingRefused(RequestError):
    """An arm request that failed the pre-arm check ``check``."""

    def __init__(self, check: str, why: str):
        super().__init__(f"pre-arm check {check} failed: {why}", {"check": check, "armed": False})
        self.check = check


@dataclass(frozen=True)
class GatewayReading:
    """What the pre-arm checks need from one gateway ``status`` reply, received at ``rx_s``."""

    rx_s: float
    icb_link_ok: bool
    triplets: int  # completed CAN triplets (cumulative)
    triplets_dropped: int  # triplets lost to sequence gaps (cumulative)

    @classmethod
    def from_status(cls, status: Mapping[str, Any], rx_s: float) -> GatewayReading:
        """From the gateway ``status`` reply; missing parts (CAN or ICB disabled) read as
        failing (link not ok, no triplets)."""
        icb_part, can_part = status.get("icb"), status.get("can")
        icb: Mapping[str, Any] = icb_part if isinstance(icb_part, Mapping) else {}
        can: Mapping[str, Any] = can_part if isinstance(can_part, Mapping) else {}

        def count(value: Any) -> int:
            return int(value) if isinstance(value, int) and not isinstance(value, bool) else 0

        return cls(rx_s, icb.get("link_ok") is True, count(can.get("completed")),
                   count(can.get("triplets_dropped")))


def _finite(*values: Any) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in values)


class Arming:
    """The armed flag and the rules that set and clear it."""

    def __init__(self, operator_timeout_s: float = OPERATOR_TIMEOUT_S, *,
                 require_calibration: bool = False,
                 max_can_drop_fraction: float = MAX_CAN_DROP_FRACTION,
                 gateway_fresh_s: float = GATEWAY_FRESH_S, estimator_clean_s: float = ESTIMATOR_CLEAN_S,
                 checks: tuple[str, ...] = CHECKS):
        if not (_finite(operator_timeout_s) and 0.0 <= operator_timeout_s <= 120.0):
            raise ValueError(f"operator_timeout_s must be in [0, 120] s (0: off), got {operator_timeout_s!r}")
        if not (_finite(max_can_drop_fraction) and 0.0 <= max_can_drop_fraction <= 1.0):
            raise ValueError(f"max_can_drop_fraction must be in [0, 1], got {max_can_drop_fraction!r}")
        unknown = [c for c in checks if c not in CHECKS]
        if unknown:
            raise ValueError(f"unknown pre-arm checks {unknown}; known: {', '.join(CHECKS)}")
        self.checks = tuple(checks)
        self.operator_timeout_s = float(operator_timeout_s)
        self.require_calibration = require_calibration
        self.max_can_drop_fraction = float(max_can_drop_fraction)
        self.gateway_fresh_s, self.estimator_clean_s = gateway_fresh_s, estimator_clean_s
        self.armed = False
        self.reason = "disarmed at start"
        self.operator = ""
        self._heartbeat_rx_s = -math.inf
        self._armed_s = -math.inf
        self._rejected_s = -math.inf
        self._gateway: list[GatewayReading] = []  # the last two readings

    # --- inputs --------------------------------------------------------------------------
    def on_heartbeat(self, operator: str, now_s: float) -> None:
        self.operator, self._heartbeat_rx_s = operator, now_s

    def on_gateway(self, reading: GatewayReading) -> None:
        last = self._gateway[-1:] if self._gateway else []
        if last and (reading.triplets < last[0].triplets
                     or reading.triplets_dropped < last[0].triplets_dropped):
            last = []  # the gateway restarted: its counters began again
        self._gateway = [*last, reading]

    def on_state_rejected(self, now_s: float) -> None:
        """A non-finite state arrived (the pilot refused it): unhealthy, disarm."""
        self._rejected_s = now_s
        if self.armed:
            self.disarm("estimator unhealthy: non-finite state")

    def on_state(self, state: EstimatorState) -> None:
        """An accepted state: disarm if the filter stopped running (the estimator reset)."""
        if self.armed and "estimator_aligned" in self.checks and not getattr(state, "aligned", False):
            self.disarm("estimator unhealthy: filter not aligned")

    # --- commands ------------------------------------------------------------------------
    def arm(self, state: EstimatorState | None, state_age_s: float, stale_after_s: float,
            now_s: float, operator: str = "") -> None:
        """Arm if every pre-arm check passes, else :class:`ArmingRefused` (nothing changed).
        The arm request itself counts as the operator's first heartbeat."""
        check, why = self.first_failure(state, state_age_s, stale_after_s, now_s)
        if check:
            raise ArmingRefused(check, why)
        if operator or not self.operator:
            self.operator = operator or self.operator
        self._heartbeat_rx_s = max(self._heartbeat_rx_s, now_s)
        self._armed_s = now_s
        if not self.armed:
            self.armed, self.reason = True, f"armed by {self.operator or 'an operator'}"

    def disarm(self, reason: str) -> None:
        if self.armed:
            self.armed, self.reason = False, f"disarmed: {reason}"

    def step(self, now_s: float) -> None:
        """The failsafes that depend on time alone: the operator heartbeat."""
        if not self.armed or self.operator_timeout_s == 0.0:
            return
        silent_s = now_s - max(self._heartbeat_rx_s, self._armed_s)
        if silent_s > self.operator_timeout_s:
            self.disarm(f"operator heartbeat lost ({silent_s:.1f} s > {self.operator_timeout_s:g} s)")

    # --- checks --------------------------------------------------------------------------
    def first_failure(self, state: EstimatorState | None, state_age_s: float,
                      stale_after_s: float, now_s: float) -> tuple[str, str]:
        """``(check, why)`` of the first failing pre-arm check, ``("", "")`` if all pass."""
        for check, why in self._failures(state, state_age_s, stale_after_s, now_s):
            if check in self.checks:
                return check, why
        return "", ""

    def _failures(self, state: EstimatorState | None, state_age_s: float, stale_after_s: float,
                  now_s: float) -> Iterator[tuple[str, str]]:
        """Every failing check in order; one that cannot be judged ends the list."""
        yield from self._estimator_failures(state, state_age_s, stale_after_s, now_s)
        yield from self._gateway_failures(now_s)

    def _estimator_failures(self, state: EstimatorState | None, state_age_s: float,
                            stale_after_s: float, now_s: float) -> Iterator[tuple[str, str]]:
        if state is None or state_age_s > stale_after_s:
            age = "none received" if state is None else f"last one {state_age_s:.2f} s old"
            yield "estimator_state", f"no fresh estimator state ({age})"
            return
        if not _finite(state.x_m, state.y_m, state.z_m, state.roll_rad, state.pitch_rad,
                       state.yaw_rad, getattr(state, "position_sigma_m", 0.0)):
            yield "estimator_finite", "the estimator state is not finite"
        elif now_s - self._rejected_s <= self.estimator_clean_s:
            yield "estimator_finite", (f"a non-finite estimator state was refused "
                                       f"{now_s - self._rejected_s:.2f} s ago")
        if self.require_calibration and not getattr(state, "calibrated", False):
            yield "estimator_aligned", "the estimator is not calibrated (run its calibrate RPC)"
        elif not getattr(state, "aligned", False):
            yield "estimator_aligned", "the estimator's filter is not aligned yet"

    def _gateway_failures(self, now_s: float) -> Iterator[tuple[str, str]]:
        fresh = [r for r in self._gateway if now_s - r.rx_s <= self.gateway_fresh_s]
        if not fresh:
            yield "icb_link", "no gateway status (is the gateway running?)"
            yield "can_drop_rate", "no gateway status (is the gateway running?)"
            return
        if not fresh[-1].icb_link_ok:
            yield "icb_link", "the ICB does not answer on RS-232 (gateway icb link_ok false)"
        if len(fresh) < 2:
            yield "can_drop_rate", "one gateway status so far: no CAN rate yet"
            return
        a, b = fresh
        got, lost = b.triplets - a.triplets, b.triplets_dropped - a.triplets_dropped
        if got <= 0:
            yield "can_drop_rate", "no navigation-module triplets arrive on CAN"
        elif lost / (got + lost) > self.max_can_drop_fraction:
            yield "can_drop_rate", (f"{100 * lost / (got + lost):.1f} % of CAN triplets lost "
                                    f"(limit {100 * self.max_can_drop_fraction:g} %)")
