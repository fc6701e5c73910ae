"""Vector synthesis (Hua 2016 §2.3): components, polygonize, template fit (eq. 9), Algorithm 1."""
import json
import math
import pathlib
import threading
import time

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from lib.model import Component, ComponentSet, DocumentError, Program
from lib.solvers.irregular import detect_regions, fit_template, synthesize_vector
from lib.solvers.irregular.vector import contact_matrix

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "irregular"


def areas(polys):
    return sorted(round(p.area, 6) for p in polys)


def test_cross_in_a_square_gives_four_quadrants():
    cs = ComponentSet((0, 0, 8, 8), (Component("x", "cross", 3, 5, 0, (5, 3, 3, 5)),))
    polys = detect_regions(cs)
    assert areas(polys) == [9.0, 15.0, 15.0, 25.0]


def test_quad_inside_an_outline_gives_a_ring_and_a_room():
    cs = ComponentSet((0, 0, 10, 10), (Component("q", "quad", 5, 5, 0, (4, 2)),))
    polys = detect_regions(cs)
    assert areas(polys) == [8.0, 92.0]
    ring = max(polys, key=lambda p: p.area)
    assert len(ring.interiors) == 1


def test_rotated_t_and_l_give_the_expected_rooms():
    """T at (4, 3) turned 270° (bar vertical x = 4, stem towards -x), L at (4, 3) with arms +x and +y."""
    cs = ComponentSet((0, 0, 10, 6), (Component("t", "T", 4, 3, 270, (3, 3, 4)),
                                      Component("l", "L", 4, 3, 0, (6, 3))))
    polys = detect_regions(cs)
    # left of x = 4 is cut at y = 3 by the stem; right of x = 4 is cut at y = 3 by the L's arm
    assert areas(polys) == [12.0, 12.0, 18.0, 18.0]


def test_walls_sticking_out_of_the_outline_are_clipped_and_slivers_dropped():
    cs = ComponentSet((0, 0, 10, 6), (Component("a", "bar", 4, 3, 90, (20,)), Component("b", "bar", 9.7, 3, 90, (6,))))
    assert areas(detect_regions(cs, min_region_m2=2.0)) == [24.0, 34.2]  # the 0.3 x 6 m strip is a sliver


def test_contact_matrix_measures_shared_walls():
    polys = (box(0, 0, 4, 3), box(4, 0, 6, 3), box(0, 3, 6, 5))
    c = contact_matrix(polys)
    assert c[0, 1] == pytest.approx(3.0)
    assert c[0, 2] == pytest.approx(4.0)
    assert c[1, 2] == pytest.approx(2.0)
    assert c[1, 0] == c[0, 1]


@pytest.mark.parametrize("angle", [0.0, 17.0, 90.0, 133.0])
def test_rectangle_fits_its_own_template_exactly(angle):
    from shapely import affinity
    room = affinity.rotate(box(2, 1, 6, 4), angle, origin=(4, 2.5))
    rect, m, _ = fit_template(room, 4.0, 3.0)
    assert m / 12.0 == pytest.approx(1.0, abs=1e-3)  # m/A = 1 (Table 4's measure)
    assert rect.symmetric_difference(room).area < 0.02


def test_template_in_an_l_room_finds_the_larger_arm():
    """L of a 6 x 2 arm and a 2 x 4 arm: a 5 x 2 template fits the long arm entirely."""
    room = Polygon([(0, 0), (6, 0), (6, 2), (2, 2), (2, 6), (0, 6)])
    rect, m, _ = fit_template(room, 5.0, 2.0)
    assert m == pytest.approx(10.0, abs=0.02)


def test_template_bigger_than_the_room_overlaps_the_whole_room():
    room = box(0, 0, 2, 2)
    _, m, _ = fit_template(room, 3.0, 3.0)
    assert m == pytest.approx(4.0, abs=1e-3)


def test_component_set_round_trip_and_bad_documents():
    text = (EXAMPLES / "03_components_bars_T_L.json").read_text()
    cs = ComponentSet.from_json(text)
    assert ComponentSet.from_json(cs.to_json()) == cs
    data = json.loads(text)
    data["components"][0]["kind"] = "Z"
    with pytest.raises(DocumentError, match=r"components\[0\]\.kind"):
        ComponentSet.from_dict(data)
    data = json.loads(text)
    data["components"][1]["lengths_m"] = [1.0]
    with pytest.raises(DocumentError, match="a T component has 3 lengths"):
        ComponentSet.from_dict(data)


@pytest.fixture(scope="module")
def example_result():
    prog = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
    cs = ComponentSet.from_json((EXAMPLES / "03_components_bars_T_L.json").read_text())
    return prog, cs, synthesize_vector(prog, cs, seed=1, iterations=60, time_limit_s=20)


def test_vector_layout_meets_every_required_connection(example_result):
    prog, cs, res = example_result
    assert res.status in ("ok", "low_quality")
    by = {r.name: r for r in res.rooms}
    assert len({r.region for r in res.rooms}) == len(prog.rooms)  # one region per room
    for a, b in prog.adjacency:
        shared = by[a].polygon.boundary.intersection(by[b].polygon.boundary).length
        assert shared >= prog.door_m[0] - 1e-9, (a, b, shared)
    for r in res.rooms:
        assert r.quality == pytest.approx(r.overlap_m2 / (r.template.area), rel=1e-6)
        assert 0.0 < r.quality <= 1.0 + 1e-9
        assert r.template.area == pytest.approx(by[r.name].template.area)


