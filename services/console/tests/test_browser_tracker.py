"""The overhead tracker in the console (headless chromium): the annotated overhead view, the
tracked position, the calibration points with their reprojection error, and the tracked track
on the map. The tracker is the real service on the simulator's rendered tank view."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest

playwright_sync = pytest.importorskip("playwright.sync_api")
pytest.importorskip("rovnav_tracker")
pytest.importorskip("rovnav_sim.camera.overhead")

from rovnav.service import ServiceShell  # noqa: E402
from rovnav.session import SessionOptions  # noqa: E402
from rovnav_sim.camera.overhead import OverheadRenderer  # noqa: E402
from rovnav_tracker.calibration import load_calibration  # noqa: E402
from rovnav_tracker.config import TrackerConfig  # noqa: E402
from rovnav_tracker.core import PositionTracker  # noqa: E402
from rovnav_tracker.service import TrackerService  # noqa: E402


CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian chromium")]


@pytest.fixture
def page(console, tracker_service):
    url, _ = console
    with playwright_sync.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        pg = browser.new_context(viewport={"width": 1500, "height": 1000}).new_page()
        errors: list[str] = []
        pg.on("pageerror", lambda err: errors.append(str(err)))
        pg.goto(url)
        yield pg
        browser.close()
    assert errors == [], errors


class CircleCamera:
    """The simulated tank with the vehicle going round a 0.8 m circle, ~20 frames a second."""

    description = "simulated overhead camera"

    def __init__(self) -> None:
        self.renderer = OverheadRenderer()
        self.k = 0

    def open(self) -> None:
        pass

    def read(self):
        time.sleep(0.05)
        self.k += 1
        a = 0.05 * self.k
        return self.renderer.render({"x_m": 0.8 * math.cos(a), "y_m": 0.8 * math.sin(a),
                                     "yaw_rad": a + math.pi / 2})

    def close(self) -> None:
        pass


@pytest.fixture
def tracker_service(session_factory):
    shell = ServiceShell("tracker", SessionOptions(), session=session_factory())
    shell.announce()
    cfg = TrackerConfig(calibration="sim-overhead", frames_rate_hz=5.0)
    service = TrackerService(shell, cfg, PositionTracker(load_calibration("sim-overhead")),
                             source=CircleCamera()).start()
    yield service
    service.stop()
    shell.close()


def test_overhead_view_position_calibration_and_track_on_the_map(page):
    page.wait_for_selector("#tracker-panel:not([hidden])", timeout=10000)
    page.wait_for_function("Number(document.getElementById('overhead').dataset.frames || 0) >= 2",
                           timeout=10000)
    assert page.evaluate("document.getElementById('overhead').naturalWidth") == 720
    page.wait_for_function("document.getElementById('tracker-calibration').dataset.points === '4'",
                           timeout=10000)
    calib = page.text_content("#tracker-calibration")
    assert "4 points, reprojection" in calib and "cm RMS" in calib
    assert "(-1.25, -1.25) m" in calib  # the first marker, south-west of the tank
    info = page.text_content("#tracker-info")
    assert page.get_attribute("#tracker-info", "data-valid") == "true"
    x = float(info.split("x ")[1].split(" m N")[0])
    y = float(info.split("y ")[1].split(" m E")[0])
    assert abs(math.hypot(x, y) - 0.8) < 0.05  # on the circle the vehicle drives
    page.wait_for_function("Number(document.getElementById('map').dataset.tracked || 0) >= 5",
                           timeout=10000)
    assert "tracker" in page.text_content("#health")
