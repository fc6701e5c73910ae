"""Sweeps on Dask (lib.explore): the arch threshold against an independent thrust-line LP, rows
kept when a design fails, cancellation, a cluster by address, and the command line."""
import json
import math
import pathlib
import subprocess
import sys
import threading

import numpy as np
import pytest
from scipy.optimize import linprog

from lib.explore import sweep
from lib.explore import tasks

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONTINUOUS_T_OVER_R = 0.1075   # Milankovitch / Heyman: continuous semicircular arch, self-weight


def _polygon_area_centroid_x(P):
    P = np.asarray(P, float)
    x, y = P[:, 0], P[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    a = cr.sum() / 2
    return abs(a), ((x + x1) * cr).sum() / (6 * a)


def thrust_line_stands(n, t_over_R):
    """Independent 2D check: a thrust line of the half arch lies inside every joint.

    The same voussoirs as the masonry generator (straight intrados and extrados chords between
    radial joints at kπ/N, R = 1), by statics alone: a horizontal crown thrust H at height
    m/H (inside the crown joint for even N; anywhere for odd N, the crown being inside a block)
    and, at each joint of the half arch at angle φ from the crown, the resultant of H and the
    weight W above it crossing the joint between the intrados and extrados radii. By symmetry
    and convexity a symmetric thrust line exists when any does, and the conditions are linear
    in (H, m): a two-variable LP.
    """
    ri, ro = 1 - t_over_R / 2, 1 + t_over_R / 2
    phis = sorted({round(k * math.pi / n - math.pi / 2, 12) for k in range(n + 1)})
    phis = [p for p in phis if p >= -1e-12]
    pt = lambda r, p: (r * math.sin(p), r * math.cos(p))  # noqa: E731
    A, b, W, Mx, start = [], [], 0.0, 0.0, 0.0
    for p in phis:
        if p <= 1e-12:                      # crown joint (even N): ri·H <= m <= ro·H
            A += [[ri, -1], [-ro, 1]]
            b += [0, 0]
            continue
        if start == 0.0 and n % 2:          # half of the crown block, cut on the axis
            q = math.pi / (2 * n)
            poly = [(0.0, ri * math.cos(q)), pt(ri, p), pt(ro, p), (0.0, ro * math.cos(q))]
        else:
            poly = [pt(ri, start), pt(ri, p), pt(ro, p), pt(ro, start)]
        a, cx = _polygon_area_centroid_x(poly)
        W, Mx = W + a, Mx + a * cx
        s, c, xc = math.sin(p), math.cos(p), Mx / W
        # crossing radius r = (m + xc W) / (W s + H c) within [ri, ro]
        A += [[ri * c, -1], [-ro * c, 1]]
        b += [xc * W - ri * W * s, ro * W * s - xc * W]
        start = p
    res = linprog([0, 0], A_ub=A, b_ub=b, bounds=[(0, None), (None, None)], method="highs")
    return res.status == 0


def thrust_line_threshold(n, tol=1e-7):
    lo, hi = 0.01, 0.3
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if thrust_line_stands(n, mid) else (mid, hi)
    return hi


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client
    from lib.explore import local_cluster
    c = local_cluster(2)
    client = Client(c)
    yield c, client
    client.close()
    c.close()


@pytest.fixture(scope="module")
def cli_arch():
    out = subprocess.run([sys.executable, "-m", "lib.explore", "arch-threshold", "--voussoirs", "12", "13", "20",
                          "40", "--workers", "2"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


def test_cli_prints_the_table_of_the_issue(cli_arch):
    assert set(cli_arch) >= {"results", "workers", "seconds"}
    assert cli_arch["workers"] == 2 and cli_arch["seconds"] > 0 and cli_arch["failed"] == 0
    assert [set(r) for r in cli_arch["results"]] == [{"voussoirs", "t_over_R"}] * 4
    assert [r["voussoirs"] for r in cli_arch["results"]] == [12, 13, 20, 40]


def test_arch_threshold_equals_an_independent_thrust_line_lp(cli_arch):
    """The 3D contact-force LP of the masonry tool and a 2D thrust line agree to the bisection's 1e-5."""
    for r in cli_arch["results"]:
        assert r["t_over_R"] == pytest.approx(thrust_line_threshold(r["voussoirs"]), abs=1.5e-5), r


def test_arch_thresholds_lie_below_the_continuous_arch_and_approach_it(cli_arch):
    """Heyman: finitely many voussoirs need slightly less than t/R = 0.1075 (hinges only at joints);
    13 voussoirs (no crown joint) less than 12. Not monotone for few voussoirs (N = 6 needs more than
    N = 8: its joint at 60° is far from the continuous arch's hinge near 54°), so the trend is checked
    from 12 up."""
    t = {r["voussoirs"]: r["t_over_R"] for r in cli_arch["results"]}
    for n, v in t.items():
        assert 0.100 < v < CONTINUOUS_T_OVER_R, (n, v)
    assert t[12] < t[20] < t[40]                       # even counts rise toward the continuous value
    assert CONTINUOUS_T_OVER_R - t[40] < 1e-4
    assert t[13] < t[12]                               # odd: no joint at the crown
    # the continuous arch itself: circular voussoirs in the limit give 0.1075 (Milankovitch)
    assert thrust_line_threshold(2000) == pytest.approx(CONTINUOUS_T_OVER_R, abs=1e-4)


def test_the_threshold_separates_standing_from_falling():
    r = tasks.arch_threshold(12, tolerance=1e-4)
    assert tasks.arch_stands(12, r["t_over_R"])
    assert not tasks.arch_stands(12, r["t_over_R"] - 2e-4)


def test_a_failing_design_keeps_its_row_and_the_others(cluster):
    _, client = cluster
    res = sweep(tasks.arch_threshold, [{"voussoirs": 12}, {"voussoirs": 1}, {"voussoirs": 20}],
                client=client, common={"tolerance": 1e-3})
    assert res.status == "done" and res.workers == 2
    assert [r["voussoirs"] for r in res.rows] == [12, 1, 20]
    bad = res.rows[1]
    assert bad["status"] == "failed" and "at least 2" in bad["error"] and "ValueError" in bad["error"]
    assert res.failures == (bad,)
    assert res.rows[0]["t_over_R"] == pytest.approx(0.10486, abs=2e-3)
    assert "1 failed" in res.message
    assert isinstance(res.table(), list) or len(res.table()) == 3


def test_cancel_stops_the_sweep_and_keeps_what_finished(cluster):
    _, client = cluster
    cancel = threading.Event()
    seen = []

    def progress(fraction, message):
        seen.append((fraction, message))
        if fraction > 0:
            cancel.set()

    params = [{"voussoirs": n} for n in (12, 14, 16, 18, 20, 22, 24, 26, 28, 30)]
    res = sweep(tasks.arch_threshold, params, client=client, progress=progress, cancel=cancel)
    assert res.status == "cancelled"
    assert 1 <= len(res.rows) < len(params)
    assert all(r["status"] == "ok" for r in res.rows)
    assert seen[0] == (0.0, "0 of 10 designs") and "(cancelled)" in seen[-1][1]


def test_time_limit_returns_what_finished(cluster):
    _, client = cluster
    params = [{"voussoirs": n} for n in range(30, 50)]
    res = sweep(tasks.arch_threshold, params, client=client, time_limit_s=1.0)
    assert res.status == "time_limit" and len(res.rows) < len(params)
    assert "time limit" in res.message


def test_any_cluster_by_its_scheduler_address(cluster):
    c, _ = cluster
    res = sweep(tasks.arch_threshold, [{"voussoirs": 12}], scheduler=c.scheduler_address,
                common={"tolerance": 1e-3})
    assert res.workers == 2 and res.rows[0]["status"] == "ok"
    with pytest.raises(ValueError, match="keeps its own workers"):
        sweep(tasks.arch_threshold, [{"voussoirs": 12}], scheduler=c.scheduler_address, workers=3)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "lib.explore", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("args, words", [
    (("arch-threshold", "--voussoirs", "12", "1"), "at least 2, got 1"),
    (("arch-threshold", "--voussoirs", "12", "--workers", "0"), "--workers of at least 1"),
    (("precast-weights", "no/such.json", "--lambdas", "1"), "cannot read no/such.json"),
    (("precast-weights", "examples/programs/02_two_bedroom_flat.json", "--lambdas", "-1"), "λ values ≥ 0"),
    (("structure-materials", "examples/programs/02_two_bedroom_flat.json", "--c-wall", "100"), "expected"),
    ((), "expected a verb"),
    (("arch-threshold", "--voussoirs", "12", "--scheduler", "tcp://127.0.0.1:9"), "cannot reach a Dask scheduler"),
])
def test_cli_refuses_bad_input_in_one_plain_line(args, words):
    out = _cli(*args)
    assert out.returncode == 2 and out.stdout == ""
    assert words in out.stderr and out.stderr.count("\n") == 1 and "Traceback" not in out.stderr


def test_cli_precast_weights_and_structure_materials():
    out = _cli("precast-weights", "examples/programs/02_two_bedroom_flat.json", "--lambdas", "0", "4",
               "--time-limit", "2", "--workers", "2")
    assert out.returncode == 0, out.stderr[-2000:]
    rows = json.loads(out.stdout)["results"]
    assert [r["lam"] for r in rows] == [0.0, 4.0]
    for r in rows:
        assert isinstance(r["cuts"], int) and r["cuts"] <= r["cuts_direct"]
        assert 0 <= r["area_error"] < 0.5
    out = _cli("structure-materials", "examples/buildings/11_building_A.json", "--c-wall", "100", "10000",
               "--time-limit", "10", "--workers", "2")
    assert out.returncode == 0, out.stderr[-2000:]
    weak, strong = json.loads(out.stdout)["results"]
    assert weak["C_wall_kN_m2"] == 100.0 and strong["C_wall_kN_m2"] == 10000.0
    added = lambda r: r["real_columns"] + r["real_beams"] + r["wall_columns"]  # noqa: E731
    assert weak["stabilized"] and strong["stabilized"]
    assert added(weak) > added(strong)     # weaker walls need more columns and beams
