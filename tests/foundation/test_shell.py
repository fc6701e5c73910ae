"""The app shell without a browser: project routing, per-tab messages, runner cancellation,
the storage widget's messages, lazy tabs and refusals in plain words."""
import json
import os
import pathlib
import sys
import threading
import time

import pytest

from lib.model import Assembly, Building, Program, Project, load_document
from lib.widgets.app import App, describe_place
from lib.widgets.page import BackgroundRunner, FakeApp, Page, stop_reason

ROOT = pathlib.Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
import datetime
NOW = datetime.datetime(2026, 12, 15, tzinfo=datetime.timezone.utc)


def upload(app, name, data):
    app.upload.value = ({"name": name, "type": "application/json", "size": len(data), "content": memoryview(data),
                         "last_modified": NOW},)


def full_project_text() -> str:
    return Project(building=Building.from_json((EX / "buildings/03_block_four_storey.json").read_text()),
                   program=Program.from_json((EX / "programs/02_two_bedroom_flat.json").read_text()),
                   assembly=Assembly.from_json((EX / "assemblies/02_arch_12_voussoirs.json").read_text())).to_json()


@pytest.fixture(scope="module")
def app():
    a = App()
    yield a
    a.wait(120)


# ---- lazy tabs ---------------------------------------------------------------------------------
def test_only_the_first_tab_is_built_at_start():
    code = ("import sys; from lib.widgets.app import App; a = App(); "
            "print(len(a.pages), "
            "[m for m in ('cv2', 'cvxpy', 'osqp', 'scipy.optimize', 'lib.solvers.masonry', 'lib.solvers.precast', "
            "'lib.solvers.irregular') if m in sys.modules])")
    import subprocess
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[0] == "1 []"


def test_the_first_page_opens_only_the_widget_models_it_shows():
    """Every widget model is a message through the server at page load: the Structure tab opens
    with its side panels, property fields and the other tabs' progress rows not yet built (293
    models before, 146 now), and every model it opens is on screen."""
    code = ("import ipywidgets as W; from ipywidgets.widgets.widget import _instances as models; "
            "from lib.widgets.app import App; a = App(); seen = set()\n"
            "def walk(w):\n"
            "    if isinstance(w, W.Widget) and w.model_id not in seen:\n"
            "        seen.add(w.model_id)\n"
            "        for k in w.keys:\n"
            "            v = getattr(w, k, None)\n"
            "            for u in (v if isinstance(v, (list, tuple)) else [v]): walk(u)\n"
            "walk(a.widget); walk(a.storage); print(len(models), len(seen))")
    import subprocess
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    opened, shown = map(int, out.stdout.split())
    assert opened <= 160 and opened == shown


def test_a_tab_is_built_when_first_shown(app):
    assert [t.title for t in app.tools] == ["Structure", "Precast", "Masonry", "Irregular"]
    app.tabs.selected_index = 1
    assert app.is_built(1) and app.slots[1].children == (app.page(1).widget,)
    app.tabs.selected_index = 0


# ---- Open and Save: the project ------------------------------------------------------------------
def test_a_project_opens_every_part_in_its_tab(app):
    upload(app, "class.json", full_project_text().encode())
    app.wait(120)
    assert len(app.editor.building.levels) == 4
    assert app.page(1).document().name == Program.from_json((EX / "programs/02_two_bedroom_flat.json").read_text()).name
    assert len(app.page(2).document().blocks) == 13  # 12 voussoirs on the ground block
    assert "Opened class.json" in app.status_text
    saved = load_document(app.storage.project_json())
    assert saved.building == app.editor.building and saved.assembly == app.page(2).document()
    assert saved.program == app.page(1).document()


def test_save_writes_every_built_tab(app):
    p = app.project()
    assert p.building == app.editor.building
    assert p.program is not None and p.assembly is not None


def test_a_tab_built_and_not_edited_is_in_the_save_file():
    """Save downloads the parts kept in the browser: a tab only looked at is in it too (its
    parts were kept only after an edit, so App.project() said more than Save downloaded)."""
    a = App()
    assert load_document(a.storage.project_json()).program is None
    a.tabs.selected_index = 1                       # Precast, shown and not edited
    saved = load_document(a.storage.project_json())
    assert saved.program == a.page(1).document() and saved.layout is not None
    assert a.project() == saved and not a.storage.edited
    a.wait(60)


