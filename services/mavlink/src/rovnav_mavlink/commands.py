"""COMMAND_LONG / COMMAND_INT, SET_MODE and MANUAL_CONTROL mapped onto the pilot's RPCs.

Every command gets a COMMAND_ACK. A pilot refusal is MAV_RESULT_FAILED with a STATUSTEXT in the
pilot's words; a parameter the bridge cannot map is MAV_RESULT_DENIED; a command rovnav does not
have is MAV_RESULT_UNSUPPORTED. MAV_CMD_COMPONENT_ARM_DISARM is the pilot's ``arm`` (param1 1;
a failed pre-arm check comes back as ``PreArm: ...`` STATUSTEXT, as ArduPilot words it, and
MAV_RESULT_FAILED) and ``disarm`` (param1 0).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Callable

from pymavlink.dialects.v20 import ardupilotmega as mav

from rovnav_mavlink.mission import PilotCall, statustext
from rovnav_mavlink.modes import pilot_mode

log = logging.getLogger("rovnav.mavlink")

THRUSTERS = {1: "port", 2: "starboard", 3: "vertical"}  # DO_MOTOR_TEST instance (1-based)


@dataclass
class Result:
    out: list[Any]
    mode_set: str | None = None  # the pilot mode the bridge just set, if any


@dataclass(frozen=True)
class Command:
    command: int
    params: tuple[float, float, float, float, float, float, float]
    src: tuple[int, int]


def _whole(value: float) -> int:
    """``value`` as an int when it is a finite number, else -1 (NaN and inf come over links;
    -1 is no mode, motor, throttle type or message id)."""
    return int(value) if math.isfinite(value) and abs(value) < 2**31 else -1


def command_of(msg: Any) -> Command:
    p = (msg.param1, msg.param2, msg.param3, msg.param4)
    if msg.get_type() == "COMMAND_INT":
        rest = (float(msg.x), float(msg.y), float(msg.z))
    else:
        rest = (msg.param5, msg.param6, msg.param7)
    return Command(int(msg.command), (*(float(v) for v in p), *rest),  # type: ignore[arg-type]
                   (msg.get_srcSystem(), msg.get_srcComponent()))


class Commands:
    """``extra(msg_id)`` gives the messages a MAV_CMD_REQUEST_MESSAGE asks for (None: unknown)."""

    def __init__(self, call: PilotCall, extra: Callable[[int], list[Any] | None]):
        self.call = call
        self.extra = extra
        self.manual_forwarded = 0
        self.manual_ignored = 0

    def _ack(self, cmd: Command, result: int) -> Any:
        return mav.MAVLink_command_ack_message(cmd.command, result, 0, 0, cmd.src[0], cmd.src[1])

    def _rpc(self, name: str, request: dict) -> dict:
        try:
            return self.call(name, request)
        except OSError as err:  # LinkError: no pilot answered (STATUSTEXT holds 50 characters)
            log.warning("pilot %s: %s", name, err)
            return {"ok": False, "error": f"{name} did not answer"}

    def set_mode(self, cmd: Command, mode: str) -> Result:
        reply = self._rpc("mode", {"mode": mode})
        if reply.get("ok"):
            return Result([self._ack(cmd, mav.MAV_RESULT_ACCEPTED)], mode_set=mode)
        return Result([*statustext(f"pilot: {reply.get('error', 'refused')}"),
                       self._ack(cmd, mav.MAV_RESULT_FAILED)])

    def on_command(self, cmd: Command) -> Result:
        c, p = cmd.command, cmd.params
        if c == mav.MAV_CMD_DO_SET_MODE:
            if _whole(p[0]) < 0 or not _whole(p[0]) & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return Result([*statustext("set mode: only custom modes"),
                               self._ack(cmd, mav.MAV_RESULT_DENIED)])
            try:
                mode = pilot_mode(_whole(p[1]))
            except ValueError as err:
                return Result([*statustext(str(err)), self._ack(cmd, mav.MAV_RESULT_DENIED)])
            return self.set_mode(cmd, mode)
        if c == mav.MAV_CMD_MISSION_START:
            return self.set_mode(cmd, "auto")
        if c == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm_disarm(cmd)
        if c == mav.MAV_CMD_DO_MOTOR_TEST:
            return self._motor_test(cmd)
        if c in (mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                 mav.MAV_CMD_GET_HOME_POSITION):
            msg_id = {mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                      mav.MAV_CMD_GET_HOME_POSITION: mav.MAVLINK_MSG_ID_HOME_POSITION}.get(
                c, _whole(p[0]))
            messages = self.extra(msg_id)
            if messages is None:
                return Result([self._ack(cmd, mav.MAV_RESULT_UNSUPPORTED)])
            return Result([self._ack(cmd, mav.MAV_RESULT_ACCEPTED), *messages])
        return Result([self._ack(cmd, mav.MAV_RESULT_UNSUPPORTED)])

    def _arm_disarm(self, cmd: Command) -> Result:
        wanted = _whole(cmd.params[0])
        if wanted not in (0, 1):
            return Result([*statustext("arm: param1 1 arms, 0 disarms"),
                           self._ack(cmd, mav.MAV_RESULT_DENIED)])
        if wanted == 0:
            reply = self._rpc("disarm", {})
        else:
            reply = self._rpc("arm", {"operator": f"mavlink:{cmd.src[0]}"})
        if reply.get("ok"):
            return Result([self._ack(cmd, mav.MAV_RESULT_ACCEPTED)])
        error = str(reply.get("error", "refused"))
        text = f"PreArm: {error.removeprefix('pre-arm check ')}" if reply.get("check") else f"pilot: {error}"
        return Result([*statustext(text), self._ack(cmd, mav.MAV_RESULT_FAILED)])

    def _motor_test(self, cmd: Command) -> Result:
        instance, throttle_type, value, seconds = cmd.params[:4]
        thruster = THRUSTERS.get(_whole(instance))
        if thruster is None:
            return Result([*statustext("motor test: motor 1 port, 2 starboard, 3 vertical"),
                           self._ack(cmd, mav.MAV_RESULT_DENIED)])
        # ArduSub's motor test is bidirectional: 50 % or 1500 us is stopped
        if not (math.isfinite(value) and math.isfinite(seconds)):
            return Result([*statustext("motor test: throttle and time must be numbers"),
                           self._ack(cmd, mav.MAV_RESULT_DENIED)])
        if _whole(throttle_type) == mav.MOTOR_TEST_THROTTLE_PERCENT:
            thrust = (value - 50.0) / 50.0
        elif _whole(throttle_type) == mav.MOTOR_TEST_THROTTLE_PWM:
            thrust = (value - 1500.0) / 400.0
        else:
            return Result([*statustext("motor test: throttle as percent or PWM"),
                           self._ack(cmd, mav.MAV_RESULT_DENIED)])
        reply = self._rpc("motor_test", {"thruster": thruster, "thrust": thrust, "seconds": seconds})
        if reply.get("ok"):
            return Result([self._ack(cmd, mav.MAV_RESULT_ACCEPTED)])
        return Result([*statustext(f"pilot: {reply.get('error', 'refused')}"),
                       self._ack(cmd, mav.MAV_RESULT_FAILED)])

    def on_set_mode(self, msg: Any) -> Result:
        """SET_MODE (the older message some GCSs still send): no COMMAND_ACK, like ArduPilot
        answers it only with the next HEARTBEAT; a refusal is a STATUSTEXT."""
        try:
            mode = pilot_mode(int(msg.custom_mode))
        except ValueError as err:
            return Result([*statustext(str(err))])
        reply = self._rpc("mode", {"mode": mode})
        if reply.get("ok"):
            return Result([], mode_set=mode)
        return Result([*statustext(f"pilot: {reply.get('error', 'refused')}")])

    def on_manual_control(self, msg: Any, pilot_mode_now: str | None) -> list[Any]:
        """MANUAL_CONTROL as ArduSub reads it: x forward (surge), r yaw (clockwise), z thrust
        0..1000 with 500 neutral and up positive; rovnav's heave is positive down. Only in
        MANUAL: other modes ignore the sticks (counted)."""
        if pilot_mode_now != "manual":
            self.manual_ignored += 1
            return []
        axes = (msg.x, msg.r, msg.z)
        if any(not -1000 <= v <= 1000 for v in axes) or msg.z < 0:
            self.manual_ignored += 1
            return []
        request = {"surge": msg.x / 1000.0, "yaw": msg.r / 1000.0, "heave": -(msg.z - 500) / 500.0}
        reply = self._rpc("manual", request)
        if not reply.get("ok"):
            self.manual_ignored += 1
            return [*statustext(f"pilot: {reply.get('error', 'refused')}")]
        self.manual_forwarded += 1
        return []
