"""Areas against targets scaled to the outline, keeping the outline, and room-kind words.

A program's areas are proportions of its outline (the rooms fill the rectangle), so each
room's error is measured against its *share*: its target times the outline's area over the
sum of the storey's targets. The shares are computed here from the program itself, not
with the library's own helper, so these tests do not take the code's word for them.
"""
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from lib.model import DocumentError, Program, ProgramRoom
from lib.solvers.precast import generate_layout
from lib.solvers.precast.layout import area_errors, scaled_targets_m2

MEAN_GOAL, MAX_GOAL = 0.10, 0.25


def share_errors(result):
    """Relative error of every room's area against its share of the final outline."""
    lay = result.layout
    W, H = lay.outline_m
    out = {}
    for s in range(lay.program.storeys):
        rooms = [r for r in lay.rooms if r.storey == s]
        total = sum(r.target_m2 for r in rooms)
        for r in rooms:
            share = r.target_m2 * W * H / total
            out[r.name] = (r.area_m2 - share) / share
    return out


def twelve_by_nine():
    """A 12 m × 9 m flat whose targets sum to 93 m² of the 108 m² outline."""
    rooms = (("living", 28, "living"), ("kitchen", 12, "kitchen"), ("bed1", 16, "bedroom"),
             ("bed2", 13, "bedroom"), ("bath", 6, "bath"), ("study", 6, "study"), ("hall", 8, "hall"),
             ("storage", 4, "storage"))
    adj = (("hall", "living"), ("hall", "bed1"), ("hall", "bed2"), ("hall", "bath"), ("living", "kitchen"),
           ("hall", "storage"), ("living", "study"))
    return Program(rooms=tuple(ProgramRoom(n, float(a), k) for n, a, k in rooms), adjacency=adj, outline_m=(12.0, 9.0))


def test_scaled_targets_fill_each_storey():
    from lib.model.layout import Layout, PlacedRoom
    p = Program(rooms=(ProgramRoom("a", 30.0, "living", 0), ProgramRoom("b", 10.0, "bedroom", 0),
                       ProgramRoom("c", 20.0, "bedroom", 1), ProgramRoom("d", 20.0, "stair", 1)),
                outline_m=(10.0, 5.0), storeys=2)
    lay = Layout(p, (10.0, 5.0), (PlacedRoom("a", "living", 0, ((0, 0, 6, 5),), 30.0),
                                  PlacedRoom("b", "bedroom", 0, ((6, 0, 10, 5),), 10.0),
                                  PlacedRoom("c", "bedroom", 1, ((0, 0, 5, 5),), 20.0),
                                  PlacedRoom("d", "stair", 1, ((5, 0, 10, 5),), 20.0)))
    assert scaled_targets_m2(lay).tolist() == pytest.approx([37.5, 12.5, 25.0, 25.0])  # 50 m² per storey
    assert [e.error for e in area_errors(lay)] == pytest.approx([30 / 37.5 - 1, 20 / 12.5 - 1, 0.0, 0.0])


def test_surplus_is_shared_in_proportion_on_a_12_by_9_outline():
    """The 4 m² store's share of 108 m² is 4.65 m²; absorbing the surplus made it 6.84 m² (+47 %)."""
    res = generate_layout(twelve_by_nine(), time_limit_s=20.0)
    errs = share_errors(res)
    assert abs(errs["storage"]) <= MAX_GOAL, errs
    assert np.mean(np.abs(list(errs.values()))) <= MEAN_GOAL, errs
    assert max(abs(e) for e in errs.values()) <= MAX_GOAL, errs
    # the result reports the same errors the test computed
    reported = {e.name: e.error for e in area_errors(res.layout)}
    assert reported == pytest.approx(errs, abs=1e-9)
    d = res.to_dict()
    assert d["area_error_max"] == pytest.approx(max(abs(e) for e in errs.values()), abs=1e-4)


def test_every_example_program_meets_the_area_goal(generated):
    for name, res in generated.items():
        errs = np.abs(list(share_errors(res).values()))
        assert errs.mean() <= MEAN_GOAL and errs.max() <= MAX_GOAL, (name, errs.mean(), errs.max())


KINDS = ("living", "bedroom", "kitchen", "bath", "storage", "hall", "study", "toilet", "dining")


@st.composite
def programs(draw):
    """One-storey programs of 3–9 rooms, 3–25 m² each and 20 m² or more in all (below that one
    0.3 m casting move is a sixth of a room), a spanning tree of connections, and an outline
    0–15 % larger than the targets' sum with an aspect ratio up to 1.8."""
    n = draw(st.integers(3, 9))
    areas = [draw(st.integers(30, 250)) / 10 for _ in range(n)]
    assume(sum(areas) >= 20.0)
    kinds = [draw(st.sampled_from(KINDS)) for _ in range(n)]
    parents = [draw(st.integers(0, i - 1)) for i in range(1, n)]
    surplus = draw(st.integers(0, 15)) / 100
    aspect = draw(st.integers(100, 180)) / 100
    total = sum(areas) * (1 + surplus)
    W = round(float(np.sqrt(total * aspect)), 1)
    H = round(total / W, 1)
    rooms = tuple(ProgramRoom(f"r{i}", a, k) for i, (a, k) in enumerate(zip(areas, kinds)))
    adj = tuple((f"r{p}", f"r{i}") for i, p in enumerate(parents, start=1))
    return Program(rooms=rooms, adjacency=adj, outline_m=(W, H))


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(programs())
def test_generated_programs_meet_the_area_goal(program):
    errs = np.abs(list(share_errors(generate_layout(program, time_limit_s=20.0)).values()))
    assert errs.mean() <= MEAN_GOAL, errs
    assert errs.max() <= MAX_GOAL, errs


