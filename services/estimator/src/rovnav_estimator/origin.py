"""The vehicle origin on the estimator: where the T frame's (0, 0) is on the Earth.

``origin_lat_deg``/``origin_lon_deg`` (WGS-84; unset: NaN, no origin) are estimator parameters,
so they come from ``[estimator]``, ``ROVNAV_ESTIMATOR_ORIGIN_LAT_DEG`` or ``--set`` and can be
set at the dive site through the ``params`` RPC. Every published ``estimator/state`` carries the
origin and the state's ``lat_deg``/``lon_deg`` (pymap3d, no hand-written geodesy), NaN without.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from rovnav.config import param
from rovnav.errors import ConfigError
from rovnav.messages import EstimatorState
from rovnav.mission.geodetic import Origin, origin_or_none


@dataclass
class OriginParams:
    origin_lat_deg: float = param(math.nan, unit="deg", min=-90.0, max=90.0,
                                  help="latitude (WGS-84) of the T frame's origin; unset (NaN): "
                                       "no origin, lat_deg/lon_deg on the state are NaN")
    origin_lon_deg: float = param(math.nan, unit="deg", min=-180.0, max=180.0,
                                  help="longitude (WGS-84) of the T frame's origin; set with "
                                       "origin_lat_deg")

    def check_origin(self) -> None:
        if math.isnan(self.origin_lat_deg) != math.isnan(self.origin_lon_deg):
            raise ConfigError("origin_lat_deg and origin_lon_deg are set together (or neither)")

    def origin(self) -> Origin | None:
        return origin_or_none(self.origin_lat_deg, self.origin_lon_deg)


def with_geodetic(state: EstimatorState, origin: Origin | None) -> EstimatorState:
    """``state`` with its WGS-84 position and the origin (unchanged: NaN, without one)."""
    if origin is None:
        return state
    lat, lon = origin.to_geodetic(state.x_m, state.y_m, state.z_m)
    return replace(state, lat_deg=lat, lon_deg=lon, origin_lat_deg=origin.lat_deg,
                   origin_lon_deg=origin.lon_deg)
