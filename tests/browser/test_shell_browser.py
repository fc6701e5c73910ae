"""The shell in Chromium at 1280 × 800 (a projector, a laptop): messages in view and per tab,
the project file through Save and Open, restore after a reload or a lost kernel, and a newer
background job that cancels the older one."""
import json
import pathlib
import time

import pytest

from lib.model import Assembly, Building, IrregularDocument, Program, Project, load_document
from browser_helpers import wait_until

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
VIEWPORT = {"width": 1280, "height": 800}

VISIBLE_TAB_TEXT = """() => {
  const panels = [...document.querySelectorAll('.widget-tab-contents > *, .lm-TabPanel-stackedPanel > *')]
    .filter(el => el.getBoundingClientRect().height > 0);
  const out = [];
  for (const p of panels) {
    out.push(p.innerText);
    for (const i of p.querySelectorAll('input')) out.push(i.value);
    for (const o of p.querySelectorAll('option')) out.push(o.textContent);
  }
  return out.join('\\n');
}"""


@pytest.fixture
def shell(browser, voila, app_page_class):
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = ctx.new_page()
    yield app_page_class(page, voila.url)
    ctx.close()


def choose_file(app_page, name: str, data: bytes, scroll: bool = True) -> None:
    """Open a file with the header's Open; ``scroll=False`` clicks it without scrolling the page."""
    page = app_page.page
    with page.expect_file_chooser() as chooser:
        if scroll:
            page.locator(".jupyter-widgets.widget-upload").first.click()
        else:
            page.evaluate("() => document.querySelector('.jupyter-widgets.widget-upload').click()")
    chooser.value.set_files(files=[{"name": name, "mimeType": "application/json", "buffer": data}])


SCROLLED = """() => Math.max(...[...document.querySelectorAll('*')].map(e => e.scrollTop))"""


def click_tab(app_page, title: str) -> None:
    app_page.page.locator(".lm-TabBar-tab", has_text=title).first.click()




def in_viewport(box) -> bool:
    return box is not None and box["y"] >= 0 and box["y"] + box["height"] <= VIEWPORT["height"] \
        and box["x"] >= 0 and box["x"] + min(box["width"], 200) <= VIEWPORT["width"]


def test_a_refused_open_is_said_in_view_in_plain_words(shell):
    shell.open()
    d = json.loads((EX / "buildings/02_house_two_storey.json").read_text())
    d["levels"][0]["rooms"][1]["rect"] = [5, 0, 1, 4]
    choose_file(shell, "student.json", json.dumps(d).encode())
    text = shell.wait_status("student.json")
    status = shell.page.locator(".archistat-status.error")
    assert status.count() == 1 and in_viewport(status.bounding_box()), status.bounding_box()
    assert shell.page.evaluate("() => window.scrollY") == 0
    assert "nothing was changed" in text and "levels[" not in text and "rooms[" not in text
    assert f"room {d['levels'][0]['rooms'][1]['id']}" in text
    levels = shell.page.locator(".widget-dropdown:has(label:text-is('Level')) option")
    assert levels.count() == 2  # still the two-storey house
    # scrolled down a tab taller than the window (Precast: the room list, the graph, the info
    # under the plan), a refused Open there is still said in view
    click_tab(shell, "Precast")
    shell.page.get_by_text("Keep the outline").first.wait_for(timeout=60000)
    shell.page.mouse.move(1255, 700)          # the margin beside the plan: the wheel scrolls the page
    shell.page.mouse.wheel(0, 600)
    wait_until(lambda: shell.page.evaluate(SCROLLED) > 100, 10, "the page scrolling")
    choose_file(shell, "again.json", b"{oops", scroll=False)
    shell.wait_status("again.json")
    assert shell.page.evaluate(SCROLLED) > 100
    assert in_viewport(shell.page.locator(".archistat-status.error").bounding_box())
    # the button reads "Open": the upload counter ("Open (0)") is drawn at size 0 and the label by CSS
    shown = shell.page.locator(".jupyter-widgets.widget-upload").first.evaluate(
        "el => [getComputedStyle(el).fontSize, getComputedStyle(el, '::after').content]")
    assert shown == ["0px", '"Open"']


