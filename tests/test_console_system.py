"""The operator console in headless chromium against the whole system under ``rovnav up``.

Everything here is real: the simulated VideoRay with its navigation module on SLCAN/TCP and ICB
on RS-232/TCP, the gateway, estimator, pilot, video service and console. The browser is Debian's
chromium driven by Playwright; the test checks what the operator sees against what the services
publish, through a client that knows only docs/api.md.
"""

from __future__ import annotations

import math
import re
import os
import time
from pathlib import Path

import pytest

from apiclient import ApiClient
from system import System
from rovnav.testing import wait_for

playwright_sync = pytest.importorskip("playwright.sync_api")

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]
PASSWORD = "system-test-operator"
# Saved beside the tests (git ignores it); ROVNAV_UPDATE_DOCS=1 refreshes the README's picture.
SCREENSHOT = (Path(__file__).resolve().parents[1] / "docs" / "console.png"
              if os.environ.get("ROVNAV_UPDATE_DOCS") == "1"
              else Path(__file__).resolve().parent / "artifacts" / "console-system.png")
SERVICES = {"sim", "gateway", "estimator", "pilot", "video", "console"}
MAP_SCALE_PX_M = 20.0  # the map's initial zoom (map.js), centred on the origin

pytestmark = [pytest.mark.slow, pytest.mark.browser,
              pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian chromium")]


def _try_client(endpoint: str) -> ApiClient | None:
    try:
        return ApiClient(endpoint)
    except Exception:  # noqa: BLE001 - the router is not listening yet
        return None


@pytest.fixture(scope="module")
def system():
    """``rovnav up`` on free ports; yields ``(system, url, client)``; SIGINT must exit 0."""
    sysm = System("--seed", "2", env={"ROVNAV_CONSOLE_PASSWORD": PASSWORD}).start()
    client = None
    try:
        url = wait_for(lambda: next((m.group(1) for line in sysm.lines
                                 if (m := re.search(r"console: (http://\S+)", line))), None), 60)
        assert url == f"http://127.0.0.1:{sysm.http_port}/", sysm.log()
        client = wait_for(lambda: _try_client(sysm.endpoint), 30)
        assert client is not None, sysm.log()
        client.watch("estimator/state", "pilot/status", "video/status", "sim/truth")
        assert wait_for(lambda: SERVICES <= client.alive(), 60), (client.alive(), sysm.log())
        assert wait_for(lambda: client.age_s("estimator/state") < 0.5, 30), sysm.log()
        yield sysm, url, client
    finally:
        if client is not None:
            client.close()
        rc = sysm.stop()
        assert rc == 0, sysm.log()


@pytest.fixture(scope="module")
def browser():
    with playwright_sync.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def page(system, browser):
    _, url, client = system
    # Before any browser: the console must not hold the camera's frames.
    assert wait_for(lambda: (client.get("video/status") or {}).get("subscribers") is False, 5), \
        client.get("video/status")
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda err: errors.append(str(err)))
    pg.goto(url)
    yield pg
    context.close()
    assert errors == [], errors
    # The last browser has left: the video service sees no subscriber again.
    assert wait_for(lambda: (client.get("video/status") or {}).get("subscribers") is False, 5), \
        client.get("video/status")


def _text(page, selector: str) -> str:
    return page.text_content(selector) or ""


def _wait_text(page, selector: str, needle: str, timeout_ms: int = 10000) -> None:
    page.wait_for_function("([s, n]) => (document.querySelector(s).textContent || '').includes(n)",
                           arg=[selector, needle], timeout=timeout_ms)


def test_page_shows_live_values_and_the_simulators_video(page, system):
    _, _, client = system
    page.wait_for_function("document.getElementById('link').textContent === 'live'", timeout=15000)
    first = _text(page, "#nav-info")
    assert re.search(r"x -?\d+\.\d\d m N, y -?\d+\.\d\d m E, z -?\d+\.\d\d m", first), first
    # The attitude plots and numbers follow the real estimator (the sim's waves move the ROV).
    page.wait_for_function(f"document.getElementById('nav-info').textContent !== {first!r}", timeout=5000)
    page.wait_for_function("Number(document.getElementById('video').dataset.frames || 0) >= 5",
                           timeout=20000)
    # The picture is the simulator's front camera, decoded at the size its frames announce
    # (checked on a completely loaded frame: between two frames the element may be mid-swap).
    info = re.match(r"front (\d+)×(\d+) #\d+", _text(page, "#video-info"))
    assert info, _text(page, "#video-info")
    page.wait_for_function(
        """([w, h]) => { const img = document.getElementById('video');
                         return img.complete && img.naturalWidth === w && img.naturalHeight === h; }""",
        arg=[int(info.group(1)), int(info.group(2))], timeout=10000)
    assert page.eval_on_selector("#video", "img => Number(img.dataset.errors || 0)") == 0
    status = wait_for(lambda: (s := client.get("video/status")) and s["subscribers"] and s, 5)
    assert status and status["online"] and status["frames_published"] > 0, status
    health = _text(page, "#health")
    for service in ("sim", "gateway", "estimator", "pilot", "video"):
        assert re.search(rf"{service}\s*alive", health), health
    assert "IDLE" in _text(page, "#mode-pill")


