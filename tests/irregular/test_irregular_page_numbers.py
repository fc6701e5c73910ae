"""The Irregular tab's numbers agree, its optional fields clear, and a replaced document comes back
with Undo (issue 20, items 7, 13 and 5)."""
import html
import re

import pytest

from lib.model import ComponentSet, Program, Project, load_document
from lib.views import irregular as V
from lib.widgets.irregular_page import EXAMPLES, IMAGES, IrregularPage
from lib.widgets.page import FakeApp


@pytest.fixture
def page():
    app = FakeApp()
    p = IrregularPage(app)
    p.app_ = app
    return p


def _table_cells(table_html):
    rows = re.findall(r"<tr>(.*?)</tr>", table_html)
    return [[html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", r)] for r in rows[1:]]


def test_the_tables_g_column_adds_up_to_the_sum_row_and_to_every_caption(page):
    """Issue 20 #7: the table's g values added up to 2.35, the caption said G = 2.45."""
    page.synthesize_button.click()
    page.app_.wait()
    res = page.state.raster
    assert res.status == "ok" and len(res.layouts) > 1
    for k, lay in enumerate(res.layouts):
        page.result_buttons.value = k
        cells = _table_cells(page.table.value)
        rooms, total = cells[:-1], cells[-1]
        assert [c[0] for c in rooms] == [r.name for r in lay.rooms] and total[0] == "Sum"
        g_cents = [round(100 * float(c[4])) for c in rooms]
        assert sum(g_cents) == round(100 * float(total[4]))          # the column adds up to its sum row
        caption = html.unescape(page.thumbs.children[k].children[1].value)
        shown_g = float(re.search(r"shape error G = ([0-9.]+)", caption).group(1))
        assert round(100 * shown_g) == sum(g_cents)                   # and the caption says the same G
        # each g is the room's eq. 5 cost to the hundredth, the sum within 0.005 a room of the exact one
        assert g_cents == [round(100 * r.shape_cost) for r in lay.rooms]
        assert abs(shown_g - lay.shape_cost) <= 0.005 * len(lay.rooms) + 1e-9


def test_shape_errors_round_once_and_add_the_rounded_values():
    from types import SimpleNamespace as R
    per_room, total = V.shape_errors(R(rooms=[R(shape_cost=0.334), R(shape_cost=0.334), R(shape_cost=0.336)]))
    assert per_room == ("0.33", "0.33", "0.34") and total == "1.00"
    per_room, total = V.shape_errors(R(rooms=[R(shape_cost=0.444)] * 5))
    assert per_room == ("0.44",) * 5 and total == "2.20"   # the rounded exact sum 2.22 would disagree


def _row(page, name):
    return next(r.children for r in page.rooms_box.children if r.children[0].value == name)


def test_clearing_an_optional_width_or_depth_means_not_set(page):
    """Issue 20 #13: clearing an "(optional)" width or depth silently restored the old number."""
    page.set_document(Program.from_json((EXAMPLES / "02_program_II.json").read_text()))
    name = page.state.doc.program.rooms[0].name
    width, depth = _row(page, name)[2], _row(page, name)[3]
    width.value = "3.5"
    depth.value = "2.8"
    assert (page.state.doc.program.room(name).width_m, page.state.doc.program.room(name).depth_m) == (3.5, 2.8)
    width.value = ""
    assert page.state.doc.program.room(name).width_m is None and page.state.doc.program.room(name).depth_m == 2.8
    assert _row(page, name)[2].value == ""                      # the field stays empty
    assert ("info", f"{name}: no template width (not set)") in page.app_.messages[-2:]
    depth.value = "  "
    assert page.state.doc.program.room(name).depth_m is None and _row(page, name)[3].value == ""
    # text that is no length is refused in words; the field shows the document again
    width.value = "wide"
    assert page.state.doc.program.room(name).width_m is None
    assert page.app_.messages[-1][0] == "error" and "expected the template width in metres" in page.app_.messages[-1][1]
    assert _row(page, name)[2].value == ""
    width.value = "2,5"                                           # a decimal comma is a number too
    assert page.state.doc.program.room(name).width_m == 2.5 and _row(page, name)[2].value == "2.5"


def test_edit_room_clears_a_template_size_from_blank_text():
    prog = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
    name = prog.rooms[0].name
    p, _ = V.edit_room(prog, name, "depth_m", "4")
    assert p.room(name).depth_m == 4.0
    for blank in ("", "   ", None, 0, "0"):
        q, what = V.edit_room(p, name, "depth_m", blank)
        assert q.room(name).depth_m is None and what.endswith("no template depth (not set)")
    with pytest.raises(ValueError, match="from 0 to 100"):
        V.edit_room(p, name, "depth_m", "-2")
    with pytest.raises(ValueError, match="positive"):
        V.edit_room(p, name, "area_m2", "0")


def _fingerprint(page):
    s = page.state
    return s.doc.to_json(), s.view.mode, None if s.seg is None else s.seg.labels.tobytes()


def _ctrl_z(page, shift=False):
    page.view.layer("interaction")._handle_custom_msg(
        {"event": "key_down", "key": "z", "shift_key": shift, "ctrl_key": True, "meta_key": False}, [])


def _opened(kind):
    if kind == "program":                 # Open of a room program, Send, or an example of the tab
        return Program.from_json((EXAMPLES / "01_program_I.json").read_text())
    if kind == "components":
        return ComponentSet.from_json((EXAMPLES / "06_components_crosses.json").read_text())
    other = IrregularPage(FakeApp())      # a saved Irregular document, with its own image
    other.load_image_file(IMAGES / "02_blobs.png")
    doc = load_document(other.document().to_json())
    return Project.of({"irregular": doc}, name="class work") if kind == "project" else doc


@pytest.mark.parametrize("kind", ["program", "components", "irregular", "project"])
def test_replacing_the_document_is_one_undo_step(page, kind):
    """Issue 20 #5: Open, Examples and Send replace the tab's document (the shell calls
    ``set_document``, or ``set_project_parts`` for a project); Ctrl+Z brings back the one before,
    image and regions included, and Ctrl+Shift+Z the opened one again."""
    page.load_image_file(IMAGES / "01_grid.png")          # the user's own work: another image
    page.add_room.click()                                  # and an edited program
    before = _fingerprint(page)
    doc = _opened(kind)
    if kind == "project":
        page.set_project_parts(doc.parts())
    else:
        page.set_document(doc)
    opened = _fingerprint(page)
    assert opened != before
    _ctrl_z(page)
    assert _fingerprint(page) == before
    assert ("info", "Undone") in page.app_.messages[-2:]
    _ctrl_z(page, shift=True)
    assert _fingerprint(page) == opened
    page.undo()
    page.undo()                                            # and on, to the edits before it
    assert [r.name for r in page.state.doc.program.rooms] == [r.name for r in IrregularPage(FakeApp()).state.doc.program.rooms]


def test_a_refused_document_leaves_the_undo_history_alone(page):
    before, n = _fingerprint(page), len(page.history)
    bad = V.with_image(page.document(), "broken.png", b"\x89PNG\r\n\x1a\n" + bytes(40))
    with pytest.raises(ValueError, match="previous image stays"):
        page.set_document(bad)
    assert _fingerprint(page) == before and len(page.history) == n
