"""Document model: JSON round trips, every rejected input, every example loads."""
import json
import pathlib

import pytest
from hypothesis import given, settings, strategies as st

from lib.model import (Assembly, Beam, Block, Building, Column, DocumentError, Level, Materials, Opening, Program,
                       ProgramRoom, Projection, Room, Stair, Void, apply_preset, load_document)
from lib.model._read import MAX_DOCUMENT_BYTES

ROOT = pathlib.Path(__file__).resolve().parents[2]


def level(**kw):
    base = {"id": "L0", "height_m": 3.0, "boundary": [0, 0, 10, 8]}
    base.update(kw)
    return base


def building(*levels, **kw):
    doc = {"schema": 1, "levels": list(levels) or [level()]}
    doc.update(kw)
    return doc


def error_of(cls, doc) -> DocumentError:
    text = doc if isinstance(doc, str) else json.dumps(doc)
    with pytest.raises(DocumentError) as info:
        cls.from_json(text)
    return info.value


# ---- round trips -------------------------------------------------------------------------------
def test_minimal_building_round_trip_fills_defaults():
    b = Building.from_json(json.dumps(building()))
    assert b.levels[0].boundary == (0.0, 0.0, 10.0, 8.0)
    assert b.materials == Materials()
    text = b.to_json()
    assert Building.from_json(text) == b
    assert Building.from_json(text).to_json() == text
    assert json.loads(text)["schema"] == 1


def test_save_is_strict_json():
    b = Building.from_json(json.dumps(building()))
    assert "NaN" not in b.to_json()
    # allow_nan=False: an impossible float in a hand-built document cannot be written
    bad = Building(levels=(Level("L0", float("nan"), (0, 0, 1, 1)),))
    with pytest.raises(ValueError):
        bad.to_json()


coord = st.integers(min_value=-200, max_value=200).map(lambda v: v * 0.05)
size = st.integers(min_value=2, max_value=100).map(lambda v: v * 0.1)


@st.composite
def buildings(draw):
    n_levels = draw(st.integers(1, 3))
    x0, y0 = draw(coord), draw(coord)
    w, h = draw(size), draw(size)
    boundary = (x0, y0, x0 + w, y0 + h)
    levels = []
    counter = iter(range(10_000))
    for i in range(n_levels):
        rooms = []
        for _ in range(draw(st.integers(0, 4))):
            fx0 = draw(st.floats(0, 0.5)); fy0 = draw(st.floats(0, 0.5))
            fx1 = draw(st.floats(0.55, 1)); fy1 = draw(st.floats(0.55, 1))
            rooms.append(Room(f"R{next(counter)}", (x0 + fx0 * w, y0 + fy0 * h, x0 + fx1 * w, y0 + fy1 * h),
                              draw(st.text(max_size=8))))
        stairs = ()
        if draw(st.booleans()):
            stairs = (Stair(f"S{next(counter)}", (x0, y0, x0 + w / 4, y0 + h / 2), draw(st.sampled_from(["+x", "-x", "+y", "-y"])),
                            draw(st.floats(0.1, 0.9))),)
        openings = ()
        if draw(st.booleans()):
            openings = (Opening(f"O{next(counter)}", "window", "boundary", "south", 0.0, w / 2, 1.0, 0.5),)
        columns = tuple(Column(f"C{next(counter)}", x0 + draw(st.floats(0, 1)) * w, y0 + draw(st.floats(0, 1)) * h)
                        for _ in range(draw(st.integers(0, 2))))
        beams = (Beam(f"B{next(counter)}", x0, y0 + h / 2, x0 + w, y0 + h / 2),) if draw(st.booleans()) else ()
        levels.append(Level(f"L{next(counter)}", draw(st.floats(2.2, 5)), boundary, rooms=tuple(rooms),
                            columns=columns, beams=beams,
                            stairs=stairs, voids=(Void(f"V{next(counter)}", boundary),) if draw(st.booleans()) else (),
                            openings=openings, C_col_kN=draw(st.one_of(st.none(), st.floats(100, 1e5)))))
    mats = Materials(draw(st.floats(1, 1e5)), draw(st.floats(1, 1e5)), draw(st.floats(1, 1e5)), draw(st.floats(1, 100)),
                     draw(st.floats(0.1, 0.6)))
    return Building(levels=tuple(levels), materials=mats, name=draw(st.text(max_size=20)))


