"""JupyterHub started as `make hub` does, on free 127.0.0.1 ports, with the test authenticator.

Without Chromium the browser test skips and says how to get it, except under ``CI=true``, where
a missing browser is a failure: CI must never pass by skipping.
"""
from __future__ import annotations

import os
import pathlib
import signal
import socket
import subprocess
import time

import pytest

from tests.chromium import CHROMIUM_ARGS, require_chromium

ROOT = pathlib.Path(__file__).resolve().parents[2]
PASSWORD = "class-test-password"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def hub_chromium():
    return require_chromium("the hub's browser test"), CHROMIUM_ARGS


class Hub:
    """`make hub PORT=… HUB_AUTH=dummy` in its own process group, state in a temporary folder."""

    def __init__(self, state: pathlib.Path):
        import psutil
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        self.state = state
        self.password = PASSWORD
        env = dict(os.environ, ARCHISTAT_HUB_STATE=str(state), ARCHISTAT_HUB_DUMMY_PASSWORD=PASSWORD,
                   ARCHISTAT_HUB_API_PORT=str(free_port()), ARCHISTAT_PROXY_API_PORT=str(free_port()),
                   PYTHONUNBUFFERED="1")
        self.log_path = state / "hub.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(["make", "--no-print-directory", "hub", f"PORT={self.port}", "HUB_AUTH=dummy"],
                                     cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        self._psutil = psutil
        deadline = time.monotonic() + 240     # `make hub` may first install the hub's requirements
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"make hub exited with status {self.proc.returncode}: {self.log_tail()}")
            if "JupyterHub is now running" in self.log_path.read_text(errors="replace"):
                return
            time.sleep(0.3)
        raise TimeoutError(f"the hub did not start in 240 s: {self.log_tail()}")

    def log_in(self, browser, name: str, **context_options):
        """A new 1280×800 browser context logged in as ``name``: ``(context, page)``; the page
        records every response of the visit in ``page.responses`` (the static files' headers)."""
        ctx = browser.new_context(viewport={"width": 1280, "height": 800}, **context_options)
        page = ctx.new_page()
        page.responses = []
        page.on("response", lambda r: page.responses.append(r))
        page.goto(self.url + "hub/login")
        page.fill("input[name=username]", name)
        page.fill("input[name=password]", self.password)
        page.click("[type=submit]")
        return ctx, page

    def open_app(self, page, name: str, timeout_s: float = 180) -> None:
        """Wait until ``name``'s server is up and their app has drawn its plan in ``page``.

        The hub's spawn page moves on by itself once the server is ready; Playwright does not
        always report that navigation of a page it did not start, so once the hub says the
        server is ready the app's URL (where the spawn page goes) is opened here."""
        from tests.browser.browser_helpers import canvas_ink, wait_until
        app = f"{self.url}user/{name}/voila/render/app.ipynb"
        wait_until(lambda: f"Server {name} is ready" in self.log_tail(10 ** 7), timeout_s, f"{name}'s server starting")
        if "/voila/render/app.ipynb" not in page.url:
            page.goto(app, timeout=timeout_s * 1000)
        wait_until(lambda: canvas_ink(page) > 500, timeout_s, f"{name}'s app drawn (hub log: {self.log_tail(600)})",
                   loading=True)
        assert page.url.startswith(app), page.url

    def log_tail(self, n: int = 3000) -> str:
        return self.log_path.read_text(errors="replace")[-n:]

    def processes(self):
        try:
            return self._psutil.Process(self.proc.pid).children(recursive=True)
        except self._psutil.NoSuchProcess:
            return []

    def user_servers(self) -> dict:
        """{user name: single-user server process} of this hub."""
        out = {}
        for p in self.processes():
            try:
                if "jupyterhub-singleuser" in " ".join(p.cmdline()):
                    out[p.environ().get("JUPYTERHUB_USER")] = p
            except self._psutil.Error:
                pass
        return out

    def stop(self) -> None:
        procs = self.processes()
        try:
            os.killpg(self.proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            self.proc.wait(90)         # the hub stops its proxy, services and users' servers
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
        for p in procs:                # whatever the hub left behind, by PID
            try:
                p.kill()
            except self._psutil.Error:
                pass
        self.log.close()


@pytest.fixture(scope="module")
def hub(tmp_path_factory):
    h = Hub(tmp_path_factory.mktemp("hub"))
    yield h
    h.stop()
