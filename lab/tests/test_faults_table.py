"""The fast rows of the fault table (`make faults`) as asserting tests: a few short
whole-system runs on loopback. The soak, the fuzzing and the CPU starvation are bench-style
rows of `make faults` only (minutes long, and they load the machine)."""

from __future__ import annotations

import pytest

from rovnav_lab.faults import access, fuzz, kills, links
from rovnav_lab.faults.rig import start_system
from rovnav_lab.faults.table import Row, format_table
from rovnav.registry import RPCS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def system():
    up, watch = start_system("--without", "video,console,mavlink")
    try:
        yield up, watch
    finally:
        watch.close()
        up.stop()


def test_the_table_prints_every_row_with_its_verdict():
    text = format_table([Row("a fault", "a goal", "1.0 s", True), Row("b", "g", "never", False)])
    lines = text.splitlines()
    assert lines[0].split(" | ")[0].strip() == "fault"
    assert "PASS" in lines[2] and "FAIL" in lines[3]
    assert lines[-1] == "1 passed, 1 failed"


def test_fuzz_payloads_are_many_distinct_and_malformed():
    mode = next(r for r in RPCS if (r.service, r.name) == ("pilot", "mode"))
    batch = fuzz.payloads(mode, 300, seed=1)
    assert len(batch) >= 300 and len(set(batch)) > 150
    assert b'{"mode": "idle", "mode": "auto"}' in batch  # the duplicate-key switch to AUTO
    assert fuzz.judge(None) == "no reply"
    assert fuzz.judge({"ok": False, "error": "internal error: KeyError"}) == "internal error"
    assert fuzz.judge({"ok": False}) == "refusal without error"
    assert fuzz.judge({"ok": False, "error": "mode must be one of ..."}) == "ok"


@pytest.mark.parametrize("service,how", [("pilot", "kill"), ("estimator", "kill"),
                                         ("pilot", "stop"), ("estimator", "stop")])
def test_a_dead_or_frozen_link_of_the_command_chain_leaves_the_wire_neutral(system, service,
                                                                            how):
    row = kills.service_row(*system, service, how)
    assert row.passed, row


def test_a_killed_gateway_leaves_the_wire_neutral_within_a_second(system):
    row = kills.service_row(*system, "gateway", "kill")
    assert row.passed, row


def test_a_frozen_gateway_is_killed_by_the_watchdog_and_a_new_one_writes_neutral(system):
    # SIGSTOP: the ICB would fly the last command for ever; rovnav up's watchdog replaces it
    row = kills.service_row(*system, "gateway", "stop")
    assert row.passed, row


def test_the_children_die_with_a_killed_launcher():
    row = kills.launcher_row()
    assert row.passed, row


def test_can_garbage_is_counted_and_the_state_gap_bounded(system):
    row = links.garbage_row(*system, "can")
    assert row.passed, row


def test_serial_garbage_is_counted_and_survived(system):
    row = links.garbage_row(*system, "serial")
    assert row.passed, row


def test_a_silent_icb_is_seen_and_ridden_out():
    row = links.icb_silence_row()
    assert row.passed, row


def test_a_client_without_a_certificate_is_refused_by_the_tls_router():
    row = access.rogue_client_row()
    assert row.passed, row


def test_the_services_ride_out_a_router_restart():
    row = access.router_restart_row()
    assert row.passed, row
