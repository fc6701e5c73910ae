"""Masonry benchmark: each example analysed as the Masonry tab runs it (before/after the Clarabel
solvers), analytic gradient against finite differences (Table 1), and the weight increase to
feasibility of the torque metric against the tension metric (Table 3).

Run from the repository root: ``python benchmarks/masonry.py`` (``--tab``: only the 576-block
torus as the tab shows it, verdict, gradient, the 2D scene of the export and the orbit in
Chromium; ``--orbit``: the orbit alone; ``--buildings``: from-building for the example buildings
and the tilting table of the two-storey house). One run; finite-difference
time is the paper's definition (one QP solve per gradient component, §9 Performance):
one measured QP solve at the model's geometry times the number of components.
"""
from __future__ import annotations

import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from lib.solvers.masonry import gradient, optimize  # noqa: E402
from lib.solvers.masonry.analysis import build  # noqa: E402
from lib.solvers.masonry.equilibrium import OsqpSolver  # noqa: E402
from lib.solvers.masonry.generators import arch_on_columns, half_torus, shell, stack, t_shape  # noqa: E402

PAPER_T1 = {"arch (Fig. 9)": (12, 792, "0.41 s", "127 s"), "stack (Fig. 10)": (8, 528, "0.36 s", "84.5 s"),
            "shell (Fig. 12)": (24, 1584, "1.19 s", "269 s"), "torus 232 (Fig. 14)": (232, 15312, "80.6 s", "8.37e3 s"),
            "torus 400 (Fig. 14)": (400, 26400, "138.6 s", "2.28e4 s"),
            "torus 576 (Fig. 14)": (576, 38016, "720.6 s", "4.95e4 s")}


PAPER_GRADIENT = {"03_arch_on_columns": "0.41 s", "04_stack_of_eight": "0.36 s", "06_shell": "1.19 s",
                  "08_half_torus_232": "80.6 s", "09_half_torus_400": "138.6 s", "10_half_torus_576": "720.6 s"}


def app_analysis_before(a):
    """The tab's analysis before: validate (prepare), then analyze_and_gradient detected the
    contacts again, solved the QP by OSQP and the least-tension LP by HiGHS's interior point."""
    from lib.solvers.masonry.analysis import prepare, summarize
    from lib.solvers.masonry.equilibrium import least_tension_highs
    from lib.solvers.masonry.gradient import structural_gradient
    t0 = time.perf_counter()
    prepare(a)                                   # set_document's validation
    sys_ = build(a)                              # the analysis prepared again
    sol = OsqpSolver(sys_).solve()
    y, grads, cab, f = structural_gradient(sys_, sol.x)
    least, _ = least_tension_highs(sys_)
    r = summarize(a, sys_, f, sol.status, t0, least=least)
    return r, {}


def app_analysis_after(a):
    """The tab's analysis now: prepare once (set_document), then analyze_and_gradient(prepared=...)."""
    from lib.solvers.masonry.analysis import prepare
    from lib.solvers.masonry.gradient import analyze_and_gradient
    stages, last = {}, [time.perf_counter(), None]

    def progress(_fraction, message):
        now = time.perf_counter()
        if last[1] is not None:
            stages[last[1]] = now - last[0]
        last[0], last[1] = now, message

    t0 = time.perf_counter()
    prepared = prepare(a)
    stages["contacts"] = time.perf_counter() - t0
    r, g = analyze_and_gradient(a, prepared=prepared, progress=progress)
    stages[last[1]] = time.perf_counter() - last[0]
    return r, stages


