"""The operator's safety views in headless chromium: command vs reality, STOP, loud staleness,
layouts for phone and tablet, heading 0-360 and the uPlot strip charts."""

from __future__ import annotations

import math
import re

import pytest

from rovnav.messages import pack

import browser_util
from browser_util import PASSWORD, launch, log_in, needs_chromium, playwright_sync

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def browser():
    with playwright_sync.sync_playwright() as pw:
        b = launch(pw)
        yield b
        b.close()


def open_page(browser, url, width=1500, height=1000, errors=None):
    _, pg = browser_util.open_page(browser, url, [] if errors is None else errors, width, height)
    return pg


@pytest.fixture
def page(browser, console, fake_vehicle):
    errors: list[str] = []
    pg = open_page(browser, console[0], errors=errors)
    pg.wait_for_function("document.getElementById('link').textContent === 'live'", timeout=5000)
    yield pg
    pg.context.close()
    assert errors == [], errors


def text(page, selector: str) -> str:
    return page.text_content(selector) or ""


def wait_text(page, selector: str, needle: str, timeout=5000) -> None:
    page.wait_for_function(
        "([s, n]) => (document.querySelector(s)?.textContent || '').includes(n)", arg=[selector, needle],
        timeout=timeout)


def start_motor_test(page, thrust="0.3", seconds="5") -> None:
    page.select_option("#mt-thruster", "port")
    page.fill("#mt-thrust", thrust)
    page.fill("#mt-seconds", seconds)
    page.click("#mt-form button[type=submit]")
    page.wait_for_function("document.querySelector('#thrust tr[data-thruster=port] td[data-col=written]')"
                           f".textContent === '+{float(thrust):.2f}'", timeout=5000)


# --- 1. command vs reality -----------------------------------------------------------------
def test_demanded_written_and_applied_thrust_with_the_icb_command_age(page, fake_vehicle):
    wait_text(page, "#health", "ICB RS-232 link")
    wait_text(page, "#health", "ok, command 0.05 s old")
    log_in(page)
    start_motor_test(page)
    row = "#thrust tr[data-thruster=port]"
    for col in ("demand", "applied"):
        page.wait_for_function(f"document.querySelector('{row} td[data-col={col}]').textContent === '+0.30'")
    assert "ICB acted on a command 0.05 s old" in text(page, "#icb-age")
    # the gateway stops writing what the pilot demands: the written cell says so, loudly
    fake_vehicle.written_override = {"port": 0.0, "reason": "stale"}
    page.wait_for_selector(f"{row} td[data-col=written].mismatch", timeout=3000)
    assert text(page, f"{row} td[data-col=written]") == "+0.00"
    assert text(page, f"{row} td[data-col=demand]") == "+0.30"
    wait_text(page, "#icb-age", "gateway: stale")
    # the ICB acts on an old command: health red, banner, age shown
    fake_vehicle.icb_command_age_s = 0.8
    wait_text(page, "#health", "BEHIND: command 0.80 s old")
    cls = page.eval_on_selector("#health tr:has-text('ICB RS-232') td:last-child", "td => td.className")
    assert cls == "dead"
    wait_text(page, "#banners", "ICB BEHIND: the vehicle acts on a command 0.80 s old")
    assert page.get_attribute("#icb-age", "class") == "bad"
    fake_vehicle.icb_command_age_s = 0.3  # under 0.5 s: ok again
    wait_text(page, "#health", "ok, command 0.30 s old")
    assert page.locator("#banners [data-banner=icb]").count() == 0


# --- 2. STOP -------------------------------------------------------------------------------
def test_stop_by_space_sends_idle_and_is_confirmed_by_what_the_gateway_wrote(page, fake_vehicle):
    log_in(page)
    start_motor_test(page)
    page.evaluate("document.activeElement && document.activeElement.blur()")
    page.keyboard.press("Space")
    wait_text(page, "#stop-status", "STOPPED: the gateway wrote neutral 23 31 00 00 00 00 00 00", 4000)
    assert fake_vehicle.modes[-1] == "idle"
    assert page.get_attribute("#stop-status", "class") == "ok"
    # this pilot has no arming yet: STOP says so and still works
    wait_text(page, "#stop-status", "no arming on this pilot (disarm not served)", 4000)
    page.wait_for_function("document.querySelector('#thrust tr[data-thruster=port] td[data-col=written]')"
                           ".textContent === '+0.00'", timeout=2000)


