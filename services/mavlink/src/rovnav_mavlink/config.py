"""The bridge's settings, declared once with unit and range (``--config`` TOML section
``[mavlink]``, ``ROVNAV_MAVLINK_<FIELD>``, ``--set KEY=VALUE``, flags)."""

from __future__ import annotations

from dataclasses import dataclass

from rovnav.config import param
from rovnav.errors import ConfigError

from rovnav_mavlink.geodetic import Origin

_SCHEMES = ("udpout:", "udpin:", "udp:", "tcp:", "tcpin:")


def parse_endpoints(text: str) -> tuple[str, ...]:
    """Comma-separated pymavlink connection strings, each checked for a known scheme."""
    items = tuple(part.strip() for part in text.split(",") if part.strip())
    if not items:
        raise ConfigError("endpoints must name at least one link, e.g. udpout:127.0.0.1:14550")
    for item in items:
        if not item.startswith(_SCHEMES) or ":" not in item.split(":", 1)[1]:
            raise ConfigError(f"endpoint {item!r} is not one of "
                              f"{', '.join(s + 'HOST:PORT' for s in _SCHEMES)}")
    return items


@dataclass(frozen=True)
class MavlinkConfig:
    endpoints: str = param("udpout:127.0.0.1:14550",
                           help="comma-separated links (pymavlink strings): udpout:HOST:PORT sends "
                                "to a GCS (QGC listens on 14550), udpin:HOST:PORT listens and answers "
                                "the last sender, tcpin:HOST:PORT serves, tcp:HOST:PORT connects")
    origin_lat_deg: float = param(0.0, unit="deg", min=-90.0, max=90.0,
                                  help="latitude (WGS-84) of the T frame's origin when the "
                                       "estimator has none (its origin_lat_deg wins)")
    origin_lon_deg: float = param(0.0, unit="deg", min=-180.0, max=180.0,
                                  help="longitude (WGS-84) of the T frame's origin")
    origin_alt_m: float = param(0.0, unit="m", min=-500.0, max=9000.0,
                                help="altitude of the water surface at the origin (AMSL)")
    system_id: int = param(1, min=1, max=255, help="MAVLink system id of the vehicle")
    component_id: int = param(1, min=1, max=255, help="MAVLink component id (1: autopilot)")
    default_radius_m: float = param(1.0, unit="m", min=0.05, max=50.0,
                                    help="acceptance radius of a waypoint whose param2 is 0")
    fs_gcs_timeout_s: float = param(5.0, unit="s", min=0.0, max=120.0,
                                    help="GCS heartbeat failsafe: silence this long while the "
                                         "bridge flies the vehicle (0 disables; ArduSub FS_GCS)")
    fs_gcs_action: str = param("hold", choices=("hold", "idle"),
                               help="pilot mode the failsafe sets")
    rpc_timeout_s: float = param(2.0, unit="s", min=0.1, max=30.0,
                                 help="how long a pilot RPC may take")
    signing_key_file: str = param("", help="MAVLink 2 signing: a file holding the 32-byte key as "
                                           "64 hex digits, or a passphrase (SHA-256, as MAVProxy's "
                                           "`signing setup`); empty: unsigned")
    allow_unsigned: bool = param(False, help="with a key: still accept unsigned messages")

    def check(self) -> None:
        parse_endpoints(self.endpoints)
        self.origin()

    def origin(self) -> Origin:
        try:
            return Origin(self.origin_lat_deg, self.origin_lon_deg, self.origin_alt_m)
        except ValueError as err:
            raise ConfigError(str(err)) from err
