"""Masonry tab: a 3D block viewer with forces, gradients, constraints and reshaping.

Wiring only, on the page base (:mod:`lib.widgets.page`). The page holds one immutable
:class:`lib.views.masonry.MasonryState` (the assembly, its analysis and gradient, the plotted
iterations, the run it waits for, the settings and the tab's message); ``commit`` is the one way
it changes and :meth:`MasonryPage.render` sets every widget from it after every change. Undo and
Redo are the base's ``history`` and ``future``: a new model (Open, Examples, Send, New, Make) and
a Step or Optimize result are undo steps; what a click sets, the boxes and the other settings are
not, and Undo keeps them (:func:`lib.views.masonry.restored`). The settings come back after a
reload through ``view_settings``. What the state becomes on a click, a key or a new document,
and every sentence the tab says, are the pure functions of :mod:`lib.views.masonry`.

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
  Send, New, Make): the previous model comes back with the result it had; Ctrl+Shift+Z or
  Ctrl+Y: redo.

A new document shows at once with no result ("analysing…") and starts its analysis; the base's
job runner cancels a running analysis or optimization of the previous model, and its result is
never shown. Step and Optimize say why they stopped.
"""
from __future__ import annotations

import base64
import pathlib
import re
import threading
from dataclasses import replace
from typing import Optional

import ipywidgets as W
import numpy as np
from ipycanvas import Canvas, hold_canvas

from lib.model import Assembly
from lib.solvers.masonry import AssemblyError, optimize
from lib.solvers.masonry.analysis import checked_shapes, prepare
from lib.solvers.masonry.generators import t_shape
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.solvers.masonry.make import MAKERS, make, still_generated
from lib.views import masonry as V
from lib.views import scene3d as s3
from lib.views.draw import draw_on_canvas, to_png, to_svg
from lib.views.masonry import PIXELS, TILT_COLOUR, Analysed, MasonryState
from lib.widgets.page import Page
from lib.widgets.view3d import View3D

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "assemblies"
MODES = V.MODES
CANVAS_W, CANVAS_H = 720, 480
PLOT_W, PLOT_H = 300, 170
NEW_MODEL_NAME = "new model"
NOTE = "<small style='color:#667085;line-height:1.3'>{}</small>"


