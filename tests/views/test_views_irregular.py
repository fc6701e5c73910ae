"""lib.views.irregular: scene contents with known geometry, hit-test priority, edits, scale."""
import math

import pytest
import shapely

from lib.model import Component, ComponentSet, IrregularDocument, Program
from lib.views import irregular as V
from lib.views.draw import Circle, Poly, Text


@pytest.fixture
def program():
    return Program.from_dict({"schema": 1, "rooms": [{"name": "Foyer", "area_m2": 8}, {"name": "Dining", "area_m2": 12},
                                                     {"name": "Connecting hall", "area_m2": 6}],
                              "adjacency": [["Foyer", "Dining"], ["Dining", "Connecting hall"]],
                              "scale_m_per_px": 0.05})


@pytest.fixture
def walls():
    return ComponentSet((0.0, 0.0, 10.0, 8.0), (Component("long", "bar", 5.0, 4.0, 0.0, (8.0,)),
                                                 Component("short", "bar", 5.0, 4.0, 90.0, (2.0,))))


def test_scale_from_the_image_width_and_from_a_known_length():
    assert V.scale_from_width(400, 20.0) == pytest.approx(0.05)
    # the points are 5 m apart at 0.05 m/px (100 px); they are really 10 m apart
    assert V.scale_from_length((0.0, 0.0), (3.0, 4.0), 0.05, 10.0) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="same"):
        V.scale_from_length((1.0, 1.0), (1.0, 1.0), 0.05, 3.0)
    with pytest.raises(ValueError, match="open an image"):
        V.scale_from_width(0, 10.0)
    with pytest.raises(ValueError, match="above 0"):
        V.scale_from_width(100, -2.0)
    assert V.scale_text(0.05, 400, 300) == "0.05 m per pixel; the image is 20.0 × 15.0 m"


def test_set_scale_is_saved_in_the_program(program):
    p, what = V.set_scale(program, 0.025)
    assert p.scale_m_per_px == 0.025 and Program.from_dict(p.to_dict()).scale_m_per_px == 0.025
    assert "0.025 m per pixel" in what
    with pytest.raises(ValueError):
        V.set_scale(program, float("nan"))


def test_hit_prefers_the_nearest_wall_then_the_smallest_component(walls):
    # on both walls at their crossing (5, 4): equally near, the shorter component wins
    assert V.hit_component(walls, 5.0, 4.0, 0.2) == "short"
    # on the long bar away from the crossing
    assert V.hit_component(walls, 8.0, 4.1, 0.2) == "long"
    # near the short bar's arm, nearer to it than to the long one
    assert V.hit_component(walls, 5.05, 4.8, 0.2) == "short"
    assert V.hit_component(walls, 1.0, 7.0, 0.2) is None


def test_room_at_picks_the_smallest_polygon():
    big, small = shapely.box(0, 0, 10, 10), shapely.box(2, 2, 4, 4)
    assert V.room_at([big, small], 3.0, 3.0) == 1
    assert V.room_at([big, small], 8.0, 8.0) == 0
    assert V.room_at([big, small], 20.0, 8.0) is None


