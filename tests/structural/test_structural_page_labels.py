"""The words drawn over an explained element (a student asks why a wall fails) do not sit on top
of one another: each label's box, measured with the font the browser draws ``sans-serif`` with
here (DejaVu Sans, as ``fc-match sans-serif`` says), is clear of every other explanation label at
the zoom shown."""
import itertools
import pathlib

from PIL import ImageFont

from lib.model import Building
from lib.views.draw import Text
from lib.views.plan_scene import explain_prims, explanation, shown_grid
from lib.widgets.page import FakeApp
from lib.widgets.structural_page import StructurePage

ROOT = pathlib.Path(__file__).resolve().parents[2]
FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"


def boxes_px(labels, transform):
    """Screen boxes ``(x0, y0, x1, y1)`` of centred labels, their widths from the real font."""
    out = []
    for t in labels:
        font = ImageFont.truetype(FONT, round(t.size_px))
        w = font.getlength(t.text)
        h = t.size_px * 1.15
        x, y = transform.to_screen(*t.at)
        out.append((x - w / 2, y - h / 2, x + w / 2, y + h / 2))
    return out


def overlaps(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_the_labels_of_an_explained_wall_do_not_cover_one_another():
    """Weak walls, ground floor: the wall b20 under the wall above, with a slab area on each side.
    At the fitted zoom its labels (two slab areas with m² and kN, the wall and the wall column
    above, the way to the ground) were drawn over one another, unreadable."""
    page = StructurePage(FakeApp(), Building.from_json((ROOT / "examples/buildings/15_weak_walls.json").read_text()))
    x, y = page.view.transform.to_screen(5.0, 5.8)
    page.view.simulate("mouse_down", x, y)
    page.view.simulate("mouse_up", x, y)
    view = page.state.view
    exp = explanation(page.state.result, view)
    assert exp is not None and exp["element"] == view.explained
    grid = shown_grid(page.state.result, view)[0]
    labels = [p for p in explain_prims(exp, grid, view) if isinstance(p, Text)]
    assert len(labels) >= 4
    boxes = boxes_px(labels, page.view.transform)
    clashes = [(a.text, b.text) for (a, ba), (b, bb) in itertools.combinations(zip(labels, boxes), 2)
               if overlaps(ba, bb)]
    assert clashes == []


def test_undo_of_an_opened_project_says_it_was_opened_not_restored():
    """Open of a saved project file is one undo step; Undo said "Undid: Restored the building",
    as if the browser's copy had been restored."""
    from lib.model import Project
    from lib.widgets.app import App
    app = App()
    house = Building.from_json((ROOT / "examples/buildings/01_house_one_storey.json").read_text())
    before = app.editor.building
    app.open_bytes(Project(building=house).to_json().encode(), "ada.archistat.json")
    assert app.editor.building == house
    app.editor.undo()
    assert app.editor.building == before
    assert "Restored" not in app.status_text and app.status_text.startswith("Undid: Opened ")
