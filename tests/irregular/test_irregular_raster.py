"""Raster synthesis (Hua 2016 §2.2): splits (eq. 2), centre (eq. 3), costs (eqs. 4-6), annealing (eqs. 7-8)."""
import itertools
import math
import threading

import numpy as np
import pytest
import shapely

from lib.model import Program
from lib.solvers.irregular import build_units, segment_image, synthesize_raster
from lib.solvers.irregular.raster import area_error_matrix, cost_matrix, depth_center, split_candidates
from lib.solvers.irregular.segment import WALL, Region, SegmentResult
from lib.solvers.irregular.synthetic import framed, grid_image


def seg_from_labels(labels: np.ndarray, scale: float) -> SegmentResult:
    """A SegmentResult built straight from known labels (no image processing)."""
    k = int(labels.max()) + 1
    regs = tuple(Region(i, shapely.Polygon(), float((labels == i).sum()) * scale ** 2, int((labels == i).sum()),
                        (0.0, 0.0, 0.0)) for i in range(k))
    return SegmentResult(labels.astype(np.int32), regs, scale, "given", 0.0, np.zeros(labels.shape + (3,), np.uint8))


def program(rooms, adjacency, scale=0.1):
    return Program.from_dict({"schema": 1, "rooms": [{"name": n, "area_m2": a} for n, a in rooms],
                              "adjacency": adjacency, "scale_m_per_px": scale})


# --- eq. 2 and eq. 3 -----------------------------------------------------------------------

def test_square_split_in_half_costs_eq_2():
    """A 20 x 20 square cut in half: two 10 x 20 parts, c = 60, a = 200: 2 * 60² / 200 = 36."""
    cost, side = split_candidates(np.ones((20, 20), bool))[0]
    assert cost == pytest.approx(36.0)
    assert side.sum() == 200


def test_splits_are_sorted_connected_and_at_most_six():
    m = np.zeros((30, 40), bool)
    m[5:25, 5:35] = True
    m[5:12, 5:15] = False  # an L-ish region
    cands = split_candidates(m)
    assert 1 <= len(cands) <= 6
    costs = [c for c, _ in cands]
    assert costs == sorted(costs)
    for c, side in cands:
        assert (side <= m).all()


def test_depth_centre_of_a_symmetric_l_lies_on_its_diagonal():
    m = np.zeros((30, 30), bool)
    m[0:30, 0:10] = True
    m[20:30, 0:30] = True  # L symmetric about the anti-diagonal through (col 0, row 29)
    cx, cy = depth_center(m)
    assert cx == pytest.approx(29 - cy, abs=1e-9)
    # depth pulls the centre towards the thick corner, beyond the plain centroid
    rows, cols = np.nonzero(m)
    assert cx < cols.mean() and cy > rows.mean()


# --- eqs. 4-6 -------------------------------------------------------------------------------

def disc_labels(radius_px: float, size: int = 101):
    yy, xx = np.mgrid[0:size, 0:size]
    c = (size - 1) / 2
    lab = np.where((xx - c) ** 2 + (yy - c) ** 2 <= radius_px ** 2, 0, -1)
    return lab


def test_circle_cost_of_a_disc_of_the_desired_area_is_zero():
    lab = disc_labels(30.0)
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    area_m2 = units.area_px[0] * 0.01
    g = cost_matrix(units, np.array([area_m2, 4 * area_m2]), cost="circle")
    assert g[0, 0] == pytest.approx(0.0, abs=0.01)
    # a disc 4x too big contains the region: |R Δ Φ| = 3|R|, over |R| + 4|R|
    assert g[0, 1] == pytest.approx(3 / 5, abs=0.01)


