"""The console in headless chromium against a real router and stand-in services."""

from __future__ import annotations

import json
import re
from pathlib import Path

import msgpack
import pytest

from browser_util import launch, log_in, needs_chromium, open_page, playwright_sync

ARTIFACTS = Path(__file__).parent / "artifacts"

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def browser():
    with playwright_sync.sync_playwright() as pw:
        b = launch(pw)
        yield b
        b.close()


@pytest.fixture
def page(browser, console, fake_vehicle):
    errors: list[str] = []
    context, pg = open_page(browser, console[0], errors)
    yield pg
    context.close()
    assert errors == [], errors


def test_live_values_video_health_and_vehicle_selector(page, session_factory):
    page.wait_for_function("document.getElementById('link').textContent === 'live'", timeout=5000)
    first = page.text_content("#nav-info")
    page.wait_for_function(f"document.getElementById('nav-info').textContent !== {first!r}", timeout=3000)
    assert re.search(r"x -?\d+\.\d\d m N", page.text_content("#nav-info"))
    page.wait_for_function("Number(document.getElementById('video').dataset.frames || 0) >= 3", timeout=5000)
    page.wait_for_function("(() => { const img = document.getElementById('video');"
                           " return img.complete && img.naturalWidth === 160; })()", timeout=5000)
    health = page.text_content("#health")
    assert "pilot" in health and "alive" in health and "ICB RS-232 link" in health
    assert "dropped 3" in page.text_content("#counters")
    assert "IDLE" in page.text_content("#mode-pill")
    # a second vehicle appears in the selector; choosing it shows its state, not the first's
    other = session_factory()
    for i in range(30):
        other.put("rov/rov2/estimator/state", msgpack.packb({
            "t": float(i), "seq": i, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0,
            "x_m": 42.0, "y_m": -7.0, "z_m": 3.0, "position_sigma_m": 2.0}))
        if page.locator("#vehicle option").count() == 2:
            break
        page.wait_for_timeout(100)
    assert page.locator("#vehicle option").all_text_contents() == ["rov2", "videoray"]
    page.select_option("#vehicle", "rov2")
    # put until shown: a sample that reaches the console before the browser's select is not sent
    for i in range(50):
        other.put("rov/rov2/estimator/state", msgpack.packb({
            "t": 99.0 + i, "seq": 99 + i, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0,
            "x_m": 42.0, "y_m": -7.0, "z_m": 3.0, "position_sigma_m": 2.0}))
        if page.text_content("#nav-info").startswith("x 42.00 m N"):
            break
        page.wait_for_timeout(100)
    page.wait_for_function("document.getElementById('nav-info').textContent.startsWith('x 42.00 m N')")
    page.wait_for_timeout(300)
    assert page.text_content("#nav-info").startswith("x 42.00 m N")  # the first vehicle is filtered out


def test_mission_refused_without_login_then_sent(page, fake_vehicle):
    box = page.locator("#map").bounding_box()
    clicks = [(0.6, 0.3, "2.5"), (0.7, 0.6, "3")]
    for fx, fy, depth in clicks:
        page.mouse.click(box["x"] + box["width"] * fx, box["y"] + box["height"] * fy)
        page.wait_for_selector("#depth-prompt:not([hidden])")
        page.fill("#wp-depth", depth)
        page.press("#wp-depth", "Enter")
        page.wait_for_selector("#depth-prompt", state="hidden")
    assert page.locator("#waypoints tbody tr").count() == 2
    page.fill("#mission-name", "clicked")
    page.click("#btn-send")
    page.wait_for_function("document.getElementById('notice').textContent.includes('login required')")
    assert page.get_attribute("#notice", "class") == "error"
    assert fake_vehicle.missions == []
    log_in(page)
    page.click("#btn-send")
    page.wait_for_function("document.getElementById('notice').textContent.includes('sent: 2 waypoints')")
    (sent,) = fake_vehicle.missions
    assert sent["name"] == "clicked" and [w["z_m"] for w in sent["waypoints"]] == [2.5, 3.0]
    # map x is north (up): the first click is above the second, so north of it
    assert sent["waypoints"][0]["x_m"] > sent["waypoints"][1]["x_m"]
    assert sent["waypoints"][0]["y_m"] < sent["waypoints"][1]["y_m"]


