"""The 3D view (lib/views/scene3d.py, lib/widgets/view3d.py): what a scene costs to build and
send, and how an orbit is drawn in headless Chromium (SwiftShader WebGL) through Voila.

1. Scenes, pure Python: the Masonry tori (232, 400, 576 blocks; Whiting 2012 Fig. 14) as one
   merged mesh and every example building (Steiner 2016) as walls with openings, slabs, columns
   and beams: build time, triangles, parts, bytes of geometry and of colours (what the kernel
   sends once, and what a recolouring sends).
2. Orbit, in the browser: Voila serves tests/browser/data/view3d.ipynb (make run's template and
   config) to Chromium at 1280 x 800; a 2-second left-button drag over the 576-block torus.
   Frames drawn are Chrome's ``DrawFrame`` trace events (FACTS.md); messages are websocket
   frames the page sends. Two drags: moves sent at 60 Hz without waiting for the browser (a
   real mouse), and moves each waiting for the browser's acknowledgement (what Playwright's
   ``mouse.move`` does, as the browser tests drag).
3. The same drag on the Masonry tab of the app itself, which draws with this view (``--no-app``
   skips it). Before it did, the tab's 2D canvas drawn by the kernel gave about 2-4 frames a
   second and 66-98 websocket messages for the same drag.

    .venv/bin/python benchmarks/view3d.py [--no-app] [--seconds 2]

Targets (issue 17 §3): >= 30 frames a second orbiting the 576-block torus; 0 websocket messages
while dragging. The machine's load average is printed with the numbers: on a shared 2-core
machine SwiftShader's frames are CPU time taken from whatever else runs.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "browser")]

from conftest import CHROMIUM_ARGS, chromium_path, free_port, wait_for_port  # noqa: E402

TRACE = ["disabled-by-default-devtools.timeline.frame", "devtools.timeline", "viz", "cc"]


def chromium_cpu_s() -> float:
    """CPU seconds (user + system) of every Chromium process this benchmark started."""
    import psutil
    total = 0.0
    for c in psutil.Process().children(recursive=True):
        try:
            if "chrom" in c.name():
                t = c.cpu_times()
                total += t.user + t.system
        except psutil.Error:
            pass
    return total


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def scenes(repeat: int = 3) -> None:
    from lib.model import load_document
    from lib.solvers.structural import check_building
    from lib.views import scene3d as s3
    from lib.views.plan import PlanResult

    print("1. Scenes (pure Python, median of", repeat, "builds)")
    print(f"  {'document':42s} {'build ms':>9s} {'triangles':>10s} {'parts':>6s} {'geometry kB':>12s} "
          f"{'colours kB':>11s}")
    for name in ("08_half_torus_232", "09_half_torus_400", "10_half_torus_576"):
        a = load_document((ROOT / "examples" / "assemblies" / f"{name}.json").read_text())
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            m = s3.assembly_mesh(a)
            times.append(time.perf_counter() - t0)
        print(f"  {name:42s} {statistics.median(times) * 1e3:9.1f} {m.n_triangles:10d} {len(m.parts):6d} "
              f"{(m.vertices.nbytes + m.indices.nbytes) / 1e3:12.1f} {m.colours.nbytes / 1e3:11.1f}")
    for path in sorted((ROOT / "examples" / "buildings").glob("*.json")):
        b = load_document(path.read_text())
        result = PlanResult(check=check_building(b))
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            sc = s3.building_scene(b, result, "utilisation")
            times.append(time.perf_counter() - t0)
        m = sc.solid
        geo = m.vertices.nbytes + m.indices.nbytes + sc.slabs.vertices.nbytes + sc.slabs.indices.nbytes
        print(f"  {path.stem + ' (checked, utilisation)':42s} {statistics.median(times) * 1e3:9.1f} "
              f"{m.n_triangles + sc.slabs.n_triangles:10d} {len(m.parts) + len(sc.slabs.parts):6d} "
              f"{geo / 1e3:12.1f} {m.colours.nbytes / 1e3:11.1f}")


def serve(notebook: str):
    port = free_port()
    env = dict(os.environ, JUPYTER_PATH=str(ROOT / "share" / "jupyter"), PYTHONUNBUFFERED="1",
               JUPYTER_CONFIG_PATH=str(ROOT / "deploy" / "voila"))
    log = open(ROOT / ".pytest_cache" / f"voila-bench-view3d-{port}.log", "w")
    proc = subprocess.Popen([str(ROOT / ".venv" / "bin" / "voila"), notebook, f"--port={port}", "--no-browser"],
                            cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    wait_for_port(port, proc)
    return proc, f"http://127.0.0.1:{port}/"


async def orbit(browser, page, selector: str, seconds: float, wait_each: bool, sent: list) -> dict:
    """Drag over the element ``selector`` for ``seconds``; frames drawn, moves, messages."""
    box = await page.locator(selector).last.bounding_box()
    x0, y0 = box["x"] + box["width"] * 0.3, box["y"] + box["height"] * 0.5
    cdp = await page.context.new_cdp_session(page)
    await page.mouse.move(x0, y0)
    await page.mouse.down()
    await asyncio.sleep(0.3)
    await browser.start_tracing(page=page, categories=TRACE)
    n0 = len(sent)
    cpu0 = chromium_cpu_s()
    t0 = time.monotonic()
    k, pending = 0, []
    while time.monotonic() - t0 < seconds:
        k += 1
        move = cdp.send("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x0 + (k * 3) % 240,
                                                     "y": y0 + ((k * 3) // 240) % 40, "button": "left",
                                                     "buttons": 1})
        if wait_each:
            await move
        else:
            pending.append(asyncio.ensure_future(move))
            await asyncio.sleep(1 / 60)
    during = len(sent) - n0
    await asyncio.gather(*pending)
    elapsed = time.monotonic() - t0
    cpu = chromium_cpu_s() - cpu0
    trace = json.loads(await browser.stop_tracing())
    await page.mouse.up()
    await asyncio.sleep(1.5)
    events = trace["traceEvents"] if isinstance(trace, dict) else trace
    frames = sum(1 for e in events if e.get("name") == "DrawFrame")
    return {"fps": frames / elapsed, "frames": frames, "moves": k, "seconds": elapsed, "during": during,
            "after": len(sent) - n0 - during, "cpu_ms_per_frame": 1e3 * cpu / max(frames, 1)}


async def browser_part(seconds: float, app: bool) -> None:
    from playwright.async_api import async_playwright

    print(f"\n2. Orbit of the 576-block torus in Chromium (SwiftShader), 1280 x 800, {seconds:g} s drags")
    rows = []
    async with async_playwright() as p:
        browser = await p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        proc, url = serve("tests/browser/data/view3d.ipynb")
        try:
            page = await browser.new_page(viewport={"width": 1280, "height": 800})
            sent, requests = [], []
            page.on("websocket", lambda ws: ws.on("framesent", lambda f: sent.append(1)))
            page.on("request", lambda r: requests.append(r.url))
            t0 = time.monotonic()
            await page.goto(url)
            await page.wait_for_selector(".archistat-view3d-canvas", timeout=120000)
            await page.wait_for_function("document.querySelector('.view3d-status') && "
                                         "document.querySelector('.view3d-status').innerText.includes('torus')",
                                         timeout=120000)
            print(f"  page to torus drawn: {time.monotonic() - t0:.1f} s; requests off 127.0.0.1: "
                  f"{sum(not u.startswith(('http://127.0.0.1', 'ws://127.0.0.1', 'blob:', 'data:')) for u in requests)}")
            await asyncio.sleep(2.0)
            for wait_each, label in ((False, "WebGL view, moves at 60 Hz"), (True, "WebGL view, each move awaited")):
                r = await orbit(browser, page, ".archistat-view3d-canvas", seconds, wait_each, sent)
                rows.append((label, r, load()))
        finally:
            proc.terminate()
            proc.wait(10)
        if app:
            proc, url = serve("app.ipynb")
            try:
                page = await browser.new_page(viewport={"width": 1280, "height": 800})
                sent = []
                page.on("websocket", lambda ws: ws.on("framesent", lambda f: sent.append(1)))
                await page.goto(url)
                await page.wait_for_selector("canvas", timeout=120000)
                await page.locator(".lm-TabBar-tab", has_text="Masonry").click()
                await page.wait_for_selector(".archistat-masonry-info", timeout=60000)
                await page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
                    label="Masonry: half torus 576")
                await page.wait_for_function("document.querySelector('.archistat-masonry-info').innerText"
                                             ".includes('576 blocks')", timeout=60000)
                await asyncio.sleep(8.0)       # the analysis runs in the kernel; let it finish drawing
                canvas = ".archistat-masonry-view3d .archistat-view3d-canvas"
                r = await orbit(browser, page, canvas, seconds, False, sent)
                rows.append(("Masonry tab of the app (WebGL)", r, load()))
            finally:
                proc.terminate()
                proc.wait(10)
        await browser.close()
    print(f"  {'view':46s} {'frames/s':>8s} {'frames':>6s} {'moves':>6s} {'ws while dragging':>18s} "
          f"{'ws after release':>17s} {'Chromium CPU ms/frame':>22s}")
    for label, r, ld in rows:
        print(f"  {label:46s} {r['fps']:8.1f} {r['frames']:6d} {r['moves']:6d} {r['during']:18d} {r['after']:17d}"
              f" {r['cpu_ms_per_frame']:22.0f}   ({ld})")
    print("  Chromium CPU ms/frame: CPU of all its processes over the drag, per frame drawn; a frame")
    print("  rate of 1000 / that is what one free core would allow if nothing ran in parallel")
    print("  targets: >= 30 frames/s, 0 messages while dragging (issue 17 §3)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--no-app", action="store_true", help="skip the orbit in the app's Masonry tab")
    ap.add_argument("--seconds", type=float, default=2.0)
    args = ap.parse_args()
    print(load())
    scenes()
    if chromium_path() is None:
        print("\nNo Chromium: the browser part needs Debian's chromium")
        return
    asyncio.run(browser_part(args.seconds, not args.no_app))


if __name__ == "__main__":
    main()