def app_table(before=True):
    """Every example of examples/assemblies analysed as the tab does it, wall and CPU seconds."""
    import glob
    from lib.model import Assembly
    from lib.solvers.masonry.gradient import gradient as grad_only
    print("Masonry tab: analysis of each example as the app runs it (validate + contacts + QP + gradient + LP);")
    print("wall s (CPU s of this process). 'before' = OSQP QP + HiGHS IPM LP + contacts detected twice;")
    print("paper: Table 1's gradient time for the same model (CPLEX, 2012); no analysis time is given there.")
    print(f"{'example':22s} {'blocks':>6s} {'before':>15s} {'after':>13s} {'speed-up':>8s} {'contacts':>8s} "
          f"{'QP':>6s} {'grad':>6s} {'LP':>6s} {'gradient':>9s} {'stands':>6s} | paper gradient")
    for path in sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "examples", "assemblies", "*.json"))):
        name = os.path.basename(path)[:-5]
        a = Assembly.from_json(open(path, encoding="utf-8").read())
        if before:
            w0, c0 = time.perf_counter(), time.process_time()
            rb, _ = app_analysis_before(a)
            wb, cb = time.perf_counter() - w0, time.process_time() - c0
        w0, c0 = time.perf_counter(), time.process_time()
        ra, st = app_analysis_after(a)
        wa, ca = time.perf_counter() - w0, time.process_time() - c0
        w0 = time.perf_counter()
        grad_only(a)
        wg = time.perf_counter() - w0
        if before:
            assert rb.feasible == ra.feasible, name
        get = lambda key: next((v for k, v in st.items() if key in k), float("nan"))
        b = f"{wb:6.2f} ({cb:5.2f})" if before else "-"
        sp = f"{wb / wa:7.1f}x" if before else "-"
        print(f"{name:22s} {sum(not x.support for x in a.blocks):6d} {b:>15s} {wa:5.2f} ({ca:5.2f}) {sp:>8s} "
              f"{get('contacts'):8.2f} {get('QP'):6.2f} {get('gradient'):6.2f} {get('LP'):6.2f} {wg:8.2f}s "
              f"{'yes' if ra.feasible else 'no':>6s} | {PAPER_GRADIENT.get(name, '')}")


def table1():
    models = [("arch (Fig. 9)", arch_on_columns()), ("stack (Fig. 10)", stack()), ("shell (Fig. 12)", shell()),
              ("torus 232 (Fig. 14)", half_torus(232)), ("torus 400 (Fig. 14)", half_torus(400)),
              ("torus 576 (Fig. 14)", half_torus(576))]
    gradient(t_shape(bar_left_m=-2.0))   # first-call imports and allocations are not the arch's
    print("Table 1: analytic gradient vs finite differences (one run)")
    print(f"{'model':22s} {'blocks':>6s} {'len(∇y)':>8s} {'gradient':>10s} {'QP solve':>9s} {'finite diff':>12s} "
          f"{'speed-up':>9s} {'RSS':>8s} | paper: blocks len(∇y) gradient finite diff")
    for name, a in models:
        free = [b for b in a.blocks if not b.support]
        comps = 3 * sum(len(b.vertices) for b in a.blocks)
        t0 = time.perf_counter()
        g = gradient(a)
        tg = time.perf_counter() - t0
        t0 = time.perf_counter()
        sys_ = build(a)
        OsqpSolver(sys_).solve()
        tqp = time.perf_counter() - t0
        fd = tqp * comps
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        pb, pl, pg, pf = PAPER_T1[name]
        print(f"{name:22s} {len(free):6d} {comps:8d} {tg:9.3f}s {tqp:8.3f}s {fd:11.1f}s {fd / tg:8.0f}x "
              f"{rss:6.0f}MB | {pb:6d} {pl:6d} {pg:>9s} {pf:>9s}")
        del g


PAPER_T3 = {"T (Fig. 7)": ("105 %", "129 %"), "arch (Fig. 9)": ("9.9 %", "31.1 %"), "stack (Fig. 10)": ("148 %", "189 %")}
STACK_UPPER = [f"s{i}" for i in range(1, 8)]


def table3():
    """Table 3 under the paper's settings (its text: "Vertices other than the part modified were
    fixed", part = bottom block for T and stack, 6 column blocks for the arch, which was
    unconstrained) and, for the stack, the setting that can reach feasibility with our model."""
    print()
    print("Table 3: weight increase of the modified part at the first feasible model, torque metric vs tension")
    print("metric (Whiting'09); gradient descent stops when the tension LP says feasible (shortest feasible step)")
    print(f"{'model':16s} {'settings (ours)':48s} {'metric':8s} {'iters':>5s} {'status':>9s} {'weight +':>9s} | "
          f"paper: {'new':>6s} {'[W09]':>6s}  part modified (paper)")
    T = t_shape(bar_left_m=-2.0, stem_height_m=3.0, stem_support=0)
    cases = [("T (Fig. 7)", "bar fixed, stem modified", T, {"fix": ["bar"]}, ["stem"], "bottom block"),
             ("arch (Fig. 9)", "unconstrained, 6 column blocks measured", arch_on_columns(), {},
              [f"col{s}{k}" for s in "LR" for k in range(3)], "6 column blocks, unconstrained"),
             ("stack (Fig. 10)", "s1-s7 fixed, bottom block s0 modified", stack(), {"fix": STACK_UPPER}, ["s0"],
              "bottom block"),
             ("stack (Fig. 10)", "all free, face orientations kept, all measured", stack(),
              {"orientation": [f"s{i}" for i in range(8)]}, [f"s{i}" for i in range(8)], "(not in the paper)")]
    for name, setting, a, kw, part, paper_part in cases:
        for metric in ("torque", "tension"):
            t0 = time.perf_counter()
            r = optimize(a, metric=metric, max_iter=40, time_limit_s=30, stop_fraction=0.0, **kw)
            w0 = _part_weight(a, part)
            w1 = _part_weight(r.assembly, part)
            pn, po = PAPER_T3[name]
            print(f"{name:16s} {setting:48s} {metric:8s} {r.iterations:5d} {r.status:>9s} {100 * (w1 / w0 - 1):8.1f}% | "
                  f"{pn:>13s} {po:>6s}  {paper_part} ({time.perf_counter() - t0:.1f} s)")
    print("stack with s1-s7 fixed cannot stand: the centroid of s2..s7 lies 3.5 x 0.17 = 0.60 m right of s1's")
    print("centre, past its edge (0.5 m), and those joints are fixed; the paper's stack geometry is not given.")
    print("T of Fig. 7 is given without dimensions: ours is a 0.6 x 3 m stem under a bar from -2.0 to 1.2 m.")


