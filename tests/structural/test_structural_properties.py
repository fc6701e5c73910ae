"""Property tests: random plans always give rectangular slabs that carry exactly what is applied."""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lib.model import Beam, Building, Column, Level, Opening, Projection, Room
from lib.solvers.structural import analyze_building, consistency_check

SNAP = 0.5


@st.composite
def plans(draw):
    w = draw(st.integers(12, 40)) * SNAP
    d = draw(st.integers(12, 30)) * SNAP
    rooms = []
    for k in range(draw(st.integers(0, 4))):
        x0 = draw(st.integers(0, int(w / SNAP) - 4)) * SNAP
        y0 = draw(st.integers(0, int(d / SNAP) - 4)) * SNAP
        x1 = min(w, x0 + draw(st.integers(4, 14)) * SNAP)
        y1 = min(d, y0 + draw(st.integers(4, 14)) * SNAP)
        rooms.append(Room(f"R{k}", (x0, y0, x1, y1)))
    projections = []
    if draw(st.booleans()):
        a = draw(st.integers(0, int(w / SNAP) - 6)) * SNAP
        projections.append(Projection("P1", (a, d, a + 3.0, d + 1.5)))
    windows = []
    for k in range(draw(st.integers(0, 3))):
        side = draw(st.sampled_from(["south", "north", "east", "west"]))
        length = w if side in ("south", "north") else d
        off = draw(st.integers(0, int(length / SNAP) - 4)) * SNAP
        windows.append((f"W{k}", side, off))
    # columns and beams stored on the levels, as a designer or an accepted layout puts them
    n_levels = draw(st.integers(1, 3))
    members = []
    for k in range(draw(st.integers(0, 2))):
        on = draw(st.integers(0, n_levels - 1))
        x = draw(st.integers(1, int(w / SNAP) - 1)) * SNAP
        y = draw(st.integers(1, int(d / SNAP) - 1)) * SNAP
        if draw(st.booleans()):
            members.append((on, "columns", Column(f"C{k}", x, y)))
        elif draw(st.booleans()):
            members.append((on, "beams", Beam(f"B{k}", x, y, min(w, x + draw(st.integers(1, 16)) * SNAP), y)))
        else:
            members.append((on, "beams", Beam(f"B{k}", x, y, x, min(d, y + draw(st.integers(1, 16)) * SNAP))))
    levels = tuple(Level(f"L{i}", 3.0, (0.0, 0.0, w, d), openings=tuple(
        Opening(f"{n}_{i}", "window", "boundary", side, off, 1.5, 1.2, 0.9) for n, side, off in windows),
        projections=tuple(
        Projection(f"{p.id}_{i}", p.rect) for p in projections), rooms=tuple(
        Room(f"{r.id}_{i}", r.rect) for r in rooms if i == 0 or draw(st.booleans())),
        columns=tuple(m for on, kind, m in members if on == i and kind == "columns"),
        beams=tuple(m for on, kind, m in members if on == i and kind == "beams"))
        for i in range(n_levels))
    return Building(levels=levels)


@given(plans())
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_plans_give_rectangular_slabs_in_equilibrium(b):
    b = consistency_check(b).building
    for lv in analyze_building(b):
        g, a = lv.grid, lv.analysis
        assert not g.diagnostics
        env = b.levels[lv.index].envelope().area
        assert sum(s.area_m2 for s in g.slabs) == pytest.approx(env, rel=1e-9)
        for s in g.slabs:
            assert s.rect[2] > s.rect[0] and s.rect[3] > s.rect[1]
        carried = sum(a.column_load_kN) + sum(w for bm, w in zip(g.beams, a.beam_load_kN) if bm.kind == "wall")
        assert carried == pytest.approx(a.total_applied_kN, rel=1e-9)


@given(plans())
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_consistency_check_is_idempotent(b):
    once = consistency_check(b)
    twice = consistency_check(once.building)
    assert twice.building == once.building and twice.adjusted == ()


@given(plans())
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_optimization_of_random_plans_is_stable_or_says_why(b):
    from lib.solvers.structural import optimize_building
    res = optimize_building(b, time_limit_s=20)
    assert res.status in ("stable", "unstable", "time limit")
    if res.status == "unstable":
        assert res.message
    for lv in res.levels:
        stabilized = dict(lv.stages)["stabilized"]
        assert len(lv.grid.columns) <= len(stabilized.columns)
        if lv.status == "stable":
            assert lv.analysis.feasible and not lv.grid.diagnostics
    # the layout stored in the plan and saved gives the same grids back
    from lib.solvers.structural import check_building
    again = check_building(Building.from_json(res.optimized.to_json()))
    assert not again.adjusted
    for lv, cl in zip(res.levels, again.levels):
        shape = lambda g: sorted((round(c.x, 6), round(c.y, 6), c.is_wall) for c in g.columns)
        assert shape(cl.grid) == shape(lv.grid)
        assert sorted(s.rect for s in cl.grid.slabs) == sorted(s.rect for s in lv.grid.slabs)
