"""Masonry tab: a 3D block viewer with forces, gradients, constraints and reshaping.

One immutable :class:`MasonryState` (the assembly, its analysis and gradient, the plotted
iterations, the undo versions, the view state and the tab's message) and one
:meth:`MasonryPage.render` that sets every widget from it after every change.

The blocks are drawn by WebGL in the browser (:class:`lib.widgets.view3d.View3D`, k3d): the
browser orbits, pans and zooms by itself, so an orbit sends no message to the kernel and the
576-block torus turns at the browser's frame rate; the kernel sends the geometry when the model
changes, the colours when a constraint or the selection changes, and the overlays (joints in
tension or compression, their resultants, −∇y, the tilted gravity) when the result or the
"forces"/"gradient" boxes change (``lib.views.scene3d``). The SVG export, and the PNG export
before the browser has sent a picture of the view, are the 2D scene of ``lib.views.masonry``
through ``lib.views.draw``.

Mouse and keys on the view (click it first so it has the keyboard):

- drag: orbit; right drag: pan; wheel: zoom (all in the browser); Zoom +/−/Fit buttons;
- click a block: select it and, unless "Click sets" is "inspect", toggle the chosen
  constraint on it (supports are ground and take none);
- Escape: clear the selection;
- Delete or Backspace: remove the selected block's constraint (the block stays: blocks are
  not edited here, only constrained);
- Ctrl+Z: undo the last Step/Optimize, or the last replacement of the document (Open, Examples,
  Send, New): the previous model comes back with the result it had.

A new document (Open, Examples, New) shows at once with no result ("analysing…") and starts
its analysis; a running analysis or optimization of the previous model is cancelled and its
result is never shown. Step and Optimize say why they stopped.
"""
from __future__ import annotations

import html
import pathlib
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Optional

import ipywidgets as W
import numpy as np
from ipycanvas import Canvas, hold_canvas

from lib.model import Assembly
from lib.solvers.masonry import AssemblyError, optimize
from lib.solvers.masonry.analysis import checked_shapes, prepare
from lib.solvers.masonry.generators import t_shape
from lib.solvers.masonry.make import MAKERS, make, still_generated
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.views.draw import draw_on_canvas, to_png, to_svg
from lib.views import scene3d as s3
from lib.views.masonry import (CONSTRAINT_COLOURS, CONSTRAINTS, GRADIENT_COLOUR, PIXELS, TILT_COLOUR, Analysed,
                               MasonryView, block_forces, describe_block, describe_holding_back, holding_back,
                               model_radius, plot_scene, plot_values, scene)
from lib.widgets.page import Page
from lib.widgets.view3d import View3D

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies"
MODES = ("inspect",) + CONSTRAINTS
CANVAS_W, CANVAS_H = 720, 480
PLOT_W, PLOT_H = 300, 170
NEW_MODEL_NAME = "new model"
INFO_STYLE = "font-size:13px;line-height:1.35"   # the widgets' 28 px lines would push the panel past 800 px


@dataclass(frozen=True)
class Version:
    """What Undo restores: a model with the result and plot it had."""

    assembly: Assembly
    analysis: object
    gradient: object
    iterations: tuple
    weight_before_kN: Optional[float] = None
    replaced: bool = False           # True: the document was replaced (Open, Examples, Send, New)


@dataclass(frozen=True)
class MasonryState:
    """The whole truth of the tab (see module docstring)."""

    assembly: Assembly
    prepared: tuple = field(default=None, compare=False, repr=False)   # prepare(assembly), reused by the analysis
    analysis: object = None          # AnalysisResult of ``assembly`` or None (running, cancelled, failed)
    gradient: object = None          # GradientResult of ``assembly`` or None
    running: str = ""                # "", "Analysis", "Step", "Optimize": a job for ``assembly`` runs
    live: tuple = ()                 # infeasibility of the steps accepted so far in a running Step/Optimize
    iterations: tuple = ()           # infeasibility per iteration of the reshaping so far (metric below)
    weight_before_kN: Optional[float] = None
    undo: tuple = ()                 # Versions, oldest first
    view: MasonryView = MasonryView()
    mode: str = "inspect"
    metric: str = "torque"
    gamma: float = 0.0
    max_iter: int = 10
    message: str = ""
    message_is_error: bool = False
    notice: str = ""                 # said with the analysis's verdict when it arrives (a dropped generator)


