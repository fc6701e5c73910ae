"""Exercises in Chromium at 1280 × 800, as a student meets them (issue 16 §2): open one from the
Examples menu, see it fail, edit until every criterion shows ✓, Submit; an edit of a locked part
is refused in view and the plan stays as it was."""
import json
import pathlib
import time

import pytest

from lib.views.interaction import ViewTransform
from lib.model import Building, Project, Submission, load_document
from lib.views.plan import scene_bounds
from browser_helpers import choose, real_drag, wait_until

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
S1 = ROOT / "examples/exercises/S1_wide_slab.json"
VIEWPORT = {"width": 1280, "height": 800}


@pytest.fixture
def student(browser, voila, app_page_class):
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = ctx.new_page()
    yield app_page_class(page, voila.url)
    ctx.close()


def marks(app_page) -> dict:
    """Each criterion row of the panel: name → True (✓) or False (✗)."""
    return app_page.page.evaluate("""() => Object.fromEntries([...document.querySelectorAll(
        '.archistat-teach-card .archistat-criterion')].filter(r => r.getBoundingClientRect().height > 0)
        .map(r => [r.dataset.name, r.querySelector('.mark').textContent.trim() === '✓']))""")


def start_transform(app_page):
    start = json.loads(S1.read_text())["start"]
    box = app_page.plan_canvas_box()
    return box, ViewTransform.fit(scene_bounds(Building.from_dict(start)), box["width"], box["height"])


def in_view(box) -> bool:
    return box is not None and 0 <= box["y"] and box["y"] + box["height"] <= VIEWPORT["height"] \
        and 0 <= box["x"] and box["x"] + min(box["width"], 200) <= VIEWPORT["width"]


def test_an_exercise_fails_then_passes_after_edits_and_is_submitted(student):
    student.open()
    page = student.page
    top = student.plan_canvas_box()["y"]
    choose(student, "Exercises · Structure: S1 Hold up a wide slab")
    student.wait_status("Opened exercise S1")
    wait_until(lambda: marks(student).get("stable") is False, 20, "the start failing on 'stable'")
    shown = marks(student)
    assert set(shown) == {"stable", "max_added_columns", "boundary", "projections", "rooms", "stairs", "voids",
                          "openings", "materials"}
    assert in_view(page.locator(".archistat-teach-card").bounding_box())
    assert "Score 50 / 100" in page.locator(".archistat-teach-card").inner_text()
    brief = json.loads(S1.read_text())["brief"]
    assert brief[:60] in page.locator(".archistat-teach-card").inner_text()
    assert student.plan_canvas_box()["y"] == top            # the panel floats: the canvas stays put
    # hints, one at a time
    page.get_by_role("button", name="Hint (3)").click()
    student.wait_status("Hint 1 of 3")
    assert page.locator(".archistat-hints li").count() == 1
    # two columns on the line y = 5 m, 6 m apart (the exercise's reference solution)
    page.get_by_role("button", name="Column", exact=True).click()
    box, t = start_transform(student)
    for n, (x_m, y_m) in enumerate(((6.0, 5.0), (12.0, 5.0)), start=1):
        sx, sy = t.to_screen(x_m, y_m)
        t0 = time.monotonic()
        page.mouse.click(box["x"] + sx, box["y"] + sy)
        said = f"{n} column{'s' if n > 1 else ''} added"
        wait_until(lambda: said in page.locator(".archistat-teach-card").inner_text(), 15, f"{said!r} in the panel")
        print(f"criteria redrawn {time.monotonic() - t0:.2f} s after the click")
        assert marks(student)["stable"] is (n == 2)     # one column leaves a span over 8 m
    wait_until(lambda: all(marks(student).values()), 15, "every criterion showing ✓")
    card = page.locator(".archistat-teach-card").inner_text()
    assert "Score 100 / 100" in card and "✗" not in card
    assert "✓" * 9 in page.locator(".archistat-teach-bar").inner_text()
    # Submit on plain Voila: a download, with the author's name from the panel
    page.locator(".archistat-teach-card input[placeholder='your name']").fill("ada")
    page.locator(".archistat-teach-card input[placeholder='your name']").press("Tab")
    with page.expect_download() as info:
        page.get_by_role("button", name="Submit").click()
    assert info.value.suggested_filename == "ada__S1.json"
    sub = load_document(pathlib.Path(info.value.path()).read_bytes())
    assert isinstance(sub, Submission) and sub.exercise == "S1" and sub.author == "ada"
    assert sub.result["passed"] is True and sub.result["score"] == 100
    cols = sorted((c.x, c.y) for c in sub.document.levels[0].columns)
    assert cols == [(6.0, 5.0), (12.0, 5.0)]
    text = student.wait_status("Submitted S1 as ada")
    assert "ada__S1.json is downloading" in text
    assert in_view(page.locator(".archistat-status").bounding_box())


