"""rovnav MAVLink bridge."""