@settings(max_examples=60, deadline=None)
@given(buildings())
def test_building_save_load_save_is_identity(b):
    text = b.to_json()
    assert Building.from_json(text).to_json() == text
    assert Building.from_json(text) == b


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["living", "bedroom", "bath", "kitchen", "hall"]),
                          st.floats(1, 80)), min_size=1, max_size=8), st.integers(1, 3))
def test_program_round_trip(rooms, storeys):
    p = Program(rooms=tuple(ProgramRoom(f"r{i}", a, k, i % storeys) for i, (k, a) in enumerate(rooms)),
                adjacency=tuple((f"r{i}", f"r{i + 1}") for i in range(len(rooms) - 1)), storeys=storeys,
                outline_m=(12.0, 9.0))
    text = p.to_json()
    assert Program.from_json(text) == p
    assert Program.from_json(text).to_json() == text


def cube(bid, z0=0.0, support=False):
    v = [[0, 0, z0], [1, 0, z0], [1, 1, z0], [0, 1, z0], [0, 0, z0 + 1], [1, 0, z0 + 1], [1, 1, z0 + 1], [0, 1, z0 + 1]]
    f = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return {"id": bid, "vertices": v, "faces": f, "support": support}


def test_assembly_round_trip():
    doc = {"schema": 1, "unit_weight_kN_m3": 22.0, "friction": 0.6, "blocks": [cube("ground", -1, True), cube("b1")],
           "cables": [{"id": "c1", "start": {"block": "b1", "point": [0.5, 0.5, 1]}, "end": {"block": None, "point": [3, 0.5, 0]}}]}
    a = Assembly.from_json(json.dumps(doc))
    assert a.block("b1").vertices[6] == (1.0, 1.0, 1.0)
    assert a.cables[0].end.block is None
    assert Assembly.from_json(a.to_json()) == a


# ---- rejected input: each names the field ---------------------------------------------------------
BAD_BUILDINGS = [
    ("NaN", '{"schema": 1, "levels": [{"id": "L0", "height_m": NaN, "boundary": [0, 0, 10, 8]}]}', "levels[0].height_m"),
    ("Infinity", '{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, Infinity, 8]}]}', "levels[0].boundary[2]"),
    ("overflow", '{"schema": 1, "levels": [{"id": "L0", "height_m": 1e999, "boundary": [0, 0, 10, 8]}]}', "levels[0].height_m"),
    ("duplicate key", '{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "height_m": 4, "boundary": [0, 0, 10, 8]}]}', "levels[0].height_m"),
    ("zero height", building(level(height_m=0)), "levels[0].height_m"),
    ("negative width", building(level(boundary=[5, 0, 1, 8])), "levels[0].boundary"),
    ("zero depth", building(level(rooms=[{"id": "r", "rect": [0, 1, 2, 1]}])), "levels[0].rooms[0].rect"),
    ("duplicate id", building(level(rooms=[{"id": "r", "rect": [0, 0, 2, 2]}, {"id": "r", "rect": [2, 0, 4, 2]}])), "levels[0].rooms[1].id"),
    ("duplicate level id", building(level(), level()), "levels[1].id"),
    ("unknown field", building(level(colour="red")), "levels[0].colour"),
    ("unknown top field", building(extra=1), "extra"),
    ("wrong type", building(level(height_m="3")), "levels[0].height_m"),
    ("boolean as number", building(level(height_m=True)), "levels[0].height_m"),
    ("rect too short", building(level(boundary=[0, 0, 10])), "levels[0].boundary"),
    ("room outside", building(level(rooms=[{"id": "r", "rect": [8, 6, 11, 8]}])), "levels[0].rooms[0].rect"),
    ("stair outside", building(level(stairs=[{"id": "s", "rect": [-1, 0, 1, 3]}])), "levels[0].stairs[0].rect"),
    ("newer schema", {"schema": 2, "levels": [level()]}, "schema"),
    ("missing schema", {"levels": [level()]}, "schema"),
    ("no levels", {"schema": 1, "levels": []}, "levels"),
    ("bad direction", building(level(stairs=[{"id": "s", "rect": [0, 0, 1, 3], "direction": "up"}])), "levels[0].stairs[0].direction"),
    ("landing out of range", building(level(stairs=[{"id": "s", "rect": [0, 0, 1, 3], "landing_ratio": 1.0}])), "levels[0].stairs[0].landing_ratio"),
    ("opening host missing", building(level(openings=[{"id": "d", "kind": "door", "host": "nope", "side": "south", "offset_m": 1, "width_m": 1, "height_m": 2}])), "levels[0].openings[0].host"),
    ("opening past wall end", building(level(openings=[{"id": "d", "kind": "door", "host": "boundary", "side": "south", "offset_m": 9.5, "width_m": 1, "height_m": 2}])), "levels[0].openings[0].width_m"),
    ("opening taller than storey", building(level(openings=[{"id": "w", "kind": "window", "host": "boundary", "side": "east", "offset_m": 1, "width_m": 1, "height_m": 2.5, "sill_m": 1}])), "levels[0].openings[0].height_m"),
    ("column outside", building(level(columns=[{"id": "c", "x": 11, "y": 2}])), "levels[0].columns[0]"),
    ("beam outside", building(level(beams=[{"id": "b", "x0": 1, "y0": 1, "x1": 1, "y1": 9}])), "levels[0].beams[0]"),
    ("zero-length beam", building(level(beams=[{"id": "b", "x0": 1, "y0": 1, "x1": 1, "y1": 1}])), "levels[0].beams[0].x1"),
    ("diagonal beam", building(level(beams=[{"id": "b", "x0": 1, "y0": 1, "x1": 3, "y1": 2}])), "levels[0].beams[0].x1"),
    ("column id clash", building(level(rooms=[{"id": "c", "rect": [0, 0, 2, 2]}], columns=[{"id": "c", "x": 1, "y": 1}])),
     "levels[0].columns[0].id"),
    ("wrong document type", {"schema": 1, "type": "program", "levels": [level()]}, "type"),
    ("bad material", building(materials={"C_col_kN": -5}), "materials.C_col_kN"),
    ("unknown preset", building(materials={"preset": "Z"}), "materials.preset"),
]


