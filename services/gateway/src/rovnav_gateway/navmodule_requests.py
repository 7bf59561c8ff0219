"""Validation of ``navmodule`` RPC requests and their encoding into command frames.

Pure: :func:`command_frame` either returns the CAN frame to send or raises
:class:`RequestError` with a message for the caller, so nothing is sent for a bad request.
"""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.errors import RequestError
from rovnav.protocol import adis16354
from rovnav.protocol import navmodule as nm

COMMANDS = ("reset", "config_sampling", "config_imu", "config_compass")
GYRO_RANGE_CODES = {deg_s: code for code, (deg_s, _) in adis16354.GYRO_RANGES.items()}
COMPASS_ACTION_CODES = {name: code for code, name in nm.COMPASS_ACTIONS.items()}


@dataclass(frozen=True)
class CommandFrame:
    command: str  # reset | config_sampling | config_imu | config_compass
    frame_id: int
    data: bytes
    token: int


def _int(request: dict, name: str, lo: int, hi: int, default: int | None = None) -> int:
    if name not in request:
        if default is None:
            raise RequestError(f"missing field {name!r} (integer {lo}..{hi})")
        return default
    value = request[name]
    if isinstance(value, bool) or not isinstance(value, int):
        raise RequestError(f"{name} must be an integer {lo}..{hi}, got {value!r}")
    if not lo <= value <= hi:
        raise RequestError(f"{name} must be in {lo}..{hi}, got {value}")
    return value


def _bool(request: dict, name: str, default: bool) -> bool:
    value = request.get(name, default)
    if not isinstance(value, bool):
        raise RequestError(f"{name} must be true or false, got {value!r}")
    return value


def command_frame(request: dict | None, token: int) -> CommandFrame:
    """The frame for one request; RequestError for an unknown command or a bad field."""
    if not isinstance(request, dict) or "command" not in request:
        raise RequestError(f"request needs 'command': one of {', '.join(COMMANDS)}")
    command = request["command"]
    token &= 0xFF
    if command == "reset":
        frame_id, data = nm.encode_reset(token)
    elif command == "config_sampling":
        rate_hz = _int(request, "rate_hz", nm.SAMPLING_RATE_MIN_HZ, nm.SAMPLING_RATE_MAX_HZ)
        frame_id, data = nm.encode_config_sampling(token, rate_hz)
    elif command == "config_imu":
        gyro = request.get("gyro_range_deg_s")
        if isinstance(gyro, bool) or gyro not in GYRO_RANGE_CODES:
            raise RequestError(f"gyro_range_deg_s must be one of "
                               f"{', '.join(map(str, GYRO_RANGE_CODES))}, got {gyro!r}")
        taps = _int(request, "filter_taps_log2", 0, adis16354.FILTER_TAPS_LOG2_MAX, default=0)
        smpl_prd = _int(request, "smpl_prd", 1, 255, default=1)
        bias_null = _bool(request, "bias_null", False)
        frame_id, data = nm.encode_config_imu(token, GYRO_RANGE_CODES[gyro], taps, bias_null, smpl_prd)
    elif command == "config_compass":
        action = request.get("action")
        if action not in COMPASS_ACTION_CODES:
            raise RequestError(f"action must be one of {', '.join(COMPASS_ACTION_CODES)}, got {action!r}")
        if action == "set_rate":
            arg = _int(request, "arg", *nm.COMPASS_RATE_HZ_RANGE)
        elif action == "set_declination":
            arg = _int(request, "arg", *nm.DECLINATION_TENTHS_RANGE)
        else:
            arg = _int(request, "arg", -32768, 32767, default=0)
        frame_id, data = nm.encode_config_compass(token, COMPASS_ACTION_CODES[action], arg)
    else:
        raise RequestError(f"unknown command {command!r}; known: {', '.join(COMMANDS)}")
    return CommandFrame(command=command, frame_id=frame_id, data=data, token=token)


class RefusedError(RequestError):
    """The module refused a command; the reply carries its ``result`` code."""

    def __init__(self, result: str, value: int = 0):
        super().__init__(f"navigation module refused the command: {result}",
                         fields={"result": result, "value": value})
        self.result = result
        self.value = value

