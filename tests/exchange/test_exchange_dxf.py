"""DXF drawings read back with ezdxf: walls, rooms, structure, precast panels, irregular rooms, blocks."""
import math

import pytest
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from lib.exchange import export
from lib.model import Assembly

from .conftest import BUILDINGS, ROOT, box_building, load_building, read_dxf

PLAN_LAYERS = {"BOUNDARY", "WALLS", "ROOMS", "STAIRS", "VOIDS", "OPENINGS", "COLUMNS", "COLUMNS_WALL", "BEAMS", "SLABS"}


def polylines(block, layer):
    return [e for e in block if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == layer]


def polygon(pl) -> Polygon:
    return Polygon([(x, y) for x, y, *_ in pl.get_points()])


def test_box_walls_are_four_polylines_with_outer_8x5_and_inner_7_5x4_5():
    """The 8 m × 5 m box at 0.25 m walls: four closed wall polylines; their union's outer
    outline is 8 × 5 m and its inner outline 7.5 × 4.5 m (area 40 − 33.75 = 6.25 m²)."""
    doc = read_dxf(export(box_building(), "dxf"))
    assert doc.dxfversion == "AC1024"                       # R2010
    assert doc.header["$INSUNITS"] == 6                     # metres
    assert PLAN_LAYERS <= {layer.dxf.name for layer in doc.layers}
    # it opens on the drawing: the extents hold the plan (and its label below)
    (x0, y0, _), (x1, y1, _) = doc.header["$EXTMIN"], doc.header["$EXTMAX"]
    assert x0 <= 0 and y0 < 0 and x1 >= 8 and y1 >= 5 and x1 - x0 < 10 and y1 - y0 < 8
    walls = polylines(doc.blocks["L0"], "WALLS")
    assert len(walls) == 4 and all(w.closed for w in walls)
    union = unary_union([polygon(w) for w in walls])
    assert union.area == pytest.approx(6.25, abs=1e-9)
    assert Polygon(union.exterior).equals(box(0, 0, 8, 5))
    assert len(union.interiors) == 1
    assert Polygon(union.interiors[0]).equals(box(0.25, 0.25, 7.75, 4.75))
    # no two pieces overlap: the pieces' areas add up to the union's
    assert sum(polygon(w).area for w in walls) == pytest.approx(6.25, abs=1e-9)


def test_interior_wall_is_centred_on_the_room_side():
    """Two rooms of a 10 × 6 m plan meeting at x = 4: the wall between them is 3.875–4.125 m."""
    from lib.model import Building
    b = Building.from_dict({"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 10, 6], "rooms": [
        {"id": "A", "name": "A", "rect": [0, 0, 4, 6]}, {"id": "B", "name": "B", "rect": [4, 0, 10, 6]}]}]})
    walls = [polygon(p) for p in polylines(read_dxf(export(b, "dxf")).blocks["L0"], "WALLS")]
    assert len(walls) == 5
    inner = [w for w in walls if w.bounds[0] > 0.25 and w.bounds[2] < 9.75]
    assert [tuple(round(v, 9) for v in w.bounds) for w in inner] == [(3.875, 0.25, 4.125, 5.75)]


@pytest.mark.parametrize("path", BUILDINGS, ids=lambda p: p.stem)
def test_every_room_is_one_closed_polyline_with_its_area_and_name(path):
    b = load_building(path)
    doc = read_dxf(export(b, "dxf"))
    for lv in b.levels:
        block = doc.blocks[lv.id]
        rooms = polylines(block, "ROOMS")
        texts = [e for e in block if e.dxftype() == "TEXT" and e.dxf.layer == "ROOMS"]
        assert len(rooms) == len(lv.rooms)
        for room in lv.rooms:
            x0, y0, x1, y1 = room.rect
            matches = [p for p in rooms if polygon(p).equals(box(*room.rect))]
            assert len(matches) == 1 and matches[0].closed, room.id
            assert abs(polygon(matches[0]).area - (x1 - x0) * (y1 - y0)) <= 1e-6
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            near = [t.dxf.text for t in texts if math.hypot(t.dxf.align_point.x - cx, t.dxf.align_point.y - cy) < 0.5]
            assert (room.name or room.id) in near
            assert f"{(x1 - x0) * (y1 - y0):.2f} m²" in near


@pytest.mark.parametrize("path", BUILDINGS, ids=lambda p: p.stem)
def test_each_level_has_a_block_a_sheet_and_its_openings(path):
    b = load_building(path)
    doc = read_dxf(export(b, "dxf"))
    inserts = [e for e in doc.modelspace() if e.dxftype() == "INSERT"]
    assert [i.dxf.name for i in inserts] == [lv.id for lv in b.levels]
    sheets = [name for name in doc.layouts.names() if name != "Model"]
    assert len(sheets) == len(b.levels)
    for lv in b.levels:
        block = doc.blocks[lv.id]
        assert len(polylines(block, "OPENINGS")) == len(lv.openings)
        assert len([p for p in polylines(block, "STAIRS") if p.closed]) == len(lv.stairs)   # + the run arrows
        assert len(polylines(block, "VOIDS")) == len(lv.voids)
        # the walls and the openings cut out of them cover the wall region exactly once
        walls = unary_union([polygon(p) for p in polylines(block, "WALLS")])
        env = lv.envelope()
        outer = env.difference(env.buffer(-b.materials.wall_thickness_m, join_style=2))
        assert walls.difference(env).area < 1e-9
        assert outer.difference(walls).area <= sum(op.width_m for op in lv.openings) * b.materials.wall_thickness_m + 1e-6


