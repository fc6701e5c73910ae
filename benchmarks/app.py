"""App benchmarks: a fresh kernel's import and first-tab build, project Save and restore for the
largest examples, mouse-up → redrawn canvas in the kernel, and in a real browser page open →
canvas drawn, mouse-up → redrawn overlay, kernel memory, ten pages at once. Prints tables
beside the targets (issues 9 and 11).

    .venv/bin/python benchmarks/app.py              # everything, ending with the class table
    .venv/bin/python benchmarks/app.py --kernel     # only the rows without a browser
    .venv/bin/python benchmarks/app.py --no-class   # everything but the class table

The class table (N = 1, 5, 10, 20, 30 simultaneous pages: served, drawn after, RSS) is
benchmarks/serving.py's, run last because it starts a fresh server for every N.

Other parts of the app add rows with ``@kernel_row("name", "target")``: a function that returns
the measured value as text (see ``KERNEL_ROWS``).
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "browser")]

from conftest import CHROMIUM_ARGS, AppPage, VoilaServer, chromium_path  # noqa: E402

CLICK_TO_REDRAW_JS = """async ([x, y]) => {
  const c = document.querySelectorAll('canvas')[0];
  const r = c.getBoundingClientRect();
  const sum = () => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                      let s = 0; for (let i = 0; i < d.length; i += 7) s = (s * 31 + d[i]) % 1000000007; return s; };
  const before = sum();
  const opts = {clientX: r.left + x, clientY: r.top + y, bubbles: true};
  c.dispatchEvent(new MouseEvent('mousedown', opts));
  c.dispatchEvent(new MouseEvent('mouseup', opts));
  const t0 = performance.now();
  while (performance.now() - t0 < 5000) {
    await new Promise(requestAnimationFrame);
    if (sum() !== before) return performance.now() - t0;
  }
  return null;
}"""

DRAG_TO_STATUS_JS = """async ([x, y, dx]) => {
  const c = document.querySelectorAll('canvas')[0];
  const r = c.getBoundingClientRect();
  const status = () => (document.querySelector('.archistat-status') || {}).textContent || '';
  const ev = (type, px) => c.dispatchEvent(new MouseEvent(type, {clientX: r.left + px, clientY: r.top + y, bubbles: true}));
  ev('mousedown', x);
  for (let k = 1; k <= 8; k++) { ev('mousemove', x + dx * k / 8); await new Promise(res => setTimeout(res, 30)); }
  ev('mouseup', x + dx);
  const t0 = performance.now();
  while (performance.now() - t0 < 10000) {
    if (status().includes('Move')) return performance.now() - t0;
    await new Promise(requestAnimationFrame);
  }
  return null;
}"""


def row(name, value, target, paper="—"):
    print(f"| {name:<44} | {value:>22} | {target:>10} | {paper:>18} |")


def header(title, last="FACTS.md"):
    print(f"\n## {title}\n")
    print(f"| {'measure':<44} | {'value':>22} | {'target':>10} | {last:>18} |")
    print(f"|{'-' * 46}|{'-' * 24}|{'-' * 12}|{'-' * 20}|")


# ---- rows measured in the kernel, without a browser ---------------------------------------------
KERNEL_ROWS: list = []   # (name, target, reference, fn() -> str)


def kernel_row(name, target="", reference="—"):
    """Register ``fn() -> str`` as a row of the in-kernel table (other parts add theirs here)."""
    def wrap(fn):
        KERNEL_ROWS.append((name, target, reference, fn))
        return fn
    return wrap


FRESH_KERNEL = r"""
import json, sys, time, resource
t0 = time.perf_counter()
import ipykernel.ipkernel  # what every kernel has loaded before the notebook runs
t1 = time.perf_counter()
from lib.widgets.app import App
t2 = time.perf_counter()
app = App()
t3 = time.perf_counter()
rss = int(open('/proc/self/status').read().split('VmRSS:')[1].split()[0]) * 1024
heavy = [m for m in ('cv2', 'cvxpy', 'osqp', 'scipy.optimize', 'lib.solvers.masonry', 'lib.solvers.precast',
                     'lib.solvers.irregular', 'Pynite') if m in sys.modules]
tabs = {}
for i in range(1, len(app.tools)):
    s = time.perf_counter(); app.page(i); tabs[app.tools[i].title] = time.perf_counter() - s
app.wait(120)
rss_all = int(open('/proc/self/status').read().split('VmRSS:')[1].split()[0]) * 1024
print(json.dumps({"ipykernel_s": t1 - t0, "import_s": t2 - t1, "build_s": t3 - t2, "rss": rss, "heavy": heavy,
                  "tabs": tabs, "rss_all": rss_all}))
