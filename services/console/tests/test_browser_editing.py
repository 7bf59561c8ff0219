"""Mission editing, progress and uncertainty in the browser: drag, insert, cell edits with the
pilot's rules, undo/redo; distance, ETA, percent done and the pilot's reason; the sigma circle
against the track spacing; fixing the position on the map."""

from __future__ import annotations

import pytest

from rovnav import rpc
from rovnav.errors import RequestError
from rovnav.keys import VehicleKeys

from browser_util import launch, log_in, needs_chromium, open_page, playwright_sync

pytestmark = needs_chromium


@pytest.fixture
def page(console, fake_vehicle):
    url, _ = console
    errors: list[str] = []
    with playwright_sync.sync_playwright() as pw:
        browser = launch(pw)
        context, pg = open_page(browser, url, errors)
        try:
            yield pg
        finally:
            context.close()
            browser.close()
    assert errors == [], errors


def _cells(page) -> list[list[str]]:
    return page.evaluate("""() => [...document.querySelectorAll('#waypoints tbody tr')]
        .map((tr) => [...tr.cells].slice(1, 5).map((td) => td.textContent))""")


def _add(page, box, fx, fy, depth="2") -> tuple[float, float]:
    x, y = box["x"] + box["width"] * fx, box["y"] + box["height"] * fy
    page.mouse.click(x, y)
    page.wait_for_selector("#depth-prompt:not([hidden])")
    page.fill("#wp-depth", depth)
    page.press("#wp-depth", "Enter")
    page.wait_for_selector("#depth-prompt", state="hidden")
    return x, y


def test_drag_insert_edit_undo_redo_then_send(page, fake_vehicle):
    box = page.locator("#map").bounding_box()
    p0 = _add(page, box, 0.3, 0.5)
    p1 = _add(page, box, 0.7, 0.5)
    before = _cells(page)
    assert len(before) == 2 and before[0][0] == before[1][0]  # same northing: a level leg
    # drag waypoint 1 down (south) by 60 px: it moves, the map does not pan, nothing is added
    page.mouse.move(*p1)
    page.mouse.down()
    for k in range(1, 7):
        page.mouse.move(p1[0], p1[1] + 10 * k)
    page.mouse.up()
    moved = _cells(page)
    assert len(moved) == 2 and moved[0] == before[0]
    assert float(moved[1][0]) < float(before[1][0]) - 1.0  # further south
    assert moved[1][1] == before[1][1]
    # the + at the middle of the leg inserts a waypoint there
    mid = ((p0[0] + p1[0]) / 2, (p0[1] + p1[1] + 60) / 2)
    page.mouse.click(*mid)
    three = _cells(page)
    assert len(three) == 3
    assert abs(float(three[1][0]) - (float(moved[0][0]) + float(moved[1][0])) / 2) < 0.2
    # a cell is edited in place; the pilot's rules refuse 70 m
    z = page.locator("#waypoints tbody tr").nth(0).locator("td").nth(3)
    z.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("70")
    page.keyboard.press("Enter")
    page.wait_for_function(
        "document.getElementById('notice').textContent.includes('z_m must be between 0 and 58.5 m')")
    assert "invalid" in z.get_attribute("class")
    z.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("3.5")
    page.keyboard.press("Enter")
    assert _cells(page)[0][2] == "3.5"
    # undo: the depth, then the insertion; redo brings them back
    page.click("#btn-undo")
    assert _cells(page)[0][2] == "2.0"
    page.click("#btn-undo")
    assert len(_cells(page)) == 2
    page.click("#btn-redo")
    page.keyboard.press("Control+y")
    assert len(_cells(page)) == 3 and _cells(page)[0][2] == "3.5"
    # what is sent is what is shown
    log_in(page)
    page.fill("#mission-name", "edited")
    page.click("#btn-send")
    page.wait_for_function("document.getElementById('notice').textContent.includes('sent: 3 waypoints')")
    sent = fake_vehicle.missions[-1]
    assert [round(w["z_m"], 1) for w in sent["waypoints"]] == [3.5, 2.0, 2.0]
    assert [f"{w['x_m']:.1f}" for w in sent["waypoints"]] == [c[0] for c in _cells(page)]


CASES = [
    {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 1},
    {"x_m": 0, "y_m": 0, "z_m": 58.6, "radius_m": 1},
    {"x_m": 0, "y_m": 0, "z_m": -0.1, "radius_m": 1},
    {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 0},
    {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 50.5},
    {"x_m": 0, "y_m": 0, "z_m": 58.5, "radius_m": 50},
]


