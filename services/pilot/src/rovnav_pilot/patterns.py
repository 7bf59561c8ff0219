"""Search patterns: the one mission contract's :mod:`rovnav.mission.patterns` (kept importable
here for the pilot's modules and older callers)."""

from rovnav.mission.patterns import (MAX_EXTENT_M, PATTERN_TYPES, Frame, expanding_square, lawnmower,
                                     line, pattern_from_request, square)

__all__ = ["MAX_EXTENT_M", "PATTERN_TYPES", "Frame", "expanding_square", "lawnmower", "line",
           "pattern_from_request", "square"]
