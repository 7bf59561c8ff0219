"""Force <-> wire: the one place that turns force demands into direction bits and back. Pure.

rovnav's thrust is in force terms everywhere above the RS-232 wire (``pilot/thrusters``,
``gateway/thrusters``): port/starboard in [-1, 1], positive = forward force; vertical in
[-1, 1], positive = downward force; lights in [0, 1]. The wire (``rovnav.protocol.rovcom``)
is in direction-bit terms. Between them is the vehicle file (``vehicles/*.toml``): each
thruster's slot, whether its direction bit is reversed relative to force, and its largest
current. On the VideoRay Pro 3 the port thruster is reversed (thesis 5.5), so a forward demand
goes out as D5 = 1 (starboard) and D4 = 0 (port), equal currents. LABUST's Pro III driver does
the same: ``port_direction = !(thrust[port] > 0)``, ``stbd_direction = thrust[stbd] > 0``
(pi19404/labust-ros-pkg, labust_hardware_devices/videoray/src/VR3Details.cpp).
"""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.protocol import rovcom
from rovnav.vehicle import Vehicle

# rovcom.Command's field for each slot (Appendix A: byte 2 port, 3 starboard, 4 vertical)
_SLOT_FIELDS = {2: "port", 3: "starboard", 4: "vertical"}


@dataclass(frozen=True)
class ForceCommand:
    """Normalized force: port/starboard positive = forward, vertical positive = down."""

    port: float = 0.0
    starboard: float = 0.0
    vertical: float = 0.0
    lights: float = 0.0


class ThrustMap:
    """Maps force demands to :class:`rovcom.Command` (direction-bit terms) and back."""

    def __init__(self, vehicle: Vehicle):
        self.vehicle = vehicle

    def to_wire(self, port: float, starboard: float, vertical: float,
                lights: float = 0.0) -> rovcom.Command:
        """The command for a force demand (each clamped to [-1, 1], lights to [0, 1]); a
        thruster's full demand writes its ``max_magnitude``."""
        v = self.vehicle
        fields: dict[str, float] = {}
        for name, force in (("port", port), ("starboard", starboard), ("vertical", vertical)):
            t = v.thrusters[name]
            f = max(-1.0, min(1.0, force))
            sign = -1.0 if t.reversed else 1.0
            fields[_SLOT_FIELDS[t.slot]] = sign * f * t.max_magnitude / rovcom.THRUST_MAX
        lights_wire = max(0.0, min(1.0, lights)) * v.lights.max_magnitude / rovcom.LIGHTS_MAX
        return rovcom.Command(port=fields["port"], starboard=fields["starboard"],
                              vertical=fields["vertical"], lights=lights_wire)

    def to_force(self, cmd: rovcom.Command) -> ForceCommand:
        """What a command asks of each thruster, in force terms (``to_wire``'s inverse up to
        the currents' quantization)."""
        v = self.vehicle
        out: dict[str, float] = {}
        for name in ("port", "starboard", "vertical"):
            t = v.thrusters[name]
            wire = getattr(cmd, _SLOT_FIELDS[t.slot])
            sign = -1.0 if t.reversed else 1.0
            out[name] = max(-1.0, min(1.0, sign * wire * rovcom.THRUST_MAX / t.max_magnitude))
        lights = min(1.0, cmd.lights * rovcom.LIGHTS_MAX / v.lights.max_magnitude)
        return ForceCommand(**out, lights=lights)

    def encode(self, port: float, starboard: float, vertical: float, lights: float = 0.0) -> bytes:
        return rovcom.encode_command(self.to_wire(port, starboard, vertical, lights))

    def force_from_bytes(self, raw: bytes) -> ForceCommand:
        """The force a written command asks for (ProtocolError if not 8 good bytes)."""
        return self.to_force(rovcom.decode_command(raw))
