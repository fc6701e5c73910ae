"""lib/widgets/view3d.py driven in Python (no browser): what the kernel sends to the WebGL view and
when, what a click reports, the selection's tint, the camera and the PNG's round trip."""
import base64
import math
import pathlib

import numpy as np
import pytest

from lib.model import Assembly, load_document
from lib.solvers.masonry.generators import box_block
from lib.views import scene3d as s3
from lib.views.masonry import SELECTION_COLOUR

from lib.widgets.view3d import FOV_DEG, View3D

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _stack():
    return Assembly((box_block("ground", (-2, -2, -1), (4, 4, 1), support=True),
                     box_block("a", (0, 0, 0), (1, 1, 1)), box_block("b", (0, 0, 1), (1, 1, 1))))


class Traits:
    """Counts the changes of the k3d mesh's synced traits (what goes to the browser)."""

    def __init__(self, obj):
        self.changes = []
        obj.observe(lambda c: self.changes.append(c["name"]), names=["vertices", "indices", "colors"])


def test_new_colours_for_the_same_assembly_send_colours_only():
    a = _stack()
    v = View3D()
    v.show_assembly(a)
    watch = Traits(v._mesh_obj)
    cols = s3.block_colours(a, frozenset({("b", "fix")}))
    v.show_assembly(a, cols)
    v.set_colours(s3.block_colours(a))
    assert v.sent_geometry == 1
    assert watch.changes == ["colors", "colors"]
    v.show_assembly(_stack())                 # another document: its geometry goes
    assert v.sent_geometry == 2 and "vertices" in watch.changes


def test_the_colouring_of_a_building_changes_without_its_geometry():
    from lib.solvers.structural import check_building
    from lib.views.plan import PlanResult
    b = load_document((ROOT / "examples/buildings/15_weak_walls.json").read_text())
    result = PlanResult(check=check_building(b))
    v = View3D()
    v.show_building(b, result, "kinds")
    watch = Traits(v._mesh_obj)
    v.show_building(b, result, "utilisation")
    assert v.sent_geometry == 1 and watch.changes == ["colors"]
    want = s3.building_scene(b, result, "utilisation").solid.colours
    assert (np.asarray(v._mesh_obj.colors) == want).all()


def test_a_click_on_a_triangle_calls_back_with_its_part():
    a = _stack()
    v = View3D()
    v.show_assembly(a)
    got = []
    v.on_pick(got.append)
    v.pick_triangle(12 + 3)                  # the ground has 12 triangles: this is block a's
    v.pick_triangle(10 ** 6)                 # nothing there: no call
    assert [p.id for p in got] == ["a"] and got[0].kind == "block"


def test_select_tints_one_block_outlines_it_and_clears():
    a = _stack()
    v = View3D()
    v.show_assembly(a)
    base = np.asarray(v._mesh_obj.colors).copy()
    v.select("b")
    tinted = np.asarray(v._mesh_obj.colors)
    owner = v.mesh.vertex_owner
    assert (tinted[owner != 2] == base[owner != 2]).all()
    assert (tinted[owner == 2] == s3.mix_int(int(base[owner == 2][0]), s3.rgb_int(SELECTION_COLOUR), 0.55)).all()
    outline = v._extra["lines:selection"]
    assert len(outline.vertices) == 24 and outline.visible       # a box's 12 edges
    v.select(None)
    assert (np.asarray(v._mesh_obj.colors) == base).all() and not outline.visible
    # a recolouring keeps the selection's tint
    v.select("a")
    v.set_colours(s3.block_colours(a, frozenset({("b", "fix")})))
    assert v.selected == ("a", None, None) and np.asarray(v._mesh_obj.colors)[owner == 1][0] != base[owner == 1][0]


def test_a_new_model_is_framed_by_the_camera():
    a = _stack()
    v = View3D()
    v.show_assembly(a)
    lo, hi = v.mesh.bounds()
    cam = np.array(v.plot.camera)
    centre = (np.array(lo) + np.array(hi)) / 2
    assert cam[3:6] == pytest.approx(centre) and cam[6:] == pytest.approx([0, 0, 1])
    r = np.linalg.norm(np.subtract(hi, lo)) / 2
    # the bounding sphere fills the vertical field of view, with 8 % to spare
    assert np.linalg.norm(cam[:3] - centre) == pytest.approx(1.08 * r / math.sin(math.radians(FOV_DEG) / 2))


def test_a_png_requested_arrives_through_the_screenshot_the_browser_sends():
    v = View3D()
    v.show_assembly(_stack())
    got = []
    v.request_png(got.append)
    png = b"\x89PNG\r\n\x1a\n" + b"0" * 20
    v.plot.screenshot = base64.b64encode(png).decode()         # what k3d's front end sets
    assert got == [png] and v.last_png == png
    v.plot.screenshot = base64.b64encode(png + b"1").decode()
    assert got == [png]                                         # asked once, answered once