"""


def fresh_kernel() -> dict:
    import json
    import subprocess
    runs = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", FRESH_KERNEL], cwd=ROOT, capture_output=True, text=True,
                             timeout=300)
        if out.returncode != 0:
            raise RuntimeError(out.stderr[-2000:])
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return runs


def _median(values):
    return statistics.median(values) if values else float("nan")


def save_and_restore_rows() -> list:
    """Project Save (serialise every tab) and restore (parse + set every tab) on the largest examples."""
    from lib.model import Assembly, Building, Program, Project, load_document
    from lib.solvers.precast import generate_layout
    from lib.widgets.app import App
    ex = ROOT / "examples"
    building = Building.from_json((ex / "buildings/14_building_D.json").read_text())
    assembly = Assembly.from_json((ex / "assemblies/10_half_torus_576.json").read_text())
    program = Program.from_json((ex / "programs/01_apartment_14_rooms.json").read_text())
    layout = generate_layout(program, time_limit_s=30).layout
    project = Project(building=building, program=program, layout=layout, assembly=assembly)
    app = App(build_all=True)
    app.wait(120)
    text = project.to_json()
    t_parse, t_set, t_save, t_store = [], [], [], []
    for _ in range(3):
        t0 = time.perf_counter()
        doc = load_document(text)
        t1 = time.perf_counter()
        app.open_project(doc, "the benchmark project")
        t2 = time.perf_counter()
        app.wait(300)   # the tabs' own analyses, started by the restore, are not part of it
        t_parse.append(t1 - t0)
        t_set.append(t2 - t1)
        t3 = time.perf_counter()
        saved = app.project().to_json()
        t4 = time.perf_counter()
        for i in range(len(app.tools)):
            app._page_changed(i)
        t5 = time.perf_counter()
        t_save.append(t4 - t3)
        t_store.append(t5 - t4)
    return [("project file: building D + torus 576 + 14 rooms", f"{len(text) / 1e6:.2f} MB", "", "—"),
            ("  restore: parse and check the file", f"{_median(t_parse) * 1000:.0f} ms", "", ""),
            ("  restore: set every tab (analyses run after)", f"{_median(t_set) * 1000:.0f} ms", "< 2 s", ""),
            ("  Save: serialise every tab", f"{_median(t_save) * 1000:.0f} ms", "< 0.5 s", ""),
            ("  autosave: every tab to the browser widget", f"{_median(t_store) * 1000:.0f} ms", "", ""),
            ("  saved project has every part", str(sorted(load_document(saved).parts())), "", "")]


def drag_rows() -> list:
    """Mouse-up → redrawn canvas in the kernel: the canvas's own mouse messages, as a browser sends them."""
    from lib.model import Building, Program
    from lib.solvers.precast import wall_segments
    from lib.widgets.app import App
    app = App(build_all=True)
    app.wait(120)
    ed = app.editor
    ex = ROOT / "examples"
    app.page(0).set_document(Building.from_json((ex / "buildings/14_building_D.json").read_text()))
    out = []
    b = ed.building
    room = b.levels[0].rooms[0]
    cx, cy = (room.rect[0] + room.rect[2]) / 2, (room.rect[1] + room.rect[3]) / 2
    lat = []
    for k in range(6):
        view = ed.view
        x, y = view.transform.to_screen(cx, cy)
        dx = (1 if k % 2 == 0 else -1) * view.transform.scale_px_per_m * 0.5
        before = view.redraw_count
        view.simulate("mouse_down", x, y)
        for j in range(1, 7):
            view.simulate("mouse_move", x + dx * j / 6, y)
            time.sleep(0.02)
        t0 = time.perf_counter()
        view.simulate("mouse_up", x + dx, y)
        lat.append((time.perf_counter() - t0) * 1000)
        assert view.redraw_count > before
        cx += (dx / view.transform.scale_px_per_m)
    out.append(("mouse-up → redrawn, building D (kernel)", f"{_median(lat):.0f} ms", "< 100 ms", ""))

    precast = app.page(1)
    precast.set_document(Program.from_json((ex / "programs/01_apartment_14_rooms.json").read_text()))
    app.wait(120)
    precast.mode.value = "Layout"
    lat = []
    for k in range(4):
        lay = precast.result.layout
        segs = [w for w in wall_segments(lay, 0) if not w.is_exterior and w.length_m > 1.0]
        w = segs[k % len(segs)]
        mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
        view = precast.view
        x, y = view.transform.to_screen(mx, my)
        step = view.transform.scale_px_per_m * 0.3 * (1 if k % 2 == 0 else -1)
        dx, dy = (0, -step) if w.is_horizontal else (step, 0)
        before = view.redraw_count
        view.simulate("mouse_down", x, y)
        for j in range(1, 7):
            view.simulate("mouse_move", x + dx * j / 6, y + dy * j / 6)
            time.sleep(0.02)
        t0 = time.perf_counter()
        view.simulate("mouse_up", x + dx, y + dy)
        app.wait(60)
        while view.redraw_count <= before + 1 and time.perf_counter() - t0 < 10:
            time.sleep(0.002)
        lat.append((time.perf_counter() - t0) * 1000)
    out.append(("mouse-up → redrawn, 14-room precast layout", f"{_median(lat):.0f} ms", "< 100 ms",
                "(moves the wall, re-casts)"))
    return out


