"""The documents added for the project file: Layout, ComponentSet, IrregularDocument, Project.

Round trips, field-path errors, and a fuzz of every document type: ``load_document`` must
refuse any mutated example with a ``DocumentError`` (a sentence with a path), never another
exception.
"""
import base64
import copy
import json
import pathlib

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from lib.model import (Assembly, Building, ComponentSet, DocumentError, IrregularDocument, Layout, PlacedRoom,
                       Program, ProgramRoom, Project, document_type, load_document)
from lib.solvers.irregular.synthetic import png_bytes

ROOT = pathlib.Path(__file__).resolve().parents[2]
EX = ROOT / "examples"


def tiny_png() -> bytes:
    import numpy as np
    return png_bytes(np.full((4, 6, 3), 200, dtype=np.uint8))


def two_room_layout() -> Layout:
    """Two rooms of 6 m² side by side on a 4 m × 3 m outline: areas 6 + 6 = 12 m², the outline's."""
    program = Program(rooms=(ProgramRoom("a", 6.0), ProgramRoom("b", 6.0)), outline_m=(4.0, 3.0),
                      adjacency=(("a", "b"),), name="two rooms")
    return Layout(program, (4.0, 3.0), (PlacedRoom("a", "room", 0, ((0.0, 0.0, 2.0, 3.0),), 6.0),
                                        PlacedRoom("b", "room", 0, ((2.0, 0.0, 4.0, 3.0),), 6.0)))


def irregular_doc() -> IrregularDocument:
    program = Program.from_json((EX / "irregular/01_program_I.json").read_text())
    cs = ComponentSet.from_json((EX / "irregular/03_components_bars_T_L.json").read_text())
    return IrregularDocument(program, cs, "grey.png", base64.b64encode(tiny_png()).decode())


def full_project() -> Project:
    return Project(building=Building.from_json((EX / "buildings/02_house_two_storey.json").read_text()),
                   program=Program.from_json((EX / "programs/02_two_bedroom_flat.json").read_text()),
                   layout=two_room_layout(),
                   assembly=Assembly.from_json((EX / "assemblies/02_arch_12_voussoirs.json").read_text()),
                   irregular=irregular_doc(), name="class demo")


# ---- round trips ---------------------------------------------------------------------------
def test_layout_round_trip_has_its_type():
    lay = two_room_layout()
    d = lay.to_dict()
    assert d["type"] == "layout" and d["schema"] == 1
    again = load_document(lay.to_json())
    assert again == lay
    assert sum(r.area_m2 for r in again.rooms) == pytest.approx(12.0, abs=1e-12)  # m², the outline


def test_layout_reads_the_precast_result_json():
    """The Precast CLI's result (walls, cuts, timings beside the rooms) opens as its layout."""
    d = two_room_layout().to_dict()
    d.update(type="precast-layout", walls=[], cuts_direct=3, cuts_optimized=1, seconds=0.1)
    del d["schema"]
    assert load_document(json.dumps(d)) == two_room_layout()


def test_components_round_trip():
    text = (EX / "irregular/03_components_bars_T_L.json").read_text()
    cs = load_document(text)
    assert isinstance(cs, ComponentSet) and cs.to_dict()["type"] == "components"
    assert load_document(cs.to_json()) == cs


def test_irregular_document_round_trip():
    doc = irregular_doc()
    again = load_document(doc.to_json())
    assert again == doc and again.image_png() == tiny_png()
    bare = IrregularDocument(doc.program)
    assert load_document(bare.to_json()) == bare


def test_project_round_trip_with_every_part_and_with_none():
    p = full_project()
    again = load_document(p.to_json())
    assert isinstance(again, Project) and again == p
    assert set(again.parts()) == {"building", "program", "layout", "assembly", "irregular"}
    empty = load_document('{"schema": 1, "type": "project"}')
    assert empty == Project() and empty.parts() == {}
    assert document_type(p) == "project" and document_type(p.layout) == "layout"


def test_project_of_checks_the_part_types():
    with pytest.raises(ValueError, match="must be a Building"):
        Project.of({"building": two_room_layout()})
    with pytest.raises(ValueError, match="no part"):
        Project.of({"plan": None})


# ---- field-path errors ------------------------------------------------------------------------
def error(doc) -> DocumentError:
    with pytest.raises(DocumentError) as info:
        load_document(json.dumps(doc))
    return info.value


