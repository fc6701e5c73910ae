"""Cables (§7): tension-only members, virtual torques when they cannot balance a block."""
import numpy as np
import pytest

from lib.model import Cable, CableEnd
from lib.solvers.masonry import analyze, gradient
from lib.solvers.masonry.cables import cable_tensions
from lib.solvers.masonry.generators import _assembly, box_block


def _hanging(x_attach):
    """A 1 m³ block (20 kN) hanging from a support by one cable attached at x_attach on its top."""
    top = box_block("top", (-2, -2, 5), (4, 4, 1), support=True)
    blk = box_block("b", (-0.5, -0.5, 0), (1, 1, 1))
    c = Cable("c", CableEnd((x_attach, 0.0, 5.0), "top"), CableEnd((x_attach, 0.0, 1.0), "b"), 0.0)
    return _assembly([top, blk], "hanging", cables=[c])


def test_cable_through_centroid_carries_the_weight():
    a = _hanging(0.0)
    assert cable_tensions(a)["c"] == pytest.approx(20.0, rel=1e-6)
    assert analyze(a).feasible


def test_off_centre_cable_needs_a_virtual_torque():
    """Fig. 8: the cable balances the weight but not its moment, 20 kN × 0.3 m = 6 kN·m."""
    a = _hanging(0.3)
    r = analyze(a)
    assert not r.feasible
    assert r.infeasibility == pytest.approx(0.5 * 6.0 ** 2, rel=1e-3)  # (kN·m)²
    g = gradient(a)
    # moving the block-end attachment towards the centroid lowers y
    assert g.cables[0][1][0] > 0


def test_cable_ends_follow_their_blocks_through_optimize():
    from lib.solvers.masonry import optimize
    from lib.solvers.masonry.generators import cable_bridge
    a = cable_bridge()
    r = optimize(a, max_iter=3)
    assert r.history[-1] < r.history[0]
    out = r.assembly
    for c0, c1 in zip(a.cables, out.cables):
        b0 = next(b for b in a.blocks if b.id == c0.end.block)
        b1 = next(b for b in out.blocks if b.id == c1.end.block)
        shift = np.mean(b1.vertices, axis=0) - np.mean(b0.vertices, axis=0)
        assert np.array(c1.end.point) == pytest.approx(np.array(c0.end.point) + shift, abs=1e-8)
        assert c1.start.point == pytest.approx(c0.start.point)   # the tower is a support
