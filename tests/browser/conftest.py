"""Voila serving app.ipynb on a free 127.0.0.1 port, and Debian's Chromium driven by Playwright.

Without a browser the tests skip with a reason saying how to get one, except under
``CI=true``, where a missing browser is a failure: CI must never pass by skipping.
"""
from __future__ import annotations

import os
import pathlib
import socket
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:      # the benchmarks import this file directly
    sys.path.insert(0, str(ROOT))
from tests.chromium import CHROMIUM_ARGS, chromium_path, require_chromium  # noqa: E402,F401 (benchmarks use them)


def require_browser() -> str:
    return require_chromium("the browser tests")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    """Probe with a TCP connect: any GET of the page would start a kernel."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"voila exited with status {proc.returncode}")
        with socket.socket() as s:
            s.settimeout(0.5)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise TimeoutError(f"voila did not listen on port {port} within {timeout_s:.0f} s")


class VoilaServer:
    """Voila serving ``notebook`` (the app by default) as `make run` sets it up: the project's
    template and server config, on a free 127.0.0.1 port; its log in .pytest_cache."""

    def __init__(self, extra_args=(), notebook: str = "app.ipynb"):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        env = dict(os.environ, JUPYTER_PATH=str(ROOT / "share" / "jupyter"), PYTHONUNBUFFERED="1",
                   JUPYTER_CONFIG_PATH=str(ROOT / "deploy" / "voila"))   # as `make run` sets it
        voila = pathlib.Path(sys.executable).with_name("voila")
        self.log_path = ROOT / ".pytest_cache" / f"voila-{self.port}.log"
        self.log_path.parent.mkdir(exist_ok=True)
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([str(voila), notebook, f"--port={self.port}", "--no-browser", *extra_args],
                                     cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        wait_for_port(self.port, self.proc)

    def kernel_pids(self, kernel_id: str = "") -> list[int]:
        """Kernel processes of this server (the one whose connection file names ``kernel_id``)."""
        import psutil
        try:
            children = psutil.Process(self.proc.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []
        out = []
        for c in children:
            try:
                cmd = " ".join(c.cmdline())
                if "ipykernel" in cmd and kernel_id in cmd:
                    out.append(c.pid)
            except psutil.Error:
                pass
        return out

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


@pytest.fixture(scope="session")
def chromium():
    return require_browser()


@pytest.fixture(scope="session")
def voila(chromium):
    server = VoilaServer()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def browser(chromium, playwright_session):
    b = playwright_session.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
    yield b
    b.close()


class AppPage:
    """A page of the app with its request log and helpers that read what a user sees."""

    def __init__(self, page, url):
        self.page = page
        self.url = url
        self.requests: list[str] = []
        page.on("request", lambda r: self.requests.append(r.url))

    def open(self, timeout_s: float = 60.0) -> "AppPage":
        self.page.goto(self.url)
        self.wait_drawn(timeout_s)
        return self

    def inked_pixels(self) -> int:
        """Pixels that are neither white nor the grid's background, over every canvas."""
        return self.page.evaluate("""() => {
            let n = 0;
            for (const c of document.querySelectorAll('canvas')) {
                if (!c.width || !c.height) continue;
                const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                for (let i = 0; i < d.length; i += 16) {
                    if (d[i+3] > 0 && (d[i] < 200 || d[i+1] < 200 || d[i+2] < 200)) n++;
                }
            }
            return n;
        }""")

    def wait_drawn(self, timeout_s: float = 60.0) -> None:
        self.page.wait_for_selector("canvas", timeout=timeout_s * 1000)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.inked_pixels() > 500:
                return
            time.sleep(0.1)
        raise AssertionError("the canvas stayed blank")

    def reload_and_restore(self, timeout_s: float = 60.0) -> None:
        """Reload the page as a person does and take the work back from the Restore offer (after
        a second, so the browser has written its copy on the kernel's last revision)."""
        time.sleep(1.0)
        self.page.reload()
        self.wait_drawn(timeout_s)
        self.page.locator(".archistat-restore").click(timeout=timeout_s * 500)
        self.wait_status("kept in this browser", timeout_s)

    def status(self) -> str:
        return self.page.locator(".archistat-status").inner_text()

    def wait_status(self, needle: str, timeout_s: float = 15.0) -> str:
        deadline = time.monotonic() + timeout_s
        text = ""
        while time.monotonic() < deadline:
            text = self.status()
            if needle in text:
                return text
            time.sleep(0.05)
        raise AssertionError(f"status line never said {needle!r}; it says {text!r}")

    def field(self, label: str):
        return self.page.locator(f".widget-inline-hbox:has(label:text-is('{label}')) input").first

    def plan_canvas_box(self):
        """Bounding box of the plan editor's canvas stack (the top layer takes the mouse)."""
        return self.page.locator("canvas").first.bounding_box()


@pytest.fixture
def voila_server_class():
    """The VoilaServer helper, for tests that need a server with other settings."""
    return VoilaServer


@pytest.fixture
def app_page_class():
    """The AppPage helper, for tests that manage their own browser context."""
    return AppPage


@pytest.fixture
def app_page(browser, voila):
    ctx = browser.new_context(viewport={"width": 1300, "height": 950}, accept_downloads=True)
    page = ctx.new_page()
    yield AppPage(page, voila.url)
    ctx.close()
