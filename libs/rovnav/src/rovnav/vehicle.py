"""The vehicle description (``vehicles/<type>.toml``): what differs between two vehicles.

Per thruster its RS-232 slot, its direction bit and whether that bit is reversed relative to
force (as ArduSub's per-motor direction parameters), its limits and thrust curve; the lights'
slot and limit; the sensors' mounting. :func:`load_vehicle` checks every key once, at start-up,
and a bad file raises :class:`ConfigError` naming the key and what it allows.

Which file: ``--vehicle-file FILE`` (services that drive thrusters take it; ``--vehicle`` and
``ROVNAV_VEHICLE`` are the vehicle *id* in the Zenoh keys), else ``$ROVNAV_VEHICLE_FILE``,
else :data:`DEFAULT_VEHICLE`. A value that is a bare name (``videoray-pro3``) is looked up as
``<name>.toml`` in ``$ROVNAV_VEHICLES_DIR`` and then in the ``vehicles/`` folder of the source
checkout this package runs from (an editable install); the Docker image copies ``vehicles/``
and sets ``ROVNAV_VEHICLES_DIR`` (Dockerfile).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from rovnav.errors import ConfigError

DEFAULT_VEHICLE = "videoray-pro3"
ENV_FILE = "ROVNAV_VEHICLE_FILE"
ENV_DIR = "ROVNAV_VEHICLES_DIR"
THRUSTERS = ("port", "starboard", "vertical")
COMMAND_LEN = 8  # Appendix A: the PC sends 8 bytes; bytes 0-1 are the header, 7 the bits
BITS_BYTE = 7
# Appendix A: the currents of bytes 2, 3, 4 take their directions from D4, D5, D6 of byte 7
# (a thruster may sit in any of the three slots, e.g. plugged into another ICB port).
SLOT_BITS = {2: 4, 3: 5, 4: 6}
LIGHTS_SLOT = 5


@dataclass(frozen=True)
class Thruster:
    """One thruster. ``reversed``: direction bit 1 gives *negative* force (backward; up for
    the vertical), because the propeller is mounted the other way."""

    name: str
    slot: int  # byte index in the 8-byte command (2, 3 or 4)
    direction_bit: int  # its direction bit in command byte 7 (slot + 2, Appendix A)
    reversed: bool
    max_magnitude: int  # the current written for a full demand (<= thrust_max)
    forward_max_n: float  # thrust at full demand in the positive-force direction (N)
    reverse_ratio: float  # negative-force thrust / positive-force thrust, same demand

    @property
    def direction_mask(self) -> int:
        return 1 << self.direction_bit

    def thrust_n(self, demand: float) -> float:
        """Force (N, positive = forward/down) for a normalized force demand in [-1, 1]:
        revs linear in the demand, thrust with revs squared, weaker in reverse."""
        d = max(-1.0, min(1.0, demand)) if math.isfinite(demand) else 0.0
        return self.forward_max_n * d * d * (1.0 if d >= 0 else -self.reverse_ratio)


@dataclass(frozen=True)
class Lights:
    slot: int
    max_magnitude: int


@dataclass(frozen=True)
class Vehicle:
    name: str
    description: str
    thrust_max: int
    lights_max: int
    thrusters: dict[str, Thruster]
    lights: Lights
    imu_mounting_rpy_deg: tuple[float, float, float]  # S frame in BODY, zyx (thesis 2.1)
    compass_heading_offset_deg: float
    path: str = ""

    def thruster(self, name: str) -> Thruster:
        if name not in self.thrusters:
            raise ConfigError(f"no thruster {name!r}; this vehicle has {', '.join(self.thrusters)}")
        return self.thrusters[name]


# --- finding the file ----------------------------------------------------------------------
def _checkout_vehicles_dir() -> Path | None:
    """``vehicles/`` of the source checkout this module is imported from, if any."""
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "vehicles"
        if (candidate / f"{DEFAULT_VEHICLE}.toml").is_file():
            return candidate
    return None


def search_dirs(env: Mapping[str, str] | None = None) -> list[Path]:
    env = os.environ if env is None else env
    dirs = [Path(env[ENV_DIR])] if env.get(ENV_DIR) else []
    checkout = _checkout_vehicles_dir()
    if checkout is not None:
        dirs.append(checkout)
    return dirs


def resolve_vehicle_path(choice: str | None = None, env: Mapping[str, str] | None = None) -> Path:
    """The file for ``choice`` (a path or a bare vehicle name), else ``$ROVNAV_VEHICLE``, else
    the default; ConfigError saying where it looked if there is none."""
    env = os.environ if env is None else env
    value = choice or env.get(ENV_FILE) or DEFAULT_VEHICLE
    source = "--vehicle-file" if choice else ENV_FILE if env.get(ENV_FILE) else "the default vehicle"
    if "/" in value or os.sep in value or value.endswith(".toml"):
        path = Path(value).expanduser()
        if not path.is_file():
            raise ConfigError(f"{source}: no vehicle file {str(path)!r}")
        return path
    dirs = search_dirs(env)
    for d in dirs:
        path = d / f"{value}.toml"
        if path.is_file():
            return path
    looked = ", ".join(str(d) for d in dirs) or "nowhere (no vehicles/ folder found)"
    raise ConfigError(f"{source}: vehicle {value!r} not found as {value}.toml in {looked}; "
                      f"give --vehicle-file FILE, set {ENV_FILE}=FILE or {ENV_DIR}=DIR")


def load_vehicle(choice: str | None = None, env: Mapping[str, str] | None = None) -> Vehicle:
    """Find (:func:`resolve_vehicle_path`), read and check a vehicle file."""
    path = resolve_vehicle_path(choice, env)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"vehicle file {path}: cannot read it: {err}") from err
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"vehicle file {path}: not valid TOML: {err}") from err
    try:
        vehicle = vehicle_from_dict(data)
    except ConfigError as err:
        raise ConfigError(f"vehicle file {path}: {err}") from err
    return Vehicle(**{**vehicle.__dict__, "path": str(path)})


# --- checking it ---------------------------------------------------------------------------
def _table(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    value = data.get(key)
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}{key}: missing table")
    return value


def _int(data: Mapping[str, Any], key: str, where: str, lo: int, hi: int) -> int:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where}{key}: must be an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise ConfigError(f"{where}{key}: must be in [{lo}, {hi}], got {value}")
    return value


def _float(data: Mapping[str, Any], key: str, where: str, lo: float, hi: float) -> float:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}{key}: must be a number in [{lo:g}, {hi:g}], got {value!r}")
    if not lo <= value <= hi:
        raise ConfigError(f"{where}{key}: must be in [{lo:g}, {hi:g}], got {value}")
    return float(value)


def _bool(data: Mapping[str, Any], key: str, where: str) -> bool:
    value = data.get(key)
    if not isinstance(value, bool):
        raise ConfigError(f"{where}{key}: must be true or false, got {value!r}")
    return value


def _no_unknown(data: Mapping[str, Any], known: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{where}{unknown[0]}: unknown key; known: {', '.join(known)}")


def _thruster(name: str, data: Mapping[str, Any], thrust_max: int) -> Thruster:
    where = f"thrusters.{name}."
    _no_unknown(data, ("slot", "direction_bit", "reversed", "max_magnitude", "forward_max_n",
                       "reverse_ratio"), where)
    slot = _int(data, "slot", where, 2, 4)
    bit = _int(data, "direction_bit", where, 4, 6)
    if bit != SLOT_BITS[slot]:
        raise ConfigError(f"{where}direction_bit: Appendix A pairs slot {slot} with bit "
                          f"{SLOT_BITS[slot]} of byte {BITS_BYTE}, got {bit}")
    return Thruster(name=name, slot=slot, direction_bit=bit,
                    reversed=_bool(data, "reversed", where),
                    max_magnitude=_int(data, "max_magnitude", where, 1, thrust_max),
                    forward_max_n=_float(data, "forward_max_n", where, 0.01, 1000.0),
                    reverse_ratio=_float(data, "reverse_ratio", where, 0.01, 1.0))


def vehicle_from_dict(data: Mapping[str, Any]) -> Vehicle:
    """Check a parsed vehicle file; ConfigError names the first bad key."""
    _no_unknown(data, ("name", "description", "limits", "thrusters", "lights", "sensors"), "")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"name: must be a non-empty string, got {name!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"description: must be a string, got {description!r}")
    limits = _table(data, "limits", "")
    _no_unknown(limits, ("thrust_max", "lights_max"), "limits.")
    # Appendix A's own ranges bound what any file may ask for.
    thrust_max = _int(limits, "thrust_max", "limits.", 1, 220)
    lights_max = _int(limits, "lights_max", "limits.", 1, 200)
    tables = _table(data, "thrusters", "")
    _no_unknown(tables, THRUSTERS, "thrusters.")
    thrusters = {n: _thruster(n, _table(tables, n, "thrusters."), thrust_max) for n in THRUSTERS}
    lights_t = _table(data, "lights", "")
    _no_unknown(lights_t, ("slot", "max_magnitude"), "lights.")
    lights = Lights(slot=_int(lights_t, "slot", "lights.", LIGHTS_SLOT, LIGHTS_SLOT),
                    max_magnitude=_int(lights_t, "max_magnitude", "lights.", 1, lights_max))
    slots = [t.slot for t in thrusters.values()]
    if len(set(slots)) != len(slots):
        raise ConfigError(f"thrusters.*.slot: two thrusters share a byte ({slots})")
    sensors = _table(data, "sensors", "")
    _no_unknown(sensors, ("imu", "compass"), "sensors.")
    imu = _table(sensors, "imu", "sensors.")
    _no_unknown(imu, ("mounting_rpy_deg",), "sensors.imu.")
    rpy = imu.get("mounting_rpy_deg")
    if (not isinstance(rpy, list) or len(rpy) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            or not -360.0 <= v <= 360.0 for v in rpy)):
        raise ConfigError(f"sensors.imu.mounting_rpy_deg: must be [roll, pitch, yaw] in degrees "
                          f"within [-360, 360], got {rpy!r}")
    compass = _table(sensors, "compass", "sensors.")
    _no_unknown(compass, ("heading_offset_deg",), "sensors.compass.")
    offset = _float(compass, "heading_offset_deg", "sensors.compass.", -180.0, 180.0)
    return Vehicle(name=name, description=description, thrust_max=thrust_max,
                   lights_max=lights_max, thrusters=thrusters, lights=lights,
                   imu_mounting_rpy_deg=(float(rpy[0]), float(rpy[1]), float(rpy[2])),
                   compass_heading_offset_deg=offset)