@pytest.mark.parametrize("name,doc,path", BAD_BUILDINGS, ids=[b[0] for b in BAD_BUILDINGS])
def test_bad_building_names_the_field(name, doc, path):
    err = error_of(Building, doc)
    assert err.path == path, str(err)
    assert str(err).startswith(path)


@pytest.mark.parametrize("text,needle", [
    ("", "empty"), ("   ", "empty"), ("{", "not valid JSON"), ("[1, 2]", "expected a building document"),
    ('"text"', "expected a building document"), ("\ufeff{\"schema\": 1}", "levels"),
])
def test_unparseable_building(text, needle):
    assert needle in str(error_of(Building, text))


def test_size_cap():
    big = json.dumps(building(name="x" * (MAX_DOCUMENT_BYTES + 10)))
    assert "limit" in str(error_of(Building, big))


def test_nesting_cap():
    deep = '{"schema": 1, "levels": ' + "[" * 100_000 + "]" * 100_000 + "}"
    assert "nested" in str(error_of(Building, deep))


def test_not_utf8():
    with pytest.raises(DocumentError, match="UTF-8"):
        Building.from_json(b"\xff\xfe{}")


BAD_PROGRAMS = [
    ("unknown adjacency room", {"schema": 1, "rooms": [{"name": "a", "area_m2": 10}], "adjacency": [["a", "b"]]}, "adjacency[0][1]"),
    ("self connection", {"schema": 1, "rooms": [{"name": "a", "area_m2": 10}], "adjacency": [["a", "a"]]}, "adjacency[0]"),
    ("repeated connection", {"schema": 1, "rooms": [{"name": "a", "area_m2": 10}, {"name": "b", "area_m2": 5}],
                             "adjacency": [["a", "b"], ["b", "a"]]}, "adjacency[1]"),
    ("zero area", {"schema": 1, "rooms": [{"name": "a", "area_m2": 0}]}, "rooms[0].area_m2"),
    ("duplicate name", {"schema": 1, "rooms": [{"name": "a", "area_m2": 1}, {"name": "a", "area_m2": 2}]}, "rooms[1].name"),
    ("storey out of range", {"schema": 1, "storeys": 2, "rooms": [{"name": "a", "area_m2": 1, "storey": 2}]}, "rooms[0].storey"),
    ("kind not a word", {"schema": 1, "rooms": [{"name": "a", "area_m2": 1, "kind": 3}]}, "rooms[0].kind"),
    ("negative panel", {"schema": 1, "rooms": [{"name": "a", "area_m2": 1}], "panels_m": [0.6, -1]}, "panels_m[1]"),
    ("bad outline", {"schema": 1, "rooms": [{"name": "a", "area_m2": 1}], "outline_m": [10]}, "outline_m"),
    ("NaN weight", '{"schema": 1, "rooms": [{"name": "a", "area_m2": 1}], "weights": {"area": NaN}}', "weights.area"),
]