def _part_weight(a, ids):
    import numpy as np
    from lib.solvers.masonry.geometry import volume_centroid
    return sum(volume_centroid(np.array(b.vertices), [list(f) for f in b.faces])[0] for b in a.blocks if b.id in ids)


def stack_rigid():
    print()
    print("Fig. 10: stack, top and bottom fixed, the rest rigid (paper: 40 iterations to feasibility)")
    r = optimize(stack(), fix=["s0", "s7"], rigid=[f"s{i}" for i in range(1, 7)], max_iter=60, stop_fraction=0.0,
                 time_limit_s=60)
    print(f"{r.status:9s} after {r.iterations} iterations, y {r.history[0]:.3g} -> {r.history[-1]:.3g} ({r.seconds:.1f} s)")


def shell_reshape():
    print()
    print("Fig. 12: shell, unconstrained, to 1 % of the initial infeasibility (paper: <= 4 iterations)")
    r = optimize(shell(), max_iter=10, time_limit_s=60)
    print(f"{r.status:9s} after {r.iterations} iterations: " + " ".join(f"{h:.3g}" for h in r.history)
          + f"  ({r.seconds:.1f} s)")


def figure16():
    print()
    print("Fig. 16: infeasibility per iteration, unconstrained arch on columns (paper: feasible in <= 4)")
    for method in ("gradient", "lbfgs"):
        r = optimize(arch_on_columns(), max_iter=20, method=method)
        print(f"{method:8s} {r.status:9s} " + " ".join(f"{h:.3g}" for h in r.history) + f"  ({r.seconds:.2f} s)")


def tab_torus(repeat=3):
    """The 576-block half torus as the Masonry tab shows it (issue 20 #11): from set_document to the
    verdict on screen and to the gradient's arrows, and what an orbit frame costs to build."""
    import pathlib
    import statistics
    from lib.model import Assembly
    from lib.views.masonry import Analysed, scene
    from lib.widgets.masonry_page import MasonryPage
    from lib.widgets.page import FakeApp
    path = pathlib.Path(__file__).resolve().parents[1] / "examples" / "assemblies" / "10_half_torus_576.json"
    a = Assembly.from_json(path.read_text())
    print()
    print("Masonry tab, 576-block half torus: set_document to the verdict shown and to the gradient drawn;")
    print("wall s (CPU s of the kernel process), median of", repeat, "| README said: about 2.5 s; issue 20: 3.2-3.8 s")
    page = MasonryPage(FakeApp())
    page.wait_idle()
    rows = []
    for _ in range(repeat):
        page.set_document(page.new_document())
        page.wait_idle()
        marks = {}
        original = page.render

        def record(state, marks=marks, original=original):
            now = (time.perf_counter(), time.process_time())
            if state.assembly is a and state.analysis is not None and "verdict" not in marks:
                marks["verdict"] = now
            if state.assembly is a and state.gradient is not None and "gradient" not in marks:
                marks["gradient"] = now
            original(state)

        page.render = record
        t0 = (time.perf_counter(), time.process_time())
        page.set_document(a)
        marks["shown"] = (time.perf_counter(), time.process_time())
        page.wait_idle()
        page.render = original
        rows.append({k: (v[0] - t0[0], v[1] - t0[1]) for k, v in marks.items()})
    for key, label in (("shown", "model drawn, blocks checked"), ("verdict", "verdict and forces shown"),
                       ("gradient", "gradient arrows shown")):
        w = statistics.median(r[key][0] for r in rows)
        c = statistics.median(r[key][1] for r in rows)
        print(f"  {label:30s} {w:6.2f} s ({c:5.2f} CPU-s)")
    s = page.state
    # the 2D scene was every orbit frame once (the kernel drew it); it is now what Export's SVG,
    # and its PNG before the browser sent a picture of the 3D view, are made of
    for label, res, arrows in (("blocks only", None, True),
                               ("joint colours, no arrows", Analysed(s.analysis, s.gradient), False),
                               ("everything", Analysed(s.analysis, s.gradient), True)):
        times = []
        for _ in range(5):
            t = time.perf_counter()
            prims = scene(a, res, s.view, arrows=arrows)
            times.append(time.perf_counter() - t)
        print(f"  2D scene (export), {label:34s} {statistics.median(times) * 1000:6.0f} ms, {len(prims)} primitives")
    from lib.views import scene3d as s3
    times = []
    for _ in range(5):
        t = time.perf_counter()
        s3.assembly_overlays(a, s.analysis, s.gradient)
        times.append(time.perf_counter() - t)
    print(f"  3D overlays (once per result), joints and arrows    {statistics.median(times) * 1000:6.0f} ms")