def test_messages_belong_to_their_tab(shell):
    shell.open()
    choose_file(shell, "broken.json", b'{"schema": 1, "levels": [NaN')
    shell.wait_status("broken.json")
    click_tab(shell, "Precast")
    wait_until(lambda: "broken.json" not in shell.status(), 20, "the Structure error leaving the Precast tab")
    click_tab(shell, "Structure")
    assert "broken.json" in shell.wait_status("broken.json", 10)
    choose_file(shell, "house.json", (EX / "buildings/01_house_one_storey.json").read_bytes())
    shell.wait_status("Opened house.json")
    assert shell.page.locator(".archistat-status.error").count() == 0   # the success cleared the error


def full_project() -> Project:
    program_i = Program.from_json((EX / "irregular/01_program_I.json").read_text())
    return Project(building=Building.from_json((EX / "buildings/03_block_four_storey.json").read_text()),
                   program=Program.from_json((EX / "programs/04_office_floor.json").read_text()),
                   assembly=Assembly.from_json((EX / "assemblies/02_arch_12_voussoirs.json").read_text()),
                   irregular=IrregularDocument(program_i))


def test_project_open_fills_every_tab_and_save_writes_them_back(shell):
    shell.open()
    project = full_project()
    choose_file(shell, "class.archistat.json", project.to_json().encode())
    shell.wait_status("Opened class.archistat.json", 60)
    page = shell.page
    levels = page.locator(".widget-dropdown:has(label:text-is('Level')) option")
    wait_until(lambda: levels.count() == 4, 20, "four levels in the Structure tab")
    for title, needle in (("Precast", "open_office"), ("Masonry", "arch of 12 voussoirs"), ("Irregular", "MBedroom")):
        click_tab(shell, title)
        wait_until(lambda: needle in page.evaluate(VISIBLE_TAB_TEXT), 60, f"{needle!r} in the {title} tab")
    with page.expect_download() as info:
        page.locator("#archistat-save").click()
    saved = load_document(pathlib.Path(info.value.path()).read_bytes())
    assert isinstance(saved, Project)
    assert saved.building == project.building and saved.assembly == project.assembly
    assert saved.program == project.program and saved.irregular.program == project.irregular.program
    assert info.value.suggested_filename.endswith(".json")


def test_the_work_is_offered_back_after_a_reload(shell):
    shell.open()
    page = shell.page
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(label="Structure: house one storey")
    shell.wait_status("Opened example")
    levels = page.locator(".widget-dropdown:has(label:text-is('Level')) option")
    wait_until(lambda: levels.count() == 1, 20, "the one-storey house")
    wait_until(lambda: page.evaluate("""() => Object.entries(localStorage).some(([k, v]) =>
        k.endsWith(':project') && JSON.parse(v).edited)"""), 20, "the edited project in localStorage")
    page.reload()
    shell.wait_drawn()
    banner = page.locator(".archistat-banner")
    wait_until(lambda: "Restore the work of" in (banner.inner_text() if banner.count() else ""), 20, "the offer")
    assert in_viewport(banner.bounding_box())
    assert levels.count() == 2   # a fresh page shows the default two-storey house until Restore
    page.locator(".archistat-restore").click()
    wait_until(lambda: levels.count() == 1, 20, "the restored one-storey house")
    shell.wait_status("kept in this browser")
    assert banner.is_hidden()


def canvas_top(app_page) -> float:
    return app_page.plan_canvas_box()["y"]


def test_a_long_message_does_not_move_the_canvas(shell):
    """Issue 20 #2: the canvas stood at y = 196 px under a one-line message and 216-256 px under
    longer ones, so the next click landed off. The message line has one height; a long message
    shows its first line and opens over the page while pointed at."""
    shell.open()
    page = shell.page
    top = canvas_top(shell)
    d = json.loads((EX / "buildings/02_house_two_storey.json").read_text())
    d["levels"][0]["rooms"][1]["rect"] = [5, 0, 1, 4]
    long_name = "a_student_plan_with_a_name_long_enough_to_need_more_than_one_line_" * 3 + ".json"
    choose_file(shell, long_name, json.dumps(d).encode())
    text = shell.wait_status("nothing was changed")
    assert long_name in text
    status = page.locator(".archistat-status")
    # about 7 px a character at 14 px: well over the 1250 px of the line, so it needs more than one
    assert len(text) > 300, "the message fits one line: not a test"
    assert canvas_top(shell) == top
    assert status.evaluate("el => el.scrollWidth > el.clientWidth + 100")   # shown as one line, cut
    status.hover()
    wait_until(lambda: status.bounding_box()["height"] > 50, 5, "the long message opening while pointed at")
    assert canvas_top(shell) == top               # it opens over the page, not into it
    page.mouse.move(640, 780)
    choose_file(shell, "house.json", (EX / "buildings/01_house_one_storey.json").read_bytes())
    shell.wait_status("Opened house.json")
    assert canvas_top(shell) == top
    # nor do Export's links in the header (they made it 2 px taller)
    page.get_by_role("button", name="Export").click()
    shell.wait_status("Export ready", 30)
    assert canvas_top(shell) == top


