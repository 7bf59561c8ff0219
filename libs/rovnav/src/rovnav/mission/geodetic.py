"""The vehicle origin and conversions between geodetic coordinates and the local T frame.

One origin serves the whole vehicle: the estimator's ``origin_lat_deg``/``origin_lon_deg``
(published on ``estimator/state``), the pilot's geodetic waypoints, the console and the MAVLink
bridge.

The T frame is north-east-down with its origin at the configured point (docs/api.md:
``x_m`` north, ``y_m`` east, ``z_m`` depth). pymap3d does the geodesy on the WGS-84 ellipsoid;
nothing here is hand-written trigonometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymap3d


@dataclass(frozen=True)
class Origin:
    """Where the T frame's (0, 0, 0) is: WGS-84 latitude/longitude (deg) and the altitude of
    the water surface there (m above mean sea level; 0 at sea)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 <= self.lat_deg <= 90.0):
            raise ValueError(f"origin latitude must be in -90..90 deg, got {self.lat_deg!r}")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"origin longitude must be in -180..180 deg, got {self.lon_deg!r}")
        if not math.isfinite(self.alt_m):
            raise ValueError(f"origin altitude must be finite, got {self.alt_m!r}")

    def to_local(self, lat_deg: float, lon_deg: float, depth_m: float = 0.0) -> tuple[float, float]:
        """(x_m north, y_m east) of a point at ``depth_m`` below the surface; ValueError for a
        latitude/longitude out of range."""
        if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
            raise ValueError(f"latitude must be in -90..90 deg, got {lat_deg!r}")
        if not (math.isfinite(lon_deg) and -180.0 <= lon_deg <= 180.0):
            raise ValueError(f"longitude must be in -180..180 deg, got {lon_deg!r}")
        north, east, _down = pymap3d.geodetic2ned(lat_deg, lon_deg, self.alt_m - depth_m,
                                                   self.lat_deg, self.lon_deg, self.alt_m)
        return float(north), float(east)

    def to_geodetic(self, x_m: float, y_m: float, depth_m: float = 0.0) -> tuple[float, float]:
        """(lat_deg, lon_deg) of the T-frame point (``x_m`` north, ``y_m`` east)."""
        lat, lon, _alt = pymap3d.ned2geodetic(x_m, y_m, depth_m, self.lat_deg, self.lon_deg,
                                              self.alt_m)
        return float(lat), float(lon)


def origin_or_none(lat_deg: float, lon_deg: float, alt_m: float = 0.0) -> Origin | None:
    """The Origin at ``lat_deg``/``lon_deg``, or None when either is NaN (no origin set), as
    ``estimator/state`` carries it."""
    if math.isnan(lat_deg) or math.isnan(lon_deg):
        return None
    return Origin(lat_deg, lon_deg, alt_m)