def test_the_browsers_save_joins_the_parts_as_project_text_does(tmp_path):
    """The Save link's projectText (JavaScript, run by Node) and storage.project_text give the same
    bytes for the same parts, a name with quotes and accents among them."""
    import re
    import shutil
    import subprocess
    from lib.widgets.storage import ESM, PROJECT_HEAD, project_text
    node = shutil.which("node")
    assert node, "Node runs the browser's projectText here"
    parts = {"building": Building.from_json((EX / "buildings/01_house_one_storey.json").read_text()).to_json(),
             "program": Program.from_json((EX / "programs/02_two_bedroom_flat.json").read_text()).to_json(),
             "assembly": "", "layout": "", "irregular": ""}
    name = 'Maison "Été" 2'
    function = re.search(r"function projectText\(parts, name\) \{.*?\n\}", ESM, re.S).group(0)
    head = re.search(r"const PARTS = .*?;\nconst HEAD = .*?;", ESM).group(0)
    script = tmp_path / "save.js"
    script.write_text(head + "\n" + function + "\nconst inp = JSON.parse(require('fs').readFileSync(0, 'utf8'));"
                      "\nprocess.stdout.write(projectText(inp.parts, inp.name));\n")
    out = subprocess.run([node, str(script)], input=json.dumps({"parts": parts, "name": name}),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == project_text(parts, name)
    assert out.stdout.startswith(PROJECT_HEAD) and load_document(out.stdout).program.to_json() == parts["program"]


def test_a_refused_project_puts_every_tab_back(app):
    """The model reads the project, but the Masonry tab refuses an assembly with no support:
    the building and program already given to their tabs are put back."""
    app.wait(60)
    before = (app.editor.building, app.page(1).document(), app.page(2).document())
    d = json.loads(full_project_text())
    d["building"] = json.loads((EX / "buildings/01_house_one_storey.json").read_text())
    d["program"] = json.loads((EX / "programs/01_apartment_14_rooms.json").read_text())
    for blk in d["assembly"]["blocks"]:
        blk["support"] = False
    upload(app, "broken.json", json.dumps(d).encode())
    app.wait(60)
    after = (app.editor.building, app.page(1).document(), app.page(2).document())
    assert after == before, "a refused project changed a tab"
    text = app.status_text
    assert text.startswith("⚠") and "broken.json" in text and "Masonry tab refused" in text and "no support" in text
    assert "every tab keeps what it had" in text


def test_a_refused_file_says_why_without_a_field_path(app):
    before = app.editor.building
    d = json.loads((EX / "buildings/02_house_two_storey.json").read_text())
    d["levels"][0]["rooms"][1]["rect"] = [5, 0, 1, 4]
    upload(app, "student.json", json.dumps(d).encode())
    text = app.status_text
    assert app.editor.building == before
    room = d["levels"][0]["rooms"][1]
    assert f"level {d['levels'][0]['id']}, room {room['id']}, rect" in text
    assert "levels[0]" not in text and "nothing was changed" in text


def test_describe_place_names_items_by_id():
    data = {"levels": [{"id": "L0", "rooms": [{"id": "G1"}, {"name": "Hall"}, {}]}]}
    assert describe_place("levels[0].rooms[0].rect", data) == "level L0, room G1, rect"
    assert describe_place("levels[0].rooms[1].area_m2", data) == "level L0, room Hall, area m2"
    assert describe_place("levels[0].rooms[2]", data) == "level L0, room 3"
    assert describe_place("building.levels[0].height_m", {"building": data}) == "building, level L0, height m"


def test_a_refused_number_is_placed_by_the_ids_of_the_file():
    """A NaN is refused by the reader, yet the message names the level as the app shows it (by
    its id, L0), not by its place in the list counted from one ("level 1")."""
    from lib.model import Building, DocumentError
    from lib.widgets.app import plain_document_error
    raw = '{"schema": 1, "levels": [{"id": "L0", "height_m": NaN, "boundary": [0, 0, 1, 1]}]}'
    with pytest.raises(DocumentError) as err:
        Building.from_json(raw)
    text = plain_document_error(err.value, raw)
    assert text.startswith("level L0, height m: expected a finite number"), text


def test_a_broken_json_message_reads_as_a_sentence():
    """json's "Unterminated string starting at" is followed by the place once, not "at at line"."""
    from lib.model import Building, DocumentError
    with pytest.raises(DocumentError) as err:
        Building.from_json('{"schema": 1, "name": "unfinished')
    assert "string starting at line 1 column 23" in str(err.value) and "at at" not in str(err.value), str(err.value)


def test_a_single_document_goes_to_the_tab_of_its_type(app):
    app.tabs.selected_index = 0
    upload(app, "arch.json", (EX / "assemblies/02_arch_12_voussoirs.json").read_bytes())
    assert app.active_index == 2 and "Opened arch.json" in app.status_text
    app.wait(60)
    app.tabs.selected_index = 0


def test_restore_text_opens_the_browsers_copy(app):
    text = Project(building=Building.from_json((EX / "buildings/01_house_one_storey.json").read_text())).to_json()
    app.storage._message(app.storage, {"type": "restore", "project": text, "label": "14:02"}, [])
    assert len(app.editor.building.levels) == 1
    assert "Opened the work of 14:02 kept in this browser" in app.status_text
    app.storage._message(app.storage, {"type": "restore", "project": "[1, 2"}, [])
    assert app.status_text.startswith("⚠ Restore failed") and len(app.editor.building.levels) == 1


# ---- messages belong to their tab -----------------------------------------------------------------
def test_messages_belong_to_their_tab_and_a_success_clears_an_error(app):
    app.tabs.selected_index = 0
    masonry = app.page(2)
    masonry.error("Masonry went wrong")
    assert "Masonry went wrong" not in app.status_text
    app.tabs.selected_index = 2
    assert "Masonry went wrong" in app.status_text and app.status_text.startswith("⚠")
    masonry.status("Block 3 selected")
    assert app.status_text == "Block 3 selected"
    app.tabs.selected_index = 0
    assert "Block 3" not in app.status_text
    app.wait(60)


def test_the_storage_widget_gets_each_change(app):
    rev = app.storage.revision
    b = app.editor.building
    app.editor.apply(b.without_element(b.levels[0].rooms[0].id), "Delete room")
    assert app.storage.revision > rev and app.storage.edited
    assert Building.from_json(app.storage.building) == app.editor.building


def test_export_offers_pictures_and_the_document(app):
    app.tabs.selected_index = 0
    app.export_button.click()
    links = app.export_links.value
    assert "image/png;base64" in links and "image/svg+xml;base64" in links and "application/json;base64" in links


# ---- the storage widget ---------------------------------------------------------------------------
def test_storage_answers_pings_and_sends_downloads():
    from lib.widgets.storage import ProjectStorage
    sent = []
    s = ProjectStorage()
    s.send = lambda content, buffers=None: sent.append((content, buffers))
    s._message(s, {"type": "ping"}, [])
    assert sent[-1][0] == {"type": "pong"}
    s.download("a.dxf", "image/vnd.dxf", b"0\nSECTION")
    assert sent[-1] == ({"type": "download", "filename": "a.dxf", "mime": "image/vnd.dxf"}, [b"0\nSECTION"])
    s._message(s, {"type": "offered", "saved_at": "2026-12-15T14:02:00Z"}, [])
    assert s.events[-1]["type"] == "offered"
    with pytest.raises(ValueError):
        s.store({"plan": None})


def test_storage_joins_parts_into_a_project():
    from lib.widgets.storage import ProjectStorage
    s = ProjectStorage()
    b = Building.from_json((EX / "buildings/01_house_one_storey.json").read_text())
    s.store({"building": b}, edited=False)
    assert s.revision == 1 and not s.edited
    p = load_document(s.project_json())
    assert p == Project(building=b)
    s.store({"building": None})
    assert load_document(s.project_json()) == Project() and s.edited


def test_a_restore_that_raises_never_reaches_the_comm():
    from lib.widgets.storage import ProjectStorage

    def boom(_text, _label):
        raise RuntimeError("bug")
    s = ProjectStorage(on_restore=boom)
    s._message(s, {"type": "restore", "project": "{}"}, [])  # logged, not raised


# ---- the runner -------------------------------------------------------------------------------
def slow_job(started, results):
    def fn(progress, cancel):
        started.set()
        for k in range(200):
            if cancel.is_set():
                return "stopped"
            progress(k / 200, f"step {k}")
            time.sleep(0.01)
        return "first"
    return fn


def test_a_newer_request_cancels_the_running_one_and_its_result_is_dropped():
    msgs, done = [], []
    r = BackgroundRunner(lambda m: msgs.append(("error", m)), lambda m: msgs.append(("info", m)))
    started = threading.Event()
    first_cancel = []

    def first(progress, cancel):
        first_cancel.append(cancel)
        started.set()
        while not cancel.is_set():
            time.sleep(0.005)
        time.sleep(0.05)   # still returns something after being cancelled
        return "old"
    r.start(first, done.append, "Analysis")
    assert started.wait(5)
    r.start(lambda progress, cancel: "new", done.append, "Analysis")
    r.wait(10)
    time.sleep(0.2)
    assert first_cancel[0].is_set()
    assert done == ["new"], "the replaced run's result was shown"
    assert r.superseded == 1
    assert not [m for m in msgs if m[0] == "error"]
    assert not [m for m in msgs if "another computation" in m[1]]


def test_cancel_says_why_the_job_stopped():
    msgs = []
    r = BackgroundRunner(lambda m: msgs.append(m), lambda m: msgs.append(m))
    started = threading.Event()
    r.start(slow_job(started, []), lambda res: None, "Optimize")
    assert started.wait(5)
    r.cancel()
    r.wait(10)
    assert "Optimize stopped" in msgs[-1] and "Cancel was pressed" in msgs[-1]


class _Result:
    status = "time_limit"


def test_a_result_that_stopped_early_says_so():
    msgs = []
    r = BackgroundRunner(msgs.append, msgs.append)
    r.start(lambda progress, cancel: _Result(), lambda res: None, "Stabilize")
    r.wait(10)
    assert "it stopped early: it reached its time limit" in msgs[-1]
    assert stop_reason(type("R", (), {"status": "optimal"})()) == ""


def test_a_page_message_in_on_done_is_kept():
    fake = FakeApp()

    class P(Page):
        title = "T"
    page = P(fake)
    page.run_in_background(lambda progress, cancel: 3, lambda res: page.status(f"got {res}: 2 of 10 iterations, "
                                                                              "the step no longer lowers it"), "Optimize")
    fake.wait()
    assert fake.page_messages(page)[-1] == ("info", "got 3: 2 of 10 iterations, the step no longer lowers it")


def test_fake_app_records_per_page():
    fake = FakeApp()

    class A(Page):
        title = "A"

    class B(Page):
        title = "B"
    a, b = A(fake), B(fake)
    a.error("bad")
    b.status("fine")
    assert fake.page_messages(a) == [("error", "bad")] and fake.page_messages(b) == [("info", "fine")]
    assert fake.messages == [("error", "bad"), ("info", "fine")] and fake.last == "fine"


def test_export_adds_dxf_and_ifc_through_lib_exchange_when_it_is_there(app, monkeypatch):
    import types
    fake = types.ModuleType("lib.exchange")
    calls = []
    fake.MIME = {"dxf": "image/vnd.dxf", "ifc": "application/x-step", "csv": "text/csv"}
    fake.formats_for = lambda doc: ("dxf", "ifc") if isinstance(doc, Building) else ()
    fake.export = lambda doc, fmt, **kw: calls.append(fmt) or f"{fmt} of {len(doc.levels)} levels".encode()
    monkeypatch.setitem(sys.modules, "lib.exchange", fake)
    app.tabs.selected_index = 0
    labels = [e[0] for e in app.export_entries(app.page(0))]
    # the Structure tab names its own (the DXF draws the grid it shows); either way once each
    assert labels[:3] == ["PNG", "SVG", "Document (JSON)"]
    assert sum(lb.startswith("DXF") for lb in labels) == 1 and sum(lb.startswith("IFC") for lb in labels) == 1
    app.export_button.click()
    assert calls == []   # files for other programs are made when asked for
    sent = []
    monkeypatch.setattr(app.storage, "download", lambda *a: sent.append(a))
    dxf = next(b for b in app.export_buttons.children if b.description.startswith("DXF"))
    dxf.click()
    assert calls == ["dxf"] and sent[0][1:] == ("image/vnd.dxf", f"dxf of {len(app.editor.building.levels)} levels".encode())
    assert "made in" in app.status_text and "DXF" in app.status_text
    monkeypatch.setitem(sys.modules, "lib.exchange", None)   # not installed: no such entries
    assert not any(e[0].startswith("DXF") for e in app.export_entries(app.page(0)))


def test_a_page_s_own_exports_are_offered(app, monkeypatch):
    page = app.page(1)
    monkeypatch.setattr(page, "exports", lambda: [("Panel schedule (CSV)", "panels.csv", "text/csv", lambda: b"w,n\n")],
                        raising=False)
    app.tabs.selected_index = 1
    app.export_button.click()
    assert [b.description for b in app.export_buttons.children] == ["Panel schedule (CSV)"]
    assert "Panel schedule (CSV)" in app.status_text
    app.tabs.selected_index = 0


# ---- issue 20: what replaced a document says, the Examples menu, Save's message -----------------------
def test_the_examples_menu_shows_the_example_in_view_and_says_when_it_was_edited():
    """The menu was always blank, even while the page said "Showing the example Two-storey house"."""
    from lib.widgets.app import EDITED
    app = App()
    house2 = str(EX / "buildings/02_house_two_storey.json")
    assert "Showing the example Two-storey house" in app.status_text
    assert app.examples.value == (0, house2) and app.examples.label == "Structure: house two storey"
    one = next(v for _, v in app.examples.options if "01_house" in v[1])
    app.examples.value = one
    assert len(app.editor.building.levels) == 1 and app.examples.value == one
    before = app.examples.options
    b = app.editor.building
    app.editor.apply(b.without_element(b.levels[0].rooms[0].id), "Delete room")
    assert app.examples.value == EDITED and app.examples.label == "Structure: house one storey (edited)"
    # the browser's <select> sends an index: "(edited)" coming or going must not move the other
    # entries, or a choice made just before the menu changed opens the entry next to it
    assert app.examples.options[:len(before)] == before
    app.examples.value = one      # the example itself can be chosen again, and opens again
    assert app.editor.building.levels[0].rooms == b.levels[0].rooms and app.examples.value == one
    upload(app, "block.json", (EX / "buildings/03_block_four_storey.json").read_bytes())
    assert app.examples.value is None            # a file, not an example
    app.tabs.selected_index = 2                  # each tab shows its own
    assert app.examples.label.startswith("Masonry: ")
    app.tabs.selected_index = 0
    assert app.examples.value is None
    app.wait(60)


def test_save_says_what_it_wrote(app):
    """Save gave no message; the browser tells the kernel the file name and the parts it held."""
    app.tabs.selected_index = 0
    app.storage._handle_custom_msg({"type": "saved", "filename": "archistat_project.archistat.json",
                                    "parts": ["building", "program", "assembly"]}, [])
    assert app.status_text == "Saved archistat_project.archistat.json (plan, program, assembly): Open reads it back"
    app.storage._handle_custom_msg({"type": "saved", "filename": ["not", "a", "name"], "parts": "x"}, [])
    assert app.status_text == "Saved the project (empty): Open reads it back"   # untrusted input, plain words


def test_replacing_a_document_says_how_to_bring_it_back_when_undo_can(app, monkeypatch):
    """Open, Examples, New and Send replaced the plan with no way back; where the tab keeps the
    replaced document as an undo step, the message says so, and only then."""
    app.tabs.selected_index = 0
    page = app.page(0)
    data = (EX / "buildings/01_house_one_storey.json").read_bytes()
    upload(app, "house.json", data)
    assert ("Ctrl+Z brings back your plan" in app.status_text) == page.can_undo()
    monkeypatch.setattr(type(page), "can_undo", lambda self: True)
    upload(app, "block.json", (EX / "buildings/03_block_four_storey.json").read_bytes())
    assert app.status_text == "Opened block.json in the Structure tab; Ctrl+Z brings back your plan"
    upload(app, "block.json", (EX / "buildings/03_block_four_storey.json").read_bytes())
    assert "Ctrl+Z" not in app.status_text       # the same plan again: nothing to bring back
    app.new()
    assert app.status_text == "New building; Ctrl+Z brings back your plan"
    upload(app, "house.json", data)
    assert "Ctrl+Z" not in app.status_text       # a blank new plan is not worth bringing back
    app.tabs.selected_index = 2
    monkeypatch.setattr(type(app.page(2)), "can_undo", lambda self: True)
    arch = next(v for lab, v in app.examples.options if lab == "Masonry: stack of eight")
    app.examples.value = arch
    assert app.status_text.endswith("; Ctrl+Z brings back your assembly")
    app.wait(60)
    app.tabs.selected_index = 0


def test_can_undo_reads_the_tabs_history():
    """The shell's "Ctrl+Z brings back your plan" asks can_undo, which reads the base's list of
    past states: empty after a tab opens, one step after an edit, empty again after its Undo."""
    from lib.widgets.precast_page import PrecastPage
    p = PrecastPage(FakeApp())
    assert not p.can_undo()
    p.add_room_button.click()
    assert p.can_undo() and len(p.history) == 1
    p.undo()
    assert not p.can_undo() and p.future


# ---- issue 16 §2: exercises in the app --------------------------------------------------------------

def _choose(app, needle):
    value = next(v for label, v in app.examples.options if needle in label)
    app.examples.value = value
    return value


def _with_columns(building, *xy):
    from dataclasses import replace
    from lib.model import Column
    lv = building.levels[0]
    cols = lv.columns + tuple(Column(f"t{len(lv.columns) + k}", x, y) for k, (x, y) in enumerate(xy))
    return replace(building, levels=(replace(lv, columns=cols),) + building.levels[1:])


def test_the_menu_lists_the_exercises_without_loading_the_checks():
    """The Exercises group is read from the files' heads: lib.teach (and its solvers) load when
    an exercise is opened, not with the first page."""
    code = ("import sys; from lib.widgets.app import App; a = App(); "
            "print(sum(l.startswith('Exercises · ') for l, _ in a.examples.options), 'lib.teach' in sys.modules)")
    import subprocess
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    from lib.teach import shipped_exercises
    listed, loaded = out.stdout.split()
    assert int(listed) == len(shipped_exercises()) + 1 and loaded == "False"   # + Make an exercise


def test_an_exercise_is_checked_after_every_edit_and_a_locked_edit_is_refused(monkeypatch):
    from dataclasses import replace
    from lib.teach import check, shipped
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    panel = app.teach
    ex = shipped("S1")
    assert app.editor.building == ex.start and panel.result.criteria == check(ex, ex.start).criteria
    assert "Opened exercise S1" in app.status_text and panel.widget in app.widget.children
    assert 'data-name="stable"' in panel.criteria.value and "✗" in panel.criteria.value
    # an edit: checked in the same callback
    app.editor.apply(_with_columns(app.editor.building, (6.0, 5.0)), "Add column")
    assert panel.result.criterion("max_added_columns").value == 1 and not panel.result.passed
    # a locked part changed: refused, the plan as it was, said in words
    before = app.editor.building
    lv = before.levels[0]
    app.editor.apply(replace(before, levels=(replace(lv, boundary=(0.0, 0.0, 20.0, 10.0)),)), "Resize the boundary")
    assert app.editor.building == before and panel.refused == 1
    assert app.status_text == ("⚠ The boundary is fixed in this exercise: that edit was refused and the plan "
                               "stays as it was")
    assert Building.from_json(app.storage.building) == before     # the copy kept is the plan kept
    app.editor.apply(_with_columns(app.editor.building, (12.0, 5.0)), "Add column")
    assert panel.result.passed and panel.result.score == 100 and "✗" not in panel.marks.value
    # hints one at a time
    panel.hint_button.click()
    assert app.status_text.startswith("Hint 1 of 3: ") and panel.hints.value.count("<li>") == 1
    panel.hint_button.click(), panel.hint_button.click()
    assert panel.hints.value.count("<li>") == 3 and panel.hint_button.disabled


def test_submit_writes_into_the_class_folder_under_the_hub(monkeypatch, tmp_path):
    from lib.model import Submission
    monkeypatch.setenv("ARCHISTAT_CLASS_DIR", str(tmp_path))
    monkeypatch.setenv("JUPYTERHUB_USER", "ada")
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    app.editor.apply(_with_columns(app.editor.building, (6.0, 5.0), (12.0, 5.0)), "Add columns")
    app.teach.submit_button.click()
    sub = Submission.from_json((tmp_path / "ada__S1.json").read_text())
    assert sub.author == "ada" and sub.result["passed"] and sub.document == app.editor.building
    assert app.status_text.startswith("Submitted S1 as ada (score 100, every criterion met): ada__S1.json is in "
                                      "the class folder")


def test_submit_on_plain_voila_downloads_and_asks_for_a_name(monkeypatch):
    from lib.model import Submission
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    monkeypatch.delenv("JUPYTERHUB_USER", raising=False)
    app = App()
    sent = []
    app.storage.send = lambda content, buffers=None: sent.append((content, buffers))
    _choose(app, "S1 Hold up a wide slab")
    app.teach.submit_button.click()
    assert "write your name" in app.status_text and not sent     # refused: no author
    app.teach.name.value = "Zoë"
    app.teach.submit_button.click()
    content, buffers = sent[-1]
    assert content["type"] == "download" and content["filename"].endswith("__S1.json")
    sub = Submission.from_json(bytes(buffers[0]))
    assert sub.author == "Zoë" and sub.result["score"] == 50 and not sub.result["passed"]
    assert "criteria not met" in app.status_text and "is downloading" in app.status_text


def test_make_an_exercise_from_this_gives_an_exercise_that_checks_the_plan(monkeypatch):
    from lib.model import Exercise
    from lib.teach import check
    app = App()
    sent = []
    app.storage.send = lambda content, buffers=None: sent.append((content, buffers))
    _choose(app, "Make an exercise from this tab")
    panel = app.teach
    use, value = panel.make_goals["stable"]
    assert use.value and value.value is True                       # pre-filled from the plan's result
    assert panel.make_goals["max_added_columns"][1].value == sum(len(lv.columns) for lv in app.editor.building.levels)
    panel.make_fields["id"].value = "T1"
    panel.make_fields["brief"].value = "Keep the house standing."
    panel.make_locks["boundary"].value = True
    panel.make_fields["hints"].value = "Look at the stair\n\nthen the hall"
    panel.make_button.click()
    content, buffers = sent[-1]
    assert content["filename"] == "T1.exercise.json"
    ex = Exercise.from_json(bytes(buffers[0]))
    assert ex.start == app.editor.building and ex.locked == ("boundary",) and ex.hints == ("Look at the stair", "then the hall")
    assert check(ex, app.editor.building).passed                   # "at least as good as this": the plan passes
    assert app.status_text.startswith("Made exercise T1")
    # the teacher opens it with Open, as a student would
    upload(app, "T1.exercise.json", bytes(buffers[0]))
    assert app.teach.exercise == ex and "Opened exercise T1" in app.status_text


def test_another_document_in_the_exercise_tab_keeps_or_ends_the_exercise():
    from lib.teach import shipped
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    attempt = _with_columns(shipped("S1").start, (6.0, 5.0), (12.0, 5.0))
    upload(app, "my_attempt.json", attempt.to_json().encode())     # a student's saved attempt
    assert app.teach.exercise is not None and app.teach.result.passed
    assert "exercise S1 checks it" in app.status_text
    upload(app, "house.json", (EX / "buildings/01_house_one_storey.json").read_bytes())
    assert app.teach.exercise is None and app.teach.widget.layout.display == "none"
    assert "exercise S1 is closed" in app.status_text
    assert len(app.editor.building.levels) == 1                   # opened, not refused


def test_a_teacher_sees_the_class_and_two_submissions_side_by_side(monkeypatch, tmp_path):
    from lib.teach import make_submission, shipped, write_submission
    ex = shipped("S1")
    write_submission(make_submission(ex, _with_columns(ex.start, (6.0, 5.0), (12.0, 5.0)), "ada"), tmp_path)
    write_submission(make_submission(ex, ex.start, "bob"), tmp_path)
    monkeypatch.setenv("ARCHISTAT_CLASS_DIR", str(tmp_path))
    monkeypatch.setenv("JUPYTERHUB_USER", "bob")
    monkeypatch.setenv("ARCHISTAT_TEACHERS", "teach1, teach2")
    assert not any("Class gallery" in label for label, _ in App().examples.options)   # a student: no gallery
    monkeypatch.setenv("JUPYTERHUB_USER", "teach2")
    app = App()
    _choose(app, "Class gallery")
    panel = app.teach
    listed = panel.gallery_list.value
    assert listed.index("ada") < listed.index("bob")               # best first
    assert "2 submissions" in app.status_text
    compare = panel.gallery_compare.value
    assert "ada" in compare and "bob" in compare and "score 100" in compare and "score 50" in compare
    assert compare.count('class="archistat-criterion') == 2 * len(check_names(ex))
    assert compare.count("<svg") == 2                              # each with its drawing
    assert 'download="gallery.html"' in panel.gallery_link.value   # and the whole page, as the command writes it


def check_names(ex):
    from lib.teach import check
    return [c.name for c in check(ex, ex.start).criteria]


def test_undo_past_the_exercise_s_opening_leaves_the_exercise():
    """Opening an exercise says "Ctrl+Z brings back your plan"; that undo is not an edit of the
    exercise's locked parts to refuse, it leaves the exercise."""
    app = App()
    house = app.editor.building
    _choose(app, "S1 Hold up a wide slab")
    assert app.page(0).can_undo()                 # the replaced house is an undo step
    while app.editor.building != house and app.editor.history:
        app.editor.undo()
    assert app.editor.building == house and app.teach.exercise is None
    assert app.status_text.startswith("Undid: ")
    assert "; undo brought back your plan, so exercise S1 is closed" in app.status_text


def _fake_hub(admin: bool):
    """A hub API answering GET /hub/api/user for one token, as JupyterHub does for a server's token."""
    import http.server

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            ok = self.path == "/hub/api/user" and self.headers.get("Authorization") == "token t0ken"
            body = json.dumps({"kind": "user", "name": "prof", "admin": admin}).encode() if ok else b"{}"
            self.send_response(200 if ok else 403)
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


@pytest.mark.parametrize("admin", [True, False])
def test_a_hub_admin_sees_the_class_gallery(monkeypatch, tmp_path, admin):
    from lib.teach import make_submission, shipped, write_submission
    ex = shipped("S1")
    write_submission(make_submission(ex, ex.start, "bob"), tmp_path)
    server = _fake_hub(admin)
    try:
        monkeypatch.setenv("JUPYTERHUB_API_URL", f"http://127.0.0.1:{server.server_port}/hub/api")
        monkeypatch.setenv("JUPYTERHUB_API_TOKEN", "t0ken")
        monkeypatch.setenv("JUPYTERHUB_USER", "prof")
        monkeypatch.setenv("ARCHISTAT_CLASS_DIR", str(tmp_path))
        monkeypatch.delenv("ARCHISTAT_TEACHERS", raising=False)
        from lib.widgets import exercise_panel
        app = App()
        listed = lambda: any("Class gallery" in label for label, _ in app.examples.options)   # noqa: E731
        asked = lambda: os.environ["JUPYTERHUB_API_URL"] in exercise_panel._HUB_ADMIN        # noqa: E731
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and not (asked() and (listed() or not admin)):
            time.sleep(0.05)
        time.sleep(0.1)
        assert listed() is admin
        if admin:
            _choose(app, "Class gallery")
            assert "1 submission of 1 exercise" in app.status_text
    finally:
        server.shutdown()


def test_a_restore_brings_back_the_exercise_that_was_open():
    """A student's kernel dies at night: Reload, Restore, and the exercise goes on over the work."""
    from lib.teach import shipped
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    app.editor.apply(_with_columns(app.editor.building, (6.0, 5.0)), "Add column")
    assert shipped("S1") == load_document(app.storage.exercise)      # kept with the work
    project, exercise = app.storage.project_json(), app.storage.exercise
    fresh = App()                                                    # the page after a reload
    fresh.storage._message(fresh.storage, {"type": "restore", "project": project, "label": "23:40",
                                           "exercise": exercise}, [])
    assert fresh.teach.exercise == shipped("S1") and fresh.teach.result.criterion("max_added_columns").value == 1
    assert fresh.status_text.endswith("; exercise S1 goes on where you left it (score 50)")
    fresh.teach.close()
    assert fresh.storage.exercise == ""
    # an exercise whose locks the restored work breaks is not resumed, and the message says so
    broken = App()
    broken.storage._message(broken.storage, {"type": "restore", "project": Project(
        building=Building.from_json((EX / "buildings/01_house_one_storey.json").read_text())).to_json(),
        "label": "23:40", "exercise": exercise}, [])
    assert len(broken.editor.building.levels) == 1 and broken.teach.exercise is None
    assert broken.status_text.startswith("⚠ The work was restored, but not its exercise")


def test_the_exercise_card_shows_over_its_own_tab_only():
    app = App()
    _choose(app, "S1 Hold up a wide slab")
    panel = app.teach
    assert panel.card.layout.display == ""
    app.tabs.selected_index = 2
    assert panel.card.layout.display == "none" and panel.title.value == "Exercise S1 (Structure tab)"
    app.tabs.selected_index = 0
    assert panel.card.layout.display == "" and panel.title.value.startswith("Exercise S1: ")
    app.wait(60)
