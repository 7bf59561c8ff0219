"""The pilot's missions: the one mission contract of :mod:`rovnav.mission` (kept importable
here for the pilot's modules and older callers)."""

from rovnav.mission.document import load_mission_file, mission_from_table
from rovnav.mission.model import (MAX_DEPTH_M, MAX_NAME_LEN, MAX_RADIUS_M, MAX_WAYPOINTS,
                                  POSITION_LOST_ACTIONS, WAYPOINT_FIELDS, Mission, Waypoint,
                                  _check_waypoint, mission_from_request, waypoints_from_list,
                                  with_limits)

__all__ = ["MAX_DEPTH_M", "MAX_NAME_LEN", "MAX_RADIUS_M", "MAX_WAYPOINTS", "POSITION_LOST_ACTIONS",
           "WAYPOINT_FIELDS", "Mission", "Waypoint", "_check_waypoint", "load_mission_file",
           "mission_from_request", "mission_from_table", "waypoints_from_list", "with_limits"]