def tab_orbit(seconds=2.0):
    """Issue 17 §3: the 576-block half torus orbited in the Masonry tab of the app, in headless
    Chromium (SwiftShader WebGL) through Voila at 1280 x 800, by the approach of
    benchmarks/view3d.py: frames drawn are Chrome's DrawFrame trace events, messages the
    websocket frames the page sends (the app's 2-second connection ping counted apart)."""
    import asyncio
    import importlib.util
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("bench_view3d", root / "benchmarks" / "view3d.py")
    v3 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(v3)
    if v3.chromium_path() is None:
        print("\nNo Chromium: the orbit needs Debian's chromium")
        return

    def heartbeat(frame):
        text = frame if isinstance(frame, str) else bytes(frame).decode("utf-8", "replace")
        return '"content":{"type":"ping"}' in text

    async def run():
        from playwright.async_api import async_playwright
        rows = []
        async with async_playwright() as p:
            browser = await p.chromium.launch(executable_path=v3.chromium_path(), args=v3.CHROMIUM_ARGS)
            proc, url = v3.serve("app.ipynb")
            try:
                page = await browser.new_page(viewport={"width": 1280, "height": 800})
                sent, pings = [], []
                page.on("websocket", lambda ws: ws.on("framesent", lambda f: (pings if heartbeat(f) else sent).append(1)))
                await page.goto(url)
                await page.wait_for_selector("canvas", timeout=120000)
                await page.locator(".lm-TabBar-tab", has_text="Masonry").click()
                view = ".archistat-masonry-view3d .archistat-view3d-canvas"
                await page.wait_for_selector(view, timeout=120000)
                await page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
                    label="Masonry: half torus 576")
                await page.wait_for_function("document.querySelector('.archistat-masonry-info').innerText"
                                             ".includes('576 blocks') && document.querySelector("
                                             "'.archistat-masonry-info').innerText.includes('contact faces')",
                                             timeout=120000)
                await asyncio.sleep(6.0)         # the gradient, the overlays and the edges reach the browser
                await v3.orbit(browser, page, view, 1.0, False, [])     # warm-up: shaders compiled, not counted
                for wait_each, label in ((False, "moves at 60 Hz"), (True, "each move awaited")):
                    p0 = len(pings)
                    r = await v3.orbit(browser, page, view, seconds, wait_each, sent)
                    r["pings"] = len(pings) - p0
                    rows.append((label, r, v3.load()))
                # what the joints cost a frame: the same drag with "forces" unticked
                await page.get_by_role("checkbox", name="forces", exact=True).click()
                await asyncio.sleep(2.0)
                p0 = len(pings)
                r = await v3.orbit(browser, page, view, seconds, False, sent)
                r["pings"] = len(pings) - p0
                rows.append(("60 Hz, forces unticked", r, v3.load()))
            finally:
                proc.terminate()
                proc.wait(10)
            await browser.close()
        return rows

    rows = asyncio.run(run())
    print(f"\nMasonry tab, orbit of the 576-block half torus in Chromium (SwiftShader WebGL), 1280 x 800, "
          f"{seconds:g} s drags")
    print(f"  {'drag':22s} {'frames/s':>8s} {'frames':>6s} {'moves':>6s} {'ws while dragging':>18s} "
          f"{'ws after release':>17s} {'pings':>6s} {'Chromium CPU ms/frame':>22s}")
    for label, r, ld in rows:
        print(f"  {label:22s} {r['fps']:8.1f} {r['frames']:6d} {r['moves']:6d} {r['during']:18d} {r['after']:17d}"
              f" {r['pings']:6d} {r['cpu_ms_per_frame']:22.0f}   ({ld})")
    print("  before (the kernel drew every frame on a 2D canvas, FACTS.md): about 4 frames/s and 66 messages")
    print("  targets (issue 17 §3): >= 30 frames/s, 0 messages while dragging; pings: the app's connection")
    print("  check every 2 s (lib/widgets/storage.py), sent whatever the mouse does, not counted as messages")