def test_accepted_optimization_columns_are_on_the_columns_layer(optimized_house):
    doc = read_dxf(export(optimized_house, "dxf"))
    for lv in optimized_house.levels:
        block = doc.blocks[lv.id]
        real = [(round(c.dxf.center.x, 6), round(c.dxf.center.y, 6)) for c in block
                if c.dxftype() == "CIRCLE" and c.dxf.layer == "COLUMNS"]
        for col in lv.columns:
            assert (col.x, col.y) in real
        beams = [((round(e.dxf.start.x, 6), round(e.dxf.start.y, 6)), (round(e.dxf.end.x, 6), round(e.dxf.end.y, 6)))
                 for e in block if e.dxftype() == "LINE" and e.dxf.layer == "BEAMS"]
        for bm in lv.beams:   # a stored beam is split where other beams cross it: its pieces cover it
            on = [s for s in beams if _on_segment(s, bm)]
            assert sum(math.dist(*s) for s in on) == pytest.approx(bm.length_m, abs=1e-6)
    walls = [c for c in doc.blocks["U"] if c.dxftype() == "CIRCLE" and c.dxf.layer == "COLUMNS_WALL"]
    assert walls and all(c.dxf.radius == pytest.approx(0.125) for c in walls)


def _on_segment(seg, bm):
    (ax, ay), (bx, by) = seg
    if abs(bm.y1 - bm.y0) < 1e-9:
        return abs(ay - bm.y0) < 1e-6 and abs(by - bm.y0) < 1e-6 and min(bm.x0, bm.x1) - 1e-6 <= min(ax, bx) \
            and max(ax, bx) <= max(bm.x0, bm.x1) + 1e-6
    return abs(ax - bm.x0) < 1e-6 and abs(bx - bm.x0) < 1e-6 and min(bm.y0, bm.y1) - 1e-6 <= min(ay, by) \
        and max(ay, by) <= max(bm.y0, bm.y1) + 1e-6


def test_structure_can_be_left_out():
    b = load_building(ROOT / "examples" / "buildings" / "02_house_two_storey.json")
    doc = read_dxf(export(b, "dxf", structure=False))
    assert not [e for e in doc.blocks["L0"] if e.dxf.layer in ("COLUMNS", "COLUMNS_WALL", "BEAMS", "SLABS")]


def test_precast_panels_are_rectangles_on_panels_and_panels_cut(cast_flat):
    """Every panel of the casting is one rectangle: as many on PANELS as full panels and on
    PANELS_CUT as cut panels, each as wide as its panel and half a wall thick."""
    casting = cast_flat.casting
    doc = read_dxf(export(cast_flat.layout, "dxf", casting=casting))
    assert doc.header["$INSUNITS"] == 6
    storeys = cast_flat.layout.program.storeys
    full = [p for s in range(storeys) for p in polylines(doc.blocks[f"S{s}"], "PANELS")]
    cut = [p for s in range(storeys) for p in polylines(doc.blocks[f"S{s}"], "PANELS_CUT")]
    assert len(full) == sum(casting.panels)
    assert len(cut) == casting.cuts_optimized
    half = cast_flat.layout.program.wall_thickness_m / 2
    widths = sorted(round(w * 1000) for w in cast_flat.layout.program.panels_m)
    for p in full:
        x0, y0, x1, y1 = polygon(p).bounds
        along, across = max(x1 - x0, y1 - y0), min(x1 - x0, y1 - y0)
        assert across == pytest.approx(half, abs=1e-9)
        assert round(along * 1000) in widths
    for p in cut:
        x0, y0, x1, y1 = polygon(p).bounds
        assert 0 < max(x1 - x0, y1 - y0) < min(widths) / 1000 + 1e-9 or min(x1 - x0, y1 - y0) < half - 1e-9
    rooms = polylines(doc.blocks["S0"], "ROOMS")
    assert len(rooms) == len(cast_flat.layout.storey_rooms(0))
    assert sum(polygon(p).area for p in rooms) == pytest.approx(sum(r.area_m2 for r in cast_flat.layout.rooms
                                                                    if r.storey == 0), abs=1e-6)
    layers = [e for e in doc.blocks["S0"] if e.dxftype() == "LINE" and e.dxf.layer == "WALL_LAYERS"]
    assert len(layers) == sum(1 for p in casting.pieces_optimized if p.storey == 0)


