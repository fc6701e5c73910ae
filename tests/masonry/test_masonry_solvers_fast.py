"""The analysis's solvers (Clarabel LP and QP) against the references, statuses, stop reasons, cancel."""
import threading
import time

import numpy as np
import pytest

from lib.solvers.masonry import optimize
from lib.solvers.masonry.analysis import analyze, build, prepare
from lib.solvers.masonry.equilibrium import (ClarabelSolver, OsqpSolver, least_tension, least_tension_highs,
                                             solve_analysis_qp)
from lib.solvers.masonry.generators import (arch_on_columns, cable_bridge, half_torus, harmonic_stack,
                                            semicircular_arch, shell, slabs_on_columns, stack, t_shape)
from lib.solvers.masonry.gradient import analyze_and_gradient, structural_gradient

SMALL = {"T": lambda: t_shape(bar_left_m=-2.0), "T stands": t_shape, "arch": semicircular_arch,
         "arch on columns": arch_on_columns, "stack": stack, "harmonic stack": harmonic_stack, "shell": shell,
         "slabs": slabs_on_columns, "cable bridge": cable_bridge}


@pytest.mark.parametrize("name", sorted(SMALL))
def test_least_tension_lp_equals_the_highs_optimum(name):
    """The Clarabel LP has the optimum of the HiGHS LP it replaces (kN, within 1e-6 of the weight)."""
    s = build(SMALL[name]())
    new, st_new = least_tension(s)
    old, st_old = least_tension_highs(s)
    assert st_new == st_old == "optimal"
    assert new >= 0.0
    assert new == pytest.approx(old, abs=1e-6 * s.total_weight, rel=1e-6)


@pytest.mark.parametrize("name", ["arch on columns", "shell", "cable bridge", "T"])
def test_analysis_qp_gives_the_osqp_forces_and_gradient(name):
    """Clarabel's answer refined by the closed form is the OSQP one, and so is the gradient
    (at Clarabel's default 1e-8 tolerances the arch's active set differed: 3 % off)."""
    s = build(SMALL[name]())
    a, b = OsqpSolver(s).solve(), ClarabelSolver(s).solve()
    assert a.status == b.status == "optimal"
    ya, ga, _, fa = structural_gradient(s, a.x)
    yb, gb, _, fb = structural_gradient(s, b.x)
    assert np.abs(fa - fb).max() <= 1e-6 * s.total_weight
    assert yb == pytest.approx(ya, rel=1e-6, abs=1e-12)
    scale = max(np.abs(np.concatenate(ga)).max(), 1e-300)
    assert np.abs(np.concatenate(ga) - np.concatenate(gb)).max() <= 1e-6 * scale


def test_a_time_limited_lp_is_not_a_solution():
    s = build(half_torus(232))
    value, status = least_tension(s, time_limit_s=1e-3)
    assert status == "user_limit" and value is None
    sol = ClarabelSolver(s, time_limit_s=1e-3).solve()
    assert sol.status == "user_limit" and sol.x is None


def test_a_cancelled_lp_and_qp_return_at_once_with_their_status():
    s = build(half_torus(232))
    cancel = threading.Event()
    cancel.set()
    # the status says the solvers saw the event (a wall-clock bound failed on a loaded machine,
    # and speed belongs in benchmarks/masonry.py)
    assert least_tension(s, cancel=cancel) == (None, "cancelled")
    assert solve_analysis_qp(s, cancel=cancel).status == "cancelled"


def test_analysis_cancelled_during_the_lp_stops_promptly():
    a = half_torus(232)
    prepared = prepare(a)
    cancel = threading.Event()

    def progress(_fraction, message):
        if "LP" in message:
            threading.Timer(0.05, cancel.set).start()

    t0 = time.perf_counter()
    r, g = analyze_and_gradient(a, prepared=prepared, progress=progress, cancel=cancel)
    assert r.status == "cancelled" and g is None and not r.feasible
    assert time.perf_counter() - t0 < 5.0
    assert analyze(a, prepared=prepared, cancel=cancel).status == "cancelled"


def test_feasibility_status_is_reported():
    r = analyze(semicircular_arch())
    assert r.feasible and r.feasibility_status == "optimal" and r.least_tension_kN == pytest.approx(0.0, abs=1e-6)


def test_optimize_stops_early_and_says_why():
    """Shell of Fig. 12: two iterations of ten, by the paper's 1 % rule, not yet standing;
    the last value of the history is the y of the result analysed as a document."""
    r = optimize(shell(), max_iter=10)
    assert r.status == "converged" and r.iterations == 2 and not r.feasible
    assert "1%" in r.reason and "stopping rule" in r.reason
    assert r.history[-1] <= 0.01 * r.history[0]
    again, _ = analyze_and_gradient(r.assembly)
    assert r.analysis.infeasibility == pytest.approx(again.infeasibility, rel=1e-9)
    assert r.history[-1] == r.analysis.infeasibility


@pytest.mark.parametrize("kwargs, status, words", [
    ({"max_iter": 1}, "max_iter", "budget of 1 iteration"),
    ({"max_iter": 5, "fix": ["bar"]}, "no_direction", "gradient is zero"),
])
def test_each_stop_has_a_reason(kwargs, status, words):
    r = optimize(t_shape(bar_left_m=-2.0, stem_height_m=3.0), stop_fraction=0.0, **kwargs)
    assert r.status == status and words in r.reason


def test_feasible_result_is_feasible_when_analysed_again():
    """The stack with kept volumes: the first feasible model along the ray sat on the edge and
    its own contacts needed tension; the result now stands as the tab analyses it."""
    mid = [f"s{i}" for i in range(1, 7)]
    r = optimize(stack(), volume=mid + ["s0", "s7"], max_iter=10)
    assert r.feasible and r.status == "feasible"
    assert analyze(r.assembly).feasible


def test_cancelled_optimize_returns_promptly_with_the_best_so_far():
    a = half_torus(232)
    cancel = threading.Event()
    threading.Timer(1.0, cancel.set).start()
    t0 = time.perf_counter()
    r = optimize(a, max_iter=10, cancel=cancel)
    assert time.perf_counter() - t0 < 4.0
    assert r.status == "cancelled" and r.reason == "it was cancelled" and r.analysis is None
    assert len(r.assembly.blocks) == len(a.blocks)
