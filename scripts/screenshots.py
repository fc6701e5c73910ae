"""The README's screenshots, taken from the running app: one per tab, Chromium at 1280 x 800.

    .venv/bin/python scripts/screenshots.py [--out docs] [--url http://127.0.0.1:8866/]

(``make screenshots``.) Without ``--url`` it serves the app as ``make run`` does (the same
environment and Voila configuration, on a free 127.0.0.1 port, no kernel pool), opens it in
Debian's Chromium through Playwright, and for each tab clicks its title, waits until that tab's
canvas is drawn, and writes the viewport as PNG:

    Structure -> screenshot.png, Precast -> precast.png, Masonry -> masonry.png, Irregular -> irregular.png

The pictures are what a visitor sees first on each tab, so they cannot show buttons the app no
longer has. Exit status 0 when all four were written, 1 otherwise (one plain line on stderr).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import socket
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
from tests.chromium import CHROMIUM_ARGS, chromium_path  # noqa: E402  (the project's one Chromium gate)

#: Tab title -> file name the README links.
SHOTS = (("Structure", "screenshot.png"), ("Precast", "precast.png"), ("Masonry", "masonry.png"),
         ("Irregular", "irregular.png"))
VIEWPORT = {"width": 1280, "height": 800}

# Boxes of the canvases on screen (a hidden tab's canvas has no box).
CANVAS_BOXES_JS = """() => [...document.querySelectorAll('canvas')]
    .map(c => c.getBoundingClientRect())
    .filter(r => r.width >= 100 && r.height >= 100 && r.bottom > 0 && r.top < innerHeight)
    .map(r => ({x: r.x, y: r.y, width: r.width, height: r.height}))"""


def inked(page) -> int:
    """Inked pixels of the most drawn canvas on screen, read from a screenshot of its box: a 2D
    canvas and a WebGL one (the Masonry view, the 3D toggles) alike."""
    import io

    import numpy as np
    from PIL import Image
    best = 0
    for box in page.evaluate(CANVAS_BOXES_JS):
        px = np.asarray(Image.open(io.BytesIO(page.screenshot(clip=box))).convert("RGB"))[::2, ::2]
        best = max(best, int((px < 200).any(axis=2).sum()))
    return best



def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Served:
    """``make run``'s Voila on a free port (no pool: one page, one kernel)."""

    def __init__(self, log_path: pathlib.Path):
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        env = dict(os.environ, JUPYTER_PATH=str(ROOT / "share" / "jupyter"), PYTHONUNBUFFERED="1",
                   JUPYTER_CONFIG_PATH=str(ROOT / "deploy" / "voila"), OPENBLAS_NUM_THREADS="1")
        voila = pathlib.Path(sys.executable).with_name("voila")
        log_path.parent.mkdir(parents=True, exist_ok=True)
        self.log = open(log_path, "w")
        self.proc = subprocess.Popen([str(voila), "app.ipynb", f"--port={self.port}", "--no-browser",
                                      "--VoilaConfiguration.preheat_kernel=False"],
                                     cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:          # a TCP probe: a GET would start a kernel
            if self.proc.poll() is not None:
                raise RuntimeError(f"voila exited with status {self.proc.returncode} (log: {log_path})")
            with socket.socket() as s:
                s.settimeout(0.5)
                if s.connect_ex(("127.0.0.1", self.port)) == 0:
                    return
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"voila did not listen on port {self.port} within 90 s (log: {log_path})")

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


def wait_drawn(page, what: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if inked(page) > 300:
                return
        except Exception:      # the page is still loading its scripts: try again
            pass
        time.sleep(0.2)
    raise RuntimeError(f"the {what} tab's canvas stayed blank for {timeout_s:.0f} s")


def take(url: str, out: pathlib.Path, timeout_s: float = 120.0, settle_s: float = 1.0) -> list[pathlib.Path]:
    """Open the app at ``url`` and write one PNG per tab into ``out``; the files written."""
    from playwright.sync_api import sync_playwright
    exe = chromium_path()
    if exe is None:
        raise RuntimeError("Chromium not found: install Debian's chromium (apt-get install chromium)")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        try:
            page = browser.new_context(viewport=VIEWPORT).new_page()
            page.goto(url, timeout=timeout_s * 1000)
            page.wait_for_selector(".lm-TabBar-tab", timeout=timeout_s * 1000)
            for title, name in SHOTS:
                page.locator(".lm-TabBar-tab", has_text=title).first.click()
                wait_drawn(page, title, timeout_s)
                time.sleep(settle_s)       # the panels beside the canvas render from the same state
                page.mouse.move(0, 0)      # no hover tooltip in the picture
                target = out / name
                page.screenshot(path=str(target))
                written.append(target)
        finally:
            browser.close()
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "docs", help="folder of the PNGs (docs/)")
    ap.add_argument("--url", help="a running app to photograph (default: serve one as make run does)")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for each tab to draw")
    args = ap.parse_args(argv)
    server = None
    try:
        if args.url is None:
            server = Served(ROOT / ".pytest_cache" / "screenshots-voila.log")
        written = take(args.url or server.url, args.out, args.timeout)
    except Exception as e:        # one line, never a traceback
        print(f"error: {e}", file=sys.stderr)
        return 1
    finally:
        if server is not None:
            server.stop()
    for path in written:
        print(f"wrote {path} (1280 x 800)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