def boxes_overlap(a, b) -> bool:
    return not (a["x"] + a["width"] <= b["x"] or b["x"] + b["width"] <= a["x"]
                or a["y"] + a["height"] <= b["y"] or b["y"] + b["height"] <= a["y"])


def test_the_restore_offer_covers_no_control(shell):
    """Issue 20 #13: the Restore banner lay over Examples and Export."""
    shell.open()
    page = shell.page
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
        label="Structure: house one storey")
    shell.wait_status("Opened example")
    wait_until(lambda: page.evaluate("""() => Object.entries(localStorage).some(([k, v]) =>
        k.endsWith(':project') && JSON.parse(v).edited)"""), 20, "the edited project in localStorage")
    page.reload()
    shell.wait_drawn()
    top = canvas_top(shell)
    banner = page.locator(".archistat-banner")
    wait_until(lambda: "Restore the work of" in (banner.inner_text() if banner.count() else ""), 20, "the offer")
    box = banner.bounding_box()
    assert in_viewport(box)
    controls = [page.get_by_role("button", name="New"), page.locator(".jupyter-widgets.widget-upload").first,
                page.locator("#archistat-save"), page.locator(".widget-dropdown:has(label:text-is('Examples'))"),
                page.get_by_role("button", name="Export"), page.locator(".lm-TabBar-tab").first,
                page.locator("canvas").first]
    for control in controls:
        assert not boxes_overlap(box, control.bounding_box()), control
    assert canvas_top(shell) == top               # and it moved nothing
    page.locator(".archistat-discard").click()
    assert banner.is_hidden()


def test_the_examples_menu_shows_the_example_in_view_and_save_says_what_it_wrote(shell):
    """Issue 20 #13: the Examples menu was blank while the page said "Showing the example
    Two-storey house", and Save gave no message."""
    shell.open()
    page = shell.page
    select = page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    shown = lambda: select.evaluate("el => el.selectedIndex >= 0 ? el.options[el.selectedIndex].textContent : ''")
    assert "Showing the example Two-storey house" in shell.status()
    assert shown().replace("\u00a0", " ") == "Structure: house two storey"
    with page.expect_download() as info:
        page.locator("#archistat-save").click()
    text = shell.wait_status("Saved ")
    assert f"Saved {info.value.suggested_filename} (plan)" in text
    # an edit that makes the plan differ from the example: the menu says so
    page.get_by_role("button", name="Add level").click()
    wait_until(lambda: shown().replace("\u00a0", " ") == "Structure: house two storey (edited)", 15,
               "the menu saying the example was edited")