def test_gaussian_cost_of_a_disc_is_exp_minus_one():
    """k = 1, σ² = A/2π: the kernel's mass outside the disc of area A is A e^{-1}, so eq. 5 gives
    (A + (A - 2 A (1 - e^{-1}))) / 2A = e^{-1}."""
    lab = disc_labels(30.0)
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    g = cost_matrix(units, np.array([units.area_px[0] * 0.01]), cost="gaussian")
    assert g[0, 0] == pytest.approx(math.exp(-1), abs=0.01)


def test_compact_regions_cost_less_than_elongated_ones():
    lab = np.full((60, 130), -1)
    lab[5:45, 5:45] = 0  # 40 x 40 square
    lab[50:58, 5:125] = 1  # 8 x 120 strip, 960 px
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    g = cost_matrix(units, np.array([16.0]), cost="gaussian")
    assert g[0, 0] < g[1, 0]


# --- adjacency ------------------------------------------------------------------------------

def test_contact_length_of_two_rectangles_is_their_shared_edge():
    lab = np.full((40, 60), -1)
    lab[5:35, 5:30] = 0
    lab[5:25, 30:55] = 1  # shares 20 px of the line x = 30
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    assert units.contact_m[0, 1] == pytest.approx(2.0, abs=0.05)


def test_rooms_touch_across_a_drawn_line_but_not_across_a_wide_band_or_the_background():
    lab = np.full((40, 80), -1)
    lab[5:35, 5:30] = 0
    lab[5:35, 30:33] = WALL  # 3 px drawn line: a 0.3 m wall
    lab[5:35, 33:50] = 1
    lab[5:35, 50:60] = WALL  # 10 px: a 1 m band, too wide for a wall between two rooms
    lab[5:35, 60:75] = 2
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0, wall_gap_m=0.5)
    assert units.contact_m[0, 1] == pytest.approx(3.0, abs=0.15)
    assert units.contact_m[1, 2] == 0.0
    assert units.contact_m[0, 2] == 0.0


def test_no_contact_across_removed_background():
    lab = np.full((40, 60), -1)
    lab[5:35, 5:29] = 0
    lab[5:35, 31:55] = 1  # 2 px of removed background (-1), not a wall: no contact
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    assert units.contact_m[0, 1] == 0.0


def test_split_parts_of_one_region_conflict_unless_complementary():
    lab = np.zeros((30, 30), int)
    units = build_units(seg_from_labels(lab, 0.1))
    whole = np.nonzero(units.split < 0)[0][0]
    part = np.nonzero(units.split == 0)[0]
    other = np.nonzero(units.split == 1)[0]
    assert units.conflict[whole, part].all()
    assert not units.conflict[part[0], part[1]]
    assert units.conflict[part[0], other[0]]
    assert units.contact_m[part[0], part[1]] > 0


# --- annealing ------------------------------------------------------------------------------

def shares_wall(p, q, door_m=0.9, gap_m=0.6) -> bool:
    """Adjacency recomputed from output polygons: their gap-wide neighbourhoods overlap along
    at least a door's length (the smoothed outlines of two rooms stand a wall apart)."""
    band = p.buffer(gap_m / 2).intersection(q.buffer(gap_m / 2))
    if band.is_empty:
        return False
    r = band.minimum_rotated_rectangle
    xy = np.asarray(r.exterior.coords)
    return max(np.hypot(*(xy[1] - xy[0])), np.hypot(*(xy[2] - xy[1]))) >= door_m


@pytest.fixture(scope="module")
def grid_seg():
    img, _ = framed(*grid_image(240, 150, cols=4, rows=3, line_px=2, seed=1))
    return segment_image(img, regions=30, scale_m_per_px=0.06)