def test_motor_test_from_the_console_moves_the_simulated_vehicle(page, system):
    _, _, client = system
    assert page.is_hidden("#motor-test")
    page.fill("#password", PASSWORD)
    page.click("#login-form button")
    page.wait_for_selector("#motor-test:not([hidden])")
    _arm(page, client)
    # the logged-in page's heartbeat keeps it armed past the pilot's 5 s operator timeout
    time.sleep(6.0)
    assert client.get("pilot/status")["armed"], client.get("pilot/status")
    page.select_option("#mt-thruster", "starboard")
    page.fill("#mt-thrust", "0.3")
    page.fill("#mt-seconds", "2")
    page.click("#mt-form button[type=submit]")
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('MOTOR_TEST')",
                           timeout=5000)
    _wait_text(page, "#mt-result", "starboard +0.30: done")
    result = _text(page, "#mt-result")
    assert "bytes written: 23 31 00 42 00 00 00 20" in result, result  # D5 = 1: forward
    assert "anticlockwise and forward (as expected)" in result, result
    assert wait_for(lambda: client.get("pilot/status")["mode"] == "idle", 5)
    page.click("#btn-disarm")
    assert wait_for(lambda: not client.get("pilot/status")["armed"], 5)
    _wait_text(page, "#armed-state", "disarmed")
    page.click("#logout")  # the next test starts logged out
    page.wait_for_selector("#login-form:not([hidden])")


def _arm(page, client) -> None:
    """Press ARM until the pre-arm checks pass (the pilot reads the gateway once a second)."""
    def armed() -> bool:
        page.click("#btn-arm")
        time.sleep(0.5)
        return bool(client.get("pilot/status")["armed"])

    assert wait_for(armed, 30, period_s=0.5), client.get("pilot/status")
    _wait_text(page, "#armed-state", "ARMED")


def _click_world(page, x_m: float, y_m: float, depth_m: str, radius_m: str) -> None:
    """Click the map at T-frame (x north, y east) and answer the depth and radius prompt."""
    box = page.locator("#map").bounding_box()
    width_px = float(page.get_attribute("#map", "width"))
    height_px = float(page.get_attribute("#map", "height"))
    css = box["width"] / width_px
    u = width_px / 2 + y_m * MAP_SCALE_PX_M
    v = height_px / 2 - x_m * MAP_SCALE_PX_M
    page.mouse.click(box["x"] + u * css, box["y"] + v * css)
    page.wait_for_selector("#depth-prompt:not([hidden])")
    page.fill("#wp-depth", depth_m)
    page.fill("#wp-radius", radius_m)
    page.press("#wp-depth", "Enter")
    page.wait_for_selector("#depth-prompt", state="hidden")


