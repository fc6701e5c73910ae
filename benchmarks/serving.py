"""A class at once: N simultaneous page loads on one Voila server with a preheated kernel pool.

For each N: a fresh server (``make run``'s settings, pool of ``--pool`` kernels, filled), one
warm-up visitor, then N simultaneous GETs of the page (each starts or takes a kernel, as a
student's browser does), then ``--browsers`` Chromium pages opened right after, timed until their
canvas is drawn; total RSS (and PSS) of the server and all its kernels at the end. Then one
page alone on a fresh server: ``--alone`` first visits (fresh browser profiles, one at a time,
the pool refilled between), timed in the page from navigation start until the first tab is drawn
and until its controls are usable too; and the memory of that page's kernel.

Kernels are forked from a warm process that has built the app, as ``make run`` serves them
(``--no-fork``: each kernel a new process, as ``make run FORK=0``); the bare page below is
served the same way.

In the same run, Voila's own floor: the same bursts (``--bare-sizes``) against a bare notebook
showing one ipywidgets Label, served with the same settings; absolute seconds differ between
machines by more than the targets' margins, the ratio app / bare much less. CPU-s a page is the
CPU of the server and all its kernels from the burst to the refilled pool, over N.

And the bytes of a visit on the wire, from Chromium's own count (CDP ``encodedDataLength``):
a first visit in a fresh browser profile, and a second one in the same profile.

    .venv/bin/python benchmarks/serving.py [--pool 4] [--sizes 1 5 10 20 30] [--bare-sizes 20 30]
                                           [--browsers 4] [--no-fork] [--alone 3]
    .venv/bin/python benchmarks/serving.py --write-preload    # after upgrading Voila or a widget library

``--write-preload`` records one first visit and writes the scripts the page asks for after its
load event as the page's hints (lib.serving.preload_snippet), then stops.

Targets on 2 cores (issues 11 and 19): 20 loads all served, the slowest < 10 s; 4 browser pages
opened right after all drawn < 10 s; one page alone drawn < 2 s; a kernel that opened one tab
< 150 MB; the slowest GET of 20 and of 30 loads within 1.1x of the bare page's; a first visit
<= 2.0 MB on the wire, a second <= 0.5 MB.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import sys
import threading
import time
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "browser")]

from conftest import CHROMIUM_ARGS, AppPage, VoilaServer, chromium_path, free_port, wait_for_port  # noqa: E402

MB = 2 ** 20
#: Voila's floor: a notebook that shows one ipywidgets Label, nothing else.
BARE_CELL = "import ipywidgets as widgets\nwidgets.Label('Archistat')"


class NotebookServer(VoilaServer):
    """``make run``'s server (its environment and config) for any notebook, the app by default."""

    def __init__(self, notebook: pathlib.Path = ROOT / "app.ipynb", extra_args=()):
        import subprocess
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        env = dict(os.environ, JUPYTER_PATH=str(ROOT / "share" / "jupyter"), PYTHONUNBUFFERED="1",
                   JUPYTER_CONFIG_PATH=str(ROOT / "deploy" / "voila"))
        voila = pathlib.Path(sys.executable).with_name("voila")
        self.log_path = ROOT / ".pytest_cache" / f"voila-bench-{self.port}.log"
        self.log_path.parent.mkdir(exist_ok=True)
        self.log = open(self.log_path, "w")
        # cwd ROOT: voila.json there applies to both notebooks alike
        self.proc = subprocess.Popen([str(voila), str(notebook), f"--port={self.port}", "--no-browser", *extra_args],
                                     cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        wait_for_port(self.port, self.proc)

    def kernel_pids(self, kernel_id: str = "") -> list[int]:
        """Kernels as the test helper finds them, and kernels forked by the factory (``--fork``):
        those carry the factory's command line and are its children, the factory the server's."""
        import psutil
        out = super().kernel_pids(kernel_id)
        try:
            children = psutil.Process(self.proc.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return out
        for c in children:
            try:
                if "_factory_main" in " ".join(c.cmdline()) and c.ppid() != self.proc.pid:
                    out.append(c.pid)
            except psutil.Error:
                pass
        return out


def bare_notebook(folder: pathlib.Path) -> pathlib.Path:
    import nbformat
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(BARE_CELL)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = folder / "bare.ipynb"
    nbformat.write(nb, path)
    return path


#: Extra server arguments of this run (``--fork``: kernels forked from a warm process).
SERVER_ARGS: list = []


def start(pool: int, notebook: pathlib.Path = ROOT / "app.ipynb") -> NotebookServer:
    args = ([f"--VoilaConfiguration.default_pool_size={pool}"] if pool > 0
            else ["--VoilaConfiguration.preheat_kernel=False"])
    return NotebookServer(notebook, extra_args=args + SERVER_ARGS)


def cpu_seconds(server) -> float:
    """User + system CPU of the server and every kernel it has now, s."""
    import psutil
    total = 0.0
    for p in processes(server):
        try:
            t = p.cpu_times()
            total += t.user + t.system
        except psutil.Error:
            pass
    return total


def visit_bytes(context, url: str, timeout_s: float = 120.0) -> dict:
    """One visit of ``url`` in ``context`` until the canvas is drawn: Chromium's own byte count.

    Returns bytes on the wire (CDP ``Network.loadingFinished`` ``encodedDataLength``: headers and
    bodies as received), requests made, requests answered by the network (not by the browser's
    cache), responses gzip- or brotli-encoded, and the seconds until drawn.
    """
    page = context.new_page()
    cdp = context.new_cdp_session(page)
    cdp.send("Network.enable")
    seen: dict = {}

    def on_response(e):
        r = e["response"]
        seen.setdefault(e["requestId"], {}).update(
            url=r["url"], status=r["status"], cached=bool(r.get("fromDiskCache") or r.get("fromPrefetchCache")),
            encoding={k.lower(): v for k, v in r["headers"].items()}.get("content-encoding", ""))
    cdp.on("Network.requestWillBeSent", lambda e: seen.setdefault(e["requestId"], {}))
    cdp.on("Network.responseReceived", on_response)
    cdp.on("Network.requestServedFromCache", lambda e: seen.setdefault(e["requestId"], {}).update(cached=True))
    cdp.on("Network.loadingFinished", lambda e: seen.setdefault(e["requestId"], {}).update(bytes=e["encodedDataLength"]))
    ap = AppPage(page, url)
    t0 = time.perf_counter()
    ap.open(timeout_s)
    drawn = time.perf_counter() - t0
    time.sleep(2.0)                     # late requests (fonts, lazy chunks) still count
    page.close()
    http = [r for r in seen.values() if str(r.get("url", "")).startswith("http")]
    return {"bytes": sum(r.get("bytes", 0) for r in http), "requests": len(http),
            "from_network": sum(1 for r in http if not r.get("cached")),
            "encoded": sum(1 for r in http if r.get("encoding") in ("gzip", "br")), "drawn_s": drawn}


#: Polled every animation frame from the moment the page commits: milliseconds since navigation
#: start (``performance.now()``) when the first tab's canvas shows the plan, and when the header's
#: controls are also shown, enabled and the message line holds the kernel's first message (the
#: widgets have their state from the kernel, which has answered the page: a click now acts).
FIRST_DRAW_JS = """async (timeoutMs) => {
  const inked = () => {
    for (const c of document.querySelectorAll('.lm-TabPanel-stackedPanel:not(.lm-mod-hidden) canvas, canvas')) {
      if (!c.width || !c.height || !c.getContext) continue;
      const g = c.getContext('2d'); if (!g) continue;
      const d = g.getImageData(0, 0, c.width, c.height).data; let n = 0;
      for (let i = 0; i < d.length; i += 16) if (d[i+3] > 0 && (d[i] < 200 || d[i+1] < 200 || d[i+2] < 200)) n++;
      if (n > 500) return true;
    }
    return false;
  };
  const usable = () => {
    const ok = el => el && !el.disabled && el.getBoundingClientRect().width > 0;
    const buttons = [...document.querySelectorAll('.archistat-header button')];
    const status = document.querySelector('.archistat-status');
    return buttons.some(b => b.textContent.trim() === 'New' && ok(b)) && ok(document.querySelector('.archistat-header select'))
      && status && status.textContent.trim().length > 0;
  };
  let drawn = null;
  while (performance.now() < timeoutMs) {
    try { if (drawn === null && inked()) drawn = performance.now(); } catch (e) {}
    if (drawn !== null && usable()) return [drawn, performance.now()];
    await new Promise(r => requestAnimationFrame(r));
  }
  return [drawn, null];
}"""


def first_draw(browser, url: str, timeout_s: float = 120.0) -> tuple:
    """One first visit (a fresh browser profile, 1280 x 800): seconds from navigation start to the
    first tab drawn, and to that and its controls usable (:data:`FIRST_DRAW_JS`); None: never."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        page = ctx.new_page()
        page.goto(url, wait_until="commit")
        drawn, usable = page.evaluate(FIRST_DRAW_JS, timeout_s * 1000)
        return (drawn / 1000 if drawn is not None else None, usable / 1000 if usable is not None else None)
    finally:
        ctx.close()


#: Every script request of the page so far: URL path with its query, start and end (ms since
#: navigation start), and the navigation's load event end.
RESOURCES_JS = """() => ({
  load: performance.getEntriesByType('navigation')[0].loadEventEnd,
  scripts: performance.getEntriesByType('resource')
    .filter(e => e.initiatorType === 'script' || e.initiatorType === 'link')
    .map(e => { const u = new URL(e.name); return {path: u.pathname + u.search, start: e.startTime, end: e.responseEnd,
                                                   kind: e.initiatorType, bytes: e.encodedBodySize}; })
})"""


def record_first_visit(browser, url: str, timeout_s: float = 120.0) -> dict:
    """One first visit (a fresh profile): the scripts fetched until the first tab is drawn and
    usable, in the order the page asked for them, split at the ``load`` event (Voila's main
    starts there): ``early`` (voila.js's own chunks) and ``late`` (the extensions' files and
    the chunks the kernel's answers need), each a list of URL paths; and the times."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        page = ctx.new_page()
        page.goto(url, wait_until="commit")
        drawn, usable = page.evaluate(FIRST_DRAW_JS, timeout_s * 1000)
        seen = page.evaluate(RESOURCES_JS)
    finally:
        ctx.close()
    scripts = sorted(seen["scripts"], key=lambda r: r["start"])
    first_remote = min((r["start"] for r in scripts if "/remoteEntry." in r["path"]), default=float("inf"))
    early, late = [], []
    for r in scripts:
        if "/voila/static/" in r["path"] or "/voila/labextensions/" in r["path"]:
            (early if r["start"] < first_remote else late).append(r["path"])
    return {"early": list(dict.fromkeys(early)), "late": list(dict.fromkeys(late)), "drawn_ms": drawn,
            "usable_ms": usable, "load_ms": seen["load"], "scripts": scripts}


def write_preload(browser, pool: int) -> int:
    """``--write-preload``: record a first visit of the app without hints and write the page's
    hints (lib.serving.PRELOAD_SNIPPET) from it. Run it again after Voila or a widget library
    is upgraded (tests/deploy/test_serving.py fails when a hinted file is gone)."""
    from lib.serving import PRELOAD_SNIPPET, preload_snippet
    saved = PRELOAD_SNIPPET.read_text() if PRELOAD_SNIPPET.exists() else None
    PRELOAD_SNIPPET.write_text("")              # recorded as the page asks for them unhinted
    try:
        server = start(pool)
        try:
            wait_quiet(server, pool)
            seen = record_first_visit(browser, server.url)
        finally:
            server.stop()
    except BaseException:
        if saved is not None:
            PRELOAD_SNIPPET.write_text(saved)
        raise
    if seen["usable_ms"] is None:
        if saved is not None:
            PRELOAD_SNIPPET.write_text(saved)
        print("The first tab was never drawn: the page's hints are left as they were")
        return 1
    PRELOAD_SNIPPET.write_text(preload_snippet(seen["late"]))
    print(f"{PRELOAD_SNIPPET.relative_to(ROOT)}: {len(seen['late'])} scripts hinted at the load event "
          f"({len(seen['early'])} before it are not)")
    return 0


def processes(server):
    import psutil
    try:
        root = psutil.Process(server.proc.pid)
        return [root] + root.children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def memory(server) -> tuple[float, float]:
    """(RSS, PSS) summed over the server and every kernel, MB. PSS shares libraries fairly."""
    import psutil
    rss = pss = 0
    for p in processes(server):
        try:
            m = p.memory_full_info()
            rss += m.rss
            pss += getattr(m, "pss", m.rss)
        except psutil.Error:
            pass
    return rss / MB, pss / MB


def wait_quiet(server, kernels: int, timeout_s: float = 180.0) -> float:
    """Wait until ``kernels`` kernels exist and the server's tree is idle (the pool is filled)."""
    import psutil
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout_s:
        if len(server.kernel_pids()) >= kernels:
            procs = processes(server)
            for p in procs:
                try:
                    p.cpu_percent(None)
                except psutil.Error:
                    pass
            time.sleep(1.0)
            busy = 0.0
            for p in procs:
                try:
                    busy += p.cpu_percent(None)
                except psutil.Error:
                    pass
            if busy < 15.0:
                return time.perf_counter() - t0
        else:
            time.sleep(0.3)
    raise TimeoutError(f"the pool of {kernels} kernels did not settle in {timeout_s:.0f} s")


def burst(url: str, n: int, timeout_s: float = 300.0) -> list:
    """N GETs started at the same moment; each one's time to the last byte (None if it failed)."""
    times = [None] * n
    gate = threading.Barrier(n)

    def get(i):
        gate.wait()
        t0 = time.perf_counter()
        try:
            with urllib.request.urlopen(url, timeout=timeout_s) as r:
                body = r.read()
            if r.status == 200 and b"application/vnd.jupyter.widget-view+json" in body:   # the app's output
                times[i] = time.perf_counter() - t0
        except OSError:
            pass
    threads = [threading.Thread(target=get, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return times


def draw(browser, url: str, k: int, timeout_s: float = 180.0) -> list:
    """K browser pages opened at once; each one's time until its canvas shows the plan (None: never)."""
    ctxs = [browser.new_context(viewport={"width": 1280, "height": 800}) for _ in range(k)]
    pages = [AppPage(c.new_page(), url) for c in ctxs]
    t0 = time.perf_counter()
    for ap in pages:
        ap.page.goto(ap.url, wait_until="commit")
    drawn = [None] * k
    while time.perf_counter() - t0 < timeout_s and None in drawn:
        for i, ap in enumerate(pages):
            if drawn[i] is None:
                try:
                    if ap.page.locator("canvas").count() and ap.inked_pixels() > 500:
                        drawn[i] = time.perf_counter() - t0
                except Exception:   # the page is still loading: try again
                    pass
        time.sleep(0.05)
    return drawn, ctxs


def fmt(ts):
    ok = [t for t in ts if t is not None]
    return f"{len(ok)}/{len(ts)}", (f"{max(ok):.2f} s" if ok else "—")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pool", type=int, default=int(os.environ.get("POOL", 4)))
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 5, 10, 20, 30])
    ap.add_argument("--bare-sizes", type=int, nargs="*", default=[20, 30],
                    help="burst sizes also run against a bare one-Label notebook (none: skip)")
    ap.add_argument("--browsers", type=int, default=4)
    ap.add_argument("--fork", dest="fork", action="store_true", default=os.environ.get("FORK", "1") != "0",
                    help="kernels forked from a warm process that has built the app (lib.serving.KernelFactory), "
                         "as make run serves them (the default)")
    ap.add_argument("--no-fork", dest="fork", action="store_false",
                    help="every kernel started as a new process, as make run FORK=0")
    ap.add_argument("--alone", type=int, default=3, help="first visits of one page alone, on a quiet server")
    ap.add_argument("--write-preload", action="store_true",
                    help="only record a first visit and write the page's preload hints (lib.serving.PRELOAD_SNIPPET)")
    args = ap.parse_args(argv)
    SERVER_ARGS.append(f"--ServedKernelSpecManager.fork_kernels={args.fork}")
    exe = chromium_path()
    if exe is None:
        print("Chromium not found: install Debian's chromium to run the serving benchmark")
        return 1
    from playwright.sync_api import sync_playwright
    import psutil

    if args.write_preload:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
            try:
                return write_preload(browser, args.pool)
            finally:
                browser.close()
    import tempfile
    rows = []
    bare_rows = {}
    app_cpu = {}
    load_before = os.getloadavg()[0]
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="archistat-bench-"))
    bare = bare_notebook(scratch)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        # bytes on the wire: a first visit (fresh profile) and a second (same profile)
        server = start(args.pool)
        try:
            wait_quiet(server, args.pool)
            ctx = browser.new_context(viewport={"width": 1280, "height": 800})
            first = visit_bytes(ctx, server.url)
            second = visit_bytes(ctx, server.url)
            ctx.close()
        finally:
            server.stop()
        # one page alone, and its kernel's memory with only the first tab open
        server = start(args.pool)
        try:
            wait_quiet(server, args.pool)
            firsts = []
            for _ in range(args.alone):           # a first visit each, the pool refilled between
                firsts.append(first_draw(browser, server.url))
                wait_quiet(server, args.pool + len(firsts))
            alone, ctxs = draw(browser, server.url, 1)
            time.sleep(1.0)
            kernels = server.kernel_pids()
            k_rss = max((psutil.Process(k).memory_full_info().rss for k in kernels), default=0) / MB
            k_pss = max((psutil.Process(k).memory_full_info().pss for k in kernels), default=0) / MB
            idle_rss, idle_pss = memory(server)
            for c in ctxs:
                c.close()
        finally:
            server.stop()
        for n in args.sizes:
            server = start(args.pool)
            try:
                wait_quiet(server, args.pool)
                warm = burst(server.url, 1)            # the warm-up visitor (the teacher)
                wait_quiet(server, args.pool + 1)
                cpu0 = cpu_seconds(server)
                served = burst(server.url, n)
                wait_quiet(server, args.pool + 1 + n)
                app_cpu[n] = (cpu_seconds(server) - cpu0) / n
                drawn, ctxs = draw(browser, server.url, args.browsers)
                rss, pss = memory(server)
                rows.append((n, served, drawn, rss, pss, len(server.kernel_pids())))
                for c in ctxs:
                    c.close()
            finally:
                server.stop()
            del warm
        # Voila's floor in the same run: the bare notebook, the same settings and bursts
        for n in args.bare_sizes:
            server = start(args.pool, bare)
            try:
                wait_quiet(server, args.pool)
                burst(server.url, 1)
                wait_quiet(server, args.pool + 1)
                cpu0 = cpu_seconds(server)
                served = burst(server.url, n)
                wait_quiet(server, args.pool + 1 + n)
                bare_rows[n] = (served, (cpu_seconds(server) - cpu0) / n)
            finally:
                server.stop()
        browser.close()

    cores = os.cpu_count()
    print(f"\n## Serving a class: Voila with a pool of {args.pool} preheated kernels"
          f"{', kernels forked from a warm process' if args.fork else ''}, {cores} cores "
          f"(load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after: other work on the machine "
          f"slows every row)\n")
    print("| simultaneous loads N | served | slowest GET | browsers drawn after | slowest drawn "
          "| kernels | RSS total | PSS total |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n, served, drawn, rss, pss, kern in rows:
        s_ok, s_max = fmt(served)
        d_ok, d_max = fmt(drawn)
        print(f"| {n} | {s_ok} | {s_max} | {d_ok} | {d_max} | {kern} | {rss:.0f} MB | {pss:.0f} MB |")
    print()
    print("| measure | value | target |")
    print("|---|---:|---:|")
    def median_s(values):
        ok = [v for v in values if v is not None]
        return f"{statistics.median(ok):.2f} s ({len(ok)}/{len(values)})" if ok else "—"
    print(f"| one page alone, first visit: navigation → first tab drawn (median of {args.alone}) "
          f"| {median_s([d for d, _ in firsts])} | |")
    print(f"| one page alone, first visit: navigation → first tab drawn and its controls usable "
          f"| {median_s([u for _, u in firsts])} | <= 2 s |")
    print(f"| one page alone: open → canvas drawn | {fmt(alone)[1]} | < 2 s |")
    print(f"| a kernel with the first tab open: RSS / PSS | {k_rss:.0f} / {k_pss:.0f} MB | < 150 MB RSS |")
    print(f"| server + pool of {args.pool} + that page's kernel: RSS / PSS | {idle_rss:.0f} / {idle_pss:.0f} MB | |")
    print(f"| first visit on the wire (Chromium, encodedDataLength) | {first['bytes'] / 1e6:.2f} MB in "
          f"{first['requests']} requests, {first['encoded']} compressed | <= 2.0 MB |")
    print(f"| second visit, same profile | {second['bytes'] / 1e6:.2f} MB, {second['from_network']} of "
          f"{second['requests']} requests to the server | <= 0.5 MB |")
    print(f"| first visit: open -> canvas drawn | {first['drawn_s']:.2f} s | |")
    if bare_rows:
        print("\n| simultaneous loads N | app: slowest GET | bare Label: slowest GET | app / bare "
              "| app CPU-s a page | bare CPU-s a page | target |")
        print("|---:|---:|---:|---:|---:|---:|---:|")
        for n, (served_bare, cpu_bare) in bare_rows.items():
            app_row = [r for r in rows if r[0] == n]
            a_max = max((t for t in app_row[0][1] if t is not None), default=None) if app_row else None
            b_ok = [t for t in served_bare if t is not None]
            b_max = max(b_ok) if b_ok else None
            ratio = f"{a_max / b_max:.2f}x" if a_max and b_max else "—"
            a_txt = f"{a_max:.2f} s" if a_max else "—"
            b_txt = f"{b_max:.2f} s ({len(b_ok)}/{n})" if b_max else "—"
            a_cpu = f"{app_cpu[n]:.2f}" if n in app_cpu else "—"
            print(f"| {n} | {a_txt} | {b_txt} | {ratio} | {a_cpu} | {cpu_bare:.2f} | <= 1.1x |")
    twenty = [r for r in rows if r[0] == 20]
    if twenty:
        n, served, drawn, *_ = twenty[0]
        ok = None not in served and max(served) < 10 and None not in drawn and max(drawn) < 10
        print(f"| 20 loads < 10 s and {args.browsers} browsers drawn < 10 s | {'met' if ok else 'not met'} | met |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
