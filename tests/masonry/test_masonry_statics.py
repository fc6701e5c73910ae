"""Known answers of rigid-block statics (§3) and of the torque metric (§4)."""
import math

import numpy as np
import pytest
import scipy.optimize

from lib.solvers.masonry import analyze
from lib.solvers.masonry.analysis import build
from lib.solvers.masonry.equilibrium import OsqpSolver, solve_cvxpy
from lib.solvers.masonry.generators import (_assembly, arch_on_columns, box_block, harmonic_stack,
                                            semicircular_arch, t_shape)
from lib.solvers.masonry.infeasibility import tension_energy, torque_metric


def test_one_block_reactions_sum_to_weight_in_equal_shares():
    """A 2 × 1 × 0.5 m block of 20 kN/m³ on a support: 20 kN, 5 kN on each corner."""
    a = _assembly([box_block("g", (-1, -1, -1), (4, 3, 1), support=True), box_block("b", (0, 0, 0), (2, 1, 0.5))], "one")
    r = analyze(a)
    assert r.feasible and r.status == "optimal"
    (iface,) = r.interfaces
    assert sum(iface.normal_kN) == pytest.approx(20.0, abs=1e-6)  # kN
    assert iface.normal_kN == pytest.approx([5.0] * 4, abs=1e-4)
    assert iface.resultant_point == pytest.approx([1.0, 0.5, 0.0], abs=1e-6)
    assert max(iface.tension_kN) < 1e-9 * 20


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_harmonic_stack_limit(n):
    """Largest overhang of n blocks is L/2·H_n: feasible just below, infeasible just above."""
    assert analyze(harmonic_stack(n, factor=0.99)).feasible
    assert not analyze(harmonic_stack(n, factor=1.01)).feasible
    top = harmonic_stack(n, factor=1.0).blocks[-1]
    assert max(v[0] for v in top.vertices) == pytest.approx(0.5 * sum(1 / k for k in range(1, n + 1)), abs=1e-9)


def test_infeasible_t_opens_on_the_far_edge():
    """T with the bar's centroid 0.4 m left of the stem: tension W·0.4/0.6 on the right edge."""
    a = t_shape(bar_left_m=-2.0)
    r = analyze(a)
    assert not r.feasible
    W = 3.2 * 0.3 * 0.5 * 20  # kN
    xc = (-2.0 + 1.2) / 2
    (iface,) = r.interfaces
    right = [t for p, t in zip(iface.points, iface.tension_kN) if p[0] > 0.3]
    assert sum(right) == pytest.approx(W * (0 - xc) / 0.6, rel=1e-6)


def _stretched_t(right):
    from lib.model import Assembly
    a = t_shape(bar_left_m=-2.0)
    stem = box_block("stem", (0, 0, 0), (right, 0.5, 1.0), support=True)
    return Assembly((stem, a.blocks[1]), (), a.unit_weight_kN_m3, a.friction, a.name)


def test_t_stretch_leaves_torque_metric_unchanged_but_tension_metric_falls():
    """Fig. 3(b): widening the stem's right side does not help; only the old metric says it does."""
    ys, es = [], []
    for right in (0.6, 0.8, 1.0):
        sys_ = build(_stretched_t(right))
        x = OsqpSolver(sys_).solve().x
        ys.append(torque_metric(sys_, x)[0])
        es.append(tension_energy(sys_, x))
    assert ys[1] == pytest.approx(ys[0], rel=1e-4) and ys[2] == pytest.approx(ys[0], rel=1e-4)
    assert es[0] > es[1] > es[2]


def test_cvxpy_and_osqp_give_the_same_forces():
    sys_ = build(arch_on_columns())
    a, b = OsqpSolver(sys_).solve(), solve_cvxpy(sys_)
    assert a.status == b.status == "optimal"
    assert np.abs(a.x - b.x).max() < 1e-4 * sys_.total_weight


