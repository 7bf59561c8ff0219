"""Magnetic disturbance detection for a raw magnetometer: the field's norm and dip angle against
a reference learned at rest (the vehicle's own iron moves with it; a magnet or steel nearby
changes the norm or the dip, or both)."""

from __future__ import annotations


class MagReference:
    """Field norm and dip angle of the undisturbed field, learned while accepted.

    ``observe`` averages the first ``learn_s`` of fields (the vehicle at rest after alignment);
    later a field is 'disturbed' when its norm or dip leaves the gates. A new field that stays
    self-consistent (norm and dip within the gates of the candidate's own running mean) for
    ``new_field_s`` becomes the reference: the vehicle has moved somewhere the field differs.
    """

    def __init__(self, norm_gate: float, dip_gate_rad: float, learn_s: float, new_field_s: float):
        self.norm_gate = norm_gate
        self.dip_gate_rad = dip_gate_rad
        self.learn_s = learn_s
        self.new_field_s = new_field_s
        self.norm: float | None = None
        self.dip_rad = 0.0
        self._learn_t = 0.0
        self._sum = [0.0, 0.0, 0.0]  # norm, dip, count while learning or as a candidate
        self._candidate_t = 0.0

    def _close(self, norm: float, dip: float, ref_norm: float, ref_dip: float) -> bool:
        return abs(norm / ref_norm - 1.0) <= self.norm_gate and abs(dip - ref_dip) <= self.dip_gate_rad

    def observe(self, norm: float, dip_rad: float, dt_s: float) -> bool:
        """Feed one field (norm in any unit, dip rad); True if it is undisturbed."""
        if self.norm is None or self._learn_t < self.learn_s:
            self._learn_t += dt_s
            s = self._sum
            s[0] += norm
            s[1] += dip_rad
            s[2] += 1.0
            self.norm, self.dip_rad = s[0] / s[2], s[1] / s[2]
            if self._learn_t >= self.learn_s:
                self._sum = [0.0, 0.0, 0.0]
            return True
        if self._close(norm, dip_rad, self.norm, self.dip_rad):
            self._sum = [0.0, 0.0, 0.0]
            self._candidate_t = 0.0
            return True
        s = self._sum
        if s[2] > 0 and not self._close(norm, dip_rad, s[0] / s[2], s[1] / s[2]):
            s[0] = s[1] = s[2] = 0.0  # not one steady new field: start over
            self._candidate_t = 0.0
        s[0] += norm
        s[1] += dip_rad
        s[2] += 1.0
        self._candidate_t += dt_s
        if self._candidate_t >= self.new_field_s:
            self.norm, self.dip_rad = s[0] / s[2], s[1] / s[2]
            self._sum = [0.0, 0.0, 0.0]
            self._candidate_t = 0.0
            return True
        return False
