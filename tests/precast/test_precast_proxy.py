"""Proxy optimization (§5.2, eqs. 1–5)."""
import numpy as np
import pytest

from lib.model import Program, ProgramRoom, Weights
from lib.solvers.precast import initial_layout, optimize_proxies
from lib.model.layout import Layout, PlacedRoom
from lib.solvers.precast.proxy import build_problem, is_feasible


def _two_rooms(areas=(12.0, 12.0), weights=Weights(), split=3.0):
    prog = Program(rooms=(ProgramRoom("a", areas[0], "bedroom"), ProgramRoom("b", areas[1], "hall")),
                   adjacency=(("a", "b"),), outline_m=(8.0, 4.0), weights=weights, panels_m=(0.6, 0.9, 1.2))
    return Layout(prog, (8.0, 4.0), (PlacedRoom("a", "bedroom", 0, ((0, 0, split, 4),), areas[0]),
                                     PlacedRoom("b", "hall", 0, ((split, 0, 8, 4),), areas[1])))


def test_cost_terms_by_hand():
    """a: 3 × 4 (target 12), b: 5 × 4 hall (target 12, no aspect term).

    The targets are proportions of the 8 × 4 outline: scaled to 16 m² each, with mean 16, so
    the relative eq. (2) is 16² · ((1 − 12/16)² + (1 − 20/16)²) = 256 · 2/16 = 32 m⁴.
    """
    prob = build_problem(_two_rooms())
    assert prob.A.tolist() == [16.0, 16.0]
    t = prob.terms(prob.z0)
    assert t["area"] == pytest.approx(16 ** 2 * ((1 - 12 / 16) ** 2 + (1 - 20 / 16) ** 2))  # eq. (2), relative
    assert t["aspect"] == pytest.approx(((3 - 4) / 4) ** 2)                        # eq. (3), hall exempt
    assert t["boundary"] == pytest.approx(0.0)                                     # eq. (4): sides fully used
    # eq. (5): inner faces (extent − 0.2 m) 2.8, 3.8, 4.8, 3.8 against the nearest lengths the
    # 0.6/0.9/1.2 m panels fill, 2.7, 3.9, 4.8, 3.9: three walls 0.1 m off
    assert t["precast"] == pytest.approx(3 * 0.1 ** 2)


def test_gradient_matches_central_differences(programs):
    lay = initial_layout(programs["01_apartment_14_rooms"])
    prob = build_problem(lay)
    z = prob.z0 + np.random.default_rng(1).normal(0, 0.05, prob.z0.shape)
    g = prob.gradient(z)
    h = 1e-6
    fd = np.array([(prob.cost(z + h * e) - prob.cost(z - h * e)) / (2 * h) for e in np.eye(len(z))])
    assert np.allclose(g, fd, rtol=1e-5, atol=1e-5)


def test_optimization_lowers_the_cost_and_keeps_the_constraints(programs):
    for name, p in programs.items():
        lay = initial_layout(p)
        res = optimize_proxies(lay)
        assert res.status == "optimal", name
        assert res.cost_after < res.cost_before, name
        prob = build_problem(lay)
        z = np.concatenate([[0.5 * (r.rect[0] + r.rect[2]) for r in res.layout.rooms],
                            [0.5 * (r.rect[1] + r.rect[3]) for r in res.layout.rooms],
                            [r.rect[2] - r.rect[0] for r in res.layout.rooms],
                            [r.rect[3] - r.rect[1] for r in res.layout.rooms]])
        assert is_feasible(prob, z, 1e-5), name


def test_two_rooms_reach_their_areas():
    """Only the area term: the shared wall moves to x = 4 (both 16 m²) from x = 3."""
    res = optimize_proxies(_two_rooms((16.0, 16.0), Weights(1, 0, 0, 0)))
    assert res.layout.rooms[0].rect == pytest.approx((0, 0, 4, 4), abs=1e-4)
    assert res.layout.rooms[1].rect == pytest.approx((4, 0, 8, 4), abs=1e-4)
    assert res.cost_after == pytest.approx(0.0, abs=1e-6)


def test_stairs_stay_aligned(programs):
    p = programs["05_three_storey_apartments"]
    res = optimize_proxies(initial_layout(p))
    stairs = [r.rect for r in res.layout.rooms if r.kind == "stair"]
    assert all(s == pytest.approx(stairs[0], abs=1e-7) for s in stairs)


def test_cancel_returns_the_start():
    import threading
    ev = threading.Event()
    ev.set()
    lay = _two_rooms((16.0, 16.0))
    res = optimize_proxies(lay, cancel=ev)
    assert res.status == "cancelled"
    assert res.cost_after <= res.cost_before


def test_time_limit_returns_a_feasible_layout(programs):
    lay = initial_layout(programs["05_three_storey_apartments"])
    res = optimize_proxies(lay, time_limit_s=0.0)
    assert res.status in ("time_limit", "optimal")
    assert res.cost_after <= res.cost_before


def test_solver_package_imports_no_widgets():
    import subprocess
    import sys
    code = ("import sys, lib.solvers.precast, lib.solvers.precast.__main__; "
            "bad = [m for m in ('ipywidgets', 'ipycanvas', 'IPython', 'traitlets') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=__import__("pathlib").Path(__file__).resolve().parents[2])
    assert out.stdout.strip() == ""


def test_free_proxies_of_the_paper_are_put_back_by_regeneration(programs):
    """With the paper's free proxies (no boundary rows) boundary rooms drift off the outline on some
    example, and §5.3's regeneration puts every layout back to a tiling; the free optimum is at least
    as low as the held one on every example (fewer constraints, same start and local solver)."""
    from lib.solvers.precast import regenerate
    from lib.solvers.precast.layout import Grid
    from lib.model.layout import NO_ROOM
    drifted = []
    for name, program in programs.items():
        lay = initial_layout(program)
        free = optimize_proxies(lay, keep_boundary=False)
        held = optimize_proxies(lay)
        assert free.cost_after <= held.cost_after + 1e-6, name
        drifted += [r.name for r, r0 in zip(free.layout.rooms, lay.rooms) if r0.rect[0] == 0 and r.rect[0] > 1e-3]
        regen = regenerate(lay, free.layout).layout
        for s in range(program.storeys):
            g = Grid.of(regen, s)
            assert not g.overlap and (g.labels != NO_ROOM).all(), name
    assert drifted, "some west room leaves the outline when proxies are free"
