"""Recording from the console: the optional recorder shown as optional while absent; start and
stop (operator only) with the file name and size, against the real recorder service."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from rovnav.testing import wait_for
from rovnav_recorder.mcapfile import read_recording

from browser_util import launch, log_in, needs_chromium, open_page, playwright_sync

pytestmark = needs_chromium


def _health_of(page, service: str) -> tuple[str, str]:
    return page.evaluate("""(name) => {
        const row = [...document.querySelectorAll('#health tr')].find((r) => r.cells[0].textContent === name);
        return row ? [row.cells[1].className, row.cells[1].textContent] : null; }""", service)


@pytest.mark.timeout(120)
def test_recording_start_stop_from_the_console(console, fake_vehicle, zenoh_router, tmp_path):
    url, _ = console
    errors: list[str] = []
    path = tmp_path / "dive.mcap"
    with playwright_sync.sync_playwright() as pw:
        browser = launch(pw)
        ctx, page = open_page(browser, url, errors)
        proc = None
        try:
            page.wait_for_function("document.querySelectorAll('#health tr').length > 3")
            assert _health_of(page, "recorder") == ["optional", "not running (optional)"]
            page.wait_for_function("document.getElementById('rec-status').textContent.includes('optional')")
            proc = subprocess.Popen([sys.executable, "-m", "rovnav_recorder", str(path), "--paused",
                                     "--connect", zenoh_router], stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL)
            page.wait_for_selector("#rec-status[data-state='stopped']", timeout=30000)
            assert _health_of(page, "recorder") == ["alive", "alive"]
            assert page.is_hidden("#btn-rec-start")  # watching: no recording control
            log_in(page)
            page.wait_for_selector("#btn-rec-start:not([hidden])", timeout=5000)
            page.click("#btn-rec-start")
            page.wait_for_selector("#rec-status[data-state='recording']")
            assert str(path) in page.text_content("#rec-status")
            page.wait_for_timeout(1500)  # some samples of the fake vehicle (50 Hz) are written
            page.click("#btn-rec-stop")
            page.wait_for_selector("#rec-status[data-state='stopped']")
            text = page.text_content("#rec-status")
            assert text.startswith("stopped: ") and str(path) in text
            size = path.stat().st_size
            assert 1024 <= size < 2**20 and text.endswith(f"({size / 1024:.1f} KiB)"), (size, text)
            assert sum(1 for s in read_recording(path) if s.key.endswith("estimator/state")) > 5
            proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=10) == 0
            page.wait_for_selector("#rec-status[data-state='absent']", timeout=15000)
            assert wait_for(lambda: _health_of(page, "recorder")[0] == "optional")
        finally:
            if proc is not None and proc.poll() is None:
                proc.kill()
            ctx.close()
            browser.close()
    assert errors == [], errors
