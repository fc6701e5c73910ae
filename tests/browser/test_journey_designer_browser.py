"""A designer with a room program (Precast), at 1280 x 800 in Chromium: a wall dragged between the
living room and the kitchen moves area between their targets, the message left in view says so,
one Undo brings back the layout and the targets together, and Redo is a button beside Undo."""
import time

import pytest

from browser_helpers import real_drag, wait_until

pytestmark = pytest.mark.browser

# The default two-bedroom flat at 1280 x 800: the inner wall between living and kitchen/storage is
# drawn at x = 957 px, from y = 250 to 445 px (the layout is deterministic: seeded generation).
WALL_PX = (957, 370)


@pytest.fixture
def small(browser, voila):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    page.goto(voila.url)
    page.wait_for_selector("canvas", timeout=60000)
    page.locator(".lm-TabBar-tab", has_text="Precast").click()
    page.get_by_role("button", name="Generate", exact=True).wait_for(timeout=60000)
    wait_until(lambda: "cut panels" in page.locator(".archistat-status").inner_text()
               or "example" in page.locator(".archistat-status").inner_text(), 60, "the flat laid out")
    time.sleep(1.0)
    yield page
    ctx.close()


def _status(page) -> str:
    return page.locator(".archistat-status").inner_text()


def _targets(page) -> list[str]:
    """The Target m² column of the room table (the first number field of each row)."""
    return page.evaluate("""() => [...document.querySelectorAll('.widget-hbox')]
        .filter(r => r.querySelector(':scope > .widget-dropdown') && r.querySelectorAll(':scope input[type=number]').length == 2)
        .map(r => r.querySelectorAll('input[type=number]')[0].value)""")


def test_a_wall_drag_is_one_undo_step_and_says_which_targets_followed(small):
    page = small
    before = _targets(page)
    assert before[:2] == ["22", "9"], before          # living, kitchen
    real_drag(page, WALL_PX, (WALL_PX[0] - 32, WALL_PX[1]))
    text = wait_until(lambda: (lambda t: t if t.startswith("Move wall: done") else "")(_status(page)), 60,
                      "the moved wall optimized")
    moved = _targets(page)
    assert moved[:2] != before[:2]
    # the targets the drag changed are in the message left in view, beside the cut panels
    assert "living 22 →" in text and "kitchen 9 →" in text, text
    page.get_by_role("button", name="Undo", exact=True).click()
    wait_until(lambda: _status(page) == "Undone", 10, "Undone")
    assert wait_until(lambda: _targets(page) == before, 10, "the targets back with the layout")
    redo = page.get_by_role("button", name="Redo", exact=True)
    assert redo.is_enabled()
    redo.click()
    assert wait_until(lambda: _targets(page) == moved, 10, "the moved targets back")
