"""Key expressions: the public address space of a rovnav system.

Every key lives under ``rov/<vehicle>/``. RPCs and liveliness tokens sit under ``@``-chunks
(``@rpc``, ``@alive``), which Zenoh's ``*`` and ``**`` never match, so a recorder on
``rov/**`` sees samples only. Which schema each key carries, and who publishes it, is
:mod:`rovnav.registry`'s; a test holds ``docs/api.md`` to the registry.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

DEFAULT_VEHICLE = "videoray"
ROOT = "rov"

# Service names used in liveliness tokens and RPC keys.
SERVICES = ("sim", "gateway", "estimator", "pilot", "video", "console", "recorder", "dvl",
            "usbl", "mavlink", "tracker", "foxglove")

# Held by `rovnav replay` (not a service) for every vehicle whose recorded samples it publishes,
# so a console can tell a recording from the live vehicle.
REPLAY_TOKEN = "replay"

_CHUNK = re.compile(r"^[A-Za-z0-9_\-]+$")


def check_chunk(value: str, what: str) -> str:
    """Return ``value`` if it is usable as one key chunk, else raise ``ValueError``."""
    if not isinstance(value, str) or not _CHUNK.match(value):
        raise ValueError(f"{what} must be letters, digits, '-' or '_', got {value!r}")
    return value


@dataclass(frozen=True)
class VehicleKeys:
    """All key expressions of one vehicle."""

    vehicle: str = DEFAULT_VEHICLE

    def __post_init__(self) -> None:
        check_chunk(self.vehicle, "vehicle id")

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.vehicle}"

    # --- samples -------------------------------------------------------------------------
    @property
    def navmodule(self) -> str:
        return f"{self.prefix}/gateway/navmodule"

    @property
    def navmodule_ack(self) -> str:
        return f"{self.prefix}/gateway/navmodule_ack"

    @property
    def icb(self) -> str:
        return f"{self.prefix}/gateway/icb"

    @property
    def gateway_thrusters(self) -> str:
        return f"{self.prefix}/gateway/thrusters"

    @property
    def estimator_state(self) -> str:
        return f"{self.prefix}/estimator/state"

    @property
    def pilot_status(self) -> str:
        return f"{self.prefix}/pilot/status"

    @property
    def pilot_thrusters(self) -> str:
        return f"{self.prefix}/pilot/thrusters"

    @property
    def operator_heartbeat(self) -> str:
        return f"{self.prefix}/operator/heartbeat"

    @property
    def sim_truth(self) -> str:
        return f"{self.prefix}/sim/truth"

    @property
    def dvl_velocity(self) -> str:
        return f"{self.prefix}/dvl/velocity"

    @property
    def usbl_fix(self) -> str:
        return f"{self.prefix}/usbl/fix"

    @property
    def tracker_position(self) -> str:
        return f"{self.prefix}/tracker/position"

    def video_jpeg(self, camera: str = "front") -> str:
        return f"{self.prefix}/video/{check_chunk(camera, 'camera')}/jpeg"

    @property
    def video_status(self) -> str:
        return f"{self.prefix}/video/status"

    # --- RPC and liveliness --------------------------------------------------------------
    def rpc(self, service: str, name: str) -> str:
        return f"{self.prefix}/@rpc/{check_chunk(service, 'service')}/{check_chunk(name, 'rpc name')}"

    def alive(self, service: str) -> str:
        return f"{self.prefix}/@alive/{check_chunk(service, 'service')}"

    @property
    def alive_all(self) -> str:
        return f"{self.prefix}/@alive/*"


ALL_VEHICLES_ALIVE = f"{ROOT}/*/@alive/*"
ALL_SAMPLES = f"{ROOT}/**"


def parse_alive(key: str) -> tuple[str, str]:
    """Split ``rov/<vehicle>/@alive/<service>`` into ``(vehicle, service)``."""
    parts = str(key).split("/")
    if len(parts) != 4 or parts[0] != ROOT or parts[2] != "@alive":
        raise ValueError(f"not a liveliness key: {key!r}")
    return parts[1], parts[3]