def test_stop_by_esc_disarms_never_while_typing_and_refused_without_login(page, fake_vehicle):
    # a watcher's STOP is refused by the console, and the page says it was not done
    page.click("#btn-stop")
    wait_text(page, "#stop-status", "STOP NOT DONE")
    assert "operator login required" in text(page, "#stop-status")
    assert page.get_attribute("#stop-status", "class") == "bad"
    assert "pilot" not in text(page, "#icb-age")  # this pilot has no arming: nothing said
    fake_vehicle.serve_disarm()
    fake_vehicle.armed = True
    wait_text(page, "#icb-age", "pilot ARMED")
    log_in(page)
    modes = len(fake_vehicle.modes)
    page.focus("#mission-name")
    page.keyboard.press("Space")  # typing a space in a field is not STOP
    page.keyboard.press("Escape")
    page.wait_for_timeout(400)
    assert len(fake_vehicle.modes) == modes and fake_vehicle.disarms == 0
    page.evaluate("document.activeElement.blur()")
    page.keyboard.press("Escape")
    wait_text(page, "#stop-status", "disarmed", 4000)
    wait_text(page, "#stop-status", "STOPPED", 4000)
    assert fake_vehicle.disarms == 1 and fake_vehicle.modes[-1] == "idle"
    wait_text(page, "#icb-age", "pilot disarmed")
    # STOP is in view wherever the page is scrolled
    page.evaluate("window.scrollTo(0, document.body.scrollHeight)")
    box = page.locator("#btn-stop").bounding_box()
    assert box and box["width"] >= 100 and 0 <= box["y"] and box["y"] + box["height"] <= 1000


def test_stop_not_confirmed_while_the_gateway_still_writes_thrust(page, fake_vehicle):
    log_in(page)
    fake_vehicle.written_override = {"port": 0.4, "raw": b"\x23\x31\x58" + bytes(5), "reason": "demand"}
    page.click("#btn-stop")
    wait_text(page, "#stop-status", "STOP NOT CONFIRMED", 5000)
    assert "it still writes port 0.40" in text(page, "#stop-status")
    fake_vehicle.written_override = None
    wait_text(page, "#stop-status", "STOPPED", 5000)


# --- 3. loud staleness ---------------------------------------------------------------------
def test_stale_state_and_lost_icb_link_are_banners_and_grey_gauges(page, fake_vehicle):
    assert page.locator("#banners .banner").count() == 0
    fake_vehicle.publish_state = False
    page.wait_for_selector("#banners [data-banner=state]", timeout=4000)
    assert "STATE STALE: no estimator/state for" in text(page, "#banners [data-banner=state]")
    assert "estimator is alive but silent" in text(page, "#banners [data-banner=state]")
    page.wait_for_selector(".panel.gauges.stale")
    page.wait_for_selector("#hud.stale")
    assert re.fullmatch(r"state \d+\.\d s old", text(page, ".panel.gauges .stale-age"))
    assert re.fullmatch(r"state \d+\.\d s old", page.evaluate("window.rovnavOps.banners.map.staleText"))
    # the age keeps counting
    first = float(text(page, ".panel.gauges .stale-age").split()[1])
    page.wait_for_timeout(600)
    assert float(text(page, ".panel.gauges .stale-age").split()[1]) > first
    fake_vehicle.publish_state = True
    page.wait_for_selector(".panel.gauges:not(.stale)", timeout=4000)
    assert page.locator("#banners [data-banner=state]").count() == 0
    assert page.evaluate("window.rovnavOps.banners.map.staleText") == ""
    fake_vehicle.icb_link_ok = False
    wait_text(page, "#banners", "ICB LINK LOST: no valid ICB reply on the RS-232 tether link")
    fake_vehicle.icb_link_ok = True
    page.wait_for_function("!document.querySelector('#banners [data-banner=icb]')", timeout=4000)


def test_replay_token_shows_a_replay_banner(page, session_factory):
    assert not page.is_visible("#banners [data-banner=replay]")
    token = session_factory().liveliness().declare_token("rov/videoray/@alive/replay")
    page.wait_for_selector("#banners [data-banner=replay]", timeout=4000)
    banner = text(page, "#banners [data-banner=replay]")
    assert banner.startswith("REPLAY: these samples come from a recording")
    assert "replay" in (page.get_attribute("body", "class") or "")
    token.undeclare()
    page.wait_for_function("!document.querySelector('#banners [data-banner=replay]')", timeout=4000)


