"""A class on JupyterHub (issue 16 §2): two students submit exercise S1 from their own servers into
the class folder, and the teacher sees both in the app's class gallery with their scores, side by
side. The hub is started as `make hub` does (tests/deploy/conftest.py's ``Hub``), with the class
folder and the teacher's name in its environment (deploy/jupyterhub/jupyterhub_config.py passes
both to every user's server)."""
import functools
import json
import os
import pathlib

import pytest

from lib.views.interaction import ViewTransform
from lib.model import Building, Submission
from lib.views.plan import scene_bounds
from tests.browser import browser_helpers
from tests.chromium import CHROMIUM_ARGS, require_chromium
from tests.deploy.conftest import Hub

pytestmark = pytest.mark.browser
# The pages here navigate between the hub and the users' servers: an evaluation that fails mid-way means "not yet".
wait_until = functools.partial(browser_helpers.wait_until, loading=True)
ROOT = pathlib.Path(__file__).resolve().parents[2]
S1 = ROOT / "examples/exercises/S1_wide_slab.json"


@pytest.fixture(scope="module")
def class_hub(tmp_path_factory):
    require_chromium("the class gallery's hub test")
    state = tmp_path_factory.mktemp("hub")
    folder = state / "class"
    saved = {k: os.environ.get(k) for k in ("ARCHISTAT_CLASS_DIR", "ARCHISTAT_TEACHERS")}
    os.environ["ARCHISTAT_CLASS_DIR"] = str(folder)     # the hub's environment, read by its config
    os.environ["ARCHISTAT_TEACHERS"] = "teacher"
    try:
        hub = Hub(state)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    hub.class_dir = folder
    yield hub
    hub.stop()


def log_in_and_open(browser, hub, name):
    ctx, page = hub.log_in(browser, name, accept_downloads=True)
    hub.open_app(page, name)
    return ctx, page


def choose(page, label):
    select = page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    find = "(el, t) => [...el.options].findIndex(o => o.textContent.replace(/\\u00a0/g, ' ') === t)"
    k = wait_until(lambda: select.evaluate(find, label) + 1, 30, f"{label!r} in the menu") - 1
    select.select_option(index=k)


def status(page):
    return page.locator(".archistat-status").inner_text()


def submit_s1(page, columns):
    choose(page, "Exercises · Structure: S1 Hold up a wide slab")
    wait_until(lambda: "Opened exercise S1" in status(page), 30, "the exercise opening")
    if columns:
        start = Building.from_dict(json.loads(S1.read_text())["start"])
        box = page.locator("canvas").first.bounding_box()
        t = ViewTransform.fit(scene_bounds(start), box["width"], box["height"])
        page.get_by_role("button", name="Column", exact=True).click()
        for n, (x, y) in enumerate(columns, start=1):
            sx, sy = t.to_screen(x, y)
            page.mouse.click(box["x"] + sx, box["y"] + sy)
            wait_until(lambda: f"{n} column" in page.locator(".archistat-teach-card").inner_text(), 20,
                       f"column {n} counted")
    assert page.locator(".archistat-teach-card input[placeholder='your name']").is_hidden()   # the hub names the user
    page.get_by_role("button", name="Submit").click()
    return wait_until(lambda: "Submitted S1" in status(page) and status(page), 30, "the submission")


def test_two_students_submit_and_the_teacher_sees_both_side_by_side(class_hub, playwright_session):
    hub = class_hub
    browser = playwright_session.chromium.launch(executable_path=require_chromium("the hub test"),
                                                 args=CHROMIUM_ARGS)
    try:
        ctx_a, ada = log_in_and_open(browser, hub, "ada")
        said = submit_s1(ada, [(6.0, 5.0), (12.0, 5.0)])
        assert "Submitted S1 as ada (score 100, every criterion met): ada__S1.json is in the class folder" in said
        ctx_b, ben = log_in_and_open(browser, hub, "ben")
        said = submit_s1(ben, [])
        assert "Submitted S1 as ben (score 50" in said
        files = sorted(p.name for p in hub.class_dir.glob("*.json"))
        assert files == ["ada__S1.json", "ben__S1.json"]
        assert Submission.from_json((hub.class_dir / "ada__S1.json").read_text()).result["passed"] is True
        # a student's menu has no gallery
        options = ben.evaluate("() => [...document.querySelectorAll('option')].map(o => o.textContent).join('|')")
        assert "Class gallery" not in options
        ctx_t, teacher = log_in_and_open(browser, hub, "teacher")
        choose(teacher, "Exercises · Class gallery (teacher)…")
        card = teacher.locator(".archistat-teach-card")
        wait_until(lambda: "Exercise S1" in card.inner_text(), 30, "the gallery")
        text = card.inner_text()
        assert "2 submissions" in text and text.index("ada") < text.index("ben")   # best first
        compare = teacher.locator(".archistat-compare")
        assert compare.count() == 1
        columns = compare.locator(":scope > div")
        assert columns.count() == 2
        left, right = columns.nth(0).inner_text(), columns.nth(1).inner_text()
        assert "ada" in left and "score 100" in left and "ben" in right and "score 50" in right
        a, b = columns.nth(0).bounding_box(), columns.nth(1).bounding_box()
        assert abs(a["y"] - b["y"]) < 2 and a["x"] + a["width"] <= b["x"] + 1      # side by side
        for ctx in (ctx_a, ctx_b, ctx_t):
            ctx.close()
    finally:
        browser.close()