def test_cell_rules_are_the_pilots(page):
    """The page's waypoint check refuses exactly what the pilot's mission check refuses, with
    the same message up to the value."""
    from rovnav_pilot.mission import Waypoint, _check_waypoint

    got = page.evaluate("""async (cases) => {
        const { checkWaypoint } = await import('/static/editor.js');
        return cases.map((wp, i) => {
            try { checkWaypoint(i, wp); return ''; } catch (e) { return e.message; } });
    }""", CASES)
    for i, (case, message) in enumerate(zip(CASES, got)):
        try:
            _check_waypoint(i, Waypoint(**{k: float(v) for k, v in case.items()}))
            expected = ""
        except RequestError as err:
            expected = str(err)
        assert message.split(", got")[0] == expected.split(", got")[0], (case, message, expected)


def test_progress_distance_eta_percent_and_reason(page, fake_vehicle):
    fake_vehicle.on_mission({"name": "legs", "waypoints": [
        {"x_m": 0, "y_m": 0, "z_m": 1, "radius_m": 1}, {"x_m": 10, "y_m": 0, "z_m": 1, "radius_m": 1},
        {"x_m": 10, "y_m": 10, "z_m": 1, "radius_m": 1}]})
    fake_vehicle.mode = "auto"
    fake_vehicle.state_extra = {"speed_m_s": 0.5}
    fake_vehicle.status_extra = {"waypoint_index": 1, "distance_to_waypoint_m": 4.0,
                                 "reason": "heading for waypoint 1 on the thesis law"}
    # status and state arrive separately: the ETA needs the state's speed as well
    page.wait_for_function("document.getElementById('mission-progress').dataset.done === '30'"
                           " && document.getElementById('mission-progress').textContent.includes('ETA 0:')")
    text = page.text_content("#mission-progress")
    # 20 m of legs; 4 m to waypoint 1 then 10 m: 14 m left at 0.5 m/s = 28 s, 30 % done
    assert "4.0 m to it" in text and "14 m left" in text and "ETA 0:28" in text and "30 % done" in text
    assert page.text_content("#pilot-reason") == "pilot: heading for waypoint 1 on the thesis law"
    assert page.is_visible("#pilot-reason")


def test_sigma_against_track_spacing_and_fix_position_here(page, fake_vehicle, session_factory):
    fixes: list[dict] = []

    def on_position(req):
        if req is not None:
            fixes.append(req)
        return {}

    key = VehicleKeys("videoray").rpc("estimator", "position")
    q = rpc.serve(session_factory(), key, on_position)
    try:
        fake_vehicle.on_mission({"name": "mower", "waypoints": [
            {"x_m": x, "y_m": y, "z_m": 1, "radius_m": 0.5} for x, y in ((0, 0), (20, 0), (20, 2), (0, 2))]})
        fake_vehicle.state_extra = {"position_sigma_m": 0.3}  # spacing 2 m: well within
        page.wait_for_function("document.getElementById('map').dataset.sigmaLevel === 'good'")
        fake_vehicle.state_extra = {"position_sigma_m": 0.8}
        page.wait_for_function("document.getElementById('map').dataset.sigmaLevel === 'fair'")
        fake_vehicle.state_extra = {"position_sigma_m": 47.0}  # beyond: red ring, no tint
        page.wait_for_function("document.getElementById('map').dataset.sigmaLevel === 'poor'")
        corner = page.evaluate("""() => { const c = document.getElementById('map');
            return Array.from(c.getContext('2d').getImageData(5, 5, 1, 1).data); }""")
        assert corner[:3] == [255, 255, 255]  # the map's corner is not tinted
        log_in(page)
        box = page.locator("#map").bounding_box()
        page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2, button="right")
        page.wait_for_selector("#fix-prompt:not([hidden])")
        page.fill("#fix-sigma", "2.5")
        page.click("#fix-form button[type=submit]")
        page.wait_for_function("document.getElementById('notice').textContent.includes('position fixed')")
        (fix,) = fixes
        assert fix["sigma_m"] == 2.5 and set(fix) == {"x_m", "y_m", "sigma_m"}
        assert page.locator("#waypoints tbody tr").count() == 0  # a fix adds no waypoint
    finally:
        q.undeclare()