def test_mission_files_save_and_load(page, tmp_path):
    toml = tmp_path / "survey.toml"
    toml.write_text('name = "survey"\n' + "".join(
        f"[[waypoints]]\nx_m = {i}.0\ny_m = 1.0\nz_m = 2.0\nradius_m = 1.5\n" for i in range(3)))
    page.set_input_files("#mission-file", str(toml))
    page.wait_for_function(
        "document.getElementById('notice').textContent.includes('loaded survey.toml: 3 waypoints')")
    assert page.input_value("#mission-name") == "survey"
    assert page.locator("#waypoints tbody tr").count() == 3
    with page.expect_download() as dl:
        page.click("#btn-save-json")
    saved = json.loads(Path(dl.value.path()).read_text())
    assert saved["name"] == "survey" and [w["x_m"] for w in saved["waypoints"]] == [0.0, 1.0, 2.0]
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[waypoints]]\nx_m = 1.0\n')
    page.set_input_files("#mission-file", str(bad))
    page.wait_for_function("document.getElementById('notice').textContent.includes('bad.toml: waypoint 0')")
    assert page.locator("#waypoints tbody tr").count() == 3  # the draft is unchanged


def test_bad_depth_gets_a_message(page):
    box = page.locator("#map").bounding_box()
    page.mouse.click(box["x"] + 100, box["y"] + 100)
    page.fill("#wp-depth", "70")
    page.press("#wp-depth", "Enter")
    assert "depth must be 0 to 58.5" in page.text_content("#notice")
    assert page.locator("#waypoints tbody tr").count() == 0


def test_gains_round_trip_and_error_shown_verbatim(page, fake_vehicle):
    page.wait_for_function("document.getElementById('g-yaw_kp').value === '0.8'", timeout=5000)
    log_in(page)
    page.fill("#g-yaw_kp", "1.25")
    page.click("#gains-form button[type=submit]")
    page.wait_for_function("document.getElementById('notice').textContent.includes('gains applied')")
    assert fake_vehicle.gains["yaw_kp"] == 1.25
    # empty the field first so only the read-back can fill it, and wait for the read to finish:
    # a reply that lands after the next fill would overwrite what the next step types
    page.fill("#g-yaw_kp", "")
    page.click("#btn-gains-read")
    page.wait_for_function("document.getElementById('g-yaw_kp').value === '1.25'")
    page.wait_for_function("document.getElementById('notice').textContent.includes('gains read')")
    page.fill("#g-surge", "7")
    page.click("#gains-form button[type=submit]")
    page.wait_for_function(
        "document.getElementById('notice').textContent.includes('surge must be between 0 and 1')")
    assert fake_vehicle.gains["surge"] == 0.5
    page.fill("#g-surge", "abc")
    page.click("#gains-form button[type=submit]")
    assert 'surge: "abc" is not a number' in page.text_content("#notice")
    # the guidance law is a choice, sent as its name; the read-back selects what the pilot has
    page.fill("#g-surge", "0.5")
    page.select_option("#g-guidance", "ilos")
    page.click("#gains-form button[type=submit]")
    page.wait_for_function("document.getElementById('notice').textContent.includes('\"guidance\":\"ilos\"')")
    assert fake_vehicle.gains["guidance"] == "ilos"
    page.select_option("#g-guidance", "")
    page.click("#btn-gains-read")
    page.wait_for_function("document.getElementById('g-guidance').value === 'ilos'")
    # the line laws' speed floor can be turned off from the form
    page.wait_for_function("document.getElementById('g-los_min_speed_m_s').value === '0.3'")
    page.fill("#g-los_min_speed_m_s", "0")
    page.click("#gains-form button[type=submit]")
    page.wait_for_function("document.getElementById('notice').textContent.includes('\"los_min_speed_m_s\":0')")
    assert fake_vehicle.gains["los_min_speed_m_s"] == 0.0