class MasonryPage(Page):
    title = "Masonry"
    document_types = ("assembly",)
    project_keys = ("assembly",)

    def __init__(self, app):
        super().__init__(app)
        self._lock = threading.RLock()
        self._rendering = False
        self._drawn = {}                 # part -> key of what it shows (render skips unchanged parts)
        self._token = 0                  # the current job; older jobs' results are discarded
        self._cancels: dict[int, threading.Event] = {}
        self._deferred: Optional[threading.Thread] = None
        self._overlays_key = None        # what the overlays shown were made from
        self._overlays = None            # scene3d.Overlays shown (rebuilt when the result or a box changes)
        self._fitted_for = None          # the state's model frame (MasonryView.camera) the 3D camera was fitted to

        # the WebGL view: built with the tab, which the shell builds when it is first shown (k3d's
        # 2.6 MB front end goes over the websocket then, not with the first page)
        self.view3d = View3D(CANVAS_W, CANVAS_H)
        self.view3d.widget.add_class("archistat-masonry-view3d")
        self.view3d.on_pick(self.guarded("Click")(lambda part: self._click_block(self._index_of(part.id))))
        self.view3d.on_key(self.guarded("Key")(self._on_key))

        def button(label, tip, fn, style=""):
            b = W.Button(description=label, tooltip=tip, button_style=style, layout=W.Layout(width="auto"))
            b.on_click(self.guarded(label)(lambda _b: fn()))
            return b

        self.zoom_in = button("Zoom +", "Zoom in (or use the wheel over the model)", lambda: self.view3d.zoom(1.25))
        self.zoom_out = button("Zoom −", "Zoom out", lambda: self.view3d.zoom(0.8))
        self.fit_button = button("Fit", "Show the whole model", self.view3d.reset_camera)
        self.png_button = button("PNG", "A picture of the 3D view as it is drawn now (the browser makes it)",
                                 self.request_png)
        self.png_link = W.HTML("")
        self.mode = W.ToggleButtons(options=MODES, value="inspect", description="Click sets",
                                    tooltips=["select a block and read its weight", "fix the block's vertices",
                                              "keep the block's thickness", "keep its face orientations",
                                              "keep its volume", "translate only"],
                                    style={"button_width": "86px"})
        self.show_forces = W.Checkbox(value=True, description="forces", indent=False, layout=W.Layout(width="90px"))
        self.show_gradient = W.Checkbox(value=True, description="gradient", indent=False,
                                        layout=W.Layout(width="90px"))
        self.gamma = W.FloatSlider(value=0.0, min=0.0, max=5.0, step=0.1, description="γ volume",
                                   continuous_update=False)
        self.max_iter = W.IntSlider(value=10, min=1, max=60, description="iterations", continuous_update=False)
        self.metric = W.Dropdown(options=[("torque (2012)", "torque"), ("tension (2009)", "tension")],
                                 value="torque", description="metric", layout=W.Layout(width="230px"))
        self.tilt_azimuth = W.BoundedFloatText(value=0.0, min=0.0, max=360.0, step=15.0, description="tilt toward °",
                                               tooltip="0 = +x, 90 = +y", style={"description_width": "90px"},
                                               layout=W.Layout(width="160px"))
        for w, name in ((self.mode, "mode"), (self.show_forces, "show_forces"), (self.show_gradient, "show_gradient"),
                        (self.gamma, "gamma"), (self.max_iter, "max_iter"), (self.metric, "metric")):
            w.observe(self.guarded("Setting")(lambda ch, name=name: self._on_widget(name, ch["new"])), names="value")
        self.analyse_button = button("Analyse", "Analyse the model again", self.analyse)
        self.step_button = button("Step", "One reshaping step along the gradient", lambda: self._reshape(1, "Step"))
        self.optimize_button = button("Optimize", "Reshape until it stands (or the iteration budget ends)",
                                      lambda: self._reshape(self.state.max_iter, "Optimize"), "primary")
        self.tilt_button = button("Tilt", "Lean gravity toward the azimuth until the model falls (tilting table)",
                                  self.tilt)
        self.undo_button = button("Undo", "Back to the previous version (Ctrl+Z on the view)", self.undo)
        self.clear_button = button("Clear constraints", "Remove every constraint", self._clear)
        self.message = W.HTML(layout=W.Layout(width="320px"))
        self.info = W.HTML(layout=W.Layout(width="320px"))
        self.legend = W.HTML(layout=W.Layout(width="320px"))
        self.plot = Canvas(width=PLOT_W, height=PLOT_H, layout=W.Layout(width=f"{PLOT_W}px", height=f"{PLOT_H}px"))
        self.plot.on_client_ready(self.guarded("Plot")(lambda: self._client_ready(self.plot, "plot")))
        # the Make panel: a generator and its parameters; sliders act on release (continuous_update
        # False) and every change starts an analysis that cancels the one before (see _start)
        self.make_choice = W.Dropdown(options=[("— choose a model to make —", "")] +
                                      [(m.label, m.name) for m in MAKERS.values()], value="",
                                      description="Make", layout=W.Layout(width="320px"))
        self.make_choice.observe(self.guarded("Make")(lambda ch: self._on_make_choice(ch["new"])), names="value")
        self.make_params = W.VBox([], layout=W.Layout(width="325px"))
        self.make_note = W.HTML(layout=W.Layout(width="320px"))
        self._param_widgets: dict = {}
        self._panel_for = None           # the Generator the parameter widgets show
        self.make_panel = W.VBox([self.make_choice, self.make_params, self.make_note],
                                 layout=W.Layout(width="330px", border="1px solid #e4e7ec", padding="2px"))
        side = W.VBox([self.make_panel, self.message, self.info, W.HTML("<b>Infeasibility per iteration</b>"),
                       self.plot, self.legend], layout=W.Layout(width="340px"))
        controls = W.VBox([self.mode,
                           W.HBox([self.analyse_button, self.step_button, self.optimize_button, self.undo_button,
                                   self.clear_button, self.show_forces, self.show_gradient]),
                           W.HBox([self.gamma, self.max_iter, self.metric, self.tilt_azimuth, self.tilt_button])])
        toolbar = W.HBox([self.zoom_in, self.zoom_out, self.fit_button, self.png_button, self.png_link,
                          W.HTML("<small style='color:#667085'>drag: orbit · right drag: pan · wheel: zoom · "
                                 "Esc: deselect · Delete: remove the block's constraint · Ctrl+Z: undo</small>")],
                         layout=W.Layout(align_items="center", width=f"{CANVAS_W}px", flex_flow="row wrap"))
        self.widget = W.VBox([controls, W.HBox([W.VBox([self.view3d.widget, toolbar]), side])])
        self.state = MasonryState(t_shape(bar_left_m=-2.0))
        self.set_document(self.state.assembly)

    # -- state ----------------------------------------------------------------------------------
    def _set(self, state: MasonryState) -> None:
        """Every change ends here: the new state, then the one render."""
        with self._lock:
            self.state = state
            self.render()

    def _say(self, state: MasonryState, text: str, error: bool = False) -> MasonryState:
        """``state`` with the tab's message, also sent to the shell's status line."""
        (self.error if error else self.status)(text)
        return replace(state, message=text, message_is_error=error)

    # -- document contract ------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        """Show ``doc`` at once with no result, check its blocks, then analyse it in the background.

        Blocks that are not sound (a face not planar or convex, no support) raise ``ValueError``
        and change nothing. The contacts are found by the background job (0.96 CPU-s of the
        576-block torus), so the kernel stays free for the next click; a model whose contacts
        say it cannot be analysed (a block touching nothing) is refused then, with the model
        before it put back and a message naming the block.
        """
        self._set_document(doc)

    def _set_document(self, doc, made: bool = False, note: str = "") -> None:
        """:meth:`set_document`; ``made``: ``doc`` comes from the Make panel's generator, whose
        models are sound by construction, so its contacts are found in the background with the
        analysis (the dome's take 1.2 s) instead of before the model is shown."""
        if not isinstance(doc, Assembly):
            raise ValueError("the Masonry tab opens assembly documents")
        if doc.generator is not None and not made and not still_generated(doc):
            # a saved model whose blocks were edited by hand: its parameters no longer make it
            note = (f"its blocks are not those of its {doc.generator.name} parameters (edited by hand?), "
                    "so the parameters were dropped")
            doc = replace(doc, generator=None)
        before = self.state
        ids = {b.id for b in doc.blocks if not b.support}
        try:
            view = replace(before.view, constraints=frozenset(c for c in before.view.constraints if c[0] in ids),
                           selection=None, tilt=()).fitted(doc)
        except (ValueError, TypeError):
            view = before.view
        name = doc.name or "the assembly"
        # replacing the document is one undoable step (issue 20 #5): the previous model, with
        # the result and plot it had, goes on the undo list; the page's own first model does not
        undo = before.undo
        if doc is not before.assembly:
            undo = undo + (Version(before.assembly, before.analysis, before.gradient, before.iterations,
                                   before.weight_before_kN, replaced=True),)
        state = MasonryState(doc, None, view=view, mode=before.mode, metric=before.metric, gamma=before.gamma,
                             max_iter=before.max_iter, running="Analysis", undo=undo,
                             message=f"Analysing {name} ({counted(len(ids), 'block')})…")
        if note:
            state = replace(state, message=f"{state.message[:-1]}; {note}", notice=note)
            self.status(f"{name}: {note}")
        if made:
            self._set(state)
            self._analyse()
            return
        try:
            checked_shapes(doc)
        except AssemblyError as exc:
            raise ValueError(str(exc)) from None
        # the contacts (0.96 CPU-s of the torus's 1.2) are found by the background job, so the
        # kernel answers the next click meanwhile (an example chosen while the torus opens)
        self._set(state)
        self._analyse()

    def document(self):
        return self.state.assembly

    def new_document(self):
        """A plain new model: the T of two blocks that stands, named as new (not as Fig. 3's example),
        made by the Make panel's T generator so its parameters are there to change."""
        return replace(make("t"), name=NEW_MODEL_NAME)

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def project_parts(self) -> dict:
        return {"assembly": self.state.assembly}

    def set_project_parts(self, parts: dict) -> None:
        if parts.get("assembly") is not None:
            self.set_document(parts["assembly"])

    def exports(self) -> list:
        """Extra Export entries: the assembly in every format ``lib.exchange`` takes for it (DXF)."""
        from lib.exchange import MIME, export, filename_for, formats_for
        a = self.state.assembly
        return [(fmt.upper(), filename_for(a, fmt), MIME[fmt], lambda fmt=fmt: export(a, fmt))
                for fmt in formats_for(a)]

    def svg(self):
        return to_svg(self._scene(), PIXELS, CANVAS_W, CANVAS_H)

    def png(self):
        """The 3D view as the browser last drew it (after PNG), else the 2D scene of the model."""
        shot = self.view3d.last_png
        if shot is not None and shot.startswith(b"\x89PNG\r\n\x1a\n"):
            return shot
        return to_png(self._scene(), PIXELS, CANVAS_W, CANVAS_H)

    def request_png(self) -> None:
        """Ask the browser for the 3D view's canvas as a PNG; a download link follows when it comes
        (the kernel cannot wait for it inside this click: the answer arrives on the same loop)."""
        self.png_link.value = ""
        self.view3d.request_png(self.guarded("PNG of the 3D view")(self._png_ready))
        self._set(self._say(self.state, "Asking the browser for a PNG of the 3D view…"))

    def _png_ready(self, data: bytes) -> None:
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            self._set(self._say(self.state, "The browser sent no PNG of the 3D view (is the view shown?)", error=True))
            return
        import base64
        import re
        name = re.sub(r"[^A-Za-z0-9]+", "_", self.state.assembly.name or "assembly").strip("_").lower() or "assembly"
        href = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        self.png_link.value = (f"<a class='archistat-masonry-png' download='{name}_3d.png' href='{href}' "
                               f"style='font-size:12px;margin:0 6px'>{name}_3d.png</a>")
        self._set(self._say(self.state, f"PNG of the 3D view ready ({len(data) / 1e3:.0f} kB): click "
                                        f"{name}_3d.png to download it (Export's PNG is this picture now)"))

    # -- jobs ---------------------------------------------------------------------------------------
    def _start(self, label, fn, on_done) -> None:
        """Run ``fn(progress, cancel)`` in the background; a newer job cancels this page's older ones.

        Our own older jobs get their cancel event set here (the solvers poll it, so they stop
        within a solve), and their results are dropped by token. A runner that still holds
        one of them is waited for in a helper thread (it ends promptly), so a new request is
        never refused.
        """
        with self._lock:
            self._token += 1
            token = self._token
            for t, ev in list(self._cancels.items()):
                if t < token:
                    ev.set()

        def work(progress, cancel):
            with self._lock:
                if token != self._token:
                    return None
                self._cancels[token] = cancel
            try:
                return fn(progress, cancel)
            finally:
                self._cancels.pop(token, None)

        def done(out):
            with self._lock:
                if out is None or token != self._token:
                    return
                on_done(out)

        runner = self._runner()
        # the shell's per-page runner cancels a running job for a newer one by itself (it counts
        # them in ``superseded``); a single runner that refuses while busy is waited for instead
        if runner is not None and getattr(runner, "busy", False) and not hasattr(runner, "superseded"):
            def later():
                deadline = time.monotonic() + 30.0
                while getattr(runner, "busy", False) and time.monotonic() < deadline and token == self._token:
                    time.sleep(0.02)
                if token == self._token:
                    self.run_in_background(work, done, label)
            self._deferred = threading.Thread(target=later, name="archistat-masonry-queue", daemon=True)
            self._deferred.start()
        else:
            self.run_in_background(work, done, label)

    def _runner(self):
        """This page's background runner in the shell (or the one runner of a simpler stand-in)."""
        runner_for = getattr(self.app, "runner_for", None)
        return runner_for(self) if runner_for is not None else getattr(self.app, "runner", None)

    def wait_idle(self, timeout_s: float = 120.0) -> None:
        """Block until no job of this page is queued or running (tests and scripts)."""
        deadline = time.monotonic() + timeout_s
        runner = self._runner()
        while time.monotonic() < deadline:
            if self._deferred is not None and self._deferred.is_alive():
                self._deferred.join(max(deadline - time.monotonic(), 0))
            elif runner is not None and getattr(runner, "busy", False):
                runner.wait(max(deadline - time.monotonic(), 0))
            else:
                return

    def analyse(self) -> None:
        """(Re)analyse the current model: forces, infeasibility, gradient, feasibility."""
        self._set(replace(self.state, analysis=None, gradient=None, running="Analysis",
                          message=f"Analysing {self.state.assembly.name or 'the assembly'}…", message_is_error=False))
        self._analyse()

    def _analyse(self) -> None:
        s = self.state
        a, metric, prepared = s.assembly, s.metric, s.prepared
        self._set(replace(s, running="Analysis"))

        token_holder = {}

        def first(res):               # worker thread: the verdict and forces, before the gradient
            with self._lock:
                st = self.state
                if token_holder.get("token") != self._token or st.assembly is not a or res.status != "optimal":
                    return
                self._set(replace(st, analysis=res, gradient=None,
                                  message=_analysis_sentence(a, res, metric) + "; computing the gradient…",
                                  message_is_error=False))

        def work(progress, cancel):
            token_holder["token"] = self._token
            try:
                if prepared is None:
                    progress(0.0, "finding the contact faces")
                    ready = prepare(a)
                    with self._lock:      # kept for Step/Optimize and the next Analyse
                        if self.state.assembly is a and self.state.prepared is None:
                            self.state = replace(self.state, prepared=ready)
                else:
                    ready = prepared
                return analyze_and_gradient(a, metric=metric, prepared=ready, progress=progress, cancel=cancel,
                                            on_result=first)
            except AssemblyError as exc:    # contacts found here say it cannot be analysed
                return exc

        def done(out):
            st = self.state
            if st.assembly is not a:
                return
            if isinstance(out, AssemblyError):
                self._refused(st, a, out)
                return
            res, grad = out
            if res.status == "cancelled":
                self._set(self._say(replace(st, running=""), "Analysis cancelled: the model has no result "
                                    "(press Analyse to run it again)"))
                return
            text = _analysis_sentence(a, res, metric) + (f"; {st.notice}" if st.notice else "")
            st = replace(st, analysis=res, gradient=grad, running="", notice="")
            self._set(self._say(st, text, error=res.status != "optimal"))

        self._start("Analysis", work, done)

    def _refused(self, st, a, exc) -> None:
        """A document whose contacts say it cannot be analysed (found in the background): the
        model before it comes back, not as an undo step, and the message says why."""
        v = st.undo[-1] if st.undo and st.undo[-1].replaced else None
        if v is None:
            self._set(self._say(replace(st, running=""), f"{a.name or 'The model'} cannot be analysed: {exc}",
                                error=True))
            return
        back = replace(st, assembly=v.assembly, prepared=None, analysis=v.analysis, gradient=v.gradient,
                       iterations=v.iterations, undo=st.undo[:-1], running="", live=(),
                       weight_before_kN=v.weight_before_kN, view=replace(st.view, selection=None, tilt=()).fitted(
                           v.assembly))
        self._set(self._say(back, f"{a.name or 'The model'} was not opened: {exc}; "
                                  f"{v.assembly.name or 'the previous model'} is back", error=True))
        self.changed()
        if v.analysis is None:
            self._analyse()

    def _reshape(self, iterations: int, label: str) -> None:
        s = self.state
        a, cons, gamma, metric = s.assembly, s.view.groups(), s.gamma, s.metric
        token_holder = {}

        def live(_it, y):            # worker thread: the plot follows every accepted step
            with self._lock:
                if token_holder.get("token") == self._token and self.state.assembly is a:
                    self._set(replace(self.state, live=self.state.live + (float(y),)))

        def work(progress, cancel):
            token_holder["token"] = self._token
            return optimize(a, fix=cons["fix"], thickness=cons["thickness"], orientation=cons["orientation"],
                            volume=cons["volume"], rigid=cons["rigid"], gamma=gamma, max_iter=iterations,
                            time_limit_s=60.0, metric=metric, progress=progress, cancel=cancel, on_iteration=live)

        def done(r):
            st = self.state
            if st.assembly is not a:
                return
            st = replace(st, running="", live=())
            if r.iterations == 0:
                text = (f"{label}: the model already stands; nothing to reshape" if r.status == "feasible"
                        else f"{label} stopped before the first step: {r.reason}")
                if st.analysis is None and r.analysis is not None:   # its analysis was cancelled for this run
                    st = replace(st, analysis=r.analysis, gradient=r.gradient)
                self._set(self._say(st, text, error=r.status not in ("feasible", "cancelled")))
                if self.state.analysis is None:
                    self._analyse()
                return
            before = st.analysis.value(metric) if st.analysis is not None else r.history[0]
            base = st.iterations or (before,)
            version = Version(st.assembly, st.analysis, st.gradient, st.iterations, st.weight_before_kN)
            text = _reshape_sentence(label, r, iterations)
            result = r.assembly
            if result.generator is not None:
                # the reshaped blocks are no longer what the parameters make: say so, drop them
                text += (f". The reshaped blocks no longer follow the {MAKERS[result.generator.name].label} "
                         "parameters, which were dropped (Undo brings them back)"
                         if result.generator.name in MAKERS else "")
                result = replace(result, generator=None)
            st = replace(st, view=replace(st.view, tilt=()), assembly=result, prepared=None, analysis=r.analysis, gradient=r.gradient,
                         iterations=base + tuple(r.history[1:]), undo=st.undo + (version,),
                         weight_before_kN=st.weight_before_kN if st.weight_before_kN is not None
                         else r.weight_before_kN)
            self._set(self._say(st, text))
            self.changed()
            if r.analysis is None:       # cancelled: the best model so far still needs its analysis
                self._analyse()          # (its contacts are found in the background job)

        self._set(replace(s, running=label, live=(), message=f"{label}: reshaping along the gradient…",
                          message_is_error=False))
        self._start(label, work, done)

    def tilt(self) -> None:
        """The tilting table: lean gravity toward the azimuth until the model falls (background job)."""
        from lib.solvers.masonry.tilt import TiltCancelled, critical_tilt
        s = self.state
        if s.running:
            self._set(self._say(s, f"Tilt: wait until the {s.running.lower()} ends (or it would be cancelled)"))
            return
        a, azimuth = s.assembly, float(self.tilt_azimuth.value)

        def work(progress, cancel):
            try:
                return critical_tilt(a, azimuth, 0.05, cancel=cancel, progress=progress)
            except (AssemblyError, TiltCancelled) as exc:
                return exc

        def done(out):
            st = self.state
            if st.assembly is not a:
                return
            st = replace(st, running="")
            if isinstance(out, Exception):
                text = "Tilt cancelled" if not str(out) else f"Tilt: {out}"
                self._set(self._say(st, text, error=bool(str(out))))
                return
            self._set(self._say(replace(st, view=replace(st.view, tilt=(out["azimuth_deg"], out["critical_tilt_deg"],
                                                                          tuple(out["blocks"])))),
                                tilt_sentence(a, out)))

        self._set(replace(s, running="Tilt", message=f"Tilt: leaning gravity toward {azimuth:g}°…",
                          message_is_error=False))
        self._start("Tilt", work, done)

    def undo(self) -> None:
        s = self.state
        if not s.undo:
            self._set(self._say(s, "Nothing to undo"))
            return
        v = s.undo[-1]
        self._cancel_jobs()
        view = replace(s.view, selection=None, tilt=())
        if v.replaced:                   # another model comes back: shown whole, as when it was opened
            try:
                view = view.fitted(v.assembly)
            except (ValueError, TypeError):
                pass
        st = replace(s, assembly=v.assembly, prepared=None, analysis=v.analysis, gradient=v.gradient,
                     iterations=v.iterations, undo=s.undo[:-1], running="", live=(),
                     weight_before_kN=v.weight_before_kN, view=view)
        text = (f"Undo: back to {v.assembly.name or 'the previous assembly'}" if v.replaced
                else "Undo: back to the previous version")
        self._set(self._say(st, text))
        self.changed()
        if v.analysis is None:
            self._analyse()

    def _cancel_jobs(self) -> None:
        with self._lock:
            self._token += 1
            for ev in self._cancels.values():
                ev.set()

    def _clear(self) -> None:
        self._set(self._say(replace(self.state, view=replace(self.state.view, constraints=frozenset())),
                            "Constraints cleared"))

    # -- the Make panel -------------------------------------------------------------------------------
    def make_model(self, name: str, params: dict | None = None) -> None:
        """Make generator ``name``'s model from ``params`` and show it, analysed in the background.

        Bad parameters leave the document as it was and say why. The model replaces the document
        as one undoable step, like Open.
        """
        try:
            doc = make(name, params)
        except ValueError as exc:
            self._set(self._say(self.state, f"Make: {exc}; the model was not changed", error=True))
            return
        self._set_document(doc, made=True)
        self.changed()

    def _on_make_choice(self, name) -> None:
        if self._rendering or not name:
            return
        gen = self.state.assembly.generator
        if gen is not None and gen.name == name:
            return
        self.make_model(name)

    def _on_param(self, key, value) -> None:
        if self._rendering:
            return
        gen = self.state.assembly.generator
        name = gen.name if gen is not None else self.make_choice.value
        if not name:
            return
        params = {k: w.value for k, w in self._param_widgets.items()}   # what the panel shows
        params[key] = value
        self.make_model(name, params)

    def _param_widget(self, p):
        style = {"description_width": "120px"}
        lay = W.Layout(width="320px")
        if p.kind == "choice":
            w = W.Dropdown(options=list(p.choices), value=p.default, description=p.label, style=style, layout=lay)
        elif p.kind == "int":
            w = W.IntSlider(value=p.default, min=int(p.min), max=int(p.max), step=int(p.step), description=p.label,
                            continuous_update=False, style=style, layout=lay)
        else:
            digits = max(0, -int(np.floor(np.log10(p.step)))) if p.step < 1 else 1
            w = W.FloatSlider(value=p.default, min=p.min, max=p.max, step=p.step, description=p.label,
                              continuous_update=False, readout_format=f".{digits}f", style=style, layout=lay)
        if p.unit:
            w.description = f"{p.label} ({p.unit})"
        w.observe(self.guarded("Make")(lambda ch, key=p.key: self._on_param(key, ch["new"])), names="value")
        return w

    def _render_make(self, s: MasonryState) -> None:
        """The Make panel shows the document's generator and parameters (after Undo and Open too)."""
        gen = s.assembly.generator
        if gen is None:
            self.make_note.value = ("<small style='color:#667085;line-height:1.3'>Choose a model to make it from "
                                    "parameters; "
                                    "it is drawn and analysed as they change.</small>"
                                    if not self._param_widgets else
                                    "<small style='color:#667085;line-height:1.3'>This model has no parameters: it "
                                    "was opened, "
                                    "reshaped or edited. Move a slider to make a new one.</small>")
            return
        maker = MAKERS.get(gen.name)
        if maker is None:
            self.make_note.value = f"<small>Made by an unknown generator {html.escape(gen.name)!r}</small>"
            return
        if self._panel_for is None or self._panel_for.name != gen.name:
            self._param_widgets = {p.key: self._param_widget(p) for p in maker.params}
            self.make_params.children = tuple(self._param_widgets.values())
        values = gen.as_dict()
        self.make_choice.value = gen.name
        for key, w in self._param_widgets.items():
            if key in values and w.value != values[key]:
                w.value = values[key]
        self._panel_for = gen
        if "pointedness" in self._param_widgets:     # only a pointed arch has a pointedness
            self._param_widgets["pointedness"].disabled = values.get("shape") != "pointed"
        self.make_note.value = ("<small style='color:#667085;line-height:1.3'>Saved with the model; Step or "
                                "Optimize drops them.</small>")

    # -- widget edits -------------------------------------------------------------------------------
    def _on_widget(self, name, value) -> None:
        if self._rendering:
            return
        s = self.state
        if name in ("show_forces", "show_gradient"):
            self._set(replace(s, view=replace(s.view, **{name: bool(value)})))
        elif name == "metric":
            if value == s.metric:
                return
            self._set(self._say(replace(s, metric=value, iterations=(), live=(), analysis=None, gradient=None),
                                f"Metric: {value}; the plot starts again, analysing…"))
            self._analyse()
        else:
            self._set(replace(s, **{name: value}))

    # -- input from the 3D view -------------------------------------------------------------------
    def _index_of(self, block_id) -> Optional[int]:
        """Index of the block ``block_id`` in the document, None if it has none (a stale pick)."""
        return next((k for k, b in enumerate(self.state.assembly.blocks) if b.id == block_id), None)

    def _on_key(self, key, shift=False, ctrl=False, meta=False) -> bool:
        s = self.state
        if key == "Escape":
            self._set(replace(s, view=replace(s.view, selection=None)))
            return True
        if key in ("Delete", "Backspace"):
            bid = s.view.selection
            if bid is None:
                self._set(self._say(s, "Select a block first (click it), then Delete removes its constraint"))
            elif s.view.constraint_of(bid) is None:
                self._set(self._say(s, f"Block {bid} has no constraint to remove"))
            else:
                kind = s.view.constraint_of(bid)
                self._set(self._say(replace(s, view=s.view.with_constraint(bid, None)),
                                    f"Block {bid}: {kind} constraint removed"))
            return True
        if (ctrl or meta) and key.lower() == "z" and not shift:
            self.undo()
            return True
        return False

    def _click_block(self, k: Optional[int]) -> None:
        """A click on block ``k`` (its index; None: nothing): select it and apply the mode to it."""
        s = self.state
        if k is None:
            self._set(replace(s, view=replace(s.view, selection=None)))
            return
        blk = s.assembly.blocks[k]
        view = replace(s.view, selection=blk.id)
        if s.mode == "inspect" or blk.support:
            extra = " (support: ground, takes no constraint)" if blk.support and s.mode != "inspect" else ""
            self._set(self._say(replace(s, view=view), _block_sentence(s, k) + extra))
            return
        if view.constraint_of(blk.id) == s.mode:
            view, text = view.with_constraint(blk.id, None), f"Block {blk.id}: {s.mode} constraint removed"
        else:
            view, text = view.with_constraint(blk.id, s.mode), f"Block {blk.id}: {s.mode} constraint set"
        self._set(self._say(replace(s, view=view), text))

    # -- render -------------------------------------------------------------------------------------
    def _scene(self, state=None):
        s = state or self.state
        return scene(s.assembly, Analysed(s.analysis, s.gradient), s.view)

    def render(self) -> None:
        """Set every widget from ``self.state`` (parts whose inputs did not change are skipped)."""
        s = self.state
        self._rendering = True
        try:
            self.mode.value = s.mode
            self.show_forces.value = s.view.show_forces
            self.show_gradient.value = s.view.show_gradient
            self.gamma.value = s.gamma
            self.max_iter.value = s.max_iter
            self.metric.value = s.metric
            self._render_make(s)
        finally:
            self._rendering = False
        self.undo_button.disabled = not s.undo
        colour = "#b42318" if s.message_is_error else "#1d2939"
        self.message.value = (f"<div class='archistat-masonry-message' style='color:{colour};{INFO_STYLE}'>"
                              f"{html.escape(s.message)}</div>" if s.message else "")
        self.info.value = _info_html(s)
        self.legend.value = _legend(s.view)
        if s.live:      # a Step/Optimize is running: its accepted steps so far, after the start
            ok = s.analysis is not None and s.analysis.status == "optimal"
            values = (s.iterations or ((s.analysis.value(s.metric),) if ok else ())) + s.live
        else:
            values = plot_values(s.iterations, s.analysis, s.metric)
        self._draw("plot", self.plot, values, lambda: plot_scene(values, PLOT_W, PLOT_H))
        self._render_3d(s)

    def _render_3d(self, s: MasonryState) -> None:
        """The blocks in the WebGL view: colours (constraints) and the selection on every render,
        which the view sends only when they changed; the overlays rebuilt only when the result,
        the tilt or a "forces"/"gradient" box changed; the camera fitted when the model frame of
        the state is new (a document opened, made or brought back), kept through a reshaping."""
        key = (s.assembly, s.analysis, s.gradient, s.view.show_forces, s.view.show_gradient, s.view.tilt)
        if self._overlays is None or any(a is not b for a, b in zip(key[:3], self._overlays_key[:3])) \
                or key[3:] != self._overlays_key[3:]:
            self._overlays = tilt_overlays(s.assembly, s.view.tilt, s3.assembly_overlays(
                s.assembly, s.analysis, s.gradient, None, s.view.show_forces, s.view.show_gradient))
            self._overlays_key = key
        fit = self._fitted_for is not s.view.camera
        self.view3d.show_assembly(s.assembly, s3.block_colours(s.assembly, s.view.constraints), self._overlays,
                                  selection=s.view.selection, fit=fit)
        if fit:
            self.view3d.reset_camera()
            self._fitted_for = s.view.camera

    def _draw(self, part, canvas, key, prims_fn, force=False) -> None:
        if not force and self._drawn.get(part) == key:
            return
        prims = prims_fn()
        with hold_canvas():
            canvas.clear()
            draw_on_canvas(canvas, PIXELS, prims)
        self._drawn[part] = key

    def _client_ready(self, canvas, part) -> None:
        # a browser (re)connected: the plot's canvas is blank and ipycanvas's shared manager must
        # re-send the canvas switch (FACTS.md, Voila)
        canvas._canvas_manager._current_canvas = None
        with self._lock:
            self._drawn.pop(part, None)
            self.render()


def tilt_overlays(assembly, tilt: tuple, overlays: s3.Overlays) -> s3.Overlays:
    """``overlays`` with a tilt result drawn as the 2D view draws it: gravity leaning by the angle
    toward the azimuth (an arrow 0.6 of the model's radius long, ending at its centre, so that
    the camera fitted to the blocks shows it) and the edges of the blocks that move first, in the
    tilt's orange.

    Parameters
    ----------
    assembly : lib.model.Assembly
    tilt : tuple
        ``(azimuth_deg, tilt_deg, ids of the blocks moving first)`` (``MasonryView.tilt``), or
        ``()`` for none.
    overlays : scene3d.Overlays

    Returns
    -------
    scene3d.Overlays
        ``overlays`` itself when there is no tilt.
    """
    if not tilt:
        return overlays
    azimuth_deg, tilt_deg, moving = tilt
    centre, radius = model_radius(assembly)
    th, ph = np.radians(tilt_deg), np.radians(azimuth_deg)
    g = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), -np.cos(th)])
    start = np.asarray(centre, float) - 0.6 * radius * g
    colour = s3.rgb_int(TILT_COLOUR)
    gravity = s3.Arrows("gravity", start[None, :].astype(np.float32),
                        (0.6 * radius * g)[None, :].astype(np.float32), colour)
    lines = overlays.lines
    ids = [i for i in moving if any(b.id == i for b in assembly.blocks)]
    if ids:
        lines = lines + (s3.Lines("tilt", s3.block_edges(assembly, ids), colour, 2.5),)
    return s3.Overlays(overlays.interfaces, overlays.arrows + (gravity,), lines)