def test_an_absent_gateway_is_named_gateway(page):
    log_in(page)
    page.click("#btn-check")  # the stand-ins serve no gateway status
    wait_text(page, "#notice", "(is the gateway service running?)", 6000)
    assert "sensor-gateway" not in text(page, "#notice")


# --- 4. the router lost (its own router, so the test can stop it) ---------------------------
@pytest.fixture
def stoppable_router():
    from rovnav.session import SessionOptions, open_session
    from rovnav.testing import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    box = {"endpoint": endpoint,
           "session": open_session(SessionOptions(mode="router", connect=[], listen=[endpoint]))}
    yield box
    if box["session"] is not None:
        box["session"].close()


@pytest.fixture
def zenoh_router(stoppable_router):
    return stoppable_router["endpoint"]


def test_router_lost_is_named_as_such(page, stoppable_router):
    log_in(page)
    wait_text(page, "#health", "alive")
    stoppable_router["session"].close()
    stoppable_router["session"] = None
    page.wait_for_selector("#banners [data-banner=router]", timeout=6000)
    assert text(page, "#banners [data-banner=router]").startswith("ZENOH ROUTER LOST")
    wait_text(page, "#health", "unknown: router lost")
    assert "absent" not in text(page, "#health")
    page.click("#btn-check")
    wait_text(page, "#notice", "the console has lost its Zenoh router", 6000)
    assert "service running" not in text(page, "#notice")
    page.wait_for_selector(".panel.gauges.stale")


# --- 8. layouts, heading 0-360 -------------------------------------------------------------
@pytest.mark.parametrize("size", [(390, 844), (1024, 768)], ids=["phone", "tablet"])
@pytest.mark.parametrize("layout", ["desk", "hud"])
def test_phone_and_tablet_layouts_fit_and_keep_stop_in_view(browser, console, fake_vehicle, size, layout):
    errors: list[str] = []
    width, height = size
    pg = open_page(browser, f"{console[0]}/?layout={layout}", width, height, errors)
    try:
        pg.wait_for_function("document.getElementById('link').textContent === 'live'", timeout=5000)
        pg.wait_for_timeout(500)  # charts and HUD sized
        assert pg.evaluate("document.body.classList.contains('layout-hud')") == (layout == "hud")
        overflow = pg.evaluate("document.documentElement.scrollWidth - window.innerWidth")
        assert overflow <= 0, f"page is {overflow} px wider than the {width} px screen"
        for y in (0, 2000, 100000):
            pg.evaluate(f"window.scrollTo(0, {y})")
            box = pg.locator("#btn-stop").bounding_box()
            assert box and box["x"] >= 0 and box["x"] + box["width"] <= width
            assert box["y"] >= 0 and box["y"] + box["height"] <= height and box["width"] >= 80
        assert pg.locator("#map").bounding_box()["width"] > 165
        video = pg.locator("#video").bounding_box()["width"]
        if layout == "hud":
            assert video >= 0.8 * min(width, 4 / 3 * 0.64 * height) - 20, video
        hud = pg.locator("#hud canvas").bounding_box()
        assert hud["width"] == pytest.approx(video, abs=2)
    finally:
        pg.context.close()
    assert errors == [], errors


def test_hud_layout_puts_the_video_large_with_heading_depth_attitude(page):
    page.click("#btn-layout")
    page.wait_for_selector("body.layout-hud")
    assert page.locator("#hud-stage #video").count() == 1
    assert page.locator("#video").bounding_box()["width"] > 800
    assert page.locator("#video").bounding_box()["width"] > 1.5 * page.locator("#map").bounding_box()["width"]
    # the overlay draws ink (white, shadowed) on its transparent canvas
    painted = page.evaluate("""(() => { const c = document.querySelector('#hud canvas');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++; return n; })()""")
    assert painted > 1000
    page.reload()  # the choice is kept
    page.wait_for_selector("body.layout-hud")
    page.click("#btn-layout")
    page.wait_for_selector("body:not(.layout-hud)")
    assert page.locator(".col.left #video").count() == 1


def test_unwrapped_yaw_is_shown_as_a_heading_0_360(page, fake_vehicle, session_factory):
    fake_vehicle.publish_state = False
    pub = session_factory()
    yaw = math.radians(3123.0)  # 8 turns and 243 deg
    for i in range(5):
        pub.put("rov/videoray/estimator/state", pack({
            "t": 1e9 + i, "seq": i, "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": yaw, "x_m": 1.0,
            "y_m": 2.0, "z_m": 3.0, "yaw_unfiltered_rad": yaw, "position_sigma_m": 1.0}))
        page.wait_for_timeout(100)
    wait_text(page, "#nav-info", "heading 243°")
    assert "3123" not in text(page, "#nav-info")
    readout = page.evaluate("""(() => { const u = window.rovnavOps.charts.charts.heading;
        const ys = u.data[1].filter((v) => v != null); return ys[ys.length - 1]; })()""")
    assert readout == pytest.approx(243.0, abs=0.01)