def test_pattern_preview_then_mode_and_manual(page, fake_vehicle):
    log_in(page)
    page.select_option("#pat-type", "square")
    page.fill("#pat-side_m", "6")
    page.click("#pattern-form button[type=submit]")
    page.wait_for_function("document.getElementById('notice').textContent.includes('preview')")
    assert fake_vehicle.missions == []  # a preview uploads nothing
    page.click("#btn-pattern-use")
    assert page.locator("#waypoints tbody tr").count() == 5
    page.click("#btn-send")
    # the preview's notice also said "5 waypoints": wait for the reply to the send
    page.wait_for_function(
        """document.getElementById('notice').textContent.includes('"square 6 m" sent: 5 waypoints')""")
    assert fake_vehicle.missions[-1]["name"] == "square 6 m"
    page.wait_for_function(
        "document.querySelectorAll('#pattern-form label[data-for]:not([hidden])').length === 1")
    page.click("button[data-mode=manual]")
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('MANUAL')")
    page.keyboard.down("w")
    page.wait_for_timeout(450)
    page.keyboard.up("w")
    page.wait_for_timeout(250)
    assert len(fake_vehicle.manual) >= 3
    assert fake_vehicle.manual[0] == {"surge": 1, "yaw": 0, "heave": 0}
    assert fake_vehicle.manual[-1] == {"surge": 0, "yaw": 0, "heave": 0}  # neutral on release
    ARTIFACTS.mkdir(exist_ok=True)
    page.wait_for_timeout(2000)  # let the plots and the trail fill in for the picture
    page.screenshot(path=str(ARTIFACTS / "console.png"), full_page=True)


def test_motor_test_panel_is_for_the_operator_and_shows_what_happened(page, fake_vehicle):
    assert page.is_hidden("#motor-test")  # watchers cannot start thrusters
    log_in(page)
    page.wait_for_selector("#motor-test:not([hidden])")
    page.select_option("#mt-thruster", "port")
    page.fill("#mt-thrust", "0.2")
    page.fill("#mt-seconds", "1")
    page.click("#mt-form button[type=submit]")
    page.wait_for_function(
        "document.getElementById('mt-result').textContent.startsWith('running: port +0.20')")
    page.wait_for_function("document.getElementById('mt-result').textContent.includes('port +0.20: done')",
                           timeout=5000)
    result = page.text_content("#mt-result")
    assert fake_vehicle.motor_tests[0]["thruster"] == "port" and fake_vehicle.motor_tests[0]["seconds"] == 1.0
    assert "bytes written: 23 31 2c 00 00 00 00 00" in result  # 0.2 x 220 = 44; port reversed: D4 = 0
    assert "expected: clockwise and forward" in result
    assert "clockwise and forward (as expected)" in result and "simulator force: port +0.23 N" in result
    assert page.get_attribute("#mt-result", "class") == "ok"
    # refused unless idle: the pilot's words are shown
    page.click("button[data-mode=manual]")
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('MANUAL')")
    page.click("#mt-form button[type=submit]")
    page.wait_for_function("document.getElementById('mt-result').textContent.includes('refused')")
    assert "needs the pilot in idle, it is in manual" in page.text_content("#mt-result")
    assert page.get_attribute("#mt-result", "class") == "error" and len(fake_vehicle.motor_tests) == 1


def test_a_qgc_plan_loads_from_the_file_picker(page):
    plan = Path(__file__).resolve().parents[3] / "examples" / "missions" / "lake-square.plan"
    page.set_input_files("#mission-file", str(plan))
    page.wait_for_function(
        "document.getElementById('notice').textContent.includes('loaded lake-square.plan: 4 waypoints')")
    assert page.input_value("#mission-name") == "lake-square"
    assert page.locator("#waypoints tbody tr").count() == 4
