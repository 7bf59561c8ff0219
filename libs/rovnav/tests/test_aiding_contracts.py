"""The aiding sensors' keys and payloads, as docs/api.md defines them."""

from __future__ import annotations

import dataclasses

import pytest
from rovnav import messages
from rovnav.errors import MessageError
from rovnav.keys import VehicleKeys
from rovnav.messages import DvlVelocity, UsblFix, decode, encode


def test_aiding_keys():
    k = VehicleKeys("br2")
    assert k.dvl_velocity == "rov/br2/dvl/velocity"
    assert k.usbl_fix == "rov/br2/usbl/fix"


def _required(cls) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]


def test_aiding_fields_are_the_documented_ones():
    """The measurement is required; what the Water Linked drivers add (device stamps, counters)
    is declared with a default, so another driver need not invent it."""
    assert _required(DvlVelocity) == ["t", "seq", "vx_m_s", "vy_m_s", "vz_m_s", "valid", "fom_m_s",
                                      "altitude_m", "measured_t"]
    assert _required(UsblFix) == ["t", "seq", "x_m", "y_m", "z_m", "sigma_m", "measured_t", "valid"]
    optional = {cls: [f.name for f in dataclasses.fields(cls)
                      if f.name not in _required(cls) and f.name != "extra"]
                for cls in (DvlVelocity, UsblFix)}
    assert optional[DvlVelocity] == ["device_time_of_validity_s", "time_of_transmission_s",
                                     "status", "beams_valid", "bad_lines", "format"]
    assert optional[UsblFix] == ["acoustic_x_m", "acoustic_y_m", "temperature_c", "http_errors",
                                 "bad_replies"]
    for cls in (DvlVelocity, UsblFix):
        assert cls in messages.SCHEMAS


def test_aiding_round_trip_and_refusals():
    v = DvlVelocity(t=2.0, seq=1, vx_m_s=0.5, vy_m_s=-0.1, vz_m_s=0, valid=True, fom_m_s=0.006,
                    altitude_m=9.5, measured_t=1.8, status=4, extra={"vendor": 1})
    back = decode(DvlVelocity, encode(v))
    assert back == DvlVelocity(2.0, 1, 0.5, -0.1, 0.0, True, 0.006, 9.5, 1.8, status=4,
                               extra={"vendor": 1})
    f = UsblFix(t=3.0, seq=0, x_m=10.0, y_m=-4.0, z_m=6.0, sigma_m=1.4, measured_t=2.4, valid=True,
                extra={})
    assert decode(UsblFix, encode(f)) == f
    bad = messages.to_dict(f)
    bad["valid"] = 1
    with pytest.raises(MessageError, match="valid"):
        decode(UsblFix, messages.pack(bad))
    bad = messages.to_dict(v)
    del bad["measured_t"]
    with pytest.raises(MessageError, match="measured_t"):
        decode(DvlVelocity, messages.pack(bad))
