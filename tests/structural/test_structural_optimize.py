"""Stabilization, column merging and layout (Steiner et al. 2016, §5, eqs. 11–20)."""
import threading

import numpy as np
import pytest

from lib.model import Building, Level
from lib.solvers.structural import optimize_building
from lib.solvers.structural.grid import BEAM_REAL, build_grid, grid_spec
from lib.solvers.structural.loads import analyze_grid
from lib.solvers.structural.optimize import (grid_lines, layout_objective, merge_columns, merge_objective,
                                             merge_objective_gradient)
from lib.solvers.structural.stabilize import stabilize_grid

from structural_helpers import one_level

ONE_FLOOR = ("11_building_A", "12_building_B", "13_building_C")


def _covered_by(grid, bm):
    """Whether the beams of ``grid`` on ``bm``'s line cover it (it may be split into pieces)."""
    if bm.is_horizontal:
        pieces = sorted((b.x0, b.x1) for b in grid.beams if b.is_horizontal and abs(b.y0 - bm.y0) < 1e-6)
        lo, hi = bm.x0, bm.x1
    else:
        pieces = sorted((b.y0, b.y1) for b in grid.beams if not b.is_horizontal and abs(b.x0 - bm.x0) < 1e-6)
        lo, hi = bm.y0, bm.y1
    at = lo
    for a, b in pieces:
        if a <= at + 1e-6 and b > at:
            at = b
    return at >= hi - 1e-6


@pytest.fixture(scope="module")
def optimized(examples):
    return {name: optimize_building(b, time_limit_s=60) for name, b in examples.items()}


@pytest.mark.parametrize("name", ONE_FLOOR)
def test_stabilization_ends_stable(examples, name):
    b = examples[name]
    spec = grid_spec(b, 0)
    initial = build_grid(spec)
    assert not analyze_grid(initial, b.materials).feasible          # the look-alikes start unstable
    res = stabilize_grid(spec, initial, b.materials)
    assert res.status == "stable" and res.analysis.feasible and res.rounds >= 1
    assert len(res.grid.columns) > len(initial.columns)


def test_stabilization_reports_what_it_cannot_fix():
    """A fixed column overloaded from above cannot be helped by more columns on its floor."""
    from lib.model import Materials
    b = one_level((0, 0, 12, 12), materials=Materials(C_col_kN=50.0))
    spec = grid_spec(b, 0)
    res = stabilize_grid(spec, build_grid(spec), b.materials, C_col_kN=50.0, max_rounds=3)
    assert res.status == "unstable" and "unstable" in res.message


def test_a_twelve_metre_square_needs_one_column_and_a_t_of_beams():
    """Stabilization puts a cross of beams on the centre column; one arm is not needed.

    Without it, the slabs are 6 x 6, 6 x 6 and 12 x 6 m: every span is 6 m, within 8 m.
    """
    b = one_level((0, 0, 12, 12))
    res = optimize_building(b)
    g = res.levels[0].grid
    assert res.feasible
    # the arm goes, and the two wall pieces it met join again
    assert len(dict(res.levels[0].stages)["stabilized"].beams) == len(g.beams) + 2
    assert [(c.x, c.y) for c in g.columns if not c.is_wall] == [(6.0, 6.0)]
    assert res.levels[0].added == {"real_columns": 1, "wall_columns": 3, "real_beams": 2}
    assert sorted(sorted((s.rect[2] - s.rect[0], s.rect[3] - s.rect[1])) for s in g.slabs) == [
        [6.0, 6.0], [6.0, 6.0], [6.0, 12.0]]


@pytest.mark.parametrize("name", ONE_FLOOR + ("14_building_D",))
def test_optimization_keeps_every_constraint(optimized, name):
    """Eqs. (12)–(19) on the final grids; never more columns than the stabilized grid."""
    res = optimized[name]
    assert res.feasible and res.status == "stable"
    for lv in res.levels:
        stages = dict(lv.stages)
        stabilized, final = stages["stabilized"], lv.grid
        assert len(final.columns) <= len(stabilized.columns)
        assert sum(not c.is_wall for c in final.columns) <= sum(not c.is_wall for c in stabilized.columns)
        final_pos = {(round(c.x, 6), round(c.y, 6)) for c in final.columns}
        for c in stabilized.columns:                              # (12): fixed columns stay
            if c.is_fixed:
                assert (round(c.x, 6), round(c.y, 6)) in final_pos
        for bm in final.beams:                                    # (13), (15): axis-aligned beams
            assert bm.x0 == bm.x1 or bm.y0 == bm.y1
            if bm.kind == BEAM_REAL:                              # (17)
                assert bm.length_m <= 8.0 + 1e-9
        a = lv.analysis                                           # (18), (19)
        assert all(w <= cap * (1 + 1e-9) + 1e-9 for w, cap in zip(a.column_load_kN, a.column_capacity_kN))
        assert not final.diagnostics
        degree = [0] * len(final.columns)                         # no beam left dangling
        for bm in final.beams:
            degree[bm.i] += 1
            degree[bm.j] += 1
        assert min(degree) >= 2
        for bm in stabilized.beams:                               # only added beams may go
            if bm.origin in ("void", "void_link", "stair", "above", "lintel") or bm.kind == "wall":
                assert _covered_by(final, bm), bm
        assert a.feasible


