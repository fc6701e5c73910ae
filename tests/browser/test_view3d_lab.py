"""The 3D views in JupyterLab (issue 17's test list: "the 3D views draw ... in Voila and in
JupyterLab"), in Chromium at 1280 × 800.

A student's notebook in a temporary folder: the Masonry tab's 3D view of the 12-voussoir arch
with its joints and resultants, and the Structure tab's 3D view of the two-storey house coloured
by utilisation, each made as the tab makes it (``View3D.show_assembly``, ``View3D.show_building``).
``jupyter lab`` serves it on 127.0.0.1 with a token; the page runs all cells from the Run menu;
each view's WebGL canvas is drawn and redrawn by an orbit drag that sends the kernel nothing while
the button is held, and no K3D or widget error shows.

k3d 3.2.0 has no lab extension of its own: its plot is an anywidget whose module comes over the
widget's comm, so in JupyterLab it needs only anywidget's and the widget manager's extensions
(both in the venv, ``jupyter labextension list``).
"""
from __future__ import annotations

import io
import json
import os
import pathlib
import secrets
import subprocess
import sys

import numpy as np
import pytest

from tests.browser.browser_helpers import canvas_ink, wait_until
from tests.browser.conftest import ROOT, free_port, wait_for_port

pytestmark = pytest.mark.browser
SHOTS = ROOT / ".pytest_cache" / "view3d-lab"
NOTEBOOK = "views3d.ipynb"
BACKGROUND = np.array([0xfb, 0xfc, 0xfe])    # lib.widgets.view3d.BACKGROUND

MASONRY_CELL = '''\
# The Masonry tab's 3D view: the 12-voussoir arch with its joints and resultants
import pathlib

import lib
from lib.model import load_document
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.views import scene3d as s3
from lib.widgets.view3d import View3D

ROOT = pathlib.Path(lib.__file__).resolve().parents[1]
arch = load_document((ROOT / "examples/assemblies/02_arch_12_voussoirs.json").read_text())
result, grad = analyze_and_gradient(arch)
masonry = View3D(640, 360)
masonry.show_assembly(arch, overlays=s3.assembly_overlays(arch, result, grad))
print("checkout:", ROOT)
masonry.widget'''

STRUCTURE_CELL = '''\
# The Structure tab's 3D view: the two-storey house coloured by utilisation
from lib.solvers.structural import check_building
from lib.views.plan import PlanResult

house = load_document((ROOT / "examples/buildings/02_house_two_storey.json").read_text())
structure = View3D(640, 360)
structure.show_building(house, PlanResult(check=check_building(house)), "utilisation")
structure.widget'''


