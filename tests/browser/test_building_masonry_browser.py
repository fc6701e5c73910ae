"""A building leans (JOURNEYS.md), in Chromium at 1280×800 through Voila: the two-storey house in
Structure, Send to Masonry, and the Masonry tab shows its blocks standing."""
import pathlib
import pytest

from lib.model import Building
from lib.views import plan_lateral as L
from browser_helpers import canvas_ink, wait_until

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
HOUSE = ROOT / "examples/buildings/02_house_two_storey.json"


@pytest.fixture
def small(browser, voila, app_page_class):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    app = app_page_class(page, voila.url).open()
    yield app
    ctx.close()


def test_send_the_house_to_masonry_and_see_it_stand(small):
    app = small
    page = app.page
    made = L.make_assembly(Building.from_json(HOUSE.read_text()), L.WHOLE)
    page.get_by_role("button", name="Masonry", exact=True).click()
    send = page.get_by_role("button", name="Send to Masonry")
    send.wait_for(timeout=10000)
    chosen = page.locator(".widget-dropdown:has(label:text-is('Blocks of')) select")
    assert "Whole building (2 storeys" in chosen.evaluate("s => s.options[s.selectedIndex].text").replace("\xa0", " ")
    send.click()
    # said as it opens, then in the verdict: the assembly is named with what was made
    text = app.wait_status(f"({made.sentence().split(': ', 1)[1]})", timeout_s=20)
    assert made.assembly.name in text
    box = page.locator(".archistat-status").bounding_box()
    assert box["y"] + box["height"] <= 800                      # the message is in view
    assert "lm-mod-current" in page.locator(".lm-TabBar-tab", has_text="Masonry").get_attribute("class")
    # the Masonry tab analyses the blocks and gives its verdict
    info = page.locator(".archistat-masonry-info")
    shown = wait_until(lambda: "stands" in info.inner_text() and info.inner_text(), timeout_s=90,
                       what="the Masonry verdict")
    assert f"{made.n_blocks} blocks on 1 support" in shown and "does not stand" not in shown
    assert made.assembly.name in shown
    verdict = info.locator("span", has_text="stands").bounding_box()
    assert verdict["y"] + verdict["height"] <= 800               # the verdict is in view at 1280×800
    wait_until(lambda: canvas_ink(page) > 500, timeout_s=20, what="the blocks drawn")
    page.screenshot(path=str(ROOT / ".pytest_cache" / "building-masonry-1280.png"))
    # back in Structure, the tab says what it sent, and its plan is the one it had
    page.locator(".lm-TabBar-tab", has_text="Structure").click()
    app.wait_status(f"Sent to Masonry: {made.sentence()}", timeout_s=10)
    assert page.get_by_text("Level 0, the plan: 2 real and 20 wall columns").count() == 1
    assert send.is_visible()
