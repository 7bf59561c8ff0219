"""The one mission contract shared by the pilot, console, lab and MAVLink bridge.

:mod:`~rovnav.mission.model` (Mission, Waypoint: the validated T-frame data the pilot flies),
:mod:`~rovnav.mission.patterns` (search patterns), :mod:`~rovnav.mission.geodetic` (the vehicle
origin, pymap3d on WGS-84), :mod:`~rovnav.mission.document` (mission files: TOML/JSON and the
format dispatch), :mod:`~rovnav.mission.qgc` (QGroundControl ``.plan``) and
:mod:`~rovnav.mission.wpl` (QGC WPL 110 text).
"""
