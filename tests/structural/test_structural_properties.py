"""Property tests: random plans always give rectangular slabs that carry exactly what is applied."""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lib.model import Building, Level, Projection, Room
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
    levels = tuple(Level(f"L{i}", 3.0, (0.0, 0.0, w, d), projections=tuple(
        Projection(f"{p.id}_{i}", p.rect) for p in projections), rooms=tuple(
        Room(f"{r.id}_{i}", r.rect) for r in rooms if i == 0 or draw(st.booleans())))
        for i in range(draw(st.integers(1, 3))))
    return Building(levels=levels)


@given(plans())
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_consistency_check_is_idempotent(b):
    once = consistency_check(b)
    twice = consistency_check(once.building)
    assert twice.building == once.building and twice.adjusted == ()
