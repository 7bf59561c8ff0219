"""The vehicle origin: one definition for the whole vehicle, in :mod:`rovnav.mission.geodetic`."""

from rovnav.mission.geodetic import Origin, origin_or_none

__all__ = ["Origin", "origin_or_none"]