def test_annealed_layouts_meet_the_topology(grid_seg):
    prog = program([("C", 9), ("A", 6), ("B", 6), ("D", 6), ("E", 8)], [["C", "A"], ["C", "B"], ["C", "D"],
                                                                        ["D", "E"]], scale=0.06)
    res = synthesize_raster(grid_seg, prog, seed=3, results=3)
    assert res.status == "ok"
    assert len(res.layouts) >= 2
    assert len({lay.assignment for lay in res.layouts}) == len(res.layouts)  # distinct
    costs = [lay.geometric_cost for lay in res.layouts]
    assert costs == sorted(costs)
    for lay in res.layouts:
        assert lay.topology_error == 0
        assert len({r.unit for r in lay.rooms}) == 5
        by = {r.name: r.polygon for r in lay.rooms}
        for a, b in prog.adjacency:
            assert shares_wall(by[a], by[b]), (a, b)
        # distinct rooms do not overlap
        for p, q in itertools.combinations(by.values(), 2):
            assert p.intersection(q).area < 0.05 * min(p.area, q.area)


@pytest.mark.parametrize("w_area", [0.0, 1.0])
def test_annealing_finds_the_brute_force_optimum_on_a_tiny_case(w_area):
    lab = np.full((40, 90), -1)
    lab[5:35, 5:30] = 0
    lab[5:20, 30:60] = 1
    lab[20:35, 30:60] = 2
    lab[5:35, 60:85] = 3
    seg = seg_from_labels(lab, 0.1)
    prog = program([("X", 7.5), ("Y", 4.0), ("Z", 4.0)], [["X", "Y"], ["Y", "Z"]])
    units = build_units(seg, splits_kept=0)
    # the annealing's optimum of eq. 7, before any room is trimmed to its area (.trim)
    res = synthesize_raster(seg, prog, units=units, seed=0, results=1, iterations=600, w_area=w_area, trim=False)
    g = cost_matrix(units, np.array([7.5, 4.0, 4.0])) + w_area * area_error_matrix(units, np.array([7.5, 4.0, 4.0]))
    adj = units.contact_m >= 0.9
    feasible = {t: sum(g[u, i] for i, u in enumerate(t)) for t in itertools.permutations(range(units.count), 3)
                if adj[t[0], t[1]] and adj[t[1], t[2]]}
    best = min(feasible.values())
    optimal = {t for t, c in feasible.items() if c <= best + 1e-9}  # regions 1 and 2 are mirror images
    assert res.status == "ok"
    assert res.best.geometric_cost == pytest.approx(best, abs=1e-9)
    assert res.best.assignment in optimal
    assert len(optimal) < len(feasible)


def test_same_seed_same_result(grid_seg):
    prog = program([("C", 9), ("A", 6), ("B", 6)], [["C", "A"], ["C", "B"]], scale=0.06)
    a = synthesize_raster(grid_seg, prog, seed=7, results=2)
    b = synthesize_raster(grid_seg, prog, seed=7, results=2)
    assert [lay.assignment for lay in a.layouts] == [lay.assignment for lay in b.layouts]


def test_cancel_returns_at_once_with_a_status(grid_seg):
    prog = program([("C", 9), ("A", 6), ("B", 6)], [["C", "A"], ["C", "B"]], scale=0.06)
    ev = threading.Event()
    ev.set()
    res = synthesize_raster(grid_seg, prog, cancel=ev)
    assert res.status == "cancelled" and res.iterations == 0


def test_progress_is_reported_up_to_one(grid_seg):
    prog = program([("C", 9), ("A", 6)], [["C", "A"]], scale=0.06)
    seen = []
    synthesize_raster(grid_seg, prog, results=1, progress=lambda f, msg: seen.append(f))
    assert seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)


@pytest.mark.parametrize("rooms, adjacency, words", [
    ([(f"R{i}", 5) for i in range(30)], [[f"R{i}", f"R{i + 1}"] for i in range(29)], "too few for 30 rooms"),
    ([("A", 5), ("B", 5), ("C", 5)], [["A", "B"]], "not connected: C"),
    ([(f"K{i}", 5) for i in range(5)], [[f"K{i}", f"K{j}"] for i in range(5) for j in range(i + 1, 5)], "not planar"),
    ([("H", 5)] + [(f"S{i}", 2) for i in range(9)], [["H", f"S{i}"] for i in range(9)], "needs 9 connections"),
])
def test_impossible_programs_get_a_plain_message(grid_seg, rooms, adjacency, words):
    with pytest.raises(ValueError, match=words):
        synthesize_raster(grid_seg, program(rooms, adjacency, scale=0.06))