def _notebook(*cells) -> str:
    return json.dumps({
        "cells": [{"cell_type": "code", "execution_count": None, "id": f"cell{i}", "metadata": {}, "outputs": [],
                   "source": src} for i, src in enumerate(cells)],
        "metadata": {"kernelspec": {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"},
                     "language_info": {"name": "python"}},
        "nbformat": 4, "nbformat_minor": 5}, indent=1)


class LabServer:
    """``jupyter lab`` on a free 127.0.0.1 port with a token, no browser, rooted in ``root``.

    Its configuration, settings, workspaces and runtime files live under ``root`` too, so no
    setting of the machine's user changes what the test sees; it neither checks for updates
    nor fetches news nor asks PyPI for extensions. As root (a container), ``--allow-root``."""

    def __init__(self, root: pathlib.Path):
        self.port = free_port()
        self.token = secrets.token_hex(16)
        self.url = f"http://127.0.0.1:{self.port}/"
        home = root / ".lab"
        env = dict(os.environ, PYTHONUNBUFFERED="1", JUPYTER_CONFIG_DIR=str(home / "config"),
                   JUPYTERLAB_SETTINGS_DIR=str(home / "settings"), JUPYTERLAB_WORKSPACES_DIR=str(home / "workspaces"),
                   JUPYTER_RUNTIME_DIR=str(home / "runtime"))
        env.pop("JUPYTER_PATH", None)
        # the user's answer to "notified about official Jupyter news?": never (no toast over the views)
        settings = home / "settings" / "@jupyterlab" / "apputils-extension"
        settings.mkdir(parents=True)
        (settings / "notification.jupyterlab-settings").write_text(
            json.dumps({"fetchNews": "false", "checkForUpdates": False}))
        lab = pathlib.Path(sys.executable).with_name("jupyter-lab")
        self.log_path = ROOT / ".pytest_cache" / f"jupyterlab-{self.port}.log"
        self.log_path.parent.mkdir(exist_ok=True)
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [str(lab), "--no-browser", "--ip=127.0.0.1", f"--port={self.port}", "--ServerApp.port_retries=0",
             f"--IdentityProvider.token={self.token}", f"--ServerApp.root_dir={root}",
             "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate", "--LabApp.news_url=None",
             "--LabApp.extension_manager=readonly", *(["--allow-root"] if os.geteuid() == 0 else [])],
            cwd=root, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        wait_for_port(self.port, self.proc, timeout_s=120)

    def notebook_url(self, name: str) -> str:
        return f"{self.url}lab/tree/{name}?token={self.token}"

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


@pytest.fixture(scope="module")
def lab(chromium, tmp_path_factory):
    root = tmp_path_factory.mktemp("lab")
    (root / NOTEBOOK).write_text(_notebook(MASONRY_CELL, STRUCTURE_CELL))
    server = LabServer(root)
    yield server
    server.stop()


def _pixels(canvas) -> np.ndarray:
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB")).astype(int)


def _inked(px) -> int:
    return int((np.abs(px - BACKGROUND).sum(axis=2) > 30).sum())


def _changed(a, b) -> int:
    return int((np.abs(a - b).sum(axis=2) > 30).sum()) if a.shape == b.shape else a.shape[0] * a.shape[1]


def _run_all_cells(page) -> None:
    """Run ▸ Run All Cells, as a person does it from the menu bar."""
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-item:visible .lm-Menu-itemLabel", has_text="Run All Cells").first.click()


def test_the_masonry_and_structure_3d_views_draw_and_orbit_in_jupyterlab(browser, lab):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    console: list[str] = []
    requests: list[str] = []
    page.on("console", lambda m: console.append(f"{m.type}: {m.text}"))
    page.on("request", lambda r: requests.append(r.url))
    sent: list[str] = []          # websocket frames the page sends (to the kernel and the server)
    page.on("websocket", lambda ws: ws.on("framesent", lambda f: sent.append(ws.url)))
    try:
        page.goto(lab.notebook_url(NOTEBOOK))
        page.wait_for_selector(".jp-NotebookPanel .jp-Cell", timeout=120000)
        # the kernel the notebook names started and is idle (the status bar says so)
        wait_until(lambda: page.locator(".jp-StatusBar-TextItem", has_text="Idle").count(), 120,
                   "the kernel to be idle", loading=True)
        _run_all_cells(page)
        # both views' browser code ran: it marks its canvas and counts itself
        page.wait_for_function("(window.__archistatView3D || 0) >= 2", timeout=180000)
        canvases = page.locator("canvas.archistat-view3d-canvas")
        assert canvases.count() == 2
        assert sent, "no websocket frame seen (the cells ran through one): the orbit's count would mean nothing"
        SHOTS.mkdir(parents=True, exist_ok=True)
        out = page.locator(".jp-OutputArea-output", has_text="checkout:").first.inner_text()
        assert str(ROOT) in out, f"the kernel imported another lib: {out!r}"
        for k, name in ((0, "masonry"), (1, "structure")):
            canvas = canvases.nth(k)
            canvas.scroll_into_view_if_needed()
            before = wait_until(lambda: (lambda px: [px] if _inked(px) > 3000 else None)(_pixels(canvas)), 60,
                                f"the {name} view drawn by WebGL")[0]
            assert canvas_ink(page) > 500          # what the other browser tests read as "drawn"
            page.screenshot(path=str(SHOTS / f"{name}-before.png"))
            b = canvas.bounding_box()
            x, y = b["x"] + b["width"] * 0.5, b["y"] + b["height"] * 0.5
            page.mouse.move(x, y)
            page.mouse.down()
            n0 = len(sent)
            for k in range(1, 17):               # as browser_helpers.real_drag, with the button held
                page.mouse.move(x + 10 * k, y + 2.5 * k)
                page.wait_for_timeout(30)
            during = len(sent) - n0
            page.mouse.up()
            assert during == 0, f"the page sent {during} websocket messages while orbiting the {name} view"
            after = wait_until(lambda: (lambda px: [px] if _changed(px, before) > 2000 else None)(_pixels(canvas)),
                               30, f"the {name} view redrawn by the orbit")[0]
            page.screenshot(path=str(SHOTS / f"{name}-orbited.png"))
            assert _inked(after) > 3000, f"the {name} view is blank after the orbit"
        # nothing went wrong on the way: no K3D loader error, no widget that failed to show,
        # no Python error in an output
        assert page.get_by_text("Loader Error").count() == 0
        assert page.get_by_text("Error displaying widget").count() == 0
        assert page.locator("[data-mime-type='application/vnd.jupyter.error']").count() == 0
        k3d_errors = [m for m in console if m.startswith("error") and "k3d" in m.lower()]
        assert k3d_errors == [], k3d_errors
        foreign = [u for u in requests if not u.startswith(("http://127.0.0.1", "ws://127.0.0.1", "blob:", "data:"))]
        assert foreign == [], foreign
    finally:
        ctx.close()
