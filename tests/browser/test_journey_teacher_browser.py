"""A teacher's journey in Chromium at 1280 × 800 (JOURNEYS.md: "A teacher sets an exercise, a class
does it"), served locally with a class folder and the teacher named in ``ARCHISTAT_TEACHERS``, as
the README says the class gallery works without the hub."""
import os
import pathlib
import time

import pytest

from lib.teach import make_submission, shipped, write_submission
from browser_helpers import choose, wait_until

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
VIEWPORT = {"width": 1280, "height": 800}


@pytest.fixture(scope="module")
def teacher_server(chromium, tmp_path_factory):
    """Voila with a class folder holding one submission, the page's user a teacher."""
    from tests.browser.conftest import VoilaServer
    folder = tmp_path_factory.mktemp("class")
    s1 = shipped("S1")
    for who in ("ada", "ben", "cleo", "dan"):     # a gallery longer than its card: it scrolls
        write_submission(make_submission(s1, s1.start, who), folder)
    env = {"ARCHISTAT_CLASS_DIR": str(folder), "ARCHISTAT_TEACHERS": "teacher", "JUPYTERHUB_USER": "teacher"}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)              # the server's environment, read by its kernels
    try:
        server = VoilaServer()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    yield server
    server.stop()


@pytest.fixture
def teacher(browser, teacher_server, app_page_class):
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = ctx.new_page()
    yield app_page_class(page, teacher_server.url).open()
    ctx.close()


def card_scroll(page) -> list:
    """``[scrollTop, scrollHeight, clientHeight]`` of the exercise card on screen."""
    return page.evaluate("""() => [...document.querySelectorAll('.archistat-teach-card')]
        .filter(c => c.getBoundingClientRect().height > 0)
        .map(c => [c.scrollTop, c.scrollHeight, c.clientHeight])[0] || null""")


def test_the_class_gallery_opens_at_its_top_after_the_make_form_was_scrolled(teacher):
    """The teacher scrolls the Make form down to its button, then opens the class gallery: the
    gallery's first lines (the exercise, the grades link) are in view. The card kept the form's
    scroll and opened the gallery 76 px down, its heading out of sight."""
    page = teacher.page
    choose(teacher, "Exercises · Make an exercise from this tab…")
    teacher.wait_status("Make an exercise from the Structure tab")
    make = page.get_by_role("button", name="Make and download")
    make.scroll_into_view_if_needed()
    wait_until(lambda: (card_scroll(page) or [0])[0] > 20, 10, "the form scrolled to its button")
    choose(teacher, "Exercises · Class gallery (teacher)…")
    teacher.wait_status("Class gallery: 4 submissions", timeout_s=30)
    heading = page.locator(".archistat-teach-card").get_by_text("Exercise S1", exact=False).first
    wait_until(lambda: heading.bounding_box() is not None, 10, "the gallery's heading drawn")
    time.sleep(0.5)
    top, height, shown = card_scroll(page)
    assert height > shown and top == 0          # it could scroll, and it opens at its top
    card = page.locator(".archistat-teach-card").first.bounding_box()
    box = heading.bounding_box()
    assert card["y"] <= box["y"] and box["y"] + box["height"] <= min(card["y"] + card["height"], VIEWPORT["height"])
