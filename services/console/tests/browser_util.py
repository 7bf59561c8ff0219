"""Shared pieces of the browser tests: chromium, a page per context, logging in."""

from __future__ import annotations

from pathlib import Path

import pytest

playwright_sync = pytest.importorskip("playwright.sync_api")

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]
PASSWORD = "test-operator-pw"
needs_chromium = [pytest.mark.browser,
                  pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian chromium")]


def launch(pw):
    return pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)


def open_page(browser, url: str, errors: list[str], width: int = 1500, height: int = 1000):
    context = browser.new_context(viewport={"width": width, "height": height})
    page = context.new_page()
    page.on("pageerror", lambda err: errors.append(str(err)))
    page.goto(url)
    return context, page


def log_in(page) -> None:
    page.fill("#password", PASSWORD)
    page.click("#login-form button")
    page.wait_for_selector("#operator:not([hidden])")
