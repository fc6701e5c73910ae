"""Slicing-tree search for the program's connections (beyond §4's swap pass)."""
import numpy as np
import pytest

from lib.model import Program, ProgramRoom
from lib.solvers.precast import generate_layout, initial_layout, missing_adjacencies
from lib.solvers.precast.layout import Grid
from lib.model.layout import Layout, NO_ROOM, PlacedRoom
from lib.solvers.precast.partition import _partition_once, _scorer, impossible_connections
from lib.solvers.precast.search import StoreyState, anneal, descend, leaves, shared_length, tree_rects


def _random_tree(names, rng):
    names = list(names)
    if len(names) == 1:
        return names[0]
    k = int(rng.integers(1, len(names)))
    return ("x" if rng.integers(2) else "y", _random_tree(names[:k], rng), _random_tree(names[k:], rng))


def _program(n, rng, outline=(12.0, 9.0)):
    names = [f"r{i}" for i in range(n)]
    areas = rng.uniform(4.0, 20.0, n)
    areas *= outline[0] * outline[1] / areas.sum()
    adj = [(names[i], names[int(rng.integers(i))]) for i in range(1, n)]       # a spanning tree
    adj += [(names[int(a)], names[int(b)]) for a, b in rng.integers(n, size=(n, 2)) if a != b]
    adj = list({tuple(sorted(p)) for p in adj})
    return Program(rooms=tuple(ProgramRoom(nm, float(a)) for nm, a in zip(names, areas)),
                   adjacency=tuple(adj), outline_m=outline)


def _layout(program, rects):
    return Layout(program, program.outline_m,
                  tuple(PlacedRoom(r.name, r.kind, 0, (rects[r.name],), r.area_m2) for r in program.rooms))


def test_trees_tile_the_region_with_the_areas_asked():
    rng = np.random.default_rng(1)
    for _ in range(30):
        p = _program(int(rng.integers(2, 12)), rng)
        tree = _random_tree([r.name for r in p.rooms], rng)
        rects = tree_rects(tree, (0.0, 0.0, *p.outline_m), {r.name: r.area_m2 for r in p.rooms})
        lay = _layout(p, rects)
        g = Grid.of(lay, 0)
        assert not g.overlap and (g.labels != NO_ROOM).all()
        for r in lay.rooms:
            assert r.area_m2 == pytest.approx(p.room(r.name).area_m2, rel=1e-9)
        assert sorted(leaves(tree)) == sorted(rects)


def test_rectangle_scoring_agrees_with_the_wall_grid():
    """The search counts missing connections from rectangle sides; the layout from its walls."""
    rng = np.random.default_rng(2)
    for _ in range(40):
        p = _program(int(rng.integers(3, 12)), rng)
        tree = _random_tree([r.name for r in p.rooms], rng)
        rects = tree_rects(tree, (0.0, 0.0, *p.outline_m), {r.name: r.area_m2 for r in p.rooms})
        sc = _scorer(p, [r.name for r in p.rooms], *p.outline_m)
        lay = _layout(p, rects)
        assert sorted(sc.missing_pairs(rects)) == sorted(missing_adjacencies(lay))
        assert sc.missing(rects) == len(missing_adjacencies(lay))


def test_shared_length_of_touching_and_apart_rectangles():
    assert shared_length((0, 0, 2, 3), (2, 1, 5, 4)) == pytest.approx(2.0)
    assert shared_length((0, 0, 2, 3), (0, 3, 1, 5)) == pytest.approx(1.0)
    assert shared_length((0, 0, 2, 3), (2.5, 0, 4, 3)) == 0.0
    assert shared_length((0, 0, 2, 2), (2, 2, 4, 4)) == 0.0          # corners only


def test_search_never_returns_worse_than_its_start(programs):
    p = programs["04_office_floor"]
    _, states = _partition_once(p, *p.outline_m, None)
    areas = {r.name: r.area_m2 for r in p.rooms}
    sc = _scorer(p, [r.name for r in p.rooms], *p.outline_m)
    start = sc.key(states[0].rects(areas))
    got, key = anneal(states[0], areas, sc, 300, seed=3)
    assert key <= start and key == sc.key(got.rects(areas))
    got2, key2 = descend(got, areas, sc, max_steps=2)
    assert key2 <= key and key2 == sc.key(got2.rects(areas))


def test_the_paper_partition_alone_misses_connections_the_search_meets(programs):
    """Before the search, the office floor's corridor missed 5 of its 9 doors."""
    p = programs["04_office_floor"]
    before = initial_layout(p, search=False)
    after = initial_layout(p, time_limit_s=60.0)
    assert len(missing_adjacencies(before)) >= 3
    assert missing_adjacencies(after) == []


def test_every_example_meets_every_connection(generated):
    for name, res in generated.items():
        assert res.missing_adjacencies == (), name
        assert res.impossible == ()
        lay = res.layout
        for s in range(lay.program.storeys):
            g = Grid.of(lay, s)
            assert not g.overlap and (g.labels != NO_ROOM).all(), name


def test_same_seed_same_layout(programs):
    p = programs["01_apartment_14_rooms"]
    a = initial_layout(p, seed=5, time_limit_s=60.0)
    b = initial_layout(p, seed=5, time_limit_s=60.0)
    assert [r.parts for r in a.rooms] == [r.parts for r in b.rooms]


def test_k33_connections_miss_exactly_one_and_say_why():
    """Three rooms each linked to three others (K3,3) is not planar: at least one connection
    must go, and the search finds a layout missing only that one."""
    names = "abcdef"
    p = Program(rooms=tuple(ProgramRoom(n, 10.0) for n in names),
                adjacency=tuple((a, b) for a in "abc" for b in "def"), outline_m=(10.0, 6.0))
    res = generate_layout(p, time_limit_s=60.0)
    assert len(res.missing_adjacencies) == 1
    assert len(res.impossible) == 1 and "cannot all be met" in res.impossible[0]
    assert all(n in res.impossible[0] for n in names)
    assert res.to_dict()["impossible"] == list(res.impossible)


def test_planar_programs_are_not_called_impossible(programs):
    for p in programs.values():
        assert impossible_connections(p) == ()
    # K5 minus one link is planar
    names = "abcde"
    adj = tuple((a, b) for i, a in enumerate(names) for b in names[i + 1:] if (a, b) != ("a", "b"))
    p = Program(rooms=tuple(ProgramRoom(n, 10.0) for n in names), adjacency=adj, outline_m=(10.0, 5.0))
    assert impossible_connections(p) == ()
    p = Program(rooms=p.rooms, adjacency=adj + (("a", "b"),), outline_m=(10.0, 5.0))
    assert len(impossible_connections(p)) == 1


def test_swap_pass_after_regeneration_restores_connections_a_swap_lost(generated):
    """Swap two comparable rooms of a connected layout so connections are lost; the swap pass
    after regeneration (§4's swaps, applied to the regenerated layout) finds the way back."""
    from lib.solvers.precast import apply_swap, reconnect, run_pipeline
    res = generated["02_two_bedroom_flat"]
    lay = res.layout
    broken = run_pipeline(apply_swap(lay, "bedroom1", "living"), time_limit_s=60.0)
    assert broken.missing_adjacencies
    fixed = reconnect(broken, time_limit_s=60.0)
    assert len(fixed.missing_adjacencies) < len(broken.missing_adjacencies)
    assert fixed.start is broken.start
    for r in fixed.layout.rooms:       # targets went with the rooms
        assert r.target_m2 == pytest.approx(broken.layout.room(r.name).target_m2)