def test_merging_lowers_the_objective_and_the_columns(examples):
    b = examples["12_building_B"]
    spec = grid_spec(b, 0)
    stab = stabilize_grid(spec, build_grid(spec), b.materials)
    m = merge_columns(stab.grid, spec, b.materials)
    assert m.objective_after < m.objective_before
    assert len(m.grid.columns) < len(stab.grid.columns)
    assert m.analysis.feasible


def test_merge_objective_gradient_matches_central_differences(examples):
    """∂/∂p of eq. (11), analytic against central differences on a stabilized grid."""
    b = examples["11_building_A"]
    spec = grid_spec(b, 0)
    grid = stabilize_grid(spec, build_grid(spec), b.materials).grid
    grad = merge_objective_gradient(grid)
    beams = [(bm.i, bm.j, 0 if bm.is_horizontal else 1) for bm in grid.beams]
    p = np.array([[c.x, c.y] for c in grid.columns])

    def obj(q):
        return sum(abs(q[j, ax] - q[i, ax]) ** 0.9 for i, j, ax in beams)
    h = 1e-6
    rng = np.random.default_rng(0)
    for k in rng.choice(len(p), size=12, replace=False):
        for ax in (0, 1):
            e = np.zeros_like(p)
            e[k, ax] = h
            fd = (obj(p + e) - obj(p - e)) / (2 * h)
            assert grad[k, ax] == pytest.approx(fd, rel=1e-5, abs=1e-6)
    assert merge_objective(grid) == pytest.approx(obj(p))


def test_merge_objective_has_its_minima_at_the_ends():
    """Fig. 6: with one free column B between A and C, obj is lowest with B on A or C."""
    xs = np.linspace(0.01, 3.99, 200)
    values = xs ** 0.9 + (4 - xs) ** 0.9
    assert values.argmax() == pytest.approx(100, abs=1)
    assert values[0] < values[100] and values[-1] < values[100]


def test_layout_evens_out_the_beams(examples):
    """Eq. (20) after merging is no worse than before, and stays feasible."""
    for name in ONE_FLOOR:
        lv = optimize_building(examples[name]).levels[0]
        stages = dict(lv.stages)
        assert layout_objective(stages["laid out"]) <= layout_objective(stages["merged"]) + 1e-9
        assert lv.analysis.feasible


def test_layout_objective_by_hand():
    """Eq. (20) on an 8 x 4 floor cut by free lines x = 2 and y = 2.

    The free column (2, 2) has x beams of 2 and 6 m: |2 − 4| + |6 − 4| = 4; so have the wall
    columns (2, 0) and (2, 4) along their walls; the y beams are 2 and 2 m. Total 12; the LP
    moves x = 2 to x = 4, where eq. (20) is 0.
    """
    from lib.model import Materials
    from lib.solvers.structural.grid import BEAM_WALL, GridSpec, Segment
    from lib.solvers.structural.optimize import layout_columns
    walls = [Segment(0, 0, 8, 0, BEAM_WALL, "exterior"), Segment(8, 0, 8, 4, BEAM_WALL, "exterior"),
             Segment(0, 4, 8, 4, BEAM_WALL, "exterior"), Segment(0, 0, 0, 4, BEAM_WALL, "exterior")]
    spec = GridSpec(0, 3.0, tuple(walls + [Segment(2, 0, 2, 4, BEAM_REAL, "stabilize"),
                                           Segment(0, 2, 8, 2, BEAM_REAL, "stabilize")]), (), (), ((0, 0, 8, 4),))
    grid = build_grid(spec, split=False)
    assert layout_objective(grid) == pytest.approx(12.0)
    laid, analysis, status = layout_columns(grid, spec, Materials())
    assert status == "optimal" and analysis.feasible
    assert layout_objective(laid) == pytest.approx(0.0, abs=1e-9)
    assert sorted({c.x for c in laid.columns if not c.is_wall}) == [4.0]


def test_lines_tie_collinear_columns(examples):
    b = examples["13_building_C"]
    spec = grid_spec(b, 0)
    grid = stabilize_grid(spec, build_grid(spec), b.materials).grid
    lines = grid_lines(grid)
    for bm in grid.beams:
        axis = 1 if bm.is_horizontal else 0      # a horizontal beam shares y: one horizontal line
        assert lines.of_node[axis][bm.i] == lines.of_node[axis][bm.j]