def test_raster_rooms_keep_their_polygons_names_and_areas():
    from lib.solvers.irregular.raster import RasterLayout, RasterRoom
    a = box(0, 0, 4, 3)
    b = Polygon([(4, 0), (9, 0), (9, 3), (6, 3), (6, 5), (4, 5)])     # an L: 15 + 4 m²
    lay = RasterLayout((RasterRoom("living", 0, 0, None, a.area, 12.0, 0.0, a),
                        RasterRoom("kitchen", 1, 1, None, b.area, 19.0, 0.0, b)), 0, 0.0, 10, 0)
    doc = read_dxf(export(lay, "dxf"))
    rooms = polylines(doc.modelspace(), "ROOMS")
    assert sorted(round(polygon(p).area, 9) for p in rooms) == [12.0, 19.0]
    assert any(polygon(p).equals(b) for p in rooms) and any(polygon(p).equals(a) for p in rooms)
    names = {t.dxf.text for t in doc.modelspace() if t.dxftype() == "TEXT"}
    assert {"living", "kitchen", "12.00 m²", "19.00 m²"} <= names


def test_wall_components_are_drawn_as_centre_lines():
    from lib.model import ComponentSet
    cs = ComponentSet.from_json((ROOT / "examples" / "irregular" / "03_components_bars_T_L.json").read_text())
    doc = read_dxf(export(cs, "dxf"))
    lines = [e for e in doc.modelspace() if e.dxftype() == "LINE" and e.dxf.layer == "WALLS"]
    assert len(lines) == sum(len(c.segments()) for c in cs.components)
    assert polygon(polylines(doc.modelspace(), "BOUNDARY")[0]).equals(box(*cs.boundary_m))


def test_masonry_blocks_are_meshes_with_their_vertices_and_faces():
    path = sorted((ROOT / "examples" / "assemblies").glob("*.json"))[0]
    a = Assembly.from_json(path.read_text())
    doc = read_dxf(export(a, "dxf"))
    meshes = [e for e in doc.modelspace() if e.dxftype() == "MESH"]
    assert len(meshes) == len(a.blocks)
    for m, blk in zip(meshes, a.blocks):
        assert m.dxf.layer == ("BLOCKS_SUPPORT" if blk.support else "BLOCKS")
        assert [c for v in m.vertices for c in v] == pytest.approx([c for v in blk.vertices for c in v], abs=1e-12)
        assert [tuple(f) for f in m.faces] == [tuple(f) for f in blk.faces]


def test_vector_result_and_irregular_document():
    """A vector result draws its rooms and its wall components; an irregular document
    (program + components) draws its components and outline, or the rooms of ``result``."""
    from lib.exchange import formats_for
    from lib.model import ComponentSet
    from lib.solvers.irregular.vector import VectorResult, VectorRoom
    cs = ComponentSet.from_json((ROOT / "examples" / "irregular" / "03_components_bars_T_L.json").read_text())
    x0, y0, x1, y1 = cs.boundary_m
    left, right = box(x0, y0, (x0 + x1) / 2, y1), box((x0 + x1) / 2, y0, x1, y1)
    res = VectorResult((VectorRoom("Hall", 0, left, left.area, left.area, left, left.area, 1.0, 0.0),
                        VectorRoom("Living", 1, right, right.area, right.area, right, right.area, 1.0, 0.0)),
                       "ok", cs, (left, right), 0.0, 1.0, "exact", 1, 1, 0.0)
    doc = read_dxf(export(res, "dxf"))
    rooms = polylines(doc.modelspace(), "ROOMS")
    assert sorted(round(polygon(p).area, 9) for p in rooms) == sorted(round(p.area, 9) for p in (left, right))
    assert {"Hall", "Living"} <= {t.dxf.text for t in doc.modelspace() if t.dxftype() == "TEXT"}
    assert len([e for e in doc.modelspace() if e.dxftype() == "LINE"]) == sum(len(c.segments()) for c in cs.components)

    from lib.model import IrregularDocument, Program
    program = Program.from_json((ROOT / "examples" / "irregular" / "01_program_I.json").read_text())
    assert formats_for(IrregularDocument(program)) == ()
    with pytest.raises(ValueError, match="no wall components"):
        export(IrregularDocument(program), "dxf")
    plain = read_dxf(export(IrregularDocument(program, cs), "dxf"))
    assert not polylines(plain.modelspace(), "ROOMS") and polylines(plain.modelspace(), "BOUNDARY")
    with_rooms = read_dxf(export(IrregularDocument(program, cs), "dxf", result=res))
    assert len(polylines(with_rooms.modelspace(), "ROOMS")) == 2


def test_one_level_per_file_at_true_coordinates():
    b = load_building(ROOT / "examples" / "buildings" / "02_house_two_storey.json")
    doc = read_dxf(export(b, "dxf", level="L1"))
    inserts = [e for e in doc.modelspace() if e.dxftype() == "INSERT"]
    assert [i.dxf.name for i in inserts] == ["L1"] and tuple(inserts[0].dxf.insert) == (0.0, 0.0, 0.0)
    assert [n for n in doc.layouts.names() if n != "Model"] == ["L1 +2.90"]
    with pytest.raises(ValueError, match="no level 'L7'; its levels are L0, L1"):
        export(b, "dxf", level="L7")
