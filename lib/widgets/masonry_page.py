"""Masonry tab: a 3D block viewer with forces, gradients, constraints and reshaping.

Drag to orbit (the Pan toggle pans), Zoom ± and Fit from the canvas toolbar. A click on a
block toggles it in the constraint chosen above the canvas (fix, thickness, orientation,
volume, rigid; "inspect" only reports it). Step runs one reshaping iteration, Optimize runs
up to the iteration budget with a progress bar and Cancel; each result is a new document
version that Undo takes back. The solver does all structural work (``lib.solvers.masonry``).
"""
from __future__ import annotations

import math
import pathlib

import ipywidgets as W
import numpy as np
from ipycanvas import Canvas, hold_canvas

from lib.model import Assembly
from lib.solvers.masonry import AssemblyError, optimize
from lib.solvers.masonry.analysis import prepare
from lib.solvers.masonry.generators import t_shape
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.widgets.canvas import CanvasView
from lib.widgets.masonry_view import (CONSTRAINT_COLOURS, GRADIENT_COLOUR, Camera, FaceTable, build_scene, model_radius,
                                      pick, scene_svg)
from lib.widgets.page import Page

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies"
MODES = ("inspect", "fix", "thickness", "orientation", "volume", "rigid")


class MasonryPage(Page):
    title = "Masonry"
    document_types = ("assembly",)

    def __init__(self, app):
        super().__init__(app)
        self.assembly: Assembly = t_shape(bar_left_m=-2.0)
        self.history: list[Assembly] = []
        self.constraints = {m: set() for m in MODES[1:]}
        self.analysis = None
        self.grad = None
        self.iterations: list[float] = []
        self.weight_before = None
        self.camera = Camera()
        self.scene = None
        self._drag_camera = None
        self._faces = None
        self.live: list[float] = []

        self.view = CanvasView(width_px=720, height_px=480, on_error=lambda what, exc: self.error(f"{what} failed: {exc}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw)
        self.view.on_mouse(self._on_mouse)

        self.mode = W.ToggleButtons(options=MODES, value="inspect", description="Click sets",
                                    style={"button_width": "86px"})
        self.show_forces = W.Checkbox(value=True, description="forces", indent=False, layout=W.Layout(width="90px"))
        self.show_gradient = W.Checkbox(value=True, description="gradient", indent=False, layout=W.Layout(width="90px"))
        for c in (self.show_forces, self.show_gradient):
            c.observe(self.guarded("Redraw")(lambda _ch: self.view.redraw()), names="value")
        self.gamma = W.FloatSlider(value=0.0, min=0.0, max=5.0, step=0.1, description="γ volume",
                                   continuous_update=False)
        self.max_iter = W.IntSlider(value=10, min=1, max=60, description="iterations", continuous_update=False)
        self.metric = W.Dropdown(options=[("torque (2012)", "torque"), ("tension (2009)", "tension")],
                                 value="torque", description="metric", layout=W.Layout(width="230px"))
        self.metric.observe(self.guarded("Change metric")(lambda _ch: self._analyse()), names="value")
        self.step_button = W.Button(description="Step", tooltip="One reshaping step along the gradient")
        self.optimize_button = W.Button(description="Optimize", button_style="primary",
                                        tooltip="Reshape until it stands (or the budget ends)")
        self.undo_button = W.Button(description="Undo", tooltip="Back to the previous version")
        self.clear_button = W.Button(description="Clear constraints")
        self.step_button.on_click(self.guarded("Step")(lambda _b: self._run(1, "Step")))
        self.optimize_button.on_click(self.guarded("Optimize")(lambda _b: self._run(self.max_iter.value, "Optimize")))
        self.undo_button.on_click(self.guarded("Undo")(lambda _b: self.undo()))
        self.clear_button.on_click(self.guarded("Clear constraints")(lambda _b: self._clear()))
        self.info = W.HTML()
        self.legend = W.HTML(_legend())
        self.plot = Canvas(width=300, height=170, layout=W.Layout(width="300px", height="170px"))
        self.plot.on_client_ready(self.guarded("Plot")(self._plot_ready))
        side = W.VBox([self.info, W.HTML("<b>Infeasibility per iteration</b>"), self.plot, self.legend],
                      layout=W.Layout(width="320px"))
        controls = W.VBox([self.mode, W.HBox([self.step_button, self.optimize_button, self.undo_button,
                                              self.clear_button, self.show_forces, self.show_gradient]),
                           W.HBox([self.gamma, self.max_iter, self.metric])])
        self.widget = W.VBox([controls, W.HBox([self.view.widget, side])])
        self.set_document(self.assembly)

    # -- document contract ----------------------------------------------------------------
    def set_document(self, doc) -> None:
        if not isinstance(doc, Assembly):
            raise ValueError("the Masonry tab opens assembly documents")
        try:
            prepare(doc)
        except AssemblyError as exc:
            raise ValueError(str(exc)) from None
        self.assembly = doc
        self.history = []
        self.iterations = []
        self.weight_before = None
        ids = {b.id for b in doc.blocks}
        self.constraints = {m: {b for b in s if b in ids} for m, s in self.constraints.items()}
        self._fit()
        self._analyse()

    def document(self):
        return self.assembly

    def new_document(self):
        return t_shape()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def svg(self):
        return scene_svg(self._scene(), self.view.width_px, self.view.height_px)

    # -- analysis and reshaping ---------------------------------------------------------------
    def _analyse(self):
        a = self.assembly
        metric = self.metric.value

        def work(progress, cancel):
            progress(0.1, "solving the equilibrium QP")
            return a, analyze_and_gradient(a, metric=metric)

        def done(out):
            a_done, (res, grad) = out
            if a_done is self.assembly:
                self.analysis, self.grad = res, grad
                self._update_info()
                self.view.redraw()

        self.analysis, self.grad = None, None
        self.view.redraw()
        self.run_in_background(work, done, "Analysis")

    def _run(self, iterations, label):
        a = self.assembly
        cons = {k: sorted(v) for k, v in self.constraints.items()}
        gamma, metric = self.gamma.value, self.metric.value

        self.live = list(self.iterations) or (
            [self.analysis.infeasibility] if self.analysis is not None and metric == "torque" else [])

        def live(_it, y):           # worker thread: extend the plot as each step is accepted
            self.live.append(y)
            self._draw_plot(self.live)

        def work(progress, cancel):
            r = optimize(a, fix=cons["fix"], thickness=cons["thickness"], orientation=cons["orientation"],
                         volume=cons["volume"], rigid=cons["rigid"], gamma=gamma, max_iter=iterations,
                         time_limit_s=60.0, metric=metric, progress=progress, cancel=cancel, on_iteration=live)
            return r, analyze_and_gradient(r.assembly, metric=metric)

        def done(out):
            r, (res, grad) = out
            if self.weight_before is None:
                self.weight_before = r.weight_before_kN
            if not self.iterations:
                self.iterations = [r.history[0]]
            self.iterations += list(r.history[1:])
            self.history.append(self.assembly)
            self.assembly = r.assembly
            self.analysis, self.grad = res, grad
            self.changed()
            self._draw_plot()
            self._update_info()
            self.view.redraw()
            self.status(f"{label}: {r.iterations} iteration(s), {r.status}, infeasibility {r.history[-1]:.3g}")

        self.run_in_background(work, done, label)

    def undo(self):
        if not self.history:
            self.status("Nothing to undo")
            return
        self.assembly = self.history.pop()
        if len(self.iterations) > 1:
            self.iterations.pop()
        self.changed()
        self._draw_plot()
        self._analyse()

    def _clear(self):
        for s in self.constraints.values():
            s.clear()
        self.view.redraw()
        self.status("Constraints cleared")

    # -- view -----------------------------------------------------------------------------------
    def _fit(self):
        c, r = model_radius(self.assembly)
        self.camera = Camera(self.camera.yaw, self.camera.pitch, tuple(c))
        self.view.fit((-r, -r, r, r))

    def _scene(self):
        if self._faces is None or self._faces[0] is not self.assembly:
            self._faces = (self.assembly, FaceTable(self.assembly))
        return build_scene(self.assembly, self.camera, self.view.transform,
                           {k: v for k, v in self.constraints.items()}, self.analysis, self.grad,
                           self.show_forces.value, self.show_gradient.value, faces=self._faces[1])

    def _draw(self, view):
        self.scene = scene = self._scene()
        plan, over = view.layer("plan"), view.layer("overlay")
        plan.fill_style = "#fbfcfe"
        plan.fill_rect(0, 0, view.width_px, view.height_px)
        if scene.polygons:
            pts = np.concatenate([s for s, _, _ in scene.polygons])
            counts = [len(s) for s, _, _ in scene.polygons]
            cols = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for _, c, _ in scene.polygons])
            plan.fill_styled_polygons(pts, cols, 1.0, counts)
            plan.stroke_styled_polygons(pts, np.tile([[60, 60, 60]], (len(counts), 1)), 0.8, counts)
        if scene.interfaces:
            pts = np.concatenate([s for s, _, _ in scene.interfaces])
            counts = [len(s) for s, _, _ in scene.interfaces]
            cols = np.array([rgb for _, rgb, _ in scene.interfaces])
            alpha = np.array([a for _, _, a in scene.interfaces])
            over.fill_styled_polygons(pts, cols, alpha, counts)
        for colour in {a[4] for a in scene.arrows}:
            segs = [a for a in scene.arrows if a[4] == colour]
            over.stroke_style = colour
            over.line_width = 2 if colour == GRADIENT_COLOUR else 1.5
            over.begin_path()
            for x0, y0, x1, y1, _ in segs:
                over.move_to(x0, y0)
                over.line_to(x1, y1)
                ang = math.atan2(y1 - y0, x1 - x0)
                for da in (2.6, -2.6):
                    over.move_to(x1, y1)
                    over.line_to(x1 + 7 * math.cos(ang + da), y1 + 7 * math.sin(ang + da))
            over.stroke()

    def _on_mouse(self, kind, x_m, y_m, event):
        if kind == "drag_start":
            self._drag_camera = self.camera
        elif kind == "drag" and self._drag_camera is not None:
            sx, sy = event["start_px"]
            self.camera = self._drag_camera.orbit(event["x_px"] - sx, event["y_px"] - sy)
            self.view.redraw("plan", "overlay")
        elif kind == "drag_end":
            self._drag_camera = None
        elif kind == "click":
            self._click(event["x_px"], event["y_px"])

    def _click(self, x_px, y_px):
        scene = self.scene or self._scene()
        k = pick(scene, x_px, y_px)
        if k is None:
            return
        blk = self.assembly.blocks[k]
        mode = self.mode.value
        if mode == "inspect" or blk.support:
            info = ""
            if self.analysis is not None:
                b = self.analysis.blocks[k]
                info = f", {b.weight_kN:.3g} kN"
            self.status(f"Block {blk.id}{' (support)' if blk.support else ''}{info}")
            return
        group = self.constraints[mode]
        if blk.id in group:
            group.discard(blk.id)
            self.status(f"Block {blk.id}: {mode} constraint removed")
        else:
            for other in self.constraints.values():
                other.discard(blk.id)
            group.add(blk.id)
            self.status(f"Block {blk.id}: {mode} constraint set")
        self.view.redraw("plan")

    def _update_info(self):
        r = self.analysis
        if r is None:
            return
        verdict = "<span style='color:#1e8449'>stands</span>" if r.feasible else \
            "<span style='color:#c0392b'>infeasible</span>"
        weight = sum(b.weight_kN for b in r.blocks if not b.support)
        before = f"<br>weight before: {self.weight_before:.4g} kN" if self.weight_before is not None else ""
        self.info.value = (f"<b>{self.assembly.name or 'assembly'}</b>: {verdict}<br>"
                           f"infeasibility y = {r.infeasibility:.4g}<br>max tension: {r.max_tension_kN:.3g} kN<br>"
                           f"least tension (LP): {r.least_tension_kN if r.least_tension_kN is None else round(r.least_tension_kN, 6)} kN"
                           f"<br>weight now: {weight:.4g} kN{before}<br>{len(r.interfaces)} interfaces, "
                           f"solved in {r.seconds:.2f} s")

    def _plot_ready(self):
        # a browser (re)connected: the canvas is blank and the shared manager must re-send it
        self.plot._canvas_manager._current_canvas = None
        self._draw_plot(self.live if self.live else None)

    def _draw_plot(self, values=None):
        c = self.plot
        values = self.iterations if values is None else values
        ys = [y for y in values if y > 0]
        with hold_canvas():
            c.clear()
            c.fill_style = "#ffffff"
            c.fill_rect(0, 0, c.width, c.height)
            if len(ys) < 1:
                return
            lo, hi = math.log10(min(ys)), math.log10(max(ys))
            hi = hi if hi > lo else lo + 1
            n = max(len(values) - 1, 1)
            pts = []
            for i, y in enumerate(values):
                ly = math.log10(y) if y > 0 else lo
                pts.append((20 + 270 * i / n, 150 - 130 * (ly - lo) / (hi - lo)))
            c.stroke_style = "#2c3e50"
            c.line_width = 2
            c.stroke_lines(pts)
            c.fill_style = "#2c3e50"
            c.font = "11px sans-serif"
            c.fill_text(f"{max(ys):.3g}", 2, 14)
            c.fill_text(f"{min(ys):.3g}", 2, 166)


def _legend():
    items = "".join(f"<span style='background:{c};display:inline-block;width:10px;height:10px'></span> {k} "
                    for k, c in CONSTRAINT_COLOURS.items())
    return (f"<div style='font-size:12px'>{items}<br>"
            "<span style='color:rgb(40,90,230)'>■</span> tension &nbsp;"
            "<span style='color:rgb(40,170,70)'>■</span> compression &nbsp;"
            f"<span style='color:{GRADIENT_COLOUR}'>➜</span> gradient (descent) &nbsp;➜ interface resultant</div>")