def test_mission_from_map_clicks_is_refused_then_flown(page, system):
    _, _, client = system
    state = client.get("estimator/state")
    x0, y0 = state["x_m"], state["y_m"]
    # A 1.5 m three-sided box north, east, south of the vehicle, as an operator would click it.
    targets = [(x0 + 1.5, y0), (x0 + 1.5, y0 + 1.5), (x0, y0 + 1.5)]
    for x, y in targets:
        _click_world(page, x, y, "0.3", "0.5")
    rows = page.locator("#waypoints tbody tr")
    assert rows.count() == 3
    page.fill("#mission-name", "console-clicks")
    # Not logged in: the console refuses and says so; the pilot gets nothing.
    page.click("#btn-send")
    _wait_text(page, "#notice", "login required")
    assert page.get_attribute("#notice", "class") == "error"
    assert client.rpc("pilot", "mission")["name"] != "console-clicks"
    page.fill("#password", PASSWORD)
    page.click("#login-form button")
    page.wait_for_selector("#operator:not([hidden])")
    page.click("#btn-send")
    _wait_text(page, "#notice", "sent: 3 waypoints")
    assert wait_for(lambda: (s := client.get("pilot/status"))["waypoints_total"] == 3
                and s["mission_name"] == "console-clicks", 5), client.get("pilot/status")
    sent = client.rpc("pilot", "mission")["waypoints"]
    for wp, (x, y) in zip(sent, targets):
        assert math.hypot(wp["x_m"] - x, wp["y_m"] - y) < 0.2, (sent, targets)
        assert wp["z_m"] == pytest.approx(0.3) and wp["radius_m"] == pytest.approx(0.5)
    _arm(page, client)
    page.click("button[data-mode=auto]")
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('AUTO')",
                           timeout=5000)
    seen: set[int] = set()
    t0 = time.monotonic()

    def complete() -> bool:
        status = client.get("pilot/status")
        seen.add(status["waypoint_index"])
        return status["mission_complete"]

    assert wait_for(complete, 75, period_s=0.1), (client.get("pilot/status"), sorted(seen))
    flight_s = time.monotonic() - t0
    assert {0, 1, 2} <= seen, sorted(seen)
    assert client.get("pilot/status")["waypoint_index"] == 3
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('HOLD')",
                           timeout=5000)
    print(f"mission of 3 clicked waypoints flown in {flight_s:.1f} s")


def test_gains_round_trip_and_screenshot(page, system):
    _, _, client = system
    page.wait_for_function("document.getElementById('g-yaw_kp').value !== ''", timeout=5000)
    before = client.rpc("pilot", "gains")["gains"]
    new_kp = round(before["yaw_kp"] + 0.1, 3)
    page.fill("#g-yaw_kp", str(new_kp))
    page.click("#gains-form button[type=submit]")
    _wait_text(page, "#notice", "gains applied")
    after = client.rpc("pilot", "gains")["gains"]
    assert after["yaw_kp"] == pytest.approx(new_kp)
    assert {k: v for k, v in after.items() if k != "yaw_kp"} == \
        {k: v for k, v in before.items() if k != "yaw_kp"}
    page.click("#btn-gains-read")
    page.wait_for_function(f"Number(document.getElementById('g-yaw_kp').value) === {new_kp}")
    page.click("#btn-fit")  # the mission and the track fill the map for the picture
    page.click("#btn-layout")  # the video-first HUD layout, the camera across the top
    page.wait_for_selector("body.layout-hud")
    page.wait_for_timeout(800)
    SCREENSHOT.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(SCREENSHOT), full_page=True)
    assert SCREENSHOT.stat().st_size > 50_000
    page.click("#btn-layout")
    page.wait_for_selector("body:not(.layout-hud)")


def test_command_vs_reality_and_stop_on_the_real_services(page, system):
    """The pilot's demand, the gateway's bytes and the simulated ICB agree while the pilot holds;
    STOP (Space) is confirmed by the gateway's own report of neutral on the tether."""
    _, _, client = system
    client.rpc("pilot", "mode", {"mode": "hold"})
    page.wait_for_function("document.getElementById('mode-pill').textContent.startsWith('HOLD')",
                           timeout=5000)
    _wait_text(page, "#icb-age", "ICB acted on a command")
    age = float(re.search(r"command (\d+\.\d+) s old", page.text_content("#icb-age")).group(1))
    assert age < 0.5, page.text_content("#icb-age")
    assert "ok, command" in page.text_content("#health")
    for name in ("port", "starboard", "vertical"):
        cells = {col: page.text_content(f"#thrust tr[data-thruster={name}] td[data-col={col}]")
                 for col in ("demand", "written", "applied")}
        assert all(re.fullmatch(r"[+-]\d\.\d\d", v) for v in cells.values()), cells
    page.evaluate("document.activeElement && document.activeElement.blur()")
    page.keyboard.press("Space")
    _wait_text(page, "#stop-status", "STOPPED: the gateway wrote neutral")
    assert client.rpc("pilot", "mode")["mode"] == "idle"
    _wait_text(page, "#stop-status", "pilot IDLE")
    assert page.get_attribute("#stop-status", "class") == "ok"
    page.wait_for_function("[...document.querySelectorAll('#thrust td[data-col=written]')]"
                           ".every((td) => td.textContent === '+0.00')", timeout=3000)