def test_single_random_start_runs_mostly_reach_topology_zero(grid_seg):
    """The heat-bath moves and W_t = 10: one run of 1000 iterations from a random start meets
    a corridor-like hub with four required neighbours in most seeds (all 6 here)."""
    prog = program([("C", 9), ("A", 6), ("B", 6), ("D", 6), ("E", 8), ("F", 5)],
                   [["C", "A"], ["C", "B"], ["C", "D"], ["C", "E"], ["E", "F"], ["A", "B"]], scale=0.06)
    units = build_units(grid_seg)
    ok = 0
    for s in range(6):
        res = synthesize_raster(grid_seg, prog, units=units, seed=s, iterations=1000, results=1, restarts=1,
                                init="random")
        lay = res.layouts[0]
        adj = units.contact_m >= prog.door_m[0]
        names = [r.name for r in lay.rooms]
        recount = sum(1 for a, b in prog.adjacency if not adj[lay.rooms[names.index(a)].unit,
                                                              lay.rooms[names.index(b)].unit])
        assert recount == lay.topology_error
        assert not any(units.conflict[r.unit, q.unit] for r, q in itertools.combinations(lay.rooms, 2))
        ok += res.status == "ok"
    assert ok >= 5


def test_complements_pair_the_two_parts_of_each_split():
    from lib.solvers.irregular.raster import _complements
    lab = np.zeros((30, 40), int)
    lab[:, 20:] = 1
    units = build_units(seg_from_labels(lab, 0.1))
    comp = _complements(units)
    for u in range(units.count):
        if units.split[u] < 0:
            assert comp[u] == -1
        else:
            v = comp[u]
            assert comp[v] == u and units.split[v] == units.split[u] and units.side[v] != units.side[u]
            assert units.area_px[u] + units.area_px[v] == (lab == units.region[u]).sum()


# --- room sizes -----------------------------------------------------------------------------

def test_symmetric_gaussian_cost_of_a_disc_four_times_too_big():
    """Region a disc of area 4A: r²/2σ² = (4A/π)/(A/π) = 4, so the kernel's mass on it is
    A(1 - e^{-4}); symmetric reading 1 - 2(1 - e^{-4})A / 5A = 0.607, printed 2 e^{-4} / 5 = 0.007
    (a region far too big is nearly free as printed)."""
    lab = disc_labels(40.0, size=121)
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    a = units.area_px[0] * 0.01 / 4
    sym = cost_matrix(units, np.array([a]), cost="gaussian")[0, 0]
    printed = cost_matrix(units, np.array([a]), cost="gaussian_printed")[0, 0]
    assert sym == pytest.approx(1 - 2 * (1 - math.exp(-4)) / 5, abs=0.01)
    assert printed == pytest.approx(2 * math.exp(-4) / 5, abs=0.005)


def test_area_error_term_is_zero_at_the_target_and_a_third_at_half_or_double():
    lab = np.full((30, 60), -1)
    lab[5:25, 5:25] = 0   # 4 m²
    lab[5:25, 30:50] = 1
    units = build_units(seg_from_labels(lab, 0.1), splits_kept=0)
    e = area_error_matrix(units, np.array([4.0, 8.0, 2.0]))
    assert e[0].tolist() == pytest.approx([0.0, 1 / 3, 1 / 3])


def squares_row(sides_px, scale=0.1):
    """Squares side by side along a row, vertically centred, touching."""
    h = max(sides_px) + 10
    lab = np.full((h, sum(sides_px) + 10), -1)
    x = 5
    for k, s in enumerate(sides_px):
        y = (h - s) // 2
        lab[y:y + s, x:x + s] = k
        x += s
    return seg_from_labels(lab, scale)


