"""The Masonry tab in Chromium through Voila: examples switched during an analysis, info and plot."""
import time

import pytest

pytestmark = pytest.mark.browser


def _masonry(app_page):
    app_page.open()
    page = app_page.page
    page.locator(".lm-TabBar-tab", has_text="Masonry").click()
    page.wait_for_selector(".archistat-masonry-info", timeout=30000)
    return page


def _example(page, label):
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(label=f"Masonry: {label}")


def _info(page):
    return page.locator(".archistat-masonry-info").inner_text()


def _wait_info(page, *needles, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    text = ""
    while time.monotonic() < deadline:
        text = _info(page)
        if all(n in text for n in needles):
            return text
        time.sleep(0.05)
    raise AssertionError(f"the info panel never showed {needles!r}; it shows {text!r}")


def test_switching_examples_while_the_torus_analyses(app_page):
    """The torus's analysis is cancelled, the arch's starts at once, and the torus's result never shows."""
    page = _masonry(app_page)
    _example(page, "half torus 576")
    _wait_info(page, "576 blocks", "analysing")
    _example(page, "arch 12 voussoirs")
    text = _wait_info(page, "arch", timeout_s=5)
    assert "torus" not in text
    _wait_info(page, "arch", "infeasibility", timeout_s=30)
    time.sleep(3.0)                       # long enough for an uncancelled torus analysis to land
    text = _info(page)
    assert "arch" in text and "torus" not in text and "stands" in text
    assert "still running" not in app_page.status()


def test_info_panel_and_message_follow_the_new_model(app_page):
    page = _masonry(app_page)
    _example(page, "shell")
    _wait_info(page, "shell", "infeasibility")
    page.get_by_role("button", name="Optimize", exact=True).click()
    deadline = time.monotonic() + 90
    message = ""
    while time.monotonic() < deadline:
        message = page.locator(".archistat-masonry-message").inner_text()
        if "stopped after" in message or "stands after" in message:
            break
        time.sleep(0.2)
    assert "stopped after 2 of 10" in message and "1%" in message
    shown = page.locator(".archistat-masonry-y").inner_text()
    assert f"to {shown})" in message                 # "…(27 to 0.151)…", the info's y
    _example(page, "t shape")
    text = _wait_info(page, "T (Fig. 3)", timeout_s=10)
    assert "shell" not in text
    assert "weight before reshaping" not in _wait_info(page, "T (Fig. 3)", "infeasibility", timeout_s=30)
