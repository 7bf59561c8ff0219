"""Lines of the DVL's TCP JSON API as its manufacturer documents them."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

# docs.waterlinked.com "DVL A50/A125 TCP JSON API": the velocity report example, on one line
# (the page prints it indented for legibility; the device ends each report with a newline).
SPEC_VELOCITY_LINE = (
    b'{"time":106.3935775756836,"vx":-3.713480691658333e-05,"vy":5.703703573090024e-05,'
    b'"vz":2.4990416932269e-05,"fom":0.00016016385052353144,"covariance":[[2.4471841442164077e-08,'
    b'-3.3937477272871774e-09,-1.6659699175747278e-09],[-3.3937477272871774e-09,'
    b'1.4654466085062268e-08,4.0409570134514183e-10],[-1.6659699175747278e-09,'
    b'4.0409570134514183e-10,1.5971971523143225e-09]],"altitude":0.4949815273284912,'
    b'"transducers":[{"id":0,"velocity":0.00010825289791682735,"distance":0.5568000078201294,'
    b'"rssi":-30.494251251220703,"nsd":-88.73271179199219,"beam_valid":true},{"id":1,'
    b'"velocity":-1.4719001228513662e-05,"distance":0.5663999915122986,"rssi":-31.095735549926758,'
    b'"nsd":-89.5116958618164,"beam_valid":true},{"id":2,"velocity":2.7863150535267778e-05,'
    b'"distance":0.537600040435791,"rssi":-27.180519104003906,"nsd":-96.98075103759766,'
    b'"beam_valid":true},{"id":3,"velocity":1.9419496311456896e-05,"distance":0.5472000241279602,'
    b'"rssi":-28.006759643554688,"nsd":-88.32147216796875,"beam_valid":true}],'
    b'"velocity_valid":true,"status":0,"tracking_mode":"bottom","format":"json_v3.2",'
    b'"type":"velocity","time_of_validity":1638191471563017,'
    b'"time_of_transmission":1638191471752336}\n')

SPEC_DEAD_RECKONING_LINE = (
    b'{"ts":49056.809,"x":12.43563613697886467,"y":64.617631152402609587,'
    b'"z":1.767641898933798075,"std":0.001959984190762043,"roll":0.6173566579818726,'
    b'"pitch":0.6173566579818726,"yaw":0.6173566579818726,"type":"position_local","status":0,'
    b'"format":"json_v3.1"}\n')

SPEC_RESPONSE_LINE = (b'{"response_to":"calibrate_gyro","success":true,"error_message":"",'
                      b'"result":null,"format":"json_v3.1","type":"response"}\n')

BAD_LINES = [
    b"\x00\xff\xfe line noise\n",
    SPEC_VELOCITY_LINE[:300] + b"\n",  # truncated report
    SPEC_VELOCITY_LINE.replace(b'"vx":-3.713480691658333e-05', b'"vx":NaN'),
    SPEC_VELOCITY_LINE.replace(b'"altitude":0.4949815273284912', b'"altitude":-Infinity'),
    SPEC_VELOCITY_LINE.replace(b'"velocity_valid":true', b'"velocity_valid":"yes"'),
    b'{"type":"velocity"}\n',
    b"[1,2,3]\n",
    b'{"vx":0.1}\n',
]


@pytest.fixture
def spec() -> SimpleNamespace:
    """The example lines: ``velocity``, ``dead_reckoning``, ``response``, ``bad`` (a list)."""
    return SimpleNamespace(velocity=SPEC_VELOCITY_LINE, dead_reckoning=SPEC_DEAD_RECKONING_LINE,
                           response=SPEC_RESPONSE_LINE, bad=list(BAD_LINES))