def kernel_start_cpu(spec_manager, repeats: int = 5) -> tuple[float, float]:
    """(median CPU-s, median RSS MB) of a python3 kernel from start to running the app's cell."""
    import os
    import subprocess
    import psutil
    from jupyter_client.manager import KernelManager
    cpu, rss = [], []
    for _ in range(repeats):
        km = KernelManager(kernel_name="python3", kernel_spec_manager=spec_manager)
        km.start_kernel(cwd=str(ROOT), env=dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1"),
                        stderr=subprocess.DEVNULL)
        kc = km.client()
        try:
            kc.start_channels()
            kc.wait_for_ready(timeout=60)
            kc.execute_interactive("from lib.widgets.app import App\napp = App()", timeout=60)
            p = psutil.Process(km.provisioner.process.pid)
            t = p.cpu_times()
            cpu.append(t.user + t.system)
            rss.append(p.memory_info().rss / 2 ** 20)
        finally:
            kc.stop_channels()
            km.shutdown_kernel(now=True)
    return _median(cpu), _median(rss)


def opened_models() -> int:
    """Widget models the app opens at start (each one a comm message through the server)."""
    import subprocess
    code = ("from ipywidgets.widgets.widget import _instances as m; from lib.widgets.app import App; "
            "App(); print(len(m))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    return int(out.stdout.split()[-1])


def kernel_tables() -> None:
    import os
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at start "
          "(every time here grows with the load of other work on the machine)")
    runs = fresh_kernel()
    header("A fresh kernel (2 cores; median of 3 subprocesses)", "issue 11")
    row("import ipykernel (every kernel)", f"{_median([r['ipykernel_s'] for r in runs]):.2f} s", "", "")
    row("import lib.widgets.app", f"{_median([r['import_s'] for r in runs]):.2f} s", "", "")
    row("App(): shell + Structure tab built", f"{_median([r['build_s'] for r in runs]):.2f} s", "", "1.5 s all tabs")
    row("RSS with only the first tab", f"{_median([r['rss'] for r in runs]) / 2**20:.0f} MB", "< 150 MB", "165 MB")
    row("  heavy modules loaded at start", ", ".join(runs[0]["heavy"]) or "none", "none", "")
    for title in runs[0]["tabs"]:
        row(f"  first show of the {title} tab", f"{_median([r['tabs'][title] for r in runs]):.2f} s", "", "")
    row("RSS with every tab built", f"{_median([r['rss_all'] for r in runs]) / 2**20:.0f} MB", "", "")
    row("widget models opened at start", f"{opened_models()}", "", "293 before lazy panels")
    from jupyter_client.kernelspec import KernelSpecManager
    from lib.serving import ServedKernelSpecManager
    for name, ksm in (("kernel start + App(), CPU: as installed", KernelSpecManager()),
                      ("  served (no debugger, lib/serving.py)", ServedKernelSpecManager())):
        cpu, mb = kernel_start_cpu(ksm)
        row(name, f"{cpu:.2f} CPU-s, {mb:.0f} MB", "", "")
    header("Project file and canvas in the kernel", "note")
    for r in save_and_restore_rows() + drag_rows():
        row(*r)
    for name, target, ref, fn in KERNEL_ROWS:
        try:
            row(name, fn(), target, ref)
        except Exception as exc:  # one broken row must not hide the others
            row(name, f"failed: {type(exc).__name__}", target, ref)