def buildings_as_blocks():
    """from-building for every example building (issue 17 §1) and the tilting table on the
    two-storey house, all storeys on 0.2 m slabs, toward +x and +y (target < 10 s a direction)."""
    import glob
    from lib.model import Building
    from lib.solvers.masonry import analyze
    from lib.solvers.masonry.from_building import from_building
    from lib.solvers.masonry.tilt import critical_tilt
    print()
    print("from-building: every storey of each example building on 0.2 m slabs, then its analysis")
    print(f"{'building':26s} {'blocks':>6s} {'m3':>8s} {'make s':>7s} {'analyse s':>9s} {'stands':>6s}")
    root = os.path.join(os.path.dirname(__file__), "..", "examples", "buildings")
    for path in sorted(glob.glob(os.path.join(root, "*.json"))):
        b = Building.from_json(open(path, encoding="utf-8").read())
        t0 = time.perf_counter()
        a = from_building(b, all_levels=True, slabs_m=0.2)
        tm = time.perf_counter() - t0
        t0 = time.perf_counter()
        r = analyze(a)
        ta = time.perf_counter() - t0
        vol = sum(x.volume_m3 for x in r.blocks if not x.support)
        print(f"{os.path.basename(path)[:-5]:26s} {len(a.blocks) - 1:6d} {vol:8.2f} {tm:7.2f} {ta:9.2f} "
              f"{'yes' if r.feasible else 'no':>6s}")
    house = Building.from_json(open(os.path.join(root, "02_house_two_storey.json"), encoding="utf-8").read())
    a = from_building(house, all_levels=True, slabs_m=0.2)
    print("tilt of the two-storey house (all storeys, 0.2 m slabs), to 0.05 deg | target < 10 s a direction")
    print("  before: the model turned and its contacts found again at each of 13 bisection steps (angle only;")
    print("  the tool also found the mode and the blocks: 3 more turned models); now: one LP, checked on")
    print("  either side, the contacts found once (critical_tilt, everything it reports)")
    for az in (0.0, 90.0):
        t0 = time.perf_counter()
        before = tilt_before(a, az)
        tb = time.perf_counter() - t0
        r = critical_tilt(a, az)
        print(f"  toward {az:3.0f} deg: {r['critical_tilt_deg']:6.2f} deg ({r['critical_acceleration_g']:.3f} g), "
              f"{r['mode']}, first {', '.join(r['blocks'][:4])}{' ...' if len(r['blocks']) > 4 else ''} "
              f"in {r['seconds']:.1f} s (before: {before:6.2f} deg in {tb:.1f} s)")


def tilt_before(assembly, azimuth_deg, tolerance_deg=0.05):
    """The critical tilt as it was found before: bisection on the least-tension verdict of the
    model turned by each angle (``tilt.tilted``), its contacts detected anew each time."""
    from lib.solvers.masonry.equilibrium import FEASIBLE_TENSION, least_tension
    from lib.solvers.masonry.tilt import MAX_TILT_DEG, tilted

    def stands(angle):
        s = build(tilted(assembly, angle, azimuth_deg))
        least, _ = least_tension(s)
        return least is not None and least <= FEASIBLE_TENSION * s.total_weight

    lo, hi = 0.0, MAX_TILT_DEG
    if not stands(lo) or stands(hi):
        return lo if not stands(lo) else hi
    while hi - lo > tolerance_deg:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stands(mid) else (lo, mid)
    return 0.5 * (lo + hi)


if __name__ == "__main__":
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (BLAS threads slow down under load)")
    if "--orbit" in sys.argv:
        tab_orbit()
        sys.exit(0)
    if "--tab" in sys.argv:
        tab_torus()
        tab_orbit()
        sys.exit(0)
    if "--buildings" in sys.argv:
        buildings_as_blocks()
        sys.exit(0)
    app_table(before="--no-before" not in sys.argv)
    if "--app-only" in sys.argv:
        sys.exit(0)
    print()
    table1()
    table3()
    stack_rigid()
    shell_reshape()
    figure16()
