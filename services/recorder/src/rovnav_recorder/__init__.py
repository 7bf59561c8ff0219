"""rovnav recorder: every ``rov/**`` sample into an MCAP file, and replay of such files."""