def main() -> int:
    kernel_tables()
    if "--kernel" in sys.argv:
        return 0
    exe = chromium_path()
    if exe is None:
        print("Chromium not found: install Debian's chromium to run the app benchmarks")
        return 1
    from playwright.sync_api import sync_playwright
    import psutil

    server = VoilaServer()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
            opens = []
            for _ in range(3):
                ctx = browser.new_context(viewport={"width": 1300, "height": 950})
                t0 = time.perf_counter()
                AppPage(ctx.new_page(), server.url).open()
                opens.append(time.perf_counter() - t0)
                ctx.close()
                time.sleep(2.5)  # let the closed page's kernel go

            ctx = browser.new_context(viewport={"width": 1300, "height": 950})
            page = AppPage(ctx.new_page(), server.url).open()
            time.sleep(1.0)
            rss = [psutil.Process(pid).memory_info().rss for pid in server.kernel_pids()]
            # alternate clicks between two rooms of the default example: each changes the selection overlay
            from lib.views.interaction import ViewTransform
            from lib.model import Building
            from lib.views.plan import scene_bounds
            b = Building.from_json((ROOT / "examples/buildings/02_house_two_storey.json").read_text())
            t = ViewTransform.fit(scene_bounds(b), 760, 520)
            points = [t.to_screen(3.0, 2.25), t.to_screen(8.6, 4.0)]  # rooms G1 and G3
            lat = []
            for k in range(12):
                ms = page.page.evaluate(CLICK_TO_REDRAW_JS, list(points[k % 2]))
                if ms is not None:
                    lat.append(ms)
                time.sleep(0.15)
            ctx.close()
            time.sleep(2.5)

            ctxs = [browser.new_context(viewport={"width": 1300, "height": 950}) for _ in range(10)]
            pages = [AppPage(c.new_page(), server.url) for c in ctxs]
            t0 = time.perf_counter()
            for ap in pages:
                ap.page.goto(ap.url, wait_until="commit")
            drawn = [None] * 10
            deadline = time.perf_counter() + 180
            while time.perf_counter() < deadline and None in drawn:
                for i, ap in enumerate(pages):
                    if drawn[i] is None:
                        try:
                            if ap.page.locator("canvas").count() and ap.inked_pixels() > 500:
                                drawn[i] = time.perf_counter() - t0
                        except Exception:
                            pass
                time.sleep(0.1)
            answered = []
            for ap in pages:  # a drag of the Living room one metre east, timed to the status line's answer
                ms = (ap.page.evaluate(DRAG_TO_STATUS_JS, [*points[0], t.scale_px_per_m])
                      if ap.page.locator("canvas").count() else None)
                answered.append(ms)
            for c in ctxs:
                c.close()
            browser.close()
    finally:
        server.stop()

    # in-kernel cost of an edit in the Structure tab (rules, grid, loads, overlays, redraw), no browser
    import dataclasses
    from lib.widgets.app import App
    app = App()
    ed = app.editor
    app.examples.value = next(v for _, v in app.examples.options if "03_block" in v[1])
    t_edit = []
    for k in range(10):
        b = ed.building
        win = b.find("W00")[2]
        moved = b.with_element(0, "openings", dataclasses.replace(win, offset_m=2.0 if k % 2 else 2.5))
        t1 = time.perf_counter()
        ed.apply(moved, "Move W00")
        t_edit.append((time.perf_counter() - t1) * 1000)

    print("\n## Archistat app in headless Chromium (Voila, 2 cores)\n")
    print(f"| {'measure':<44} | {'value':>22} | {'target':>10} | {'FACTS.md':>18} |")
    print(f"|{'-' * 46}|{'-' * 24}|{'-' * 12}|{'-' * 20}|")
    row("page open → canvas drawn (median of 3)", f"{statistics.median(opens):.2f} s", "< 3 s", "2–4 s")
    row("mouse-up → redrawn overlay (median of 12)", f"{statistics.median(lat):.0f} ms" if lat else "no redraw", "< 100 ms",
        "45–60 ms (label)")
    row("  worst of 12", f"{max(lat):.0f} ms" if lat else "—", "", "")
    row("in-kernel edit → checked and redrawn, 4-storey", f"{statistics.median(t_edit):.0f} ms", "", "")
    row("kernel RSS after load (first tab only)", f"{max(rss) / 2**20:.0f} MB" if rss else "—", "< 150 MB", "165 MB")
    ok = [d for d in drawn if d is not None]
    row("ten pages at once: all drawn", f"{len(ok)}/10", "10/10", "")
    row("  time to drawn, each (s)", " ".join(f"{d:.1f}" for d in ok) if ok else "—", "", "≈11 s each")
    row("  answering a drag after load", f"{sum(a is not None for a in answered)}/10", "10/10", "")
    row("  mouse-up → status line, each (ms)", " ".join(f"{a:.0f}" for a in answered if a) or "—", "", "")
    row("  mouse-up → status line (median)", f"{statistics.median([a for a in answered if a]):.0f} ms"
        if any(answered) else "—", "", "")
    if "--no-class" not in sys.argv:
        import serving
        serving.main([])
    return 0


if __name__ == "__main__":
    sys.exit(main())
