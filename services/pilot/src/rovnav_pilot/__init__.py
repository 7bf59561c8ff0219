"""rovnav pilot: thesis 5.5 waypoint guidance, PI control, modes, search patterns, missions.

The pure core is :class:`rovnav_pilot.pilot.Pilot`; the Zenoh shell is :mod:`rovnav_pilot.node`.
"""

from rovnav_pilot.control import Gains
from rovnav_pilot.mission import Mission, Waypoint, load_mission_file, mission_from_request
from rovnav_pilot.patterns import pattern_from_request
from rovnav_pilot.pilot import Pilot

__all__ = ["Gains", "Mission", "Waypoint", "Pilot", "load_mission_file", "mission_from_request",
           "pattern_from_request"]
