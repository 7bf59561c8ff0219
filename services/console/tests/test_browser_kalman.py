"""The Kalman panel against the real estimator's parameter handling: Apply of q_diag works with
the list fields read back as they are (position_sigma_growth is two numbers)."""

from __future__ import annotations

import json

import pytest

from rovnav import rpc
from rovnav.keys import VehicleKeys

from browser_util import launch, log_in, needs_chromium, open_page, playwright_sync

pytestmark = needs_chromium


@pytest.fixture
def estimator_params(session_factory):
    """``estimator/params`` served by the estimator's own service code."""
    from rovnav_estimator.core import Estimator
    from rovnav_estimator.params import EstimatorParams
    from rovnav_estimator.service import EstimatorService

    service = EstimatorService(Estimator(EstimatorParams()), lambda state: None)
    q = rpc.serve(session_factory(), VehicleKeys("videoray").rpc("estimator", "params"),
                  service.handle_params)
    yield service
    q.undeclare()


def test_apply_q_diag_with_the_values_read_back(console, estimator_params):
    url, _ = console
    errors: list[str] = []
    with playwright_sync.sync_playwright() as pw:
        browser = launch(pw)
        context, page = open_page(browser, url, errors)
        try:
            log_in(page)
            page.click("#btn-params-read")
            page.wait_for_function(
                "document.getElementById('p-position_sigma_growth').value.includes(',')")
            # the click's reply must be in before typing: a late one would overwrite the field
            page.wait_for_function(
                "document.getElementById('notice').textContent.includes('estimator params read')")
            assert page.input_value("#p-position_sigma_growth") == "0.2, 0.05"
            page.fill("#p-q_diag", "0.0002")
            page.click("#params-form button[type=submit]")
            # 'estimator params read' is still shown until the Apply reply replaces it
            page.wait_for_function(
                "document.getElementById('notice').textContent.includes('estimator params applied')"
                " || document.getElementById('notice').className === 'error'")
            notice = page.text_content("#notice")
            assert page.get_attribute("#notice", "class") == "ok", notice
            params = estimator_params.estimator.params
            assert params.q_diag == [0.0002] * 6
            assert params.position_sigma_growth == [0.2, 0.05]  # sent back unchanged, as a list
            shown = json.loads(notice.split("applied: ", 1)[1])
            assert shown["q_diag"] == [0.0002] * 6
            # a wrong count is refused in the page, before anything is sent
            page.fill("#p-position_sigma_growth", "0.3")
            page.click("#params-form button[type=submit]")
            page.wait_for_function("document.getElementById('notice').textContent.includes('give 2')")
            assert estimator_params.estimator.params.position_sigma_growth == [0.2, 0.05]
        finally:
            context.close()
            browser.close()
    assert errors == [], errors