def test_vector_result_regions_come_from_its_components(example_result):
    _, _, res = example_result
    assert areas(res.regions) == areas(detect_regions(res.components))


def test_annealing_does_not_worsen_the_matched_start(example_result):
    prog, cs, res = example_result
    start = synthesize_vector(prog, cs, seed=1, iterations=1, time_limit_s=20)
    assert res.geometric_cost <= start.geometric_cost + 1e-9


def test_no_match_when_the_walls_make_too_few_rooms():
    prog = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
    cs = ComponentSet((0, 0, 10, 8), ())
    res = synthesize_vector(prog, cs, time_limit_s=0.5, max_rounds=3)
    assert res.status == "no_match" and res.rooms == ()


def test_cancel_stops_before_any_round():
    prog = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
    cs = ComponentSet.from_json((EXAMPLES / "03_components_bars_T_L.json").read_text())
    ev = threading.Event()
    ev.set()
    res = synthesize_vector(prog, cs, cancel=ev)
    assert res.status == "cancelled" and res.rounds == 0


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["bar", "L", "T", "cross", "quad"]), st.floats(0.5, 9.5),
                          st.floats(0.5, 5.5), st.floats(0, 360), st.floats(0.5, 6)), min_size=0, max_size=6))
def test_regions_tile_the_outline(specs):
    """Without the sliver filter the regions partition the outline: areas add up, no overlaps."""
    from lib.model.components import KINDS
    comps = tuple(Component(f"c{i}", k, x, y, a, (L,) * KINDS[k]) for i, (k, x, y, a, L) in enumerate(specs))
    cs = ComponentSet((0, 0, 10, 6), comps)
    polys = detect_regions(cs, min_region_m2=0.0)
    assert sum(p.area for p in polys) == pytest.approx(60.0, abs=1e-3)
    import shapely
    assert shapely.union_all(polys).area == pytest.approx(60.0, abs=1e-3)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), min_size=3, max_size=12),
       st.floats(0, 10), st.floats(0, 10), st.floats(-4, 4), st.floats(0.5, 6), st.floats(0.5, 6))
def test_overlap_area_agrees_with_shapely(pts, cx, cy, theta, w, d):
    """The hand-written clip (Sutherland–Hodgman) against shapely's intersection, any valid polygon."""
    import shapely
    from shapely import affinity
    from lib.solvers.irregular.vector import _rings, overlap_area
    poly = shapely.make_valid(Polygon(pts))
    polys = [g for g in shapely.get_parts(poly) if g.geom_type == "Polygon" and g.area > 1e-6]
    rect = affinity.rotate(box(cx - w / 2, cy - d / 2, cx + w / 2, cy + d / 2), theta, origin=(cx, cy),
                           use_radians=True)
    for p in polys:
        assert overlap_area(_rings(p), cx, cy, theta, w, d) == pytest.approx(p.intersection(rect).area, abs=1e-7)


def test_overlap_area_subtracts_holes():
    from lib.solvers.irregular.vector import _rings, overlap_area
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    assert overlap_area(_rings(ring), 5, 5, 0.3, 4, 4) == pytest.approx(16 - 4)


def test_match_deficit_is_zero_whenever_a_match_exists():
    """Necessary conditions never rule out a planted subgraph; brute force on small graphs."""
    from lib.solvers.irregular.matching import exact_monomorphism
    from lib.solvers.irregular.vector import match_deficit
    rng = np.random.default_rng(5)
    ruled_out = 0
    for _ in range(60):
        n, m = int(rng.integers(3, 6)), int(rng.integers(4, 8))
        P = np.triu(rng.random((n, n)) < 0.5, 1).astype(float)
        P = P + P.T
        Q = np.triu(rng.random((m, m)) < 0.45, 1).astype(float)
        Q = Q + Q.T
        mapping, finished = exact_monomorphism(P, Q, time.perf_counter() + 10)
        assert finished
        d = match_deficit(P, Q)
        if mapping is not None:
            assert d == 0
        ruled_out += d > 0
        assert (d > 0) <= (mapping is None)
    assert ruled_out > 5  # the check does rule some out


def test_crosses_walls_cannot_take_program_ii_until_moved():
    """The crosses set has no region with five neighbours, the corridor of program II needs
    five: the deficit says so, and the steered walk still reaches a valid layout."""
    from lib.solvers.irregular.vector import contact_matrix, match_deficit
    prog = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
    cs = ComponentSet.from_json((EXAMPLES / "06_components_crosses.json").read_text())
    polys = detect_regions(cs)
    Q = (contact_matrix(polys) >= prog.door_m[0]).astype(float)
    names = [r.name for r in prog.rooms]
    P = np.zeros((len(names), len(names)))
    for a, b in prog.adjacency:
        P[names.index(a), names.index(b)] = P[names.index(b), names.index(a)] = 1
    assert Q.sum(axis=1).max() == 4 and P.sum(axis=1).max() == 5
    assert match_deficit(P, Q) > 0
    res = synthesize_vector(prog, cs, seed=2, iterations=15, max_rounds=120, target_quality=0.0, time_limit_s=120)
    assert res.status == "ok" and len(res.rooms) == len(names)
    by = {r.name: r.polygon for r in res.rooms}
    for a, b in prog.adjacency:
        assert by[a].boundary.intersection(by[b].boundary).length >= prog.door_m[0] - 1e-6, (a, b)
