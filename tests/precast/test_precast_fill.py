"""Panel fill of one layer (Liu et al. 2013, §6 (i)): DP against brute force and HiGHS."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lib.solvers.precast.fill import Filler, fill_layer, fill_layer_milp, fill_layers_shared_milp


def brute_force(length_mm, widths_mm):
    """Every count vector: the largest filled width ≤ length, then the fewest panels."""
    best = None
    bounds = [range(length_mm // w + 1) for w in widths_mm]
    for counts in itertools.product(*bounds):
        filled = sum(c * w for c, w in zip(counts, widths_mm))
        if filled <= length_mm:
            key = (-filled, sum(counts))
            if best is None or key < best:
                best = key
    return -best[0], best[1]


@settings(max_examples=150, deadline=None)
@given(length=st.integers(0, 6000), widths=st.lists(st.integers(150, 2400), min_size=1, max_size=3, unique=True))
def test_dp_equals_brute_force(length, widths):
    f = fill_layer(length / 1000, [w / 1000 for w in widths])
    filled, count = brute_force(length, widths)
    assert f.filled_mm == filled
    assert sum(f.counts) == count
    assert f.gap_mm == length - filled >= 0
    assert sum(c * w for c, w in zip(f.counts, widths)) == f.filled_mm


@settings(max_examples=25, deadline=None)
@given(length=st.integers(0, 8000), widths=st.lists(st.integers(200, 1500), min_size=1, max_size=3, unique=True))
def test_milp_equals_dp(length, widths):
    a = fill_layer(length / 1000, [w / 1000 for w in widths])
    b = fill_layer_milp(length / 1000, [w / 1000 for w in widths])
    assert (a.filled_mm, sum(a.counts)) == (b.filled_mm, sum(b.counts))


def test_millimetres_are_exact():
    # 0.1 + 0.2 != 0.3 in floats; 1.2 + 0.6 must fill 1.8 exactly
    f = fill_layer(1.8, [1.2, 0.6])
    assert f.counts == (1, 1) and f.gap_mm == 0 and not f.is_cut
    f = fill_layer(0.3, [0.1, 0.2])
    assert f.gap_mm == 0 and sum(f.counts) == 2


def test_counts_follow_the_given_panel_order():
    assert fill_layer(2.4, [0.6, 1.2]).counts == (0, 2)
    assert fill_layer(2.4, [1.2, 0.6]).counts == (2, 0)


def test_wall_shorter_than_every_panel_is_one_cut():
    f = fill_layer(0.5, [0.6, 0.9])
    assert f.counts == (0, 0) and f.gap_m == pytest.approx(0.5, abs=1e-12) and f.is_cut and f.panel_count == 1


def test_gap_is_below_the_narrowest_panel():
    filler = Filler([0.6, 0.9, 1.2])
    for L in range(0, 8000, 37):
        assert filler.fill_mm(L).gap_mm < 600


@pytest.mark.parametrize("bad", [[], [0.0], [-0.6], [float("nan")], [0.0001]])
def test_bad_panels_are_refused(bad):
    with pytest.raises(ValueError):
        fill_layer(3.0, bad)


def test_bad_length_is_refused():
    with pytest.raises(ValueError, match="at least 0 m"):
        fill_layer(-1.0, [0.6])


def test_shared_inventory_without_limit_matches_dp():
    lengths = [4.0, 3.0, 2.4, 1.9, 5.1]
    panels = [0.6, 0.9, 1.2]
    shared = fill_layers_shared_milp(lengths, panels)
    assert shared.cuts == sum(fill_layer(L, panels).is_cut for L in lengths)


def test_shared_inventory_limit_against_brute_force():
    """Layers of 1.8 m and 1.2 m, panels 0.6 and 1.2 m; a cut layer may leave less than one
    widest panel. Stock (0.6, 1.2) = (1, 2): 0.6+1.2 | 1.2, no cut. (2, 1): 0.6+0.6 (cut) | 1.2,
    or 1.2+0.6 | 0.6 (cut): one cut. (1, 1): 1.2 (cut) | 0.6 (cut), since 0.6+1.2 | nothing
    leaves a 1.2 m gap: two cuts. Checked against every split of the stock."""
    import itertools
    for stock in ([1, 2], [2, 1], [1, 1]):
        best = None
        for a in itertools.product(range(stock[0] + 1), range(stock[1] + 1)):
            for b in itertools.product(range(stock[0] - a[0] + 1), range(stock[1] - a[1] + 1)):
                cuts = 0
                for L, (n6, n12) in ((1800, a), (1200, b)):
                    filled = 600 * n6 + 1200 * n12
                    if not (L - 1200 < filled <= L):
                        break
                    cuts += filled < L
                else:
                    best = cuts if best is None else min(best, cuts)
        shared = fill_layers_shared_milp([1.8, 1.2], [0.6, 1.2], inventory=stock)
        assert shared.cuts == best, stock
        used = np.sum(shared.counts, axis=0)
        assert used[0] <= stock[0] and used[1] <= stock[1]
    assert [fill_layers_shared_milp([1.8, 1.2], [0.6, 1.2], inventory=s).cuts for s in ([1, 2], [2, 1], [1, 1])] == \
        [0, 1, 2]


def test_cli_fill_contract(run_cli):
    out = run_cli("fill", "--length", "4", "--panels", "0.6,0.9,1.2")
    assert out["filled_m"] == pytest.approx(3.9, abs=1e-12) and out["gap_m"] == pytest.approx(0.1, abs=1e-12)
    assert sum(out["counts"]) == 4 and len(out["counts"]) == 3
    assert sum(c * w for c, w in zip(out["counts"], (0.6, 0.9, 1.2))) == pytest.approx(3.9, abs=1e-9)
