"""Reshaping along the gradient (§8): convergence, planarity, coincidence and user constraints."""
import numpy as np
import pytest

from lib.solvers.masonry import analyze, optimize
from lib.solvers.masonry.generators import arch_on_columns, stack, t_shape
from lib.solvers.masonry.geometry import volume_centroid
from lib.solvers.masonry.interfaces import face_frame

import pathlib

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies"
MID = [f"s{i}" for i in range(1, 7)]


def _planarity(a):
    worst = 0.0
    for b in a.blocks:
        V = np.array(b.vertices)
        size = np.ptp(V, axis=0).max()
        for f in b.faces:
            n, _, _ = face_frame(V, list(f))
            worst = max(worst, np.abs((V[list(f)] - V[list(f)].mean(0)) @ n).max() / size)
    return worst


def test_arch_on_columns_becomes_feasible_in_at_most_four_iterations():
    """§9 Convergence: the arch of Fig. 9 takes <= 4 iterations; history falls monotonically."""
    a = arch_on_columns()
    assert not analyze(a).feasible
    r = optimize(a, max_iter=10)
    assert r.feasible and r.iterations <= 4
    assert all(x > y for x, y in zip(r.history, r.history[1:]))
    out = analyze(r.assembly)
    assert out.feasible
    assert r.planarity_error < 5e-3 and r.coincidence_error < 5e-3
    assert _planarity(r.assembly) < 5e-3


def test_fixed_blocks_do_not_move():
    a = arch_on_columns()
    arch = [f"v{i}" for i in range(6)]
    r = optimize(a, fix=arch, max_iter=10)
    assert r.feasible
    for b0, b1 in zip(a.blocks, r.assembly.blocks):
        if b0.id in arch:
            assert b1.vertices == b0.vertices


def test_fixed_orientation_keeps_face_normals():
    a = stack()
    r = optimize(a, orientation=MID + ["s0", "s7"], max_iter=10)
    assert r.feasible and r.history[-1] < r.history[0]
    for b0, b1 in zip(a.blocks, r.assembly.blocks):
        if b0.id.startswith("s"):
            for f in b0.faces:
                n0, _, _ = face_frame(np.array(b0.vertices), list(f))
                n1, _, _ = face_frame(np.array(b1.vertices), list(f))
                assert n1 @ n0 > 1 - 1e-4


def test_fixed_volume_keeps_block_volumes():
    a = stack()
    r = optimize(a, volume=MID + ["s0", "s7"], max_iter=10)
    assert r.feasible
    for b0, b1 in zip(a.blocks[1:], r.assembly.blocks[1:]):
        v0 = volume_centroid(np.array(b0.vertices), [list(f) for f in b0.faces])[0]
        v1 = volume_centroid(np.array(b1.vertices), [list(f) for f in b1.faces])[0]
        assert v1 == pytest.approx(v0, rel=5e-3)
    assert r.weight_after_kN == pytest.approx(r.weight_before_kN, rel=5e-3)


def test_volume_objective_lowers_weight():
    """§8.3: with gamma > 0 the result weighs less than without."""
    a = arch_on_columns()
    plain = optimize(a, max_iter=10)
    lean = optimize(a, gamma=1.0, max_iter=10)
    assert lean.weight_after_kN < plain.weight_after_kN


def test_budgets_are_respected():
    a = stack()
    r = optimize(a, max_iter=1)
    assert r.iterations <= 1 and r.status in ("max_iter", "feasible", "converged", "stalled")
    assert len(r.history) == r.iterations + 1


def test_rigid_blocks_only_translate():
    """Fig. 10: top and bottom fixed, the rest restricted to rigid translation."""
    a = stack()
    r = optimize(a, fix=["s0", "s7"], rigid=MID, max_iter=4)
    assert r.history[-1] < r.history[0]
    moved = 0.0
    for b0, b1 in zip(a.blocks, r.assembly.blocks):
        if b0.id in MID:
            V0, V1 = np.array(b0.vertices), np.array(b1.vertices)
            assert np.abs((V1 - V1.mean(0)) - (V0 - V0.mean(0))).max() < 5e-3
            moved = max(moved, np.abs(V1.mean(0) - V0.mean(0)).max())
    assert moved > 1e-3


def test_fixed_thickness_keeps_column_thickness():
    a = arch_on_columns()
    cols = [f"col{s}{k}" for s in "LR" for k in range(3)]
    r = optimize(a, thickness=cols, max_iter=6)
    assert r.history[-1] < 0.1 * r.history[0]
    for b0, b1 in zip(a.blocks, r.assembly.blocks):
        if b0.id in cols:
            w0 = np.ptp(np.array(b0.vertices)[:, 0])
            V1 = np.array(b1.vertices)
            # x-thickness between the two side faces (faces 3 and 5 of the box), measured at each corner
            n, _, _ = face_frame(V1, [1, 2, 6, 5])
            d = [(V1[i] - V1[j]) @ n for i, j in ((1, 0), (2, 3), (6, 7), (5, 4))]
            assert d == pytest.approx([w0] * 4, rel=5e-3)