# --- 9. strip charts -----------------------------------------------------------------------
def test_strip_charts_zoom_pan_and_read_out_under_the_cursor(page):
    assert page.evaluate("typeof window.uPlot") == "function"
    assert page.locator("#charts .uplot").count() == 4
    page.wait_for_timeout(2500)  # some seconds of data
    charts = "window.rovnavOps.charts"
    span = page.evaluate(f"(() => {{ const x = {charts}.charts.roll.scales.x; return x.max - x.min; }})()")
    assert span == pytest.approx(30, abs=0.5)  # following the newest 30 s
    over = page.locator("#charts [data-chart=roll] .u-over")
    box = over.bounding_box()
    # cursor readout: the legend shows the values under the pointer
    page.mouse.move(box["x"] + box["width"] - 30, box["y"] + box["height"] / 2)
    legend = "document.querySelector('#charts [data-chart=roll] .u-legend').textContent"
    page.wait_for_function(f"/-?\\d+\\.\\d°/.test({legend})")
    # drag across the last part: zoom into it, stop following, every chart on the same span
    page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + 20)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.95, box["y"] + 20, steps=5)
    page.mouse.up()
    page.wait_for_function(f"!{charts}.follow")
    assert "paused" in text(page, "#chart-state")
    zoomed = page.evaluate(f"""(() => {{ const c = {charts}.charts;
        return ['roll', 'pitch', 'heading', 'thrust']
            .map((k) => [c[k].scales.x.min, c[k].scales.x.max]); }})()""")
    lo, hi = zoomed[0]
    assert hi - lo < 8 and all(r == pytest.approx(zoomed[0]) for r in zoomed)
    page.wait_for_timeout(500)
    assert page.evaluate(f"{charts}.charts.roll.scales.x.max") == pytest.approx(hi)  # stays put
    # the wheel zooms out about the cursor
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.wheel(0, 120)
    wider = page.evaluate(f"(() => {{ const x = {charts}.charts.roll.scales.x; return [x.min, x.max]; }})()")
    assert wider[1] - wider[0] > (hi - lo) * 1.2
    # shift+drag pans: later time moves right, so the span moves earlier
    page.keyboard.down("Shift")
    page.mouse.move(box["x"] + box["width"] * 0.3, box["y"] + 20)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.6, box["y"] + 20, steps=5)
    page.mouse.up()
    page.keyboard.up("Shift")
    panned = page.evaluate(f"(() => {{ const x = {charts}.charts.roll.scales.x; return [x.min, x.max]; }})()")
    assert panned[0] < wider[0] - 0.5
    assert panned[1] - panned[0] == pytest.approx(wider[1] - wider[0], rel=0.01)
    # double-click: follow the newest again
    page.mouse.dblclick(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.wait_for_function(f"{charts}.follow")
    page.wait_for_function(f"Math.abs({charts}.charts.roll.scales.x.max - Date.now() / 1000) < 1")


def test_console_server_gone_is_a_banner(browser, zenoh_router, fake_vehicle):
    from rovnav.session import SessionOptions, open_session
    from rovnav.testing import free_port
    from rovnav_console.app import create_app
    from rovnav_console.auth import OperatorAuth
    from rovnav_console.bridge import Bridge
    from rovnav_console.server import BackgroundServer

    session = open_session(SessionOptions(mode="client", connect=[zenoh_router]))
    bridge = Bridge(session, "videoray").start()
    server = BackgroundServer(create_app(bridge, OperatorAuth(PASSWORD)), port=free_port()).start()
    pg = open_page(browser, server.url)
    try:
        pg.wait_for_function("document.getElementById('link').textContent === 'live'", timeout=5000)
        assert pg.locator("#banners [data-banner=console]").count() == 0
        server.stop()
        pg.wait_for_selector("#banners [data-banner=console]", timeout=5000)
        assert text(pg, "#banners").startswith("CONSOLE UNREACHABLE")
        pg.wait_for_selector(".panel.gauges.stale")
    finally:
        pg.context.close()
        bridge.close()
        session.close()
