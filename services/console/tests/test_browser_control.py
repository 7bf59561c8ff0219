"""One pilot in control, in the browser: two operators and a watcher on one console."""

from __future__ import annotations

from browser_util import launch, log_in, needs_chromium, open_page, playwright_sync

pytestmark = needs_chromium


def _holder_is(page, who: str) -> None:
    page.wait_for_selector(f"#control[data-holder='{who}']", timeout=10000)


def test_take_control_handover_is_announced_and_only_the_holder_commands(console, fake_vehicle):
    url, _ = console
    errors: list[str] = []
    with playwright_sync.sync_playwright() as pw:
        browser = launch(pw)
        ca, a = open_page(browser, url, errors)
        cb, b = open_page(browser, url, errors)
        cw, watcher = open_page(browser, url, errors)
        try:
            for pg in (a, b, watcher):
                _holder_is(pg, "nobody")
            assert watcher.is_hidden("#btn-take")  # watching needs no login, taking does
            log_in(a)
            log_in(b)
            a.click("#btn-take")
            _holder_is(a, "you")
            _holder_is(b, "other")
            _holder_is(watcher, "other")
            assert "operator at" in watcher.text_content("#control")
            b.wait_for_selector("#control-banner:not([hidden])")
            assert "took control" in b.text_content("#control-banner")
            # the holder commands, the other operator is refused with who holds it
            a.click("button[data-mode='hold']")
            a.wait_for_function("document.getElementById('notice').textContent.includes('mode hold: ok')")
            b.click("button[data-mode='auto']")
            b.wait_for_function("document.getElementById('notice').textContent.includes('in control')")
            assert fake_vehicle.modes == ["hold"]
            # a handover: b takes it, a is told in a banner
            b.click("#btn-take")
            _holder_is(b, "you")
            _holder_is(a, "other")
            a.wait_for_function(
                "document.getElementById('control-banner').textContent.includes('taken from you')")
            assert a.get_attribute("#control-banner", "class") == "banner error"
            watcher.wait_for_function(
                "document.getElementById('control-banner').textContent.includes('passed from')")
            b.click("button[data-mode='idle']")
            b.wait_for_function("document.getElementById('notice').textContent.includes('mode idle: ok')")
            assert fake_vehicle.modes == ["hold", "idle"]
            b.click("#btn-release")
            for pg in (a, b, watcher):
                _holder_is(pg, "nobody")
        finally:
            for c in (ca, cb, cw):
                c.close()
            browser.close()
    assert errors == [], errors
