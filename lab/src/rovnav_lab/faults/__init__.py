"""The fault table (`make faults`, `python -m rovnav_lab.faults`): each row injects one fault
into a running system on loopback and measures what the vehicle saw against a stated goal.

The wire is read where the vehicle reads it: the simulator's ``sim/truth`` (the thrusters its
ICB applied, ``icb_command_hex`` and ``icb_command_t``). One module per group of rows; each row
function takes a rig and returns :class:`rovnav_lab.faults.table.Row` values.
"""
