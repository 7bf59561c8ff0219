"""The pilot core: modes, guidance, PI control and the stale-state safety, with no I/O.

Time is injected: every call takes ``now_s`` (seconds on one monotonic clock: the shell's
receipt clock live, simulation time in lockstep runs). Staleness is judged on when a state was
*received* (``on_state``'s ``now_s``), not on the sender's ``t``, so a frozen or skewed sender
clock cannot keep the vehicle moving.

Modes: ``idle`` neutral; ``manual`` joystick surge/yaw/heave mixed onto the thrusters, neutral
without input for 0.5 s; ``auto`` fly the mission, then ``hold``; ``hold`` keep depth and
heading with zero surge. AUTO and HOLD go neutral while the state is stale (older than 0.5 s)
and resume when fresh states return. MANUAL does not need the estimator (the operator flies by
camera, e.g. to recover the vehicle when the estimator is down): its safety is the joystick
timeout. ``motor_test`` runs one thruster alone (:mod:`rovnav_pilot.motor_test`): entered only
from IDLE with a fresh state through :meth:`Pilot.start_motor_test`, it returns to IDLE when its
time is up, and a mode change or a stale state aborts it (neutral at once).

Arming (:mod:`rovnav_pilot.arming`): the pilot starts disarmed and every demand it makes while
disarmed is neutral with ``armed`` false (the gateway writes neutral for any demand that is not
armed). Modes may change while disarmed, as in ArduSub; a motor test needs the vehicle armed.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from rovnav import config
from rovnav.errors import ConfigError, RequestError
from rovnav.messages import MODES, EstimatorState, PilotStatus, ThrusterDemand
from rovnav.mission.geodetic import Origin, origin_or_none
from rovnav_pilot.arming import Arming
from rovnav_pilot.control import PI, Gains, clamp, mix, speed_floor_surge, yaw_headroom
from rovnav_pilot.guidance import Guidance, wrap_pi
from rovnav_pilot.los import LosGuidance
from rovnav_pilot.mission import Mission
from rovnav_pilot.motor_test import MotorTestRequest, MotorTestRun

STATE_TIMEOUT_S = 0.5
# Resume a mission held for position only once the sigma is well below the limit, so a sigma
# hovering at the limit does not toggle surge on and off.
POSITION_RESUME_FRACTION = 0.8
MANUAL_TIMEOUT_S = 0.5
# A longer gap between steps (a paused process, a stale spell) must not dump a big chunk into
# the integrators at once.
MAX_DT_S = 0.2


def _finite_in(name: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{name} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise RequestError(f"{name} must be in [{low:g}, {high:g}], got {value!r}")
    return float(value)


class Pilot:
    """Maps estimator states, operator requests and time to thruster demands and a status."""

    def __init__(self, gains: Gains | None = None, arming: Arming | None = None):
        self.gains = gains if gains is not None else Gains()
        self.arming = arming if arming is not None else Arming()
        self.mode = "idle"
        self.mission: Mission | None = None
        self._guidance: Guidance | None = None
        self._yaw_pi, self._depth_pi = PI(), PI()
        self._state: EstimatorState | None = None
        self._state_rx_s = -math.inf
        self._manual = (0.0, 0.0, 0.0)  # surge, yaw, heave
        self._manual_rx_s = -math.inf
        self.lights = 0.0
        self._hold: tuple[float, float] | None = None  # (yaw_rad unwrapped, depth_m)
        self._last_step_s: float | None = None
        self.states_rejected = 0
        self.position_lost = False  # AUTO paused: position sigma beyond the mission's limit
        self.motor_test: MotorTestRun | None = None  # the running or the last test

    # --- inputs --------------------------------------------------------------------------
    def set_mission(self, mission: Mission) -> None:
        """Replace the mission (already validated by :class:`Mission`); flying restarts at
        waypoint 0 with the surge gate closed."""
        if not isinstance(mission, Mission):
            raise RequestError(f"set_mission needs a Mission, got {type(mission).__name__}")
        self.mission = mission
        self._guidance = self._make_guidance(mission)
        self.position_lost = False

    def _make_guidance(self, mission: Mission) -> Guidance:
        g = self.gains
        if g.guidance == "thesis":
            return Guidance(mission)
        kappa = g.ilos_kappa if g.guidance == "ilos" else 0.0
        return LosGuidance(mission, lookahead_m=g.los_lookahead_m, kappa=kappa,
                           turn_radius_m=g.los_turn_radius_m)

    def _switch_guidance(self) -> None:
        """After a gains change: the law (or its tuning) changes, the progress stays."""
        old = self._guidance
        if old is None or self.mission is None:
            return
        new = self._make_guidance(self.mission)
        new.index, new.gated, new.leg_start_xy_m = old.index, old.gated, old.leg_start_xy_m
        if isinstance(old, LosGuidance) and isinstance(new, LosGuidance):
            new.y_int_m = old.y_int_m
        self._guidance = new

    def set_mode(self, mode: str, now_s: float) -> None:
        """Switch mode; RequestError (and nothing changed) if refused."""
        if mode not in MODES:
            raise RequestError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "motor_test":
            raise RequestError("motor_test is entered with the motor_test RPC (thruster, thrust, seconds)")
        if mode == "auto":
            if self._guidance is None:
                raise RequestError("auto needs a mission: upload one first")
            age = self.state_age_s(now_s)
            if age > STATE_TIMEOUT_S:
                raise RequestError(f"auto needs a fresh estimator state (last one {age:.2f} s old)")
        if mode == self.mode:
            return
        if self.mode == "motor_test":
            self._end_motor_test(now_s, f"aborted: mode changed to {mode}")
        self._yaw_pi.reset()
        self._depth_pi.reset()
        if mode == "auto" and self._guidance is not None:  # refused above without one
            # the first leg starts where the vehicle is now
            here = (self._state.x_m, self._state.y_m) if self._state is not None else None
            if self._guidance.complete:
                self._guidance.restart(here)
            else:
                self._guidance.regate(here)
        elif mode == "hold":
            self._hold = None  # captured from the next fresh state
        elif mode == "manual":
            self._manual_rx_s = -math.inf  # old joystick input must not move the vehicle
        self.mode = mode

    def arm(self, now_s: float, operator: str = "") -> None:
        """Arm after the pre-arm checks (:class:`~rovnav_pilot.arming.ArmingRefused` names the
        failing one). AUTO and HOLD pick up from where the vehicle is now."""
        was_armed = self.arming.armed
        self.arming.arm(self._state, self.state_age_s(now_s), STATE_TIMEOUT_S, now_s, operator)
        if not was_armed:
            self._yaw_pi.reset()
            self._depth_pi.reset()
            self._hold = None
            if self.mode == "auto" and self._guidance is not None and self._state is not None:
                self._guidance.regate((self._state.x_m, self._state.y_m))

    def disarm(self, reason: str, now_s: float) -> None:
        """Disarm (idempotent); a running motor test ends."""
        self.arming.disarm(reason)
        self._on_disarmed(now_s)

    def _on_disarmed(self, now_s: float) -> None:
        if not self.arming.armed and self.mode == "motor_test":
            self._end_motor_test(now_s, "aborted: disarmed")
            self.mode = "idle"

    def start_motor_test(self, request: MotorTestRequest, now_s: float) -> MotorTestRun:
        """Run one thruster alone (request checked by ``motor_test.request_from``); RequestError
        (nothing changed) unless armed and IDLE with a fresh estimator state."""
        if not self.arming.armed:
            raise RequestError("motor test needs the vehicle armed: arm first",
                               {"result": "disarmed"})
        if self.mode != "idle":
            raise RequestError(f"motor test needs the pilot in idle, it is in {self.mode}",
                               {"result": "not_idle"})
        age = self.state_age_s(now_s)
        if age > STATE_TIMEOUT_S:
            raise RequestError(f"motor test needs a fresh estimator state (last one {age:.2f} s old)",
                               {"result": "state_stale"})
        test_id = self.motor_test.test_id + 1 if self.motor_test else 1
        self.motor_test = MotorTestRun(request, now_s, test_id)
        self.mode = "motor_test"
        return self.motor_test

    def _end_motor_test(self, now_s: float, outcome: str) -> None:
        if self.motor_test is not None:
            self.motor_test.finish(now_s, outcome)

    def set_gains(self, changes: Mapping[str, Any]) -> Gains:
        """Apply ``changes`` all-or-nothing; ConfigError names the bad key and its range."""
        if not isinstance(changes, Mapping):
            raise ConfigError(f"gains must be a map, got {type(changes).__name__}")
        old = self.gains
        self.gains = config.updated(self.gains, dict(changes))
        new = self.gains
        if (old.guidance, old.los_lookahead_m, old.ilos_kappa, old.los_turn_radius_m) != (
                new.guidance, new.los_lookahead_m, new.ilos_kappa, new.los_turn_radius_m):
            self._switch_guidance()
        limit = self.gains.integral_limit
        for pi in (self._yaw_pi, self._depth_pi):
            pi.integral = clamp(pi.integral, -limit, limit)
        return self.gains

    def manual_input(self, surge: float, yaw: float, heave: float, now_s: float,
                     lights: float | None = None) -> None:
        """Joystick axes in [-1, 1] (yaw positive = turn clockwise, heave positive = down),
        optional lights in [0, 1]; RequestError if out of range (nothing changed)."""
        values = (_finite_in("surge", surge, -1.0, 1.0), _finite_in("yaw", yaw, -1.0, 1.0),
                  _finite_in("heave", heave, -1.0, 1.0))
        new_lights = self.lights if lights is None else _finite_in("lights", lights, 0.0, 1.0)
        self._manual, self._manual_rx_s, self.lights = values, now_s, new_lights

    def on_state(self, state: EstimatorState, now_s: float) -> bool:
        """Take an estimator state received at ``now_s``; a non-finite pose is counted in
        ``states_rejected`` and dropped (it does not refresh the state). True if accepted."""
        pose = (getattr(state, "x_m", None), getattr(state, "y_m", None),
                getattr(state, "z_m", None), getattr(state, "yaw_rad", None))
        if not isinstance(state, EstimatorState) or not all(
                isinstance(v, (int, float)) and math.isfinite(v) for v in pose):
            self.states_rejected += 1
            self.arming.on_state_rejected(now_s)
            self._on_disarmed(now_s)
            return False
        self._state, self._state_rx_s = state, now_s
        self.arming.on_state(state)
        self._on_disarmed(now_s)
        return True

    def state_age_s(self, now_s: float) -> float:
        return now_s - self._state_rx_s

    @property
    def origin(self) -> Origin | None:
        """The vehicle origin of the latest estimator state (None before one, or without)."""
        if self._state is None:
            return None
        return origin_or_none(self._state.origin_lat_deg, self._state.origin_lon_deg)

    # --- the step ------------------------------------------------------------------------
    def step(self, now_s: float) -> tuple[ThrusterDemand, PilotStatus]:
        """One control step at ``now_s``: the demand to publish and the status to report."""
        dt_s = 0.0 if self._last_step_s is None else clamp(now_s - self._last_step_s, 0.0, MAX_DT_S)
        self._last_step_s = now_s
        age = self.state_age_s(now_s)
        stale = age > STATE_TIMEOUT_S
        report: dict[str, Any] = {"reason": self.mode}
        thrust = (0.0, 0.0, 0.0)
        self.arming.step(now_s)
        self._on_disarmed(now_s)
        if not self.arming.armed:
            self._yaw_pi.reset()
            self._depth_pi.reset()
            report["reason"] = f"{self.arming.reason}: neutral"
        elif self.mode == "manual":
            if now_s - self._manual_rx_s > MANUAL_TIMEOUT_S:
                report["reason"] = "no joystick input: neutral"
            else:
                surge, yaw, heave = self._manual
                thrust = mix(surge, yaw, heave)
        elif self.mode == "motor_test":
            thrust = self._motor_test_step(now_s, stale, report)
        elif self.mode in ("auto", "hold") and stale:
            report["reason"] = "state stale: neutral"
        elif self.mode == "auto":
            thrust = self._auto(dt_s, report)
        elif self.mode == "hold":
            thrust = self._hold_step(dt_s, report)
        return self._outputs(now_s, thrust, age, stale, report)

    def _position_untrusted(self, dt_s: float, report: dict) -> tuple[float, float, float] | None:
        """While the position sigma exceeds the mission's limit: no surge, hold depth and
        heading (or surface), and say why. None when the position can be trusted."""
        if self.mission is None or self._state is None:
            return None
        limit, state = self.mission.max_position_sigma_m, self._state
        sigma = float(getattr(state, "position_sigma_m", 0.0))
        report["position_sigma_m"] = sigma
        if limit is None:
            return None
        if not math.isfinite(sigma) or sigma > limit:
            self.position_lost = True
        elif sigma < POSITION_RESUME_FRACTION * limit:
            self.position_lost = False
        if not self.position_lost:
            return None
        action = self.mission.position_lost_action
        if self._hold is None:
            self._hold = (state.yaw_rad, state.z_m)
        yaw_sp, depth_sp = self._hold[0], 0.0 if action == "surface" else self._hold[1]
        error = wrap_pi(yaw_sp - state.yaw_rad)
        report.update(yaw_setpoint_rad=state.yaw_rad + error, yaw_error_rad=error,
                      depth_setpoint_m=depth_sp, surge=0.0)
        thrust = self._control(0.0, error, depth_sp - state.z_m, dt_s, report)
        verb = "surfacing" if action == "surface" else "holding depth and heading"
        report["reason"] = (f"position sigma {sigma:.1f} m exceeds the mission's "
                            f"{limit:g} m: {verb} until a fix")
        return thrust

    def _motor_test_step(self, now_s: float, stale: bool, report: dict) -> tuple[float, float, float]:
        run = self.motor_test
        if run is None:  # not reached: the mode is entered only with a test
            self.mode = "idle"
            return (0.0, 0.0, 0.0)
        r = run.request
        if stale or now_s >= run.end_s:
            self._end_motor_test(now_s, "aborted: state stale" if stale else "done")
            self.mode = "idle"
            report["reason"] = f"motor test {run.outcome}: idle"
            return (0.0, 0.0, 0.0)
        report["reason"] = (f"motor test: {r.thruster} at {r.thrust:+.2f} for {r.seconds:g} s "
                            f"({run.remaining_s(now_s):.1f} s left)")
        return r.demand()

    def _auto(self, dt_s: float, report: dict) -> tuple[float, float, float]:
        state, g = self._state, self.gains
        if state is None or self._guidance is None or self.mission is None:
            return 0.0, 0.0, 0.0  # not reached: auto needs a fresh state and a mission
        untrusted = self._position_untrusted(dt_s, report)
        if untrusted is not None:
            return untrusted
        self._hold = None
        gate_rad = math.radians(g.yaw_gate_deg)
        if isinstance(self._guidance, LosGuidance):
            # The navigation filter's surge and current (zero from the thesis dead reckoning,
            # which knows no current): the line laws hold the course, not only the heading.
            # Its sway is left out: a model estimate that is not better than the ILOS integral.
            water = (state.u_water_m_s, 0.0, state.current_north_m_s, state.current_east_m_s)
            out = self._guidance.step(state.x_m, state.y_m, state.yaw_rad, gate_rad, dt_s, water)
        else:
            out = self._guidance.step(state.x_m, state.y_m, state.yaw_rad, gate_rad, dt_s)
        if out is None:
            # Mission complete: keep the last waypoint's depth and the present heading.
            self.mode = "hold"
            self._hold = (state.yaw_rad, self.mission.waypoints[-1].z_m)
            thrust = self._hold_step(dt_s, report)
            report["reason"] = "mission complete: holding depth and heading"
            return thrust
        # the line laws slow for a turn (surge_scale < 1); the thesis's gate is on or off
        surge = g.surge * out.surge_scale if out.surge_allowed else 0.0
        if (isinstance(self._guidance, LosGuidance) and out.surge_allowed and out.surge_scale >= 1.0
                and state.u_water_sigma_m_s > 0.0):
            # On the leg, with the navigation filter's surge speed (dead reckoning has none): keep
            # the survey moving where the tether's drag slows it (holding the line, the vehicle
            # cannot yield to the pull as the thesis's law does).
            surge = speed_floor_surge(surge, state.u_water_m_s, g.los_min_speed_m_s, g.los_surge_max)
        report.update(yaw_setpoint_rad=out.yaw_setpoint_rad, yaw_error_rad=out.yaw_error_rad,
                      depth_setpoint_m=out.depth_setpoint_m, distance_to_waypoint_m=out.distance_m,
                      cross_track_error_m=out.cross_track_m, surge=surge)
        verb = "heading to" if out.surge_allowed else "turning to"
        report["reason"] = f"{verb} waypoint {self._guidance.index}"
        # The line-following laws hold the yaw integral while turning on the spot: a turn's
        # large error is not a steady bias (tether, trim), and the windup of a 90 deg turn takes
        # tens of seconds of heading offset on the next leg to unwind. The thesis's law as written.
        integrate = out.surge_allowed or not isinstance(self._guidance, LosGuidance)
        return self._control(surge, out.yaw_error_rad, out.depth_setpoint_m - state.z_m, dt_s,
                             report, integrate)

    def _hold_step(self, dt_s: float, report: dict) -> tuple[float, float, float]:
        state = self._state
        if state is None:
            return 0.0, 0.0, 0.0  # not reached: hold runs on a fresh state only
        if self._hold is None:
            self._hold = (state.yaw_rad, state.z_m)
        yaw_sp, depth_sp = self._hold
        error = wrap_pi(yaw_sp - state.yaw_rad)
        report.update(yaw_setpoint_rad=state.yaw_rad + error, yaw_error_rad=error,
                      depth_setpoint_m=depth_sp, surge=0.0, reason="holding depth and heading")
        return self._control(0.0, error, depth_sp - state.z_m, dt_s, report)

    def _control(self, surge: float, yaw_error_rad: float, depth_error_m: float, dt_s: float,
                 report: dict, integrate_yaw: bool = True) -> tuple[float, float, float]:
        g = self.gains
        u_yaw = self._yaw_pi.update(yaw_error_rad, dt_s, g.yaw_kp, g.yaw_ki, g.integral_limit,
                                    yaw_headroom(surge), integrate_yaw)
        u_z = self._depth_pi.update(depth_error_m, dt_s, g.depth_kp, g.depth_ki, g.integral_limit)
        report["depth_error_m"] = depth_error_m
        return mix(surge, u_yaw, u_z)

    def _outputs(self, now_s: float, thrust: tuple[float, float, float], age: float, stale: bool,
                 report: dict) -> tuple[ThrusterDemand, PilotStatus]:
        port, starboard, vertical = thrust
        demand = ThrusterDemand(t=now_s, seq=0, port=port, starboard=starboard, vertical=vertical,
                                lights=self.lights, mode=self.mode, armed=self.arming.armed)
        g = self._guidance
        status = PilotStatus(
            t=now_s, seq=0, mode=self.mode,
            mission_name=self.mission.name if self.mission else "",
            waypoint_index=g.index if g else 0,
            waypoints_total=len(self.mission.waypoints) if self.mission else 0,
            mission_complete=g.complete if g else False,
            yaw_setpoint_rad=report.get("yaw_setpoint_rad", 0.0),
            depth_setpoint_m=report.get("depth_setpoint_m", 0.0),
            yaw_error_rad=report.get("yaw_error_rad", 0.0),
            depth_error_m=report.get("depth_error_m", 0.0),
            state_age_s=age, state_stale=stale, reason=report["reason"],
            cross_track_error_m=report.get("cross_track_error_m", 0.0),
            surge=report.get("surge", 0.0),
            distance_to_waypoint_m=report.get("distance_to_waypoint_m", 0.0),
            yaw_integral=self._yaw_pi.integral, depth_integral=self._depth_pi.integral,
            states_rejected=self.states_rejected,
            guidance=self.gains.guidance, los_integral_m=getattr(g, "y_int_m", 0.0),
            position_sigma_m=report.get("position_sigma_m", 0.0), position_lost=self.position_lost,
            motor_test=self.motor_test.as_dict(now_s) if self.motor_test else {},
            armed=self.arming.armed, arming_reason=self.arming.reason,
        )
        return demand, status
