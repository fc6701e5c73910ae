"""RC, WC, RB and M_a–M_d (Steiner et al. 2016, §6.3.1, Table 1) on hand-made grids."""
from lib.solvers.structural import added_elements, split_metrics
from lib.solvers.structural.grid import BEAM_REAL, BEAM_WALL, GridSpec, Segment, build_grid


def walls(x0, y0, x1, y1):
    return [Segment(x0, y0, x1, y0, BEAM_WALL, "exterior"), Segment(x1, y0, x1, y1, BEAM_WALL, "exterior"),
            Segment(x0, y1, x1, y1, BEAM_WALL, "exterior"), Segment(x0, y0, x0, y1, BEAM_WALL, "exterior")]


def grid(*extra):
    """Two 6 x 6 slabs side by side (a wall at x = 6), plus real beams ``extra``."""
    segs = walls(0, 0, 12, 6) + [Segment(6, 0, 6, 6, BEAM_WALL, "interior")]
    segs += [Segment(*e, BEAM_REAL, "stabilize") for e in extra]
    return build_grid(GridSpec(0, 3.0, tuple(segs), (), (), ((0, 0, 12, 6),)), split=False)


INITIAL = grid()


def test_added_elements_by_hand():
    """A cross in the west slab: 1 real column, 4 wall columns, 2 straight beams (each crossed once)."""
    final = grid((3, 0, 3, 6), (0, 3, 6, 3))
    assert added_elements(INITIAL, final) == {"real_columns": 1, "wall_columns": 4, "real_beams": 2}
    assert added_elements(INITIAL, INITIAL) == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}


def test_a_beam_through_two_slabs_counts_once():
    final = grid((0, 3, 12, 3))
    assert added_elements(INITIAL, final)["real_beams"] == 1


def test_split_metrics_identical_solutions():
    auto = grid((3, 0, 3, 6))
    m = split_metrics(INITIAL, auto, auto)
    assert (m.M_a, m.M_b, m.M_c, m.M_d) == (1.0, 0.0, 1.0, 1.0)


def test_split_metrics_by_hand():
    """Auto splits the west slab once in x; the user splits it twice in x and the east slab in y.

    T_a = 1, N_a = 1 (west split by both), N_b = 1 (east only by the user), N_c = 1 (both in x),
    N_d = 0 (2 parts against 3): M_a = 1, M_b = 1, M_c = 1, M_d = 0.
    """
    auto = grid((3, 0, 3, 6))
    manual = grid((2, 0, 2, 6), (4, 0, 4, 6), (6, 3, 12, 3))
    m = split_metrics(INITIAL, auto, manual)
    assert (m.T_a, m.N_a, m.N_b, m.N_c, m.N_d) == (1, 1, 1, 1, 0)
    assert (m.M_a, m.M_b, m.M_c, m.M_d) == (1.0, 1.0, 1.0, 0.0)


def test_split_direction_differs():
    auto = grid((3, 0, 3, 6))
    manual = grid((0, 3, 6, 3))
    m = split_metrics(INITIAL, auto, manual)
    assert (m.M_a, m.M_b, m.M_c) == (1.0, 0.0, 0.0)
    assert m.M_d is None                       # not evaluated when no split has the same direction


def test_metrics_undefined_without_automatic_splits():
    m = split_metrics(INITIAL, INITIAL, grid((3, 0, 3, 6)))
    assert m.M_a is None and m.M_b is None and m.N_b == 1
