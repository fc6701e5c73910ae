"""A class at once: N simultaneous page loads on one Voila server with a preheated kernel pool.

For each N: a fresh server (``make run``'s settings, pool of ``--pool`` kernels, filled), one
warm-up visitor, then N simultaneous GETs of the page (each starts or takes a kernel, as a
student's browser does), then ``--browsers`` Chromium pages opened right after, timed until their
canvas is drawn; total RSS (and PSS) of the server and all its kernels at the end. Then one
page alone on a fresh server, and the memory of that page's kernel.

    .venv/bin/python benchmarks/serving.py [--pool 4] [--sizes 1 5 10 20 30] [--browsers 4]

Targets on 2 cores (issue 11): 20 loads all served, the slowest < 10 s; 4 browser pages opened
right after all drawn < 10 s; one page alone drawn < 2 s; a kernel that opened one tab < 150 MB.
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

from conftest import CHROMIUM_ARGS, AppPage, VoilaServer, chromium_path  # noqa: E402

MB = 2 ** 20


def start(pool: int) -> VoilaServer:
    args = ([f"--VoilaConfiguration.default_pool_size={pool}"] if pool > 0
            else ["--VoilaConfiguration.preheat_kernel=False"])
    return VoilaServer(extra_args=args)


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
    ap.add_argument("--browsers", type=int, default=4)
    args = ap.parse_args(argv)
    exe = chromium_path()
    if exe is None:
        print("Chromium not found: install Debian's chromium to run the serving benchmark")
        return 1
    from playwright.sync_api import sync_playwright
    import psutil

    rows = []
    load_before = os.getloadavg()[0]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        # one page alone, and its kernel's memory with only the first tab open
        server = start(args.pool)
        try:
            wait_quiet(server, args.pool)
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
                served = burst(server.url, n)
                drawn, ctxs = draw(browser, server.url, args.browsers)
                rss, pss = memory(server)
                rows.append((n, served, drawn, rss, pss, len(server.kernel_pids())))
                for c in ctxs:
                    c.close()
            finally:
                server.stop()
            del warm
        browser.close()

    cores = os.cpu_count()
    print(f"\n## Serving a class: Voila with a pool of {args.pool} preheated kernels, {cores} cores "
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
    print(f"| one page alone: open → canvas drawn | {fmt(alone)[1]} | < 2 s |")
    print(f"| a kernel with the first tab open: RSS / PSS | {k_rss:.0f} / {k_pss:.0f} MB | < 150 MB RSS |")
    print(f"| server + pool of {args.pool} + that page's kernel: RSS / PSS | {idle_rss:.0f} / {idle_pss:.0f} MB | |")
    twenty = [r for r in rows if r[0] == 20]
    if twenty:
        n, served, drawn, *_ = twenty[0]
        ok = None not in served and max(served) < 10 and None not in drawn and max(drawn) < 10
        print(f"| 20 loads < 10 s and {args.browsers} browsers drawn < 10 s | {'met' if ok else 'not met'} | met |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
