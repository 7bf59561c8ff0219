"""docs/api.md, rovnav.registry and the services' own code say the same thing.

The registry is the single table of keys, schemas, publishers and RPCs; these tests fail when
the page lacks (or still documents) a key, a field or an RPC, when a service publishes a field
that is not declared, and when an RPC replies with a field that the registry does not list.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path

import pytest

from rovnav import messages, registry
from rovnav.messages import from_dict, to_dict

API_MD = Path(__file__).resolve().parents[1] / "docs" / "api.md"


def _sections(text: str, level: str) -> dict[str, str]:
    """Heading line (without the hashes) -> text up to the next heading of that level or above."""
    out: dict[str, str] = {}
    parts = re.split(rf"^({level} .*)$", text, flags=re.M)
    for head, body in zip(parts[1::2], parts[2::2]):
        body = re.split(rf"^#{{1,{len(level)}}} ", body, flags=re.M)[0]
        out[head[len(level) + 1:]] = body
    return out


def _documented(name: str, text: str) -> bool:
    """``name`` appears as a word inside some backtick span of ``text``."""
    return re.search(rf"`[^`\n]*(?<![\w]){re.escape(name)}(?![\w])[^`\n]*`", text) is not None


DOC = API_MD.read_text()
TOP = _sections(DOC, "##")
SAMPLES = _sections(TOP["Samples"], "###")
RPC_SECTIONS = _sections(TOP["RPCs"], "###")


def _topic_section(topic: registry.Topic) -> tuple[str, str]:
    for head, body in SAMPLES.items():
        if head.startswith(f"`{topic.pattern}`"):
            return head, body
    raise AssertionError(f"docs/api.md has no section for {topic.pattern}")


@pytest.mark.parametrize("topic", registry.TOPICS, ids=lambda t: t.suffix)
def test_every_key_and_field_is_documented(topic):
    head, body = _topic_section(topic)
    assert f"({topic.publisher}" in head, f"{topic.pattern}: the heading should name {topic.publisher}"
    missing = [f for f in topic.fields() if f not in ("t", "seq") and not _documented(f, body)]
    assert not missing, f"docs/api.md {topic.pattern} lacks {missing}"


def test_the_page_documents_no_key_the_registry_lacks():
    patterns = {t.pattern for t in registry.TOPICS}
    for head in SAMPLES:
        key = re.match(r"`([^`]+)`", head).group(1)
        assert key in patterns, f"docs/api.md documents {key}, which rovnav.registry does not have"


@pytest.mark.parametrize("rpc", registry.RPCS, ids=lambda r: f"{r.service}/{r.name}")
def test_every_rpc_and_its_fields_are_documented(rpc):
    body = RPC_SECTIONS.get(rpc.service)
    assert body is not None, f"docs/api.md has no RPC section for {rpc.service}"
    assert re.search(rf"^\| `{rpc.name}` \|", body, flags=re.M), \
        f"docs/api.md lacks the {rpc.service} RPC {rpc.name!r}"
    missing = [f for f in rpc.request + rpc.reply if not _documented(f, body)]
    assert not missing, f"docs/api.md {rpc.service}/{rpc.name} lacks {missing}"


def test_the_page_documents_no_rpc_the_registry_lacks():
    for service, body in RPC_SECTIONS.items():
        for name in re.findall(r"^\| `([a-z_]+)` \|", body, flags=re.M):
            assert any(r.service == service and r.name == name for r in registry.RPCS), \
                f"docs/api.md documents {service}/{name}, which rovnav.registry does not have"


def test_every_schema_has_a_key_and_keys_resolve():
    assert {t.schema for t in registry.TOPICS} == set(messages.SCHEMAS)
    assert registry.schema_class("rov/br2/video/left/jpeg") is messages.VideoFrame
    assert registry.schema_class("rov/videoray/gateway/navmodule") is messages.NavModuleSample
    assert registry.schema_class("rov/videoray/video/left/extra/jpeg") is None
    assert registry.schema_class("rov/videoray/vendor/thing") is None
    assert registry.schema_class("other/videoray/estimator/state") is None


def test_services_may_publish_and_serve_only_what_they_declare():
    registry.check_publisher("estimator", "rov/videoray/estimator/state")
    registry.check_rpc("estimator", "calibrate")
    with pytest.raises(ValueError, match="registry"):
        registry.check_publisher("pilot", "rov/videoray/estimator/state")
    with pytest.raises(ValueError, match="surface"):
        registry.check_rpc("gateway", "surface")
    registry.check_rpc("a-third-party-tool", "anything")  # not a rovnav service: not checked


# --- what the services really publish and reply ------------------------------------------------

def _no_undeclared(cls, payload) -> None:
    back = from_dict(cls, payload if isinstance(payload, dict) else to_dict(payload))
    assert back.extra == {}, f"{cls.__name__} carries undeclared fields {sorted(back.extra)}"


def test_published_samples_carry_only_declared_fields():
    from rovnav.protocol import navmodule as nm
    from rovnav_estimator.core import Estimator
    from rovnav_estimator.params import EstimatorParams
    from rovnav_gateway.navmodule_core import NavModuleDecoder
    from rovnav_pilot.pilot import Pilot
    from rovnav_sim.config import SimConfig
    from rovnav_sim.world import World

    world = World(SimConfig(seed=1), seed=1)
    decoder, est, pilot = NavModuleDecoder(), Estimator(EstimatorParams()), Pilot()
    samples = []
    while len(samples) < 300:
        for t, fid, data in world.step(0.01):
            out = decoder.feed(fid, data, t)
            if isinstance(out, messages.NavModuleSample):
                samples.append(out)
    states = [est.update(s) for s in samples]
    assert states[-1].aligned  # past the alignment window: every field has its working value
    pilot.on_state(states[-1], samples[-1].t)
    _demand, status = pilot.step(samples[-1].t)
    hello = decoder.feed(nm.MSG_HELLO, nm.encode(nm.MSG_HELLO, {
        "FW_MAJOR": 1, "FW_MINOR": 2, "RESET_CAUSE": 8, "RATE_HZ_DIV4": 50}), 0.0)
    truth = {**world.truth(), "sim_t_s": world.t}  # as the live simulator publishes it
    for cls, msg in ((messages.NavModuleSample, samples[-1]), (messages.EstimatorState, states[-1]),
                     (messages.PilotStatus, status), (messages.NavModuleAck, hello),
                     (messages.SimTruth, truth)):
        _no_undeclared(cls, msg)


def _reply_fields(reply: dict) -> set[str]:
    """Top-level keys and the keys of nested maps (waypoints, pose, receivers)."""
    out = set()
    for k, v in reply.items():
        out.add(k)
        items = v if isinstance(v, list) else [v]
        for item in items:
            if isinstance(item, dict) and k not in ("params", "gains", "environment", "injected",
                                                    "can", "icb", "dropped_samples"):
                out |= set(item)
    return out


def _check_reply(service: str, name: str, reply: dict) -> None:
    (rpc,) = [r for r in registry.rpcs_of(service) if r.name == name]
    extra = _reply_fields(reply) - set(rpc.reply)
    assert not extra, f"{service}/{name} replies {sorted(extra)}, not in rovnav.registry"


def test_rpc_replies_carry_only_declared_fields(rest_samples_for_calibration):
    from rovnav_estimator.core import Estimator
    from rovnav_estimator.params import EstimatorParams
    from rovnav_estimator.service import EstimatorService
    from rovnav_pilot.pilot import Pilot
    from rovnav_pilot.rpcs import PilotRpcs
    from rovnav_sim.config import SimConfig
    from rovnav_sim.live import LiveSim

    rpcs = PilotRpcs(Pilot(), threading.Lock(), lambda: 0.0)
    wp = [{"x_m": 5.0, "y_m": 0.0, "z_m": 1.0, "radius_m": 0.5}]
    _check_reply("pilot", "mission", rpcs.mission({"name": "line", "waypoints": wp}))
    _check_reply("pilot", "mission", rpcs.mission(None))
    _check_reply("pilot", "pattern", rpcs.pattern({"type": "square", "side_m": 4.0, "z_m": 1.0,
                                                   "radius_m": 0.5}))
    _check_reply("pilot", "mode", rpcs.mode({"mode": "hold"}))
    _check_reply("pilot", "gains", rpcs.gains({"yaw_kp": 0.5}))
    _check_reply("pilot", "manual", rpcs.manual({"surge": 0.0, "yaw": 0.0, "heave": 0.0}))

    svc = EstimatorService(Estimator(EstimatorParams()), lambda state: None,
                           max_clock_offset_s=None)  # synthetic sample times
    _check_reply("estimator", "params", svc.handle_params(None))
    _check_reply("estimator", "run", svc.handle_run({"running": True}))
    _check_reply("estimator", "position", svc.handle_position(None))

    def feed_while_waiting(_duration_s: float) -> None:
        for s in rest_samples_for_calibration:
            svc.on_navmodule(s)

    _check_reply("estimator", "calibrate", svc.handle_calibrate({"duration_s": 1.0},
                                                                wait=feed_while_waiting))

    live = LiveSim(SimConfig(tether_enabled=False), "127.0.0.1", 0, 0)
    try:
        _check_reply("sim", "environment", live.handle_environment(None))
        _check_reply("sim", "reset", live.handle_reset({"x_m": 1.0}))
        _check_reply("sim", "fault", live.handle_fault({"can_bad_frames": 1}))
    finally:
        live.stop()


@pytest.fixture
def rest_samples_for_calibration():
    from rovnav.protocol.pressure import STANDARD_ATMOSPHERE_PA, adc_to_pa, pa_to_adc

    adc = pa_to_adc(STANDARD_ATMOSPHERE_PA)
    return [messages.NavModuleSample(
        t=i / 100, seq=i, accel_body_m_s2=[0.0, 0.0, -9.81], gyro_body_rad_s=[0.0, 0.0, 0.0],
        heading_deg=10.0, temperature_c=20.0, pressure_adc=adc, pressure_pa=adc_to_pa(adc),
        compass_valid=True, compass_fresh=True) for i in range(100)]


def test_rpc_request_fields_follow_the_code():
    """Where the code names its request fields in one place, the registry lists exactly those."""
    import dataclasses

    from rovnav_pilot.control import Gains
    from rovnav_sim.faults import FAULT_FIELDS
    from rovnav_sim.live import RESET_FIELDS
    from rovnav_video.config import RUNTIME_SETTINGS

    def request(service, name):
        return set(next(r for r in registry.rpcs_of(service) if r.name == name).request)

    assert request("pilot", "gains") == {f.name for f in dataclasses.fields(Gains)}
    assert request("sim", "reset") == set(RESET_FIELDS)
    assert request("sim", "fault") == set(FAULT_FIELDS)
    assert request("video", "settings") == set(RUNTIME_SETTINGS)


def test_the_console_gains_form_has_every_pilot_gain():
    """Each of the pilot's gains has a field in the console's form and in the list forms.js
    sends: a gain added to the pilot but not the page could only be set through the RPC."""
    import dataclasses

    from rovnav_pilot.control import Gains

    static = Path(__file__).resolve().parents[1] / "services/console/src/rovnav_console/static"
    page_ids = set(re.findall(r'id="g-(\w+)"', (static / "index.html").read_text()))
    forms = (static / "forms.js").read_text()
    sent = set(re.findall(r'"(\w+)"', re.search(r"const GAINS = \[(.*?)\];", forms, re.S).group(1)))
    sent |= set(re.findall(r'"(\w+)"', re.search(r"const GAIN_CHOICES = \[(.*?)\];", forms).group(1)))
    gains = {f.name for f in dataclasses.fields(Gains)}
    assert page_ids == gains and sent == gains