def test_a_lost_kernel_is_said_over_the_page_with_reload_and_download(shell, voila):
    """Issue 20 #12: after the kernel was killed (SIGKILL, as the out-of-memory killer does) the
    page showed broken widgets and the last message for 15 s and more. Now within seconds a
    notice lies over the page, Download gives the last copy kept and Reload offers it back."""
    import os
    import signal
    shell.open()
    page = shell.page
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
        label="Structure: house one storey")              # an edit, kept in the browser
    shell.wait_status("Opened example")
    wait_until(lambda: page.evaluate("""() => Object.entries(localStorage).some(([k, v]) =>
        k.endsWith(':project') && JSON.parse(v).edited && JSON.parse(v).parts.building.includes('One-storey'))"""),
        20, "the edited project in localStorage")
    kernel_id = page.evaluate("() => JSON.parse(document.getElementById('jupyter-config-data').textContent).kernelId")
    pids = voila.kernel_pids(kernel_id)
    assert pids
    os.kill(pids[0], signal.SIGKILL)
    t0 = time.monotonic()
    notice = page.locator(".archistat-lost")
    wait_until(lambda: notice.count() and notice.is_visible(), 10, "the lost-kernel notice")
    seconds = time.monotonic() - t0
    text = notice.inner_text()
    assert ("The app's server process stopped. Your work is kept in this browser: Reload to go on, "
            "or Download it") in text, text
    print(f"notice shown {seconds:.1f} s after SIGKILL")
    box = shell.plan_canvas_box()
    centre = page.evaluate(f"""() => !!document.elementFromPoint({box['x'] + box['width'] / 2},
        {box['y'] + box['height'] / 2}).closest('.archistat-lost')""")
    assert centre, "the broken widgets are not behind the notice"
    with page.expect_download() as info:
        page.get_by_role("button", name="Download").click()
    saved = load_document(pathlib.Path(info.value.path()).read_bytes())
    assert isinstance(saved, Project)
    assert saved.building == Building.from_json((EX / "buildings/01_house_one_storey.json").read_text())
    page.get_by_role("button", name="Reload").click()
    shell.wait_drawn()
    banner = page.locator(".archistat-banner")
    wait_until(lambda: "Restore the work of" in (banner.inner_text() if banner.count() else ""), 20,
               "the offer after the reload")
    assert page.locator(".archistat-lost").count() == 0 or page.locator(".archistat-lost").is_hidden()


def test_a_newer_example_cancels_a_running_analysis(shell):
    """The 576-block torus takes seconds to analyse; choosing the arch meanwhile replaces it at once."""
    shell.open()
    page = shell.page
    click_tab(shell, "Masonry")
    wait_until(lambda: "Masonry: half torus 576" in page.evaluate(
        "() => [...document.querySelectorAll('option')].map(o => o.textContent.replace(/\u00a0/g, ' ')).join('|')"), 30, "Masonry examples")
    select = page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    select.select_option(label="Masonry: half torus 576")
    cancel = page.get_by_role("button", name="Cancel")
    wait_until(lambda: any(cancel.nth(k).is_visible() for k in range(cancel.count())), 30, "the torus analysis running")
    select.select_option(label="Masonry: arch 12 voussoirs")
    seen = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        seen.append(shell.status())
        text = page.evaluate(VISIBLE_TAB_TEXT)
        if "arch of 12 voussoirs" in text and "stands" in text:
            break
        time.sleep(0.1)
    else:
        raise AssertionError(f"the arch's analysis was never shown; messages: {seen[-3:]}")
    assert not [s for s in seen if "another computation" in s or "failed" in s], seen
    time.sleep(1.0)   # the torus run, cancelled, must not overwrite the arch afterwards
    assert "half torus" not in page.evaluate(VISIBLE_TAB_TEXT).split("infeasibility")[0]


def test_export_gives_dxf_and_ifc_of_the_plan(shell):
    """Export's files for CAD and BIM are made on click and arrive as downloads (a Blob made by the
    page from the kernel's bytes)."""
    shell.open()
    page = shell.page
    page.get_by_role("button", name="Export").click()
    shell.wait_status("Export ready", 30)
    files = {}
    for label in ("DXF", "IFC"):
        with page.expect_download(timeout=60_000) as info:
            page.locator(f".archistat-export-{label.lower()}").click()
        files[label] = pathlib.Path(info.value.path()).read_bytes()
        assert info.value.suggested_filename.endswith("." + label.lower())
    import io
    import ezdxf
    doc = ezdxf.read(io.StringIO(files["DXF"].decode("utf-8")))
    rooms = [e for e in doc.entitydb.values() if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "ROOMS"]
    house = Building.from_json((EX / "buildings/02_house_two_storey.json").read_text())
    assert len(rooms) == sum(len(lv.rooms) for lv in house.levels)   # one closed polyline per room
    assert files["IFC"].startswith(b"ISO-10303-21;")


def test_the_wheel_over_a_focused_number_field_does_not_change_it(shell):
    """Issue 20 #13: the wheel over a focused number field changed a width from 11 to 11.1."""
    shell.open()
    page = shell.page
    click_tab(shell, "Precast")
    width = shell.field("Width m")
    width.wait_for(timeout=60_000)
    before = width.input_value()
    width.click()
    assert width.evaluate("el => el === document.activeElement && el.type === 'number'")
    box = width.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    for _ in range(3):
        page.mouse.wheel(0, -100)
        time.sleep(0.1)
    time.sleep(0.5)
    assert width.input_value() == before
