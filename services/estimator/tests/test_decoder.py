"""The msgspec decoder for gateway/navmodule gives what the generic decoder gives."""

from __future__ import annotations

import msgpack
import pytest
from rovnav.errors import MessageError
from rovnav.messages import NavModuleSample, decode, encode

from rovnav_estimator.decoder import NavModuleDecoder


def _sample(**kw) -> NavModuleSample:
    fields = dict(t=12.5, seq=7, accel_body_m_s2=[0.1, -0.2, -9.8], gyro_body_rad_s=[0.01, 0.0, -0.03],
                  heading_deg=271.3, temperature_c=20.5, pressure_adc=150, pressure_pa=101325.0,
                  module_seq=3, accel_counts=[1, 2, 3], gyro_counts=[-1, 0, 5], compass_fresh=True,
                  compass_valid=True, triplets_dropped=2, publish_t=99.0)
    fields.update(kw)
    return NavModuleSample(**fields)


def test_same_sample_as_the_generic_decoder_on_the_fast_path():
    d = NavModuleDecoder()
    raw = encode(_sample())
    assert d.decode(raw) == decode(NavModuleSample, raw) == _sample()
    assert d.fallbacks == 0


def test_integers_are_taken_for_floats_and_defaults_filled():
    d = NavModuleDecoder()
    m = {"t": 3, "seq": 1, "accel_body_m_s2": [0, 0, -10], "gyro_body_rad_s": [0, 0, 0],
         "heading_deg": 90, "temperature_c": 20, "pressure_adc": 100, "pressure_pa": 100000}
    s = d.decode(msgpack.packb(m))
    assert s == decode(NavModuleSample, msgpack.packb(m))
    assert type(s.t) is float and s.t == 3.0 and s.gyro_range_deg_s == 300 and s.extra == {}
    assert d.fallbacks == 0


@pytest.mark.parametrize("change", [{"pressure_adc": True}, {"seq": 1.5}, {"t": "now"},
                                    {"accel_body_m_s2": 3.0}, {"compass_fresh": 1}])
def test_malformed_gets_the_generic_error(change):
    m = msgpack.unpackb(encode(_sample()))
    m.update(change)
    raw = msgpack.packb(m)
    with pytest.raises(MessageError) as generic:
        decode(NavModuleSample, raw)
    d = NavModuleDecoder()
    with pytest.raises(MessageError) as fast:
        d.decode(raw)
    assert str(fast.value) == str(generic.value)
    assert d.fallbacks == 1


@pytest.mark.parametrize("raw", [b"\xc1", msgpack.packb([1, 2]), msgpack.packb({"t": 1.0})])
def test_not_a_sample_is_a_message_error(raw):
    with pytest.raises(MessageError):
        NavModuleDecoder().decode(raw)


def test_a_raw_magnetometer_is_kept_in_extra():
    m = msgpack.unpackb(encode(_sample()))
    m["mag_body"] = [0.2, 0.0, 0.4]
    d = NavModuleDecoder()
    s = d.decode(msgpack.packb(m))
    assert s.extra == {"mag_body": [0.2, 0.0, 0.4]} and d.fallbacks == 1