@pytest.mark.parametrize("name,doc,path", BAD_PROGRAMS, ids=[b[0] for b in BAD_PROGRAMS])
def test_bad_program_names_the_field(name, doc, path):
    assert error_of(Program, doc).path == path


BAD_ASSEMBLIES = [
    ("face index out of range", {"schema": 1, "blocks": [{**cube("b"), "faces": [[0, 1, 9], [0, 1, 2], [0, 2, 3], [1, 2, 3]]}]}, "blocks[0].faces[0][2]"),
    ("repeated face vertex", {"schema": 1, "blocks": [{**cube("b"), "faces": [[0, 1, 1], [0, 1, 2], [0, 2, 3], [1, 2, 3]]}]}, "blocks[0].faces[0]"),
    ("too few vertices", {"schema": 1, "blocks": [{**cube("b"), "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}]}, "blocks[0].vertices"),
    ("duplicate block", {"schema": 1, "blocks": [cube("b"), cube("b", 1)]}, "blocks[1].id"),
    ("cable to unknown block", {"schema": 1, "blocks": [cube("b")], "cables": [
        {"id": "c", "start": {"block": "x", "point": [0, 0, 0]}, "end": {"block": None, "point": [1, 0, 0]}}]}, "cables[0].start.block"),
    ("vertex with 2 coordinates", {"schema": 1, "blocks": [{**cube("b"), "vertices": [[0, 0]] + cube("b")["vertices"][1:]}]}, "blocks[0].vertices[0]"),
]


@pytest.mark.parametrize("name,doc,path", BAD_ASSEMBLIES, ids=[b[0] for b in BAD_ASSEMBLIES])
def test_bad_assembly_names_the_field(name, doc, path):
    assert error_of(Assembly, doc).path == path


def test_presets_follow_table_2():
    """Steiner et al. 2016, Table 2: C_col per building, and per floor for building D."""
    b = Building.from_json(json.dumps(building(level(id="L0"), level(id="L1"), level(id="L2"), level(id="L3"))))
    d = apply_preset(b, "D")
    assert d.materials.C_wall_kN_m2 == 20000 and d.materials.C_ceil_kN_m2 == 25
    assert [lv.C_col_kN for lv in d.levels] == [5800, 4800, 4800, 2100]
    assert apply_preset(b, "A").materials.C_concentrate_kN_m2 == 10000
    assert Building.from_json(d.to_json()) == d


def test_every_example_loads_and_round_trips():
    files = sorted((ROOT / "examples").rglob("*.json"))
    assert any("buildings" in str(f) for f in files)
    for f in files:
        try:
            data = json.loads(f.read_text())
        except ValueError:
            continue
        if (not isinstance(data, dict) or "schema" not in data
                or data.get("type", "building") not in ("building", "program", "assembly")):
            continue  # tool inputs that are not documents (graphs, component sets)
        doc = load_document(f.read_bytes())
        assert type(doc).from_json(doc.to_json()) == doc, f


def test_building_examples_cover_the_required_cases():
    one, two, four = (Building.from_json((ROOT / "examples/buildings" / n).read_text()) for n in
                      ("01_house_one_storey.json", "02_house_two_storey.json", "03_block_four_storey.json"))
    assert len(one.levels) == 1
    assert len(two.levels) == 2 and two.levels[0].stairs and two.levels[1].voids
    from shapely.geometry import box
    stair, void = box(*two.levels[0].stairs[0].rect), box(*two.levels[1].voids[0].rect)
    assert stair.covers(void) and void.area > 0.5 * stair.area  # the void opens above the stair
    assert len(four.levels) == 4 and sum(len(lv.stairs) for lv in four.levels) >= 3


def test_edits_return_new_documents():
    b = Building.from_json(json.dumps(building(level(rooms=[{"id": "r1", "rect": [0, 0, 4, 4]}]))))
    b2 = b.with_element(0, "rooms", Room("r2", (4, 0, 8, 4), "Study"))
    assert [r.id for r in b.levels[0].rooms] == ["r1"]
    assert [r.id for r in b2.levels[0].rooms] == ["r1", "r2"]
    assert b2.new_id("r") == "r3"
    assert b2.without_element("r1").find("r1") is None