def test_an_edit_of_a_locked_part_is_refused_in_view(student):
    student.open()
    page = student.page
    choose(student, "Exercises · Structure: S1 Hold up a wide slab")
    student.wait_status("Opened exercise S1")
    wait_until(lambda: marks(student).get("boundary") is True, 20, "the panel")
    top = student.plan_canvas_box()["y"]
    box, t = start_transform(student)
    # drag the boundary's east side (x = 18 m) 2 m outwards
    a = t.to_screen(18.0, 2.0)
    b = t.to_screen(20.0, 2.0)
    real_drag(page, (box["x"] + a[0], box["y"] + a[1]), (box["x"] + b[0], box["y"] + b[1]))
    text = student.wait_status("The boundary is fixed in this exercise")
    assert "refused" in text and "stays as it was" in text
    status = page.locator(".archistat-status.error")
    assert status.count() == 1 and in_view(status.bounding_box())
    assert marks(student)["boundary"] is True
    assert student.plan_canvas_box()["y"] == top
    # the plan kept (and kept in the browser) is the start's: Save writes it
    with page.expect_download() as info:
        page.locator("#archistat-save").click()
    saved = load_document(pathlib.Path(info.value.path()).read_bytes())
    assert isinstance(saved, Project)
    assert saved.building.levels[0].boundary == (0.0, 0.0, 18.0, 10.0)


def test_a_reload_and_restore_bring_the_exercise_back_over_the_work(student):
    """The browser keeps the exercise with the work: after a reload (or a lost kernel), Restore
    opens both, and the panel checks the work as it was left."""
    student.open()
    page = student.page
    choose(student, "Exercises · Structure: S1 Hold up a wide slab")
    student.wait_status("Opened exercise S1")
    page.get_by_role("button", name="Column", exact=True).click()
    box, t = start_transform(student)
    sx, sy = t.to_screen(6.0, 5.0)
    page.mouse.click(box["x"] + sx, box["y"] + sy)
    wait_until(lambda: "1 column added" in page.locator(".archistat-teach-card").inner_text(), 15, "the column")
    wait_until(lambda: page.evaluate("""() => Object.entries(localStorage).some(([k, v]) => {
        if (!k.endsWith(':project')) return false;
        const r = JSON.parse(v);
        return r.exercise.includes('"S1"') && JSON.parse(r.parts.building).levels[0].columns.length === 1; })"""),
               20, "the work and its exercise in localStorage")
    page.reload()
    student.wait_drawn()
    assert page.locator(".archistat-teach-card").count() == 0        # a fresh page: no exercise yet
    banner = page.locator(".archistat-banner")
    wait_until(lambda: "Restore the work of" in (banner.inner_text() if banner.count() else ""), 20, "the offer")
    page.locator(".archistat-restore").click()
    text = student.wait_status("exercise S1 goes on where you left it", 30)
    assert "score 50" in text
    wait_until(lambda: "1 column added" in page.locator(".archistat-teach-card").inner_text(), 15,
               "the panel over the restored work")


def test_a_teacher_makes_an_exercise_from_the_plan_and_downloads_it(student):
    """Make an exercise from this: the plan in view is the start, the goals come pre-filled, the
    teacher locks the boundary and writes the brief; the download is an exercise that opens."""
    from lib.model import Exercise
    student.open()
    page = student.page
    choose(student, "Exercises · Make an exercise from this tab…")
    student.wait_status("Make an exercise from the Structure tab")
    card = page.locator(".archistat-teach-card")
    card.locator(".widget-text:has(label:text-is('Id')) input").fill("H1")
    card.locator(".widget-textarea:has(label:text-is('Brief')) textarea").fill("Keep the house standing with one column less.")
    card.locator(".widget-checkbox:has-text('Boundary as given') input").check()
    card.locator(".widget-textarea:has(label:text-is('Brief')) textarea").press("Tab")
    time.sleep(0.5)
    with page.expect_download() as info:
        page.get_by_role("button", name="Make and download").click()
    assert info.value.suggested_filename == "H1.exercise.json"
    ex = load_document(pathlib.Path(info.value.path()).read_bytes())
    house = Building.from_json((ROOT / "examples/buildings/02_house_two_storey.json").read_text())
    assert isinstance(ex, Exercise) and ex.start == house and ex.locked == ("boundary",)
    assert ex.brief == "Keep the house standing with one column less."
    assert ex.goals["stable"] is True and ex.goals["max_added_columns"] == sum(len(lv.columns) for lv in house.levels)
    student.wait_status("Made exercise H1")