# -- text of the side panel -------------------------------------------------------------------------
def counted(n: int, word: str) -> str:
    """``n`` and the noun in the number it takes: "1 block", "2 blocks", "0 supports"."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _analysis_sentence(a, r, metric):
    name = a.name or "the assembly"
    if r.status != "optimal":
        return f"{name}: the equilibrium QP did not solve ({r.status}); no forces to show"
    y = r.value(metric)
    if r.feasibility_status != "optimal":
        verdict = f"feasibility undecided (the tension LP ended with {r.feasibility_status})"
    else:
        verdict = "stands" if r.feasible else "does not stand"
    return f"{name}: {verdict}, infeasibility y = {y:.4g} (analysed in {r.seconds:.2f} s)"


def tilt_sentence(a, r) -> str:
    """ "T leans 18.4° toward 0° (0.33 g) before stem topples" from a tilt result."""
    name = a.name or "The assembly"
    if r["mode"] == "none":
        return f"{name} stands however far gravity leans toward {r['azimuth_deg']:g}° (up to 89°)"
    blocks = r["blocks"]
    many = len(blocks) != 1
    verb = {"sliding": "slide" if many else "slides", "toppling": "topple" if many else "topples",
            "mixed": "slide and topple" if many else "slides and topples"}[r["mode"]]
    shown = ", ".join(blocks[:6]) + (f" and {len(blocks) - 6} more" if len(blocks) > 6 else "")
    return (f"{name} leans {r['critical_tilt_deg']:.1f}° toward {r['azimuth_deg']:g}° "
            f"({r['critical_acceleration_g']:.2f} g) before {shown or 'it'} {verb}")


def _reshape_sentence(label, r, budget):
    text = _reshape_stop_sentence(label, r, budget)
    # the steps' y counts the input's contacts; the model kept is judged on its own (issue 20 #9)
    return f"{text}. Note: {r.note}" if getattr(r, "note", "") else text


def _reshape_stop_sentence(label, r, budget):
    if r.status == "feasible":
        return (f"{label}: the model stands after {counted(r.iterations, 'iteration')} "
                f"(weight {r.weight_before_kN:.4g} → {r.weight_after_kN:.4g} kN)")
    y = f"; infeasibility {r.history[0]:.3g} → {r.history[-1]:.3g}" if len(r.history) > 1 else ""
    if r.status in ("converged", "contacts_changed"):   # the reason gives the numbers already
        y = ""
    if r.status == "max_iter":
        return f"{label}: {r.iterations} of {counted(budget, 'iteration')} done, the model does not stand yet{y}"
    return f"{label} stopped after {r.iterations} of {counted(budget, 'iteration')}: {r.reason}{y}"


def _block_sentence(s, k):
    blk = s.assembly.blocks[k]
    text = f"Block {blk.id}{' (support)' if blk.support else ''}"
    if s.analysis is not None and s.analysis.blocks:
        b = s.analysis.blocks[k]
        text += f": {b.volume_m3:.3g} m³, {b.weight_kN:.3g} kN"
    kind = s.view.constraint_of(blk.id)
    return text + (f", {kind} constraint" if kind else "")


def _info_html(s: MasonryState) -> str:
    a, r = s.assembly, s.analysis
    name = html.escape(a.name or "assembly")
    head = (f"<b>{name}</b>: {counted(sum(not b.support for b in a.blocks), 'block')} on "
            f"{counted(sum(b.support for b in a.blocks), 'support')}")
    if r is None:
        state = {"Analysis": "analysing…", "Step": "reshaping…", "Optimize": "reshaping…"}.get(s.running, "no result")
        if s.live:
            state += f" iteration {len(s.live)}: y = {s.live[-1]:.4g}"
        return f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}<br><i>{state}</i></div>"
    if r.status != "optimal":
        return (f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}<br>the equilibrium QP did not "
                f"solve ({r.status})</div>")
    if r.feasibility_status != "optimal":
        verdict = f"<span style='color:#b54708'>undecided ({html.escape(r.feasibility_status)})</span>"
    elif r.feasible:
        verdict = "<span style='color:#1e8449'>stands</span>"
    else:
        verdict = "<span style='color:#c0392b'>does not stand</span>"
    weight = sum(b.weight_kN for b in r.blocks if not b.support)
    before = f"<br>weight before reshaping: {s.weight_before_kN:.4g} kN" if s.weight_before_kN is not None else ""
    least = "—" if r.least_tension_kN is None else f"{r.least_tension_kN:.3g}"
    metric = "y (torque, Eq. 6)" if s.metric == "torque" else "tension energy (2009)"
    running = ""
    if s.running and s.live:
        running = f"<br><i>{s.running.lower()} running… iteration {len(s.live)}: y = {s.live[-1]:.4g}</i>"
    elif s.running:
        running = f"<br><i>{s.running.lower()} running…</i>"
    held = describe_holding_back(holding_back(r, a.friction, most=4)) if r.feasibility_status == "optimal" else ""
    held = f"<br><span class='archistat-masonry-held' style='color:#c0392b'>{html.escape(held)}</span>" if held else ""
    # what the student asked about first (the verdict, what holds it back, the clicked block),
    # then the numbers, so the answer stays within 800 px
    return (f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}: {verdict}{held}{_selected_html(s)}"
            f"infeasibility {metric} = <b class='archistat-masonry-y'>{r.value(s.metric):.4g}</b><br>"
            f"max tension: {r.max_tension_kN:.3g} kN · least tension (LP): {least} kN<br>"
            f"weight now: {weight:.4g} kN{before}<br>{len(r.interfaces)} contact faces, analysed in "
            f"{r.seconds:.2f} s{running}</div>")


def _selected_html(s: MasonryState) -> str:
    """The selected block's joints: the force each carries and where it would need tension."""
    bid, r = s.view.selection, s.analysis
    if bid is None or r is None or r.status != "optimal":
        return "<br>"
    try:
        bf = block_forces(r, bid, s.assembly.friction)
    except KeyError:
        return "<br>"
    lines = describe_block(bf)
    if any(bid in (c.start.block, c.end.block) for c in s.assembly.cables):
        # the analysis reports cable forces as a whole, not per cable: what the joints leave is theirs
        lines[-1] = f"its cables carry the rest: {float(np.linalg.norm(bf.residual_kN)):.3g} kN"
    rows = "".join(f"<li>{html.escape(x)}</li>" for x in lines[1:])
    return (f"<div class='archistat-masonry-joints' style='font-size:12px;margin-top:4px'>"
            f"<b>{html.escape(lines[0])}</b><ul style='margin:2px 0 2px 14px;padding:0'>{rows}</ul></div>")


def _legend(view: MasonryView) -> str:
    items = "".join(f"<span style='background:{c};display:inline-block;width:10px;height:10px'></span> {k} "
                    for k, c in CONSTRAINT_COLOURS.items())
    forces = ("<span style='color:#285ae6'>■</span> joint in tension &nbsp;"
              "<span style='color:#28aa46'>■</span> in compression &nbsp;➜ joint resultant<br>"
              if view.show_forces else "")
    grad = (f"<span style='color:{GRADIENT_COLOUR}'>➜</span> how to move vertices to stand better (−∇y)"
            if view.show_gradient else "")
    return f"<div style='font-size:12px'>{items}<br>{forces}{grad}</div>"
