"""What the simulated ICB's bytes do to the simulated vehicle: its own copy of the physics. Pure.

The simulator must not share the surface's idea of the wire, or a wrong mapping closes the loop
and goes unnoticed (a vehicle that spins when asked to go straight would fly straight here).
So this module reads the 8 bytes itself, from Appendix A, and applies the propellers as the
thesis describes the real vehicle, without ``rovnav.vehicle`` or ``rovnav.protocol.rovcom``'s
command codec:

* Appendix A: bytes 3-5 (0-based 2-4) are the port, starboard and vertical currents, 0-220;
  byte 8 (index 7) carries their directions in D4, D5, D6.
* Thesis 5.5: "The propellers are mounted in opposite directions and a positive control input
  will make the thrusters turn in the same direction. If two identical control inputs are fed
  to the port and starboard actuators the vehicle will change its yaw", and surge is
  "u_starboard = Kpx, u_port = -Kpx" (eqs. 5.10, 5.11). A positive input is direction bit 1,
  so bit 1 pushes the starboard thruster forward and the port thruster backward.
* Vertical: Appendix A's "D6 = 1, Vertical down"; nothing in the thesis contradicts it.
"""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.errors import ProtocolError

HEADER = b"\x23\x31"
COMMAND_LEN = 8
CURRENT_MAX = 220
LIGHTS_MAX = 200
PORT_DIR, STBD_DIR, VERT_DIR = 0x10, 0x20, 0x40  # D4, D5, D6 of the last byte

# Which force a direction bit of 1 gives (+1 forward/down, -1 backward/up): the mounting.
PORT_BIT_FORCE = -1.0  # mounted opposite to starboard (thesis 5.5)
STBD_BIT_FORCE = +1.0
VERT_BIT_FORCE = +1.0  # downward


@dataclass(frozen=True)
class Propellers:
    """What the thrusters are doing: normalized force (port/starboard positive = forward,
    vertical positive = down) and what arrived on the wire."""

    port: float = 0.0
    starboard: float = 0.0
    vertical: float = 0.0
    lights: float = 0.0
    currents: tuple[int, int, int] = (0, 0, 0)  # port, starboard, vertical, as received
    direction_bits: tuple[bool, bool, bool] = (False, False, False)  # D4, D5, D6


STOPPED = Propellers()


def _force(current: int, bit: bool, bit_force: float) -> float:
    return (current / CURRENT_MAX) * (bit_force if bit else -bit_force)


def from_command_bytes(raw: bytes) -> Propellers:
    """The propellers' response to one 8-byte command; ProtocolError for a bad one."""
    if len(raw) != COMMAND_LEN or raw[:2] != HEADER:
        raise ProtocolError(f"not a Pro III command: {bytes(raw).hex()}")
    port, stbd, vert, lights, _b7, b8 = raw[2:]
    if max(port, stbd, vert) > CURRENT_MAX or lights > LIGHTS_MAX:
        raise ProtocolError(f"command value out of range: {bytes(raw).hex()}")
    bits = (bool(b8 & PORT_DIR), bool(b8 & STBD_DIR), bool(b8 & VERT_DIR))
    return Propellers(port=_force(port, bits[0], PORT_BIT_FORCE),
                      starboard=_force(stbd, bits[1], STBD_BIT_FORCE),
                      vertical=_force(vert, bits[2], VERT_BIT_FORCE),
                      lights=lights / LIGHTS_MAX, currents=(port, stbd, vert), direction_bits=bits)