def test_global_mode_is_never_worse(optimized, examples):
    glob = optimize_building(examples["14_building_D"], global_mode=True, time_limit_s=60)
    per = optimized["14_building_D"]
    key = lambda t: (t["real_columns"], t["real_beams"], t["wall_columns"])
    assert key(glob.totals) <= key(per.totals)
    assert glob.per_floor_totals == per.totals and glob.mode == "global"


def test_cancel_returns_a_result_and_says_so(examples):
    ev = threading.Event()
    ev.set()
    res = optimize_building(examples["12_building_B"], cancel=ev)
    assert res.status == "cancelled"
    assert len(res.levels) == 1


def test_bad_time_limit_is_a_plain_error():
    with pytest.raises(ValueError, match="positive time limit"):
        optimize_building(one_level((0, 0, 6, 4)), time_limit_s=0)


def test_time_limit_returns_what_it_has_in_plain_words(examples):
    res = optimize_building(examples["12_building_B"], time_limit_s=0.001)
    assert res.status == "time limit" and "time limit" in res.message
    assert len(res.levels) == 1 and res.levels[0].grid.columns


def test_a_stabilizing_column_is_not_put_in_a_window():
    """The centre of a 12 x 12 floor is above a window's span: the column moves to the jamb's line."""
    from lib.model import Opening
    b = one_level((0, 0, 12, 12), openings=(Opening("W", "window", "boundary", "south", 5.5, 1.5, 1.2, 0.9),))
    spec = grid_spec(b, 0)
    res = stabilize_grid(spec, build_grid(spec), b.materials)
    real = [(c.x, c.y) for c in res.grid.columns if not c.is_wall]
    assert real == [(5.5, 6.0)]
    assert all(not (bm.origin == "lintel" and bm.x0 < 5.5 < bm.x1) for bm in res.grid.beams)


def test_global_mode_takes_more_columns_upstairs_for_fewer_below():
    """§6.3.1's user 2: lighter columns upstairs spare the ground floor.

    Two open 16 x 16 m floors, C_col = 2000 kN. Floor by floor, the top floor's one centre
    column (about 64 m² × 25 kN/m² = 1600 kN) stands on the ground floor's column, which then
    has only about 400 kN left for its own slab and needs more columns beside it. Globally
    the top floor takes lighter columns and the ground floor needs none. (Floor by floor the
    ground floor's bay grids now also reach 3 columns in all, where its rounds took 5 beside
    the top's one: the global answer is as good, with its columns upstairs.)
    """
    from lib.model import Materials
    b = Building(levels=tuple(Level(f"L{i}", 3.0, (0, 0, 16, 16)) for i in range(2)),
                 materials=Materials(C_col_kN=2000.0))
    per = optimize_building(b)
    glob = optimize_building(b, global_mode=True)
    assert per.feasible and glob.feasible
    top = next(lv for lv in per.levels if lv.index == 1)
    assert top.added["real_columns"] == 1
    centre = next(k for k, c in enumerate(top.grid.columns) if not c.is_wall)
    assert top.analysis.column_load_kN[centre] > 1500.0       # leaves under 500 kN below
    assert glob.totals["real_columns"] <= per.totals["real_columns"] <= 3
    assert glob.per_floor_totals == per.totals
    ground = next(lv for lv in glob.levels if lv.index == 0)
    assert ground.added["real_columns"] == 0
    assert next(lv for lv in glob.levels if lv.index == 1).added["real_columns"] > top.added["real_columns"]


@pytest.mark.parametrize("name", ONE_FLOOR + ("14_building_D",))
def test_the_optimized_building_checks_stable_with_the_same_counts(optimized, name):
    """The added members, stored on the levels and saved as JSON, give the optimized grids back."""
    from lib.solvers.structural import added_elements, check_building
    res = optimized[name]
    saved = Building.from_json(res.optimized.to_json())
    check = check_building(saved)
    assert check.feasible and not check.adjusted
    assert sum(len(lv.columns) for lv in saved.levels) >= res.totals["real_columns"] > 0
    for lv, cl in zip(res.levels, check.levels):
        assert added_elements(lv.stages[0][1], cl.grid) == lv.added
        assert sorted((round(c.x, 6), round(c.y, 6), c.is_wall) for c in cl.grid.columns) == \
            sorted((round(c.x, 6), round(c.y, 6), c.is_wall) for c in lv.grid.columns)
        assert sorted(s.rect for s in cl.grid.slabs) == sorted(s.rect for s in lv.grid.slabs)


def test_no_look_alike_has_a_column_in_an_opening(optimized):
    """No split, stabilization or merge stands a column inside a door or window."""
    from lib.solvers.structural.grid import columns_in_openings
    for name, res in optimized.items():
        for lv in res.levels:
            assert [columns_in_openings(g) for _, g in lv.stages] == [0] * len(lv.stages), (name, lv.index)