# ---- keep_outline ------------------------------------------------------------------------

def test_keep_outline_keeps_the_outline_exactly(programs):
    for name in ("01_apartment_14_rooms", "05_three_storey_apartments"):
        p = programs[name]
        kept = generate_layout(p, time_limit_s=20.0, keep_outline=True)
        assert kept.layout.outline_m == p.outline_m, name
        for s in range(p.storeys):
            rooms = [r for r in kept.layout.rooms if r.storey == s]
            assert sum(r.area_m2 for r in rooms) == pytest.approx(p.outline_m[0] * p.outline_m[1], abs=1e-6)
            assert max(part[2] for r in rooms for part in r.parts) == pytest.approx(p.outline_m[0], abs=1e-9)
            assert max(part[3] for r in rooms for part in r.parts) == pytest.approx(p.outline_m[1], abs=1e-9)
        c = kept.casting
        assert c.keep_outline and c.cuts_outline_free is not None
        assert c.outline_cuts == c.cuts_optimized - c.cuts_outline_free
        assert kept.to_dict()["outline_cuts"] == c.outline_cuts


def test_default_casting_may_move_the_outline_as_the_paper_does(generated):
    moved = [k for k, r in generated.items() if r.layout.outline_m != r.layout.program.outline_m]
    assert moved, "the traverse moves outer walls on at least one example"
    assert all(r.casting.outline_cuts is None for r in generated.values())


def test_recast_keeps_the_arrangement_and_only_fixes_the_outline(generated):
    """Keep the outline on a result whose casting moved the outer walls: the same rooms touch the
    same rooms, every room tiles the drawn outline, and casting again with the walls free gives
    back the layout the result had (the recast changes the casting only)."""
    from lib.solvers.precast import cast_input, recast
    from lib.solvers.precast.layout import Grid, connection_length_m
    from lib.model.layout import NO_ROOM

    def touching(lay):
        return {frozenset((lay.rooms[i].name, lay.rooms[j].name)) for s in range(lay.program.storeys)
                for (i, j), L in ((tuple(k), v) for k, v in connection_length_m(lay, s).items()) if L > 0.05}

    moved = [r for r in generated.values() if r.layout.outline_m != r.layout.program.outline_m]
    assert moved
    for res in moved:
        drawn = res.layout.program.outline_m
        kept = recast(res, keep_outline=True, time_limit_s=30.0)
        assert kept.layout.outline_m == pytest.approx(drawn, abs=1e-9)
        assert kept.casting.keep_outline
        assert touching(kept.layout) == touching(cast_input(res)) == touching(res.layout)
        for s in range(res.layout.program.storeys):
            g = Grid.of(kept.layout, s)
            assert not g.overlap and (g.labels != NO_ROOM).all()
        assert kept.proxy is res.proxy and kept.regeneration is res.regeneration
        again = recast(kept, keep_outline=False, time_limit_s=30.0)
        assert [r.parts for r in again.layout.rooms] == [r.parts for r in res.layout.rooms]
        assert again.casting.cuts_optimized == res.casting.cuts_optimized


def test_cli_keep_outline(run_cli, tmp_path):
    from tests.precast.conftest import PROGRAMS
    out = run_cli("layout", PROGRAMS[0], "--keep-outline")
    prog = json.loads(PROGRAMS[0].read_text())
    assert out["outline_m"] == prog["outline_m"]
    assert out["keep_outline"] is True and isinstance(out["outline_cuts"], int)


# ---- room kinds --------------------------------------------------------------------------

def _doc(kind):
    return {"schema": 1, "type": "program", "outline_m": [8, 5],
            "rooms": [{"name": "a", "area_m2": 25, "kind": "living"}, {"name": "b", "area_m2": 15, "kind": kind}],
            "adjacency": [["a", "b"]]}


@pytest.mark.parametrize("word, kind", [("bathroom", "bath"), ("WC", "toilet"), ("corridor", "hall"),
                                        ("Lounge", "living"), ("bed", "bedroom"), ("Living room", "living"),
                                        ("stairs", "stair"), ("foyer", "entry"), ("Bedroom 2", "bedroom")])
def test_room_kind_words_are_read_as_their_kind(word, kind):
    p = Program.from_dict(_doc(word))
    assert p.rooms[1].kind == kind
    assert p.kind_notes() == (f"b: “{word}” is read as the kind {kind}",)
    again = Program.from_json(p.to_json())
    assert again == p and json.loads(p.to_json())["rooms"][1]["kind"] == word   # saved as written


def test_an_unknown_kind_is_a_plain_room_with_a_note():
    p = Program.from_dict(_doc("gym"))
    assert p.rooms[1].kind == "room"
    assert "not a kind the layout tools rank" in p.kind_notes()[0]
    res = generate_layout(p, time_limit_s=10.0)
    assert res.notes == p.kind_notes() and res.to_dict()["notes"] == list(p.kind_notes())


def test_a_kind_that_is_not_a_word_is_still_refused():
    with pytest.raises(DocumentError) as e:
        Program.from_dict(_doc(7))
    assert e.value.path == "rooms[1].kind"


def test_a_synonym_is_ranked_like_its_kind():
    """A lounge gets the window a living room gets (windows go to habitable kinds)."""
    a = generate_layout(Program.from_dict(_doc("lounge")), time_limit_s=10.0)
    b = generate_layout(Program.from_dict(_doc("living")), time_limit_s=10.0)
    assert [op.kind for op in a.casting.openings_optimized] == [op.kind for op in b.casting.openings_optimized]