class MasonryPage(Page):
    """Masonry tab for ``Assembly`` documents (Whiting et al. 2009, 2012)."""

    title = "Masonry"
    document_types = ("assembly",)
    project_keys = ("assembly",)

    def __init__(self, app):
        super().__init__(app, MasonryState(t_shape(bar_left_m=-2.0)))
        # commits come from the kernel's thread and from the jobs' (a verdict before its gradient,
        # a Step's accepted steps): one at a time, and a job's edit applies to the state it finds
        self._lock = threading.RLock()
        self._jobs = 0                   # the last job number a state was stamped with
        self._unsaid_change = None       # a document change said to the shell after the commit's lock
        self._drawn = {}                 # part -> key of what it shows (render skips unchanged parts)
        self._overlays_key = None        # what the overlays shown were made from
        self._overlays = None            # scene3d.Overlays shown (rebuilt when the result or a box changes)
        self._fitted_for = None          # the state's model frame (MasonryView.camera) the 3D camera was fitted to
        self._png_shown = None           # the picture the PNG link holds
        self._param_widgets: dict = {}   # the Make panel's parameter widgets, of generator _panel_for
        self._panel_for = None

        # the WebGL view: built with the tab, which the shell builds when it is first shown (k3d's
        # 2.6 MB front end goes over the websocket then, not with the first page)
        self.view3d = View3D(CANVAS_W, CANVAS_H)
        self.view3d.widget.add_class("archistat-masonry-view3d")
        self.view3d.on_pick(self.guard("Click")(lambda part: self.click_block(part.id)))
        self.view3d.on_key(self.guard("Key")(self._on_key))
        # the browser sends its camera once an orbit, a pan or a wheel zoom ends (and Zoom/Fit set
        # it): kept in the state, so a reload shows the model as it was left
        self.bind(self.view3d.plot, self.set_camera, "Camera", names="camera")

        def button(label, tip, fn, style=""):
            b = W.Button(description=label, tooltip=tip, button_style=style, layout=W.Layout(width="auto"))
            b.on_click(self.guard(label)(lambda _b: fn()))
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
        self.bind(self.mode, lambda v: self._set(mode=v), "Click sets")
        self.bind(self.show_forces, lambda v: self._set(view=replace(self.state.view, show_forces=bool(v))), "Forces")
        self.bind(self.show_gradient, lambda v: self._set(view=replace(self.state.view, show_gradient=bool(v))),
                  "Gradient")
        self.bind(self.gamma, lambda v: self._set(gamma=float(v)), "γ volume")
        self.bind(self.max_iter, lambda v: self._set(max_iter=int(v)), "Iterations")
        self.bind(self.tilt_azimuth, lambda v: self._set(tilt_azimuth_deg=float(v)), "Tilt azimuth")
        self.bind(self.metric, self.set_metric, "Metric")
        self.analyse_button = button("Analyse", "Analyse the model again", self.analyse)
        self.step_button = button("Step", "One reshaping step along the gradient", lambda: self.reshape(1, "Step"))
        self.optimize_button = button("Optimize", "Reshape until it stands (or the iteration budget ends)",
                                      lambda: self.reshape(self.state.max_iter, "Optimize"), "primary")
        self.tilt_button = button("Tilt", "Lean gravity toward the azimuth until the model falls (tilting table)",
                                  self.tilt)
        self.undo_button = button("Undo", "Back to the previous version (Ctrl+Z on the view)", self.undo)
        # Redo in view, beside Undo (Ctrl+Y alone was a key a person had to know of)
        self.redo_button = button("Redo", "Forward to the version undone (Ctrl+Y on the view)", self.redo)
        self.clear_button = button("Clear constraints", "Remove every constraint", self.clear_constraints)
        self.message = W.HTML(layout=W.Layout(width="320px"))
        self.info = W.HTML(layout=W.Layout(width="320px"))
        self.legend = W.HTML(layout=W.Layout(width="320px"))
        self.plot = Canvas(width=PLOT_W, height=PLOT_H, layout=W.Layout(width=f"{PLOT_W}px", height=f"{PLOT_H}px"))
        self.plot.on_client_ready(self.guard("Plot")(self._client_ready))
        # the Make panel: a generator and its parameters; sliders act on release (continuous_update
        # False) and every change makes a model whose analysis cancels the one before
        self.make_choice = W.Dropdown(options=[("— choose a model to make —", "")] +
                                      [(m.label, m.name) for m in MAKERS.values()], value="",
                                      description="Make", layout=W.Layout(width="320px"))
        self.bind(self.make_choice, self.choose_maker, "Make")
        self.make_params = W.VBox([], layout=W.Layout(width="325px"))
        self.make_note = W.HTML(layout=W.Layout(width="320px"))
        self.make_panel = W.VBox([self.make_choice, self.make_params, self.make_note],
                                 layout=W.Layout(width="330px", border="1px solid #e4e7ec", padding="2px"))
        side = W.VBox([self.make_panel, self.message, self.info, W.HTML("<b>Infeasibility per iteration</b>"),
                       self.plot, self.legend], layout=W.Layout(width="340px"))
        controls = W.VBox([self.mode,
                           W.HBox([self.analyse_button, self.step_button, self.optimize_button, self.undo_button,
                                   self.redo_button, self.clear_button, self.show_forces, self.show_gradient]),
                           W.HBox([self.gamma, self.max_iter, self.metric, self.tilt_azimuth, self.tilt_button])])
        toolbar = W.HBox([self.zoom_in, self.zoom_out, self.fit_button, self.png_button, self.png_link,
                          W.HTML("<small style='color:#667085'>drag: orbit · right drag: pan · wheel: zoom · "
                                 "Esc: deselect · Delete: remove the block's constraint · Ctrl+Z: undo</small>")],
                         layout=W.Layout(align_items="center", width=f"{CANVAS_W}px", flex_flow="row wrap"))
        self.widget = W.VBox([controls, W.HBox([W.VBox([self.view3d.widget, toolbar]), side])])
        self.set_document(self.state.assembly)     # the page's own first model: no undo step

    # -- the base's commit, with what Masonry counts as an undo step ----------------------------------
    def commit(self, edit, *args, **kwargs) -> None:
        """The base's commit, one at a time (jobs commit from their threads); the shell hears of
        a new document after the lock (an exercise's check may undo, which may start a job)."""
        with self._lock:
            outer = self._unsaid_change is None
            if outer:
                self._unsaid_change = False
            try:
                super().commit(edit, *args, **kwargs)
            finally:
                said, self._unsaid_change = self._unsaid_change, (None if outer else self._unsaid_change)
        if outer and said:
            super().changed()

    def changed(self) -> None:
        if self._unsaid_change is not None:       # inside commit: said once it is done
            self._unsaid_change = True
        else:
            super().changed()

    def is_undo_step(self, old: MasonryState, new: MasonryState) -> bool:
        """Another model: a new document, or a Step or Optimize result (not a setting, a click,
        a result of the same model)."""
        return new.assembly is not old.assembly

    def is_document_change(self, old: MasonryState, new: MasonryState) -> bool:
        """The assembly changed: the shell autosaves."""
        return new.assembly is not old.assembly

    def noted(self, state: MasonryState, level: str, message: str) -> MasonryState:
        return replace(state, message=message, message_is_error=level == "error")

    def restored(self, past: MasonryState, current: MasonryState) -> MasonryState:
        return V.restored(past, current)

    def undo(self) -> None:
        """Back one step of the base's history, saying which model came back; a model that came
        back without a result (its analysis was running) is analysed again."""
        self._go(self.history, self.future, "Undo", "back to")

    def redo(self) -> None:
        """Forward one step undone."""
        self._go(self.future, self.history, "Redo", "forward to")

    def _go(self, source: list, target: list, word: str, way: str) -> None:
        if not source:
            self.commit(self.state, f"Nothing to {word.lower()}")
            return
        self.drop_jobs()
        with self._lock:
            current = self.state
            past = source.pop()
            target.append(current)
        back = self.restored(past, current)
        text = (f"{word}: {way} {past.assembly.name or 'the previous assembly'}" if V.is_another_model(past, current)
                else f"{word}: {way} the {'previous' if word == 'Undo' else 'next'} version")
        if back.analysis is None:
            self._analyse(back, text, undoable=False)
        else:
            self.commit(back, text, undoable=False)

    def _set(self, **changes) -> None:
        """A setting changed (not an undo step, not a document change)."""
        self.commit(replace(self.state, **changes), undoable=False)

    # -- document contract ------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        """Show ``doc`` at once with no result, check its blocks, then analyse it in the background.

        Blocks that are not sound (a face not planar or convex, no support) raise ``ValueError``
        and change nothing. The contacts are found by the background job (0.96 CPU-s of the
        576-block torus), so the kernel stays free for the next click; a model whose contacts
        say it cannot be analysed (a block touching nothing) is refused then, with the model
        before it put back and a message naming the block.
        """
        self._open(doc)

    def _open(self, doc, made: bool = False) -> None:
        """:meth:`set_document`; ``made``: ``doc`` comes from the Make panel's generator, whose
        models are sound by construction, so its blocks are not checked before it is shown."""
        if not isinstance(doc, Assembly):
            raise ValueError("the Masonry tab opens assembly documents")
        note = ""
        if doc.generator is not None and not made and not still_generated(doc):
            # a saved model whose blocks were edited by hand: its parameters no longer make it
            note = (f"its blocks are not those of its {doc.generator.name} parameters (edited by hand?), "
                    "so the parameters were dropped")
            doc = replace(doc, generator=None)
        if not made:
            try:
                checked_shapes(doc)
            except AssemblyError as exc:
                raise ValueError(str(exc)) from None
        if note:
            self.status(f"{doc.name or 'the assembly'}: {note}")
        # replacing the document is one undoable step (issue 20 #5); the contacts (0.96 CPU-s of
        # the torus's 1.2) are found by the background job, so the kernel answers the next click
        self._analyse(V.opened(self.state, doc, note))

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

    def view_settings(self) -> dict:
        """What a click sets, the boxes, the metric, γ, the iterations, the tilt azimuth, the
        constraints and the Make panel, as plain JSON data (:func:`lib.views.masonry.settings_of`)."""
        return V.settings_of(self.state)

    def set_view_settings(self, settings: dict) -> None:
        """Show again what ``view_settings`` gave (from the browser: untrusted, checked by
        :func:`lib.views.masonry.with_settings`); another metric analyses the model again."""
        s = V.with_settings(self.state, settings, MAKERS)
        if s.metric != self.state.metric:
            self.set_metric(s.metric, s)
        else:
            self.commit(s, undoable=False)

    def exports(self) -> list:
        """Extra Export entries: the assembly in every format ``lib.exchange`` takes for it (DXF)."""
        from lib.exchange import MIME, export, filename_for, formats_for
        a = self.state.assembly
        return [(fmt.upper(), filename_for(a, fmt), MIME[fmt], lambda fmt=fmt: export(a, fmt))
                for fmt in formats_for(a)]

    def scene(self, state: Optional[MasonryState] = None) -> list:
        """The 2D scene of the model (what SVG and, before the browser sent a picture, PNG draw)."""
        s = state or self.state
        return V.scene(s.assembly, Analysed(s.analysis, s.gradient), s.view)

    def svg(self):
        return to_svg(self.scene(), PIXELS, CANVAS_W, CANVAS_H)

    def png(self):
        """The 3D view as the browser last drew it (after PNG), else the 2D scene of the model."""
        if self.state.png:
            return self.state.png
        return to_png(self.scene(), PIXELS, CANVAS_W, CANVAS_H)

    def request_png(self) -> None:
        """Ask the browser for the 3D view's canvas as a PNG; a download link follows when it comes
        (the kernel cannot wait for it inside this click: the answer arrives on the same loop)."""
        self.commit(replace(self.state, png=b""), "Asking the browser for a PNG of the 3D view…", undoable=False)
        self.view3d.request_png(self.guard("PNG of the 3D view")(self._png_ready))

    def _png_ready(self, data: bytes) -> None:
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            self.commit(self.state, "The browser sent no PNG of the 3D view (is the view shown?)", "error")
            return
        name = self._png_name()
        self.commit(replace(self.state, png=data), f"PNG of the 3D view ready ({len(data) / 1e3:.0f} kB): click "
                                                   f"{name} to download it (Export's PNG is this picture now)")

    def _png_name(self) -> str:
        slug = re.sub(r"[^A-Za-z0-9]+", "_", self.state.assembly.name or "assembly").strip("_").lower()
        return f"{slug or 'assembly'}_3d.png"

    # -- jobs: the base's start_job, with the state saying which job it waits for ----------------------
    def wait_idle(self, timeout_s: float = 120.0) -> None:
        """Block until no job of this page runs (tests and scripts)."""
        self.runner.wait(timeout_s)

    def _start(self, start: MasonryState, label: str, work, done, message: Optional[str] = None,
               level: str = "info", undoable: bool = True) -> int:
        """Commit ``start`` (the change that asks for the job) waiting for a new job, then run
        ``work(progress, cancel)`` on the base's runner and ``done(result)`` after, unless the
        state moved on meanwhile (another document, an Undo, a newer job). Returns the job's number."""
        with self._lock:
            self._jobs += 1
            n = self._jobs
        self.commit(replace(start, running=label, job=n), message, level, undoable=undoable)

        def finish(out):
            if self.state.job == n:
                done(out)

        self.start_job(work(n), finish, label, on_failure=lambda: self.for_job(
            n, lambda s: replace(s, running="", job=0, live=())))
        return n

    def for_job(self, n: int, edit) -> None:
        """Commit ``edit(state)`` if the state still waits for job ``n`` (a job's step or verdict,
        from its thread; neither changes the document); otherwise nothing changes or is drawn."""
        with self._lock:
            if self.state.job == n:
                self.commit(edit(self.state), undoable=False)

    def analyse(self) -> None:
        """(Re)analyse the current model: forces, infeasibility, gradient, feasibility."""
        s = self.state
        self._analyse(replace(s, analysis=None, gradient=None, message=f"Analysing {s.assembly.name or 'the assembly'}…",
                              message_is_error=False))

    def set_metric(self, metric: str, start: Optional[MasonryState] = None) -> None:
        """Another infeasibility metric: the plot starts again and the model is analysed for it."""
        if metric not in V.METRICS:
            raise ValueError(f"expected a metric among {', '.join(V.METRICS)}, got {metric!r}")
        s = start or self.state
        if metric == self.state.metric and start is None:
            return
        self._analyse(replace(s, metric=metric, iterations=(), live=(), analysis=None, gradient=None),
                      f"Metric: {metric}; the plot starts again, analysing…", undoable=False)

    def _analyse(self, start: MasonryState, message: Optional[str] = None, level: str = "info",
                 undoable: bool = True) -> None:
        """Show ``start`` and analyse its model: the verdict and forces first, then the gradient."""
        a, metric, prepared = start.assembly, start.metric, start.prepared

        def work(n):
            def first(res):          # worker thread: the verdict and forces, before the gradient
                if res.status == "optimal":
                    self.for_job(n, lambda s: replace(s, analysis=res, gradient=None, message=V.analysis_sentence(
                        a, res, metric) + "; computing the gradient…", message_is_error=False))

            def run(progress, cancel):
                try:
                    ready = prepared
                    if ready is None:
                        progress(0.0, "finding the contact faces")
                        ready = prepare(a)
                    return ready, analyze_and_gradient(a, metric=metric, prepared=ready, progress=progress,
                                                       cancel=cancel, on_result=first)
                except AssemblyError as exc:    # contacts found here say it cannot be analysed
                    return exc
            return run

        def done(out):
            st = self.state
            if isinstance(out, AssemblyError):
                self._refused(st, out)
                return
            ready, (res, grad) = out
            st = replace(st, prepared=ready, running="", job=0)
            if res.status == "cancelled":
                self.commit(st, "Analysis cancelled: the model has no result (press Analyse to run it again)")
                return
            text = V.analysis_sentence(a, res, metric) + (f"; {st.notice}" if st.notice else "")
            self.commit(replace(st, analysis=res, gradient=grad, notice=""), text,
                        "error" if res.status != "optimal" else "info")

        self._start(start, "Analysis", work, done, message, level, undoable)

    def _refused(self, st: MasonryState, exc) -> None:
        """A document whose contacts say it cannot be analysed (found in the background): the
        model before it comes back, not as an undo step (the step its opening took is dropped),
        and the message says why."""
        name = st.assembly.name or "The model"
        if not self.history:
            self.commit(replace(st, running="", job=0), f"{name} cannot be analysed: {exc}", "error")
            return
        with self._lock:
            past = self.history.pop()
        back = self.restored(past, st)
        text = f"{name} was not opened: {exc}; {past.assembly.name or 'the previous model'} is back"
        if back.analysis is None:
            self._analyse(back, text, "error", undoable=False)
        else:
            self.commit(back, text, "error", undoable=False)

    def reshape(self, iterations: int, label: str) -> None:
        """Step (``iterations`` 1) or Optimize: reshape the model along the gradient in the background."""
        s = self.state
        a, cons, gamma, metric = s.assembly, s.view.groups(), s.gamma, s.metric

        def work(n):
            def live(_it, y):            # worker thread: the plot follows every accepted step
                self.for_job(n, lambda st: replace(st, live=st.live + (float(y),)))

            def run(progress, cancel):
                return optimize(a, fix=cons["fix"], thickness=cons["thickness"], orientation=cons["orientation"],
                                volume=cons["volume"], rigid=cons["rigid"], gamma=gamma, max_iter=iterations,
                                time_limit_s=60.0, metric=metric, progress=progress, cancel=cancel, on_iteration=live)
            return run

        def done(r):
            st = replace(self.state, running="", job=0, live=())
            if r.iterations == 0:
                text = (f"{label}: the model already stands; nothing to reshape" if r.status == "feasible"
                        else f"{label} stopped before the first step: {r.reason}")
                level = "error" if r.status not in ("feasible", "cancelled") else "info"
                if st.analysis is None and r.analysis is not None:   # its analysis was cancelled for this run
                    st = replace(st, analysis=r.analysis, gradient=r.gradient)
                if st.analysis is None:
                    self._analyse(st, text, level)
                else:
                    self.commit(st, text, level)
                return
            before = st.analysis.value(metric) if st.analysis is not None else r.history[0]
            text = V.reshape_sentence(label, r, iterations)
            result = r.assembly
            if result.generator is not None:
                # the reshaped blocks are no longer what the parameters make: say so, drop them
                text += (f". The reshaped blocks no longer follow the {MAKERS[result.generator.name].label} "
                         "parameters, which were dropped (Undo brings them back)"
                         if result.generator.name in MAKERS else "")
                result = replace(result, generator=None)
            st = replace(st, view=replace(st.view, tilt=()), assembly=result, prepared=None, analysis=r.analysis,
                         gradient=r.gradient, iterations=(st.iterations or (before,)) + tuple(r.history[1:]),
                         weight_before_kN=st.weight_before_kN if st.weight_before_kN is not None
                         else r.weight_before_kN)
            if r.analysis is None:       # cancelled: the best model so far still needs its analysis
                self._analyse(st, text)  # (its contacts are found in the background job)
            else:
                self.commit(st, text)

        self._start(replace(s, live=()), label, work, done, f"{label}: reshaping along the gradient…")

    def tilt(self) -> None:
        """The tilting table: lean gravity toward the azimuth until the model falls (background job)."""
        from lib.solvers.masonry.tilt import TiltCancelled, critical_tilt
        s = self.state
        if s.running:
            self.commit(s, f"Tilt: wait until the {s.running.lower()} ends (or it would be cancelled)")
            return
        a, azimuth = s.assembly, s.tilt_azimuth_deg

        def work(_n):
            def run(progress, cancel):
                try:
                    return critical_tilt(a, azimuth, 0.05, cancel=cancel, progress=progress)
                except (AssemblyError, TiltCancelled) as exc:
                    return exc
            return run

        def done(out):
            st = replace(self.state, running="", job=0)
            if isinstance(out, Exception):
                self.commit(st, f"Tilt: {out}" if str(out) else "Tilt cancelled", "error" if str(out) else "info")
                return
            tilt = (out["azimuth_deg"], out["critical_tilt_deg"], tuple(out["blocks"]))
            self.commit(replace(st, view=replace(st.view, tilt=tilt)), V.tilt_sentence(a, out))

        self._start(s, "Tilt", work, done, f"Tilt: leaning gravity toward {azimuth:g}°…")

    # -- input: the 3D view, the keys, the buttons ---------------------------------------------------
    def click_block(self, block_id: Optional[str]) -> None:
        """A click on block ``block_id`` (None: on nothing, or a block the model no longer has)."""
        s = self.state
        k = next((i for i, b in enumerate(s.assembly.blocks) if b.id == block_id), None)
        state, text = V.clicked(s, k)
        self.commit(state, text, undoable=False)

    def _on_key(self, key, shift=False, ctrl=False, meta=False) -> bool:
        s = self.state
        if key == "Escape":
            self.commit(replace(s, view=replace(s.view, selection=None)), undoable=False)
            return True
        if key in ("Delete", "Backspace"):
            state, text = V.constraint_removed(s)
            self.commit(state, text, undoable=False)
            return True
        if (ctrl or meta) and (key.lower() == "y" or (key.lower() == "z" and shift)):
            self.redo()
            return True
        if (ctrl or meta) and key.lower() == "z":
            self.undo()
            return True
        return False

    def set_camera(self, camera) -> None:
        """The 3D view's camera the browser sent (or Zoom and Fit set), kept in the state."""
        cam = V.camera_of(camera)
        if cam and cam != self.state.camera3d:
            self.commit(replace(self.state, camera3d=cam), undoable=False)

    def clear_constraints(self) -> None:
        self.commit(replace(self.state, view=replace(self.state.view, constraints=frozenset())), "Constraints cleared",
                    undoable=False)

    # -- the Make panel -------------------------------------------------------------------------------
    def make_model(self, name: str, params: dict | None = None) -> None:
        """Make generator ``name``'s model from ``params`` and show it, analysed in the background.

        Bad parameters leave the document as it was and say why (the panel shows its parameters
        again). The model replaces the document as one undoable step, like Open.
        """
        try:
            doc = make(name, params)
        except ValueError as exc:
            self.commit(self.state, f"Make: {exc}; the model was not changed", "error")
            return
        self._open(doc, made=True)

    def choose_maker(self, name: str) -> None:
        """The Make panel's generator chosen: its model with the default parameters ("": none)."""
        s = self.state
        if not name:
            self.commit(replace(s, make=()), undoable=False)
        elif not s.make or s.make[0] != name or V.panel_of(s.assembly) != s.make:
            self.make_model(name)

    def set_param(self, key: str, value) -> None:
        """A parameter of the Make panel changed: the model its generator makes with it."""
        if not self.state.make:
            return
        name, params = self.state.make
        self.make_model(name, {**dict(params), key: value})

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
        self.bind(w, lambda v, key=p.key: self.set_param(key, v), "Make")
        return w

    def param_widgets(self) -> dict:
        """The Make panel's parameter widgets shown now, by parameter key."""
        return dict(self._param_widgets)

    # -- render -------------------------------------------------------------------------------------
    def render(self, s: MasonryState) -> None:
        """Set every widget from ``s`` (the plot and the 3D view skip what did not change)."""
        self.mode.value = s.mode
        self.show_forces.value = s.view.show_forces
        self.show_gradient.value = s.view.show_gradient
        self.gamma.value = s.gamma
        self.max_iter.value = s.max_iter
        self.metric.value = s.metric
        self.tilt_azimuth.value = s.tilt_azimuth_deg
        self._render_make(s)
        self.undo_button.disabled = not self.history
        self.redo_button.disabled = not self.future
        # the panel before the message that speaks of it: the browser applies them in order, so a
        # message in view never stands beside the numbers of the state before it
        self.info.value = V.info_html(s)
        self.legend.value = V.legend_html(s.view)
        self.message.value = V.message_html(s)
        if s.png is not self._png_shown:
            self._png_shown = s.png
            self.png_link.value = (
                f"<a class='archistat-masonry-png' download='{self._png_name()}' href='data:image/png;base64,"
                f"{base64.b64encode(s.png).decode('ascii')}' style='font-size:12px;margin:0 6px'>{self._png_name()}</a>"
                if s.png else "")
        values = V.shown_values(s)
        self._draw("plot", self.plot, values, lambda: V.plot_scene(values, PLOT_W, PLOT_H))
        self._render_3d(s)

    def _render_make(self, s: MasonryState) -> None:
        """The Make panel shows the state's generator and parameters (the document's, when it has
        them: after Undo and Open too)."""
        if not s.make:
            self.make_choice.value = ""
            self.make_params.children = ()
            self._param_widgets, self._panel_for = {}, None
            self.make_note.value = NOTE.format("Choose a model to make it from parameters; it is drawn and "
                                               "analysed as they change.")
            return
        name, params = s.make
        maker = MAKERS.get(name)
        if maker is None:
            self.make_note.value = NOTE.format(f"Made by an unknown generator {name!r}")
            return
        if self._panel_for != name:
            self._param_widgets = {p.key: self._param_widget(p) for p in maker.params}
            self.make_params.children = tuple(self._param_widgets.values())
            self._panel_for = name
        self.make_choice.value = name
        values = dict(params)
        for key, w in self._param_widgets.items():
            if key in values and w.value != values[key]:
                w.value = values[key]
        if "pointedness" in self._param_widgets:     # only a pointed arch has a pointedness
            self._param_widgets["pointedness"].disabled = values.get("shape") != "pointed"
        self.make_note.value = NOTE.format(
            "Saved with the model; Step or Optimize drops them." if V.panel_of(s.assembly) == s.make else
            "This model has no parameters: it was opened, reshaped or edited. Move a slider to make a new one.")

    def _render_3d(self, s: MasonryState) -> None:
        """The blocks in the WebGL view: colours (constraints) and the selection on every render,
        which the view sends only when they changed; the overlays rebuilt only when the result,
        the tilt or a "forces"/"gradient" box changed; the camera fitted when the model frame of
        the state is new (a document opened, made or brought back), kept through a reshaping,
        and the state's camera when it has one (a reload, an Undo)."""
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
        if s.camera3d and tuple(self.view3d.camera) != s.camera3d:   # a camera restored, or brought back
            self.view3d.plot.camera = list(s.camera3d)

    def _draw(self, part, canvas, key, prims_fn) -> None:
        if self._drawn.get(part) == key:
            return
        prims = prims_fn()
        with hold_canvas():
            canvas.clear()
            draw_on_canvas(canvas, PIXELS, prims)
        self._drawn[part] = key

    def _client_ready(self) -> None:
        # a browser (re)connected: the plot's canvas is blank and ipycanvas's shared manager must
        # re-send the canvas switch (FACTS.md, Voila)
        self.plot._canvas_manager._current_canvas = None
        with self._lock:
            self._drawn.pop("plot", None)
            self.show()


def tilt_overlays(assembly, tilt: tuple, overlays: s3.Overlays) -> s3.Overlays:
    """``overlays`` with a tilt result drawn as the 2D view draws it: gravity leaning by the angle
    toward the azimuth (:func:`lib.views.masonry.tilted_gravity`) and the edges of the blocks that
    move first, in the tilt's orange.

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
    start, vector = V.tilted_gravity(assembly, tilt)
    colour = s3.rgb_int(TILT_COLOUR)
    gravity = s3.Arrows("gravity", start[None, :].astype(np.float32), vector[None, :].astype(np.float32), colour)
    lines = overlays.lines
    ids = [i for i in tilt[2] if any(b.id == i for b in assembly.blocks)]
    if ids:
        lines = lines + (s3.Lines("tilt", s3.block_edges(assembly, ids), colour, 2.5),)
    return s3.Overlays(overlays.interfaces, overlays.arrows + (gravity,), lines)
