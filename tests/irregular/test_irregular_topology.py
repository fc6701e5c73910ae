"""Shared edges measured on outlines (lib.solvers.irregular.topology) and the scale helpers."""
import math

import pytest
from shapely.geometry import box

from lib.model import Program
from lib.solvers.irregular.scale import scale_from_points, scale_from_width
from lib.solvers.irregular.topology import missing_connections, shared_edge_m


@pytest.mark.parametrize("q, want", [
    (box(3, 0, 6, 3), 3.0),            # abutting, the whole edge
    (box(3, 1, 6, 6), 2.0),            # abutting over 2 m of it
    (box(3.2, 0, 6, 3), 3.0),          # across a 0.2 m wall strip
    (box(3.3, 1.5, 6, 6), 1.5),        # across a 0.3 m strip, over 1.5 m
    (box(3, 3, 6, 6), 0.0),            # corner to corner
    (box(3.6, 0, 6, 3), 0.0),          # further apart than the widest wall (0.5 m)
])
def test_shared_edge_of_rectangles(q, want):
    p = box(0, 0, 3, 3)
    # exact where the ends line up; an end in mid-edge across a wall g counts up to 0.6 g more
    slack = 0.01 if q.bounds[1] == 0 else 0.6 * p.distance(q) + 0.01
    assert shared_edge_m(p, q, max_gap_m=0.5, tol_m=0.1) == pytest.approx(want, abs=slack)


@pytest.mark.parametrize("wall_m", [0.1, 0.2, 0.3])
def test_diagonal_rooms_across_a_cross_of_walls_do_not_touch(wall_m):
    """Four rooms round a cross of walls: the diagonal pairs meet at no edge (far below a door)."""
    t = wall_m
    sw, ne = box(0, 0, 3, 3), box(3 + t, 3 + t, 6, 6)
    se = box(3 + t, 0, 6, 3)
    assert shared_edge_m(sw, ne, tol_m=0.1) < 0.3
    assert shared_edge_m(sw, se, tol_m=0.1) == pytest.approx(3.0, abs=0.15)


def test_missing_connections_name_the_short_ones():
    prog = Program.from_dict({"schema": 1, "type": "program", "door_m": [0.9, 2.1],
                              "rooms": [{"name": n, "area_m2": 9} for n in "ABC"],
                              "adjacency": [["A", "B"], ["B", "C"]]})
    polys = {"A": box(0, 0, 3, 3), "B": box(3, 0, 6, 3), "C": box(6, 2.5, 9, 6)}  # B-C share 0.5 m
    miss = missing_connections(polys, prog, tol_m=0.1)
    assert [(a, b) for a, b, _ in miss] == [("B", "C")]
    assert miss[0][2] == pytest.approx(0.5, abs=0.15)


def test_scale_from_width():
    assert scale_from_width(600, 30.0) == pytest.approx(0.05)
    assert scale_from_width(1, 2.5) == 2.5


def test_scale_from_points():
    assert scale_from_points((10, 20), (90, 80), 4.0) == pytest.approx(0.04)  # 100 px
    assert scale_from_points([0.0, 0.0], [0.0, 250.0], 5.0) == pytest.approx(0.02)
    assert scale_from_points((3, 4), (0, 0), 1.0) == pytest.approx(0.2)


@pytest.mark.parametrize("args, words", [
    ((0, 10.0), "whole number of pixels"),
    ((600.5, 10.0), "whole number of pixels"),
    ((True, 10.0), "whole number of pixels"),
    ((600, 0.0), "positive"),
    ((600, -3), "positive"),
    ((600, math.nan), "positive"),
    ((600, math.inf), "positive"),
    ((600, "10"), "as a number"),
    ((10, 1e6), "outside"),
])
def test_scale_from_width_refuses_in_plain_words(args, words):
    with pytest.raises(ValueError, match=words):
        scale_from_width(*args)


@pytest.mark.parametrize("args, words", [
    (((5, 5), (5, 5), 3.0), "less than a pixel apart"),
    (((0, 0), (100, 0), 0), "positive"),
    (((0, 0), (100,), 3.0), "second point"),
    ((None, (100, 0), 3.0), "first point"),
    (((0, math.nan), (100, 0), 3.0), "finite"),
    (((0, 0), (100, 0), 1e5), "outside"),
])
def test_scale_from_points_refuses_in_plain_words(args, words):
    with pytest.raises(ValueError, match=words):
        scale_from_points(*args)
