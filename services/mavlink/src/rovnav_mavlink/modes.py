"""rovnav pilot modes as ArduSub custom modes, and the HEARTBEAT that carries them.

The bridge says it is an ArduPilot submarine (MAV_AUTOPILOT_ARDUPILOTMEGA + MAV_TYPE_SUBMARINE):
QGroundControl then loads its ArduSub plugin (mode names, depth display, the mission protocol
with item 0 as home) and Cockpit treats it as the ArduSub vehicle it is built for. With
MAV_AUTOPILOT_GENERIC QGC knows no custom mode names and flies missions the PX4 way. Modes use
ArduSub's numbers where the behaviour matches: MANUAL 19 (joystick), AUTO 3 (mission), HOLD as
ALT_HOLD 2 (the pilot holds depth and heading, not position). IDLE (thrusters neutral) has no
ArduSub counterpart: custom mode 100. The armed flag is the pilot's ``armed``.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

CUSTOM_MODES = {"manual": mav.SUB_MODE_MANUAL, "auto": mav.SUB_MODE_AUTO,
                "hold": mav.SUB_MODE_ALT_HOLD, "idle": 100}
PILOT_MODES = {number: name for name, number in CUSTOM_MODES.items()}


def pilot_mode(custom_mode: int) -> str:
    """The pilot mode of a custom mode number; ValueError for one rovnav does not have."""
    try:
        return PILOT_MODES[int(custom_mode)]
    except (KeyError, ValueError, TypeError) as err:
        names = ", ".join(f"{n} {m}" for m, n in sorted(PILOT_MODES.items()))
        raise ValueError(f"no custom mode {custom_mode!r}; known: {names}") from err


def heartbeat(mode: str, alive: bool, armed: bool = False) -> Any:
    """HEARTBEAT for pilot ``mode``; ``alive`` false (no pilot status) is MAV_STATE_CRITICAL.

    MAV_MODE_FLAG_SAFETY_ARMED is the pilot's ``armed`` (pilot/status): thrust reaches the
    thrusters only while it is set; MAV_CMD_COMPONENT_ARM_DISARM sets and clears it.
    """
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if armed and alive:
        base |= mav.MAV_MODE_FLAG_SAFETY_ARMED
    if mode != "idle":
        base |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if mode in ("auto", "hold"):
        base |= mav.MAV_MODE_FLAG_STABILIZE_ENABLED | mav.MAV_MODE_FLAG_GUIDED_ENABLED
    if mode == "auto":
        base |= mav.MAV_MODE_FLAG_AUTO_ENABLED
    if not alive:
        state = mav.MAV_STATE_CRITICAL
    elif mode == "idle":
        state = mav.MAV_STATE_STANDBY
    else:
        state = mav.MAV_STATE_ACTIVE
    return mav.MAVLink_heartbeat_message(mav.MAV_TYPE_SUBMARINE, mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                         base, CUSTOM_MODES.get(mode, CUSTOM_MODES["idle"]), state, 3)