def test_vector_scene_draws_the_outline_regions_walls_and_selection(program, walls):
    from lib.solvers.irregular import detect_regions
    regions = detect_regions(walls)
    doc = IrregularDocument(program, walls)
    prims = V.scene(doc, None, V.IrregularView(mode="vector", selected="short"), regions=regions)
    outline = [p for p in prims if isinstance(p, Poly) and p.width_px == 3 and p.closed]
    assert outline[0].points == ((0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (0.0, 8.0))
    region_polys = [p for p in prims if isinstance(p, Poly) and p.fill == "#eef2f8"]
    assert len(region_polys) == len(regions)
    assert sum(shapely.Polygon(p.points).area for p in region_polys) == pytest.approx(
        sum(r.area for r in regions), rel=1e-9)
    sel = [p for p in prims if isinstance(p, Poly) and p.stroke == V.SELECTED]
    assert len(sel) == 1 and sel[0].points[0] == pytest.approx((5.0, 3.0)) and sel[0].points[1] == pytest.approx((5.0, 5.0))


def test_raster_scene_shows_the_measured_length(program):
    doc = IrregularDocument(program)
    prims = V.scene(doc, None, V.IrregularView(mode="raster", measure=((0.0, 0.0), (3.0, 4.0))))
    assert sum(isinstance(p, Circle) for p in prims) == 2
    assert [t.text for t in prims if isinstance(t, Text)] == ["5.00 m at this scale"]


def test_graph_scene_writes_whole_names(program):
    """Finding 9: graph nodes read "Foye", "Dini"."""
    pos = V.graph_positions(program)
    names = [t.text for t in V.graph_scene(program, pos) if isinstance(t, Text)]
    assert names == ["Foyer", "Dining", "Connecting hall"]
    # every label fits the canvas at 11 px sans-serif (about 0.6 em a character)
    for t in (t for t in V.graph_scene(program, pos) if isinstance(t, Text)):
        half = 0.6 * 11 * len(t.text) / 2
        assert half <= t.at[0] <= V.GRAPH_W - half and 0 < t.at[1] < V.GRAPH_H
    assert V.graph_hit(pos, *pos["Dining"]) == "Dining"


def test_program_edits_carry_names_into_connections_and_refuse_in_plain_words(program):
    p, what = V.edit_room(program, "Foyer", "name", "Entry")
    assert ("Entry", "Dining") in p.adjacency and what == "Renamed Foyer to Entry"
    with pytest.raises(ValueError, match="already a room named 'Dining'"):
        V.edit_room(program, "Foyer", "name", "Dining")
    p, _ = V.edit_room(program, "Dining", "width_m", 3.0)
    assert p.room("Dining").width_m == 3.0
    p, _ = V.edit_room(p, "Dining", "width_m", 0)
    assert p.room("Dining").width_m is None
    p, what = V.toggle_connection(program, "Foyer", "Connecting hall")
    assert len(p.adjacency) == 3 and what.startswith("Connected")
    p, _ = V.remove_room(program, "Dining")
    assert p.adjacency == ()
    p, what = V.add_room(program)
    assert p.rooms[-1].name == "Room 4" and p.rooms[-1].area_m2 == 10.0


def test_component_edits(walls):
    cs, cid = V.add_component(walls, "L")
    assert cid == "L1" and V.component(cs, cid).lengths_m == (3.0, 3.0) and V.component(cs, cid).x_m == 5.0
    cs = V.rotate_component(cs, cid, 90.0)
    (a, b), _ = V.component(cs, cid).segments()
    assert b == pytest.approx((5.0, 7.0))   # the first arm now points north
    cs = V.set_lengths(cs, cid, "2, 1")
    assert V.component(cs, cid).lengths_m == (2.0, 1.0)
    with pytest.raises(ValueError, match="2 positive lengths"):
        V.set_lengths(cs, cid, "2")
    cs = V.move_component(cs, cid, 1.0, 1.0)
    assert (V.component(cs, cid).x_m, V.component(cs, cid).y_m) == (1.0, 1.0)
    cs = V.delete_component(cs, cid)
    assert cs == walls
    with pytest.raises(ValueError, match="select a component"):
        V.delete_component(cs, None)


def test_document_json_round_trip_with_an_image(program, walls):
    from lib.solvers.irregular.synthetic import png_bytes
    import numpy as np
    png = png_bytes(np.full((10, 12, 3), 200, np.uint8))
    doc = V.with_image(IrregularDocument(program, walls), "sketch.png", png)
    back = IrregularDocument.from_dict(doc.to_dict())
    assert back == doc and V.image_bytes(back) == png
    assert doc.to_dict()["type"] == "irregular"
    assert math.isclose(back.program.scale_m_per_px, 0.05)


def _layout_of(rooms, door_m=0.9):
    """A raster result holding rooms given as {name: polygon} (whole regions 0, 1, …)."""
    from lib.solvers.irregular.raster import RasterLayout, RasterResult, RasterRoom
    rs = tuple(RasterRoom(n, k, k, None, p.area, p.area, 0.0, p) for k, (n, p) in enumerate(rooms.items()))
    return RasterResult((RasterLayout(rs, 0, 0.0, 1, 0, door_m=door_m),), "ok", 1, 0.1, 10.0)


def test_every_required_connection_gets_a_door_in_the_wall_its_rooms_share():
    """Issue 20 #8: the result showed no door; a door goes in the middle of the shared wall
    (two 4 x 3 m rooms side by side: the wall x = 4, y from 0 to 3, the door 0.9 m centred at 1.5)."""
    prog = Program.from_dict({"schema": 1, "scale_m_per_px": 0.05, "door_m": [0.9, 2.1],
                              "rooms": [{"name": "A", "area_m2": 12}, {"name": "B", "area_m2": 12},
                                        {"name": "C", "area_m2": 12}],
                              "adjacency": [["A", "B"], ["B", "C"]]})
    rooms = {"A": shapely.box(0, 0, 4, 3), "B": shapely.box(4.2, 0, 8, 3),   # a 0.2 m wall between A and B
             "C": shapely.box(8, 0, 12, 3)}
    doc = IrregularDocument(prog, None)
    view = V.IrregularView(mode="raster")
    marks = V.door_marks(doc, view, _layout_of(rooms))
    assert [(m.a, m.b) for m in marks] == [("A", "B"), ("B", "C")]
    (a0, a1), (b0, b1) = marks[0].ends_m, marks[1].ends_m
    assert sorted([a0, a1]) == [pytest.approx((4.1, 1.05)), pytest.approx((4.1, 1.95))]   # in the wall's middle
    assert sorted([b0, b1]) == [pytest.approx((8.0, 1.05)), pytest.approx((8.0, 1.95))]
    prims = V.scene(doc, _layout_of(rooms), view)
    leaves = [p for p in prims if isinstance(p, Poly) and p.stroke == V.DOOR and not p.dash]
    assert len(leaves) == 2
    # a leaf swings into the first room of its connection, a door's width long
    (x0, y0), (x1, y1) = leaves[0].points
    assert math.dist((x0, y0), (x1, y1)) == pytest.approx(0.9, abs=1e-6)
    assert rooms["A"].contains(shapely.Point(x1, y1)) or rooms["A"].distance(shapely.Point(x1, y1)) < 1e-6
    # a connection whose rooms do not touch gets no door (the table says it is missing)
    far = dict(rooms, C=shapely.box(9, 0, 12, 3))
    assert [(m.a, m.b) for m in V.door_marks(doc, view, _layout_of(far))] == [("A", "B")]


def test_docstring_examples_of_the_view_module():
    """The view module's docstring examples (the canvas's box, the region count a program
    suggests, the messages) are exact answers."""
    import doctest
    result = doctest.testmod(V, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 8 and result.failed == 0


def test_a_document_change_drops_what_belonged_to_the_old_document(program, walls):
    """A raster result stays while the program and the regions do, a vector result while the
    program and the walls do; either goes with the program."""
    import dataclasses
    s = V.IrregularState(IrregularDocument(program, walls), seg=object(), raster="raster", vector="vector",
                         busy="Synthesize", view=V.IrregularView(result=2))
    moved = V.with_components(s, V.move_component(walls, "short", 6.0, 4.0))
    after = V.after_document_change(s, dataclasses.replace(moved, vector="vector"))
    assert (after.raster, after.vector, after.busy) == ("raster", None, "")
    assert after.view.result == 2                       # the raster result shown stays shown
    renamed, _ = V.edit_room(program, "Foyer", "name", "Entry")
    after = V.after_document_change(s, dataclasses.replace(s, doc=dataclasses.replace(s.doc, program=renamed)))
    assert (after.raster, after.vector, after.view.result) == (None, None, 0)
    assert V.after_document_change(s, dataclasses.replace(s, busy="x")).raster == "raster"   # no document change


def test_settings_round_trip_and_a_new_count_segments_again(program):
    import numpy as np
    img = np.full((60, 90, 3), 250, np.uint8)
    img[10:50, 10:44] = (200, 40, 40)
    img[10:50, 46:80] = (40, 40, 200)
    s = V.resegmented(V.IrregularState(IrregularDocument(program), image=img))
    assert len(s.seg.regions) == 2
    from lib.views.interaction import ViewTransform
    t = ViewTransform(55.0, 12.5, 400.0)
    zoomed = V.with_settings(s, {"zoom": {"box_m": list(V.view_box(s)), "mode": "raster", "scale_px_per_m": 55.0,
                                          "tx_px": 12.5, "ty_px": 400.0}})
    assert zoomed.transform(640, 440) == t and zoomed.seg is s.seg      # a zoom alone segments nothing
    back = V.with_settings(s, V.settings_of(zoomed))
    assert back.transform(640, 440) == t
    again = V.with_settings(zoomed, {"regions": 5, "method": "graph"})
    assert again.seg is not s.seg and again.view.regions == 5 and again.seg.method == "graph"
    assert again.transform(640, 440) == t                                # the same box: the zoom stays
    other = V.with_settings(zoomed, {"mode": "vector"})
    assert other.view.mode == "vector" and other.transform(640, 440) != t   # the zoom was for the image


def test_regions_text_keeps_each_note_a_clause_of_its_own():
    """A photographed sketch gets three notes (doors left open, the drawing straightened, strokes
    read as walls): joined by a space they ran together into one sentence without a break."""
    from types import SimpleNamespace as S

    from lib.views.irregular import regions_text
    text = regions_text(S(regions=(), doors=(), notes=(
        "4 gaps were left open; draw the wall or widen the program's door",
        "the drawing was turned by 3.7° and was straightened to read it",
        "the image looks like a hand-drawn plan.")))
    assert text == ("0 regions (4 gaps were left open; draw the wall or widen the program's door; the drawing "
                    "was turned by 3.7° and was straightened to read it; the image looks like a hand-drawn plan)")
