"""Analytic structural gradient (§5–6) against central finite differences of the whole pipeline."""
import dataclasses

import numpy as np
import pytest

from lib.solvers.masonry import face_parameter_derivatives, gradient
from lib.solvers.masonry.analysis import build
from lib.solvers.masonry.equilibrium import OsqpSolver
from lib.solvers.masonry.generators import arch_on_columns, stack, t_shape
from lib.solvers.masonry.gradient import closed_form
from lib.solvers.masonry.infeasibility import tension_energy, torque_metric


def _y(a, metric):
    s = build(a)
    f, _, _ = closed_form(s, OsqpSolver(s).solve().x)
    return torque_metric(s, f)[0] if metric == "torque" else tension_energy(s, f)


def _moved(a, k, direction):
    b = a.blocks[k]
    V = np.array(b.vertices) + direction
    bl = list(a.blocks)
    bl[k] = dataclasses.replace(b, vertices=tuple(map(tuple, V)))
    return dataclasses.replace(a, blocks=tuple(bl))


@pytest.mark.parametrize("model", [lambda: t_shape(bar_left_m=-2.0), arch_on_columns, stack])
@pytest.mark.parametrize("metric", ["torque", "tension"])
def test_gradient_matches_central_differences(model, metric):
    """Within 1 % (the paper reports 2.3 % for a forward difference) on single coordinates."""
    a = model()
    g = gradient(a, metric=metric)
    G = [np.array(b) for b in g.by_block]
    scale = max(np.abs(x).max() for x in G)
    rng = np.random.default_rng(1)
    cands = [(k, v, d) for k, x in enumerate(G) for v in range(len(x)) for d in range(3) if abs(x[v, d]) > 0.05 * scale]
    h = 1e-6
    for i in rng.choice(len(cands), size=min(6, len(cands)), replace=False):
        k, v, d = cands[i]
        e = np.zeros((len(G[k]), 3))
        e[v, d] = h
        fd = (_y(_moved(a, k, e), metric) - _y(_moved(a, k, -e), metric)) / (2 * h)
        assert G[k][v, d] == pytest.approx(fd, rel=1e-2)


def test_face_translation_derivative_matches_differences():
    """∂y/∂n of the bar's bottom face (Eq. 14) against moving the whole face."""
    a = t_shape(bar_left_m=-2.0)
    g = gradient(a)
    params = face_parameter_derivatives(a, g)
    bar = a.blocks[1]
    face = 0  # bottom, normal -z
    e = np.zeros((8, 3))
    for i in bar.faces[face]:
        e[i] = [0, 0, -1e-6]
    fd = (_y(_moved(a, 1, e), "torque") - _y(_moved(a, 1, -e), "torque")) / 2e-6
    assert params[1][face]["n"] == pytest.approx(fd, rel=1e-2)


def test_t_gradient_points_to_moving_the_stems_left_side():
    """Fig. 5: widening the stem leftwards helps (negative x-derivative on its left vertices); its right side does not matter."""
    a = t_shape(bar_left_m=-2.0)
    G = np.array(gradient(a).by_block[0])
    stem = np.array(a.blocks[0].vertices)
    top = stem[:, 2] > 0.5                 # the joint's corners; the grounded base does not enter
    left, right = top & (stem[:, 0] < 0.3), top & (stem[:, 0] > 0.3)
    assert np.all(G[left, 0] > 0)          # moving left (−x) lowers y
    assert np.allclose(G[right, 0], 0, atol=1e-9 * np.abs(G).max())
    assert np.allclose(G[~top], 0)


def test_dense_qr_and_sparse_lu_paths_agree(monkeypatch):
    """The pivoted QR (small systems) and the sparse augmented LU give the same ∇y."""
    import importlib
    G = importlib.import_module("lib.solvers.masonry.gradient")
    from lib.solvers.masonry.generators import shell
    a = shell()
    monkeypatch.setattr("lib.solvers.masonry.active_set.DENSE_ROWS", 10_000)
    dense = G.gradient(a)
    monkeypatch.setattr("lib.solvers.masonry.active_set.DENSE_ROWS", 0)
    sparse = G.gradient(a)
    assert sparse.infeasibility == pytest.approx(dense.infeasibility, rel=1e-8)
    gd = np.concatenate([np.array(b) for b in dense.by_block])
    gs = np.concatenate([np.array(b) for b in sparse.by_block])
    assert np.abs(gd - gs).max() <= 1e-6 * np.abs(gd).max()


def test_shell_gradient_matches_central_differences_where_the_metric_is_smooth():
    """Shell of Fig. 12 (24 blocks): within 1 % wherever the forward and backward differences
    agree within 1 %. Its three identical columns make the QP optimum degenerate, so a few
    coordinates sit on a kink of y (one-sided slopes differing several-fold, the optimum's
    forces jumping by ~1 kN for a 1e-6 m move); no single number matches a central
    difference there. Most of the sampled coordinates must be smooth for the test to count."""
    from lib.solvers.masonry.generators import shell
    a = shell()
    g = gradient(a)
    G = [np.array(b) for b in g.by_block]
    scale = max(np.abs(x).max() for x in G)
    rng = np.random.default_rng(1)
    cands = [(k, v, d) for k, x in enumerate(G) for v in range(len(x)) for d in range(3) if abs(x[v, d]) > 0.05 * scale]
    h = 1e-6
    smooth = 0
    for i in rng.choice(len(cands), size=12, replace=False):
        k, v, d = cands[i]
        e = np.zeros((len(G[k]), 3))
        e[v, d] = h
        yp, ym = _y(_moved(a, k, e), "torque"), _y(_moved(a, k, -e), "torque")
        fwd, bwd = (yp - g.infeasibility) / h, (g.infeasibility - ym) / h
        if abs(fwd - bwd) > 1e-2 * max(abs(fwd), abs(bwd)):
            continue
        smooth += 1
        assert G[k][v, d] == pytest.approx((yp - ym) / (2 * h), rel=1e-2)
    assert smooth >= 9