def test_overlays_go_as_named_objects_and_hide_when_absent():
    from lib.solvers.masonry.gradient import analyze_and_gradient
    a = _stack()
    res, grad = analyze_and_gradient(a)
    v = View3D()
    v.show_assembly(a, overlays=s3.assembly_overlays(a, res, grad))
    names = {o.name for o in v.plot.objects}
    assert {"model", "overlay:interfaces", "overlay:forces"} <= names
    v.show_assembly(a)                                          # no overlays now
    assert not v._extra["interfaces"].visible and not v._extra["arrows:forces"].visible


def test_a_building_selection_is_one_storeys_element_or_one_grid_member():
    from lib.solvers.structural import check_building
    from lib.views.plan import PlanResult, shown_grid, PlanView
    b = load_document((ROOT / "examples/buildings/02_house_two_storey.json").read_text())
    result = PlanResult(check=check_building(b))
    v = View3D()
    v.show_building(b, result, "kinds", selection="boundary", level=1)
    parts = v.mesh.parts
    tinted = {k for k in range(len(parts)) if s3.part_colours(v.mesh)[k] != v._base_colours[k]}
    assert tinted and all(parts[k].id == "boundary" and parts[k].level == 1 for k in tinted)
    assert tinted == {k for k, p in enumerate(parts) if p.id == "boundary" and p.level == 1}
    # a grid member, as the plan's target names it: a column of the ground floor
    grid, _ = shown_grid(result, PlanView(level=0))
    i = next(k for k, c in enumerate(grid.columns) if not c.is_wall) if any(not c.is_wall for c in grid.columns) else 0
    v.select(level=0, grid=("column", i))
    (k,) = s3.selected_parts(v.mesh, level=0, grid=("column", i))
    assert parts[k].id == grid.columns[i].id and parts[k].kind == "column"
    assert len(v._extra["lines:selection"].vertices) == 24            # the column's box, 12 edges
    assert {j for j in range(len(parts)) if s3.part_colours(v.mesh)[j] != v._base_colours[j]} == {k}


def test_a_selection_dropped_by_the_page_is_dropped_in_3d_and_the_same_overlays_are_not_resent():
    from lib.solvers.masonry.gradient import analyze_and_gradient
    a = _stack()
    res, grad = analyze_and_gradient(a)
    ov = s3.assembly_overlays(a, res, grad)
    v = View3D()
    v.show_assembly(a, overlays=ov, selection="b")
    assert v._extra["lines:selection"].visible and v.selected == ("b", None, None)
    sent = []
    v._extra["interfaces"].observe(lambda c: sent.append(c["name"]), names=["vertices", "colors"])
    v.show_assembly(a, overlays=ov)                       # the page's state has no selection now
    assert not v._extra["lines:selection"].visible and v.selected is None
    assert (np.asarray(v._mesh_obj.colors) == s3.assembly_mesh(a).colours).all()
    assert sent == [] and v.sent_geometry == 1


def test_zoom_moves_the_camera_toward_its_target():
    v = View3D()
    v.show_assembly(_stack())
    cam = np.array(v.plot.camera)
    v.zoom(2.0)
    new = np.array(v.plot.camera)
    assert new[3:] == pytest.approx(cam[3:])
    assert np.linalg.norm(new[:3] - new[3:6]) == pytest.approx(np.linalg.norm(cam[:3] - cam[3:6]) / 2)


def test_the_html_exporter_is_not_sent_but_the_module_is():
    v = View3D()
    sent = []
    v.plot.send = lambda content, buffers=None: sent.append((content.get("msg_type"), sum(len(b) for b in buffers or ())))
    v.plot._handle_custom_msg({"msg_type": "fetch_snapshot_source"}, [])
    assert sent == []                                  # 844 kB the view has no menu for
    v.plot._handle_custom_msg({"msg_type": "fetch_widget_module"}, [])
    assert sent and sent[0][0] == "widget_module" and sent[0][1] > 1_000_000


def test_showing_the_same_state_again_sends_nothing():
    a = _stack()
    v = View3D()
    cons = frozenset({("a", "fix")})
    v.show_assembly(a, s3.block_colours(a, cons), selection="b")
    watch = Traits(v._mesh_obj)
    outline = []
    v._extra["lines:selection"].observe(lambda c: outline.append(c["name"]), names=["vertices", "indices", "visible"])
    n = v.sent_colours
    for _ in range(3):                         # a page renders after every change of its state
        v.show_assembly(a, s3.block_colours(a, cons), selection="b")
    assert watch.changes == [] and outline == [] and v.sent_colours == n and v.sent_geometry == 1