def test_project_errors_name_the_path_from_the_top():
    d = full_project().to_dict()
    d["building"]["levels"][0]["height_m"] = -3
    assert error(d).path == "building.levels[0].height_m"
    d = full_project().to_dict()
    d["layout"]["program"]["rooms"][0]["area_m2"] = "big"
    assert error(d).path == "layout.program.rooms[0].area_m2"
    d = full_project().to_dict()
    d["irregular"]["components"]["components"][0]["kind"] = "Z"
    assert error(d).path == "irregular.components.components[0].kind"
    d = full_project().to_dict()
    d["extra"] = 1
    assert error(d).path == "extra"


@pytest.mark.parametrize("mutate, path, needle", [
    (lambda d: d["rooms"][0].update(parts=[[0, 0, 3, 3]]) or d["rooms"][1].update(parts=[[1, 0, 4, 3]]),
     "rooms", "tile the outline"),
    (lambda d: d["rooms"][0].update(parts=[[0, 0, 5, 3]]), "rooms[0].parts[0]", "leaves the"),
    (lambda d: d["rooms"][0].update(name="c"), "rooms[0].name", "no room named"),
    (lambda d: d["rooms"].pop(), "rooms", "b is missing"),
    (lambda d: d["rooms"][0].update(parts="x"), "rooms[0].parts", "expected a list"),
    (lambda d: d["rooms"][0].update(storey=1), "rooms[0].storey", "expected storey 0"),
    (lambda d: d.update(outline_m=[4]), "outline_m", "width, height"),
    (lambda d: d["rooms"][0].update(colour="red"), "rooms[0].colour", "unknown field"),
])
def test_bad_layout_names_the_field(mutate, path, needle):
    d = two_room_layout().to_dict()
    mutate(d)
    e = error(d)
    assert e.path == path and needle in e.message


@pytest.mark.parametrize("value, needle", [("%%%", "not base64"), (base64.b64encode(b"GIF89a....").decode(), "not a PNG"),
                                           (7, "expected a string")])
def test_bad_irregular_image_is_refused(value, needle):
    d = irregular_doc().to_dict()
    d["image_png_base64"] = value
    e = error(d)
    assert e.path == "image_png_base64" and needle in e.message


@pytest.mark.parametrize("kind", [[], ["building"], {}, {"a": 1}, 3, True])
def test_a_type_that_is_not_a_string_is_a_document_error(kind):
    """Found by fuzzing: a list or object as ``type`` raised TypeError (unhashable) before."""
    e = error({"schema": 1, "type": kind, "levels": []})
    assert e.path == "type"


def test_an_unknown_type_lists_the_types():
    e = error({"schema": 1, "type": "drawing"})
    assert "project" in e.message and "layout" in e.message


# ---- fuzz: mutated examples of every type give DocumentError or a document ------------------------
def _examples() -> list:
    docs = [json.loads((EX / p).read_text()) for p in (
        "buildings/02_house_two_storey.json", "programs/03_two_storey_house.json", "assemblies/12_cable_bridge.json",
        "assemblies/02_arch_12_voussoirs.json", "irregular/04_components_program_I.json")]
    docs += [two_room_layout().to_dict(), irregular_doc().to_dict(), full_project().to_dict()]
    return docs


EXAMPLES = _examples()
json_leaf = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.integers(-10**30, 10**30),
                      st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=6),
                      st.sampled_from(["building", "program", "layout", "project", "irregular", "components",
                                       "assembly", "precast-layout", "L", "bar", "door", "window"]))
json_value = st.recursive(json_leaf, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                              st.dictionaries(st.text(max_size=5), inner, max_size=3)),
                          max_leaves=8)


def _nodes(doc, path=()):
    yield path, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _nodes(v, path + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _nodes(v, path + (i,))


@st.composite
def mutated(draw):
    doc = copy.deepcopy(draw(st.sampled_from(EXAMPLES)))
    for _ in range(draw(st.integers(1, 3))):
        nodes = list(_nodes(doc))
        path, node = nodes[draw(st.integers(0, len(nodes) - 1))]
        op = draw(st.sampled_from(["replace", "delete", "add", "type"]))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        if op == "type":
            target = node if isinstance(node, dict) else doc
            if isinstance(target, dict):
                target["type"] = draw(json_value)
        elif not path:
            doc = draw(json_value) if op == "replace" else doc
        elif op == "replace":
            parent[path[-1]] = draw(json_value)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(node, dict):
            node[draw(st.text(max_size=8))] = draw(json_value)
        elif isinstance(node, list):
            node.append(draw(json_value))
    return doc


@settings(max_examples=int(__import__("os").environ.get("FUZZ_N", "400")), deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_load_document_raises_only_document_error(doc):
    text = json.dumps(doc)
    try:
        out = load_document(text)
    except DocumentError as exc:
        assert str(exc) and "Traceback" not in str(exc)
        return
    # what loads writes back to what loads the same
    assert load_document(out.to_json()) == out
