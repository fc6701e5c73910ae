"""Shell of Fig. 12: reshaping reaches the paper's stopping point (1 % of the input's infeasibility)."""
import numpy as np

from lib.solvers.masonry import optimize
from lib.solvers.masonry.analysis import build
from lib.solvers.masonry.equilibrium import least_tension
from lib.solvers.masonry.generators import shell


def test_shell_reaches_one_percent_within_six_iterations():
    a = shell()
    r = optimize(a, max_iter=6, time_limit_s=120)
    build(r.assembly)                                      # convex planar faces: the result loads again
    assert r.status in ("converged", "feasible")
    assert r.iterations <= 6
    assert r.history[-1] <= 0.01 * r.history[0]
    assert np.all(np.diff(r.history) < 0)                  # every accepted step lowers y
    assert r.planarity_error < 5e-3 and r.coincidence_error < 5e-3
    # the tension the structure cannot avoid (LP of §9) falls too, not only the metric
    before, _ = least_tension(build(a))
    after, _ = least_tension(build(r.assembly))
    assert after < 0.5 * before


def test_every_reshaped_model_loads_again():
    """A long first step on the shell once folded the crown joints' side faces (planar, positive
    volume, not convex): each accepted model must pass the model's own validation."""
    a = shell()
    for n in (1, 2):
        build(optimize(a, max_iter=n, stop_fraction=0.0).assembly)