def _independent_arch_lp(n, t_over_r, R=5.0):
    """2D limit analysis of a semicircular arch (no sliding): normal forces >= 0 at joint edges."""
    t = t_over_r * R
    ri, ro = R - t / 2, R + t / 2
    angles = [math.pi * (1 - i / n) for i in range(n + 1)]
    # unknowns per joint j: normal at intrados, normal at extrados, shear
    nv = 3 * (n + 1)
    A, b = [], []
    for i in range(n):
        rowx, rowz, rowm = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        d = angles[i] - angles[i + 1]
        am = 0.5 * (angles[i] + angles[i + 1])
        area = 0.5 * d * (ro ** 2 - ri ** 2)
        rc = (2 / 3) * (ro ** 3 - ri ** 3) / (ro ** 2 - ri ** 2) * math.sin(d / 2) / (d / 2)
        cx, cz = rc * math.cos(am), rc * math.sin(am)
        for j, sgn in ((i, 1.0), (i + 1, -1.0)):
            th = angles[j]
            nrm = np.array([math.sin(th), -math.cos(th)])  # joint normal pointing towards decreasing angle
            nrm = sgn * nrm  # on voussoir i: joint i pushes along +nrm (towards i's interior)
            tan = np.array([math.cos(th), math.sin(th)])
            for k, r in enumerate((ri, ro)):
                px, pz = r * math.cos(th), r * math.sin(th)
                col = 3 * j + k
                rowx[col] += nrm[0]
                rowz[col] += nrm[1]
                rowm[col] += (px - cx) * nrm[1] - (pz - cz) * nrm[0]
            col = 3 * j + 2
            px, pz = R * math.cos(th), R * math.sin(th)
            rowx[col] += sgn * tan[0]
            rowz[col] += sgn * tan[1]
            rowm[col] += sgn * ((px - cx) * tan[1] - (pz - cz) * tan[0])
        A += [rowx, rowz, rowm]
        b += [0.0, area, 0.0]
    bounds = [(0, None), (0, None), (None, None)] * (n + 1)
    res = scipy.optimize.linprog(np.zeros(nv), A_eq=np.array(A), b_eq=np.array(b), bounds=bounds, method="highs")
    return res.status == 0


def _threshold(feasible, lo=0.05, hi=0.15, steps=12):
    assert not feasible(lo) and feasible(hi)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("n", [12, 13])
def test_semicircular_arch_minimum_thickness(n):
    """Milankovitch: t/R ≈ 0.1075 for the continuous arch; discrete arches slightly lower.

    Our 3D analysis (friction large, so that only opening can fail) against an independent
    2D limit-analysis LP of the same voussoirs.
    """
    ours = _threshold(lambda k: analyze(semicircular_arch(n, 5.0, k * 5.0, friction=50.0)).feasible)
    ref = _threshold(lambda k: _independent_arch_lp(n, k))
    assert ours == pytest.approx(ref, abs=5e-4)
    assert 0.095 < ours < 0.1075


def test_solver_limits_are_not_solutions():
    """An iteration cap gives ``user_limit`` and no forces, never an inaccurate answer."""
    sys_ = build(semicircular_arch())
    sol = OsqpSolver(sys_, max_iter=3).solve()
    assert sol.status == "user_limit" and sol.x is None
    r = analyze(semicircular_arch(), solver=OsqpSolver(sys_, max_iter=3))
    assert r.status == "user_limit" and not r.feasible and r.interfaces == ()


def test_warm_update_gives_the_same_forces_as_a_fresh_setup():
    """OsqpSolver.update on a moved geometry equals solving that geometry from scratch."""
    import dataclasses
    a = arch_on_columns()
    b = dataclasses.replace(a, blocks=tuple(
        dataclasses.replace(k, vertices=tuple((x * 1.1 if k.id.startswith("col") else x, y, z) for x, y, z in k.vertices))
        if k.id.startswith("colL") else k for k in a.blocks))
    sa, sb = build(a), build(b)
    s = OsqpSolver(sa)
    s.solve()
    assert s.update(sb)
    warm = s.solve()
    fresh = OsqpSolver(sb).solve()
    # OSQP's first-order answers agree to its tolerance in the objective; along the nearly
    # flat compression directions they may differ, so compare the exact active-set optima
    from lib.solvers.masonry.gradient import closed_form
    fw, _, _ = closed_form(sb, warm.x)
    ff, _, _ = closed_form(sb, fresh.x)
    assert np.abs(fw - ff).max() < 1e-6 * sb.total_weight
    obj = lambda x: 0.5 * float(np.sum(sb.H * x * x))
    assert obj(warm.x) == pytest.approx(obj(fresh.x), rel=1e-5)