def test_lbfgs_lowers_the_metric_and_keeps_blocks_valid(monkeypatch):
    """§5.3: after one gradient step, L-BFGS (scipy) on y with the planarity and coincidence penalties."""
    import lib.solvers.masonry.reshape as reshape
    monkeypatch.setattr(reshape, "EXPANSIONS", 0)   # one short step (with expansion the stack stands after it)
    a = stack()
    r = optimize(a, method="lbfgs", max_iter=1)
    assert len(r.history) > 3 and r.history[-1] < 0.95 * r.history[1]
    assert r.planarity_error < 5e-3 and r.coincidence_error < 5e-3


def test_stack_of_fig10_stands_by_rigid_moves():
    """Fig. 10: top and bottom fixed, the six middle blocks translated, until it stands."""
    a = stack()
    r = optimize(a, fix=["s0", "s7"], rigid=MID, max_iter=60, stop_fraction=0.0)
    assert r.feasible and analyze(r.assembly).feasible
    assert r.weight_after_kN == pytest.approx(r.weight_before_kN, rel=1e-3)


def test_barrel_vault_of_fig15_stands_with_volumes_kept():
    """Fig. 15(b): walls, piers and flying buttresses volume-constrained, arch vertices fixed."""
    from lib.solvers.masonry.generators import barrel_vault
    a = barrel_vault()
    keep = [b.id for b in a.blocks if b.id.startswith(("wall", "pier", "flyer"))]
    arch = [b.id for b in a.blocks if b.id.startswith("a")]
    r = optimize(a, volume=keep, fix=arch, max_iter=8)
    assert r.feasible
    assert r.weight_after_kN == pytest.approx(r.weight_before_kN, rel=5e-3)
    for b0, b1 in zip(a.blocks, r.assembly.blocks):
        if b0.id in arch:
            assert b1.vertices == b0.vertices


def test_reshaping_stops_at_the_first_feasible_model():
    """Table 3 measures the first feasible model: 90 % of the final move does not stand yet
    (without the bisection of the last step 70 % already stands).

    T of Fig. 7 under the old tension metric only widens the stem's top, so the vertex-wise
    interpolated model is a valid (planar) block too."""
    import dataclasses

    from lib.solvers.masonry.analysis import build
    from lib.solvers.masonry.equilibrium import FEASIBLE_TENSION, least_tension
    a = t_shape(bar_left_m=-2.0, stem_height_m=3.0, stem_support=0)
    r = optimize(a, metric="tension", fix=["bar"], max_iter=40, stop_fraction=0.0)
    assert r.feasible
    V0 = np.array(a.blocks[1].vertices)
    V1 = np.array(r.assembly.blocks[1].vertices)
    assert np.abs(V1 - V0).max() > 0.1
    blocks = list(r.assembly.blocks)
    blocks[1] = dataclasses.replace(blocks[1], vertices=tuple(map(tuple, V0 + 0.9 * (V1 - V0))))
    half = build(dataclasses.replace(r.assembly, blocks=tuple(blocks)))
    least, _ = least_tension(half)
    assert least > FEASIBLE_TENSION * half.total_weight


def test_optimize_keeps_the_best_iterate_on_its_own_contacts():
    """Issue 20 #9: the cable bridge's steps fall to y = 2.72 with the input's contacts, but the
    reshaped models' own contacts (detected anew, as the tab analyses a document) carry less.
    With a budget of 5 the fifth iterate measures 4.76 on its own contacts and the fourth 4.57:
    the fourth is kept, and every shorter run's result (an independent measure of the earlier
    iterates) is no better than what is returned."""
    from lib.model import Assembly
    from lib.solvers.masonry import analyze
    a = Assembly.from_json((EXAMPLES / "12_cable_bridge.json").read_text())
    r = optimize(a, max_iter=5)
    y_kept = analyze(r.assembly).infeasibility
    assert abs(y_kept - r.history[-1]) < 1e-6 * max(1.0, y_kept)
    assert r.iterations == 5 and r.kept_iteration == 4
    assert "iteration 4 is kept" in r.note and "input's contacts" in r.note
    for k in range(1, 5):
        other = analyze(optimize(a, max_iter=k).assembly).infeasibility
        assert y_kept <= other + 1e-6, (k, other, y_kept)
    # the last iterate itself, measured as a document, is worse than the one kept
    last_own = dict(r.own_contacts)[5]
    assert last_own > y_kept + 0.1