def test_rooms_take_regions_near_their_areas():
    """Squares of 16, 7.8, 4 and 2 m² in a row; rooms of 8 and 4 m² that must touch take the
    7.8 and 4 m² squares. As printed, eq. 5 gives the 8 m² room the 16 m² square (g ≈ 0.04
    there against e^-1 on its own size)."""
    seg = squares_row([40, 28, 20, 14])
    prog = program([("X", 8.0), ("Y", 4.0)], [["X", "Y"]])
    units = build_units(seg)
    res = synthesize_raster(seg, prog, units=units, seed=0, results=1, trim=False)   # the units chosen
    by = {r.name: r for r in res.best.rooms}
    assert res.status == "ok"
    assert (by["X"].region, by["X"].part) == (1, None) and (by["Y"].region, by["Y"].part) == (2, None)
    # areas are the returned outlines' (Fig. 9's smoothing rounds the corners: -1 to -2 % on squares of 28 and 20 px)
    for name, want, px_area in (("X", 8.0, 7.84), ("Y", 4.0, 4.0)):
        assert by[name].area_m2 == pytest.approx(by[name].polygon.area)
        assert by[name].area_m2 == pytest.approx(px_area, rel=0.025)
        assert by[name].area_error == pytest.approx((by[name].polygon.area - want) / want)
    assert res.best.mean_area_error == pytest.approx(0.5 * (abs(by["X"].area_error) + abs(by["Y"].area_error)))
    old = synthesize_raster(seg, prog, units=units, seed=0, results=1, cost="gaussian_printed", w_area=0.0,
                            trim=False)
    assert {r.name: r.region for r in old.best.rooms}["X"] == 0


def test_split_parts_give_a_small_room_its_size():
    """Rooms of 5 and 3 m² that must touch, squares of 16 and 7.84 m²: whole squares would
    miss both areas by 57 % or more; the 7.84 m² square split in two gives each near its size."""
    seg = squares_row([40, 28])
    prog = program([("A", 5.0), ("B", 3.0)], [["A", "B"]])
    res = synthesize_raster(seg, prog, seed=0, results=1, trim=False)
    by = {r.name: r for r in res.best.rooms}
    assert res.status == "ok"
    assert by["A"].region == by["B"].region == 1 and by["A"].part is not None
    assert abs(by["A"].area_error) < 0.1 and abs(by["B"].area_error) < 0.1


def test_ejection_moves_keep_layouts_consistent(grid_seg):
    """With many ejections (one room displacing another), every returned layout still holds
    distinct, non-overlapping units, and its topology error and G recount from scratch."""
    prog = program([("C", 9), ("A", 6), ("B", 6), ("D", 6), ("E", 8), ("F", 5), ("G", 4)],
                   [["C", "A"], ["C", "B"], ["C", "D"], ["C", "E"], ["E", "F"], ["A", "B"], ["F", "G"]],
                   scale=0.06)
    units = build_units(grid_seg)
    areas = np.array([r.area_m2 for r in prog.rooms])
    g = cost_matrix(units, areas) + area_error_matrix(units, areas)
    adj = units.contact_m >= prog.door_m[0]
    for s in range(3):
        res = synthesize_raster(grid_seg, prog, units=units, seed=s, iterations=800, results=3, restarts=3,
                                init="random", p_eject=0.6, quench=False, trim=False)
        for lay in res.layouts:
            us = [r.unit for r in lay.rooms]
            assert not any(units.conflict[a, b] for a, b in itertools.combinations(us, 2))
            pos = {r.name: r.unit for r in lay.rooms}
            assert lay.topology_error == sum(1 for a, b in prog.adjacency if not adj[pos[a], pos[b]]) == 0
            assert lay.geometric_cost == pytest.approx(sum(g[u, i] for i, u in enumerate(us)))
        assert res.status == "ok"
