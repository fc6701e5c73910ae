"""App benchmarks in a real browser: page open → canvas drawn, mouse-up → redrawn overlay,
kernel memory, ten pages at once. Prints a table beside the targets.

    .venv/bin/python benchmarks/app.py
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


def main() -> int:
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
            from lib.interaction import ViewTransform
            from lib.model import Building
            from lib.render import scene_bounds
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
    row("kernel RSS after load", f"{max(rss) / 2**20:.0f} MB" if rss else "—", "< 250 MB", "165 MB")
    ok = [d for d in drawn if d is not None]
    row("ten pages at once: all drawn", f"{len(ok)}/10", "10/10", "")
    row("  time to drawn, each (s)", " ".join(f"{d:.1f}" for d in ok) if ok else "—", "", "≈11 s each")
    row("  answering a drag after load", f"{sum(a is not None for a in answered)}/10", "10/10", "")
    row("  mouse-up → status line, each (ms)", " ".join(f"{a:.0f}" for a in answered if a) or "—", "", "")
    row("  mouse-up → status line (median)", f"{statistics.median([a for a in answered if a]):.0f} ms"
        if any(answered) else "—", "", "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
