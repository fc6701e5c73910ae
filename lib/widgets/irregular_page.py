"""The Irregular tab (Hua 2016): an image or wall components plus a room program → irregular plans.

Wiring only, on the page base (:mod:`lib.widgets.page`). The page holds one immutable
:class:`~lib.views.irregular.IrregularState` — the document (program with its scale, wall
components, image), what is derived from it, the latest results, the view (mode, region count,
method, the result shown, the selected component, the length being measured) and the canvas's
zoom — and changes it only through the base's ``commit``; :meth:`IrregularPage.render` sets
every widget from it. The state, its changes and the text the tab shows are pure, in
:mod:`lib.views.irregular`; the canvas, SVG and PNG draw its ``scene`` with
:mod:`lib.views.draw`; all computing is in ``lib.solvers.irregular``.

Raster mode (§2.2): upload a PNG/JPEG or pick an example, set the scale (the image's width in
metres, or two clicks on a known length), steer the region count, Synthesize, browse several
results, read desired against actual areas (Table 1) and each room's shape error g (Table 3).
Vector mode (§2.3): place, drag and rotate wall components; Synthesize shows rooms with their
template rectangles (Fig. 7f) and the template overlap m/A (Table 4).
"""
from __future__ import annotations

import html
import logging
import math
import pathlib
from dataclasses import replace
from typing import Optional

import ipywidgets as W
from ipycanvas import Canvas, hold_canvas

from lib.model import ComponentSet, IrregularDocument, Program
from lib.model.components import KINDS
from lib.solvers.irregular import build_units, detect_regions, synthesize_raster, synthesize_vector
from lib.solvers.irregular.raster import check_program_graph
from lib.solvers.irregular.synthetic import png_bytes
from lib.views import irregular as V
from lib.views.draw import draw_on_canvas, to_png, to_svg
from lib.views.interaction import ViewTransform
from lib.views.irregular import IrregularState
from lib.widgets.canvas import CanvasView, canvas_input, undo_or_redo
from lib.widgets.page import Page, take_upload

log = logging.getLogger("archistat")

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "irregular"
IMAGES = ROOT / "examples" / "images"
UPLOAD_KEY = "upload:"
THUMB_W_PX, THUMB_H_PX = 210, 140


def _paint(c: Canvas, t, prims, reconnected: bool = False) -> None:
    if reconnected:
        c._canvas_manager._current_canvas = None  # see lib.widgets.canvas (Voila reconnects)
    with hold_canvas():
        c.clear()
        draw_on_canvas(c, t, prims)


class IrregularPage(Page):
    title = "Irregular"
    document_types = ("program", "components", "irregular")
    project_keys = ("irregular",)

    def __init__(self, app):
        program = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
        components = ComponentSet.from_json((EXAMPLES / "03_components_bars_T_L.json").read_text())
        super().__init__(app, IrregularState(IrregularDocument(program, components), regions=detect_regions(components)))
        self.rendered: Optional[IrregularState] = None   # the state the widgets show (render compares)

        self.view = CanvasView(width_px=640, height_px=440, on_error=lambda what, exc: self.error(f"{what} failed: {exc}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw)
        self.view.on_mouse(self.guard("Editing")(self._mouse))
        self.view.on_transform(self.guard("Zoom")(self._zoomed))
        canvas_input(self.view, self._key, self.error)
        # ipycanvas draws an image from an Image widget, so the state's image is sent through this
        # hidden one (render sets it from the state; the canvas never reads it back)
        self.image_widget = W.Image(format="png", layout=W.Layout(display="none"))

        self.mode_buttons = W.ToggleButtons(options=[("Raster (image)", "raster"), ("Vector (walls)", "vector")],
                                            value="raster", style={"button_width": "120px"})
        self.bind(self.mode_buttons, self._mode_changed, "Switching mode")

        # raster controls
        self.upload = W.FileUpload(accept=".png,.jpg,.jpeg", multiple=False, description="Upload image",
                                   layout=W.Layout(width="auto"))
        self.upload.add_class("archistat-upload-image")   # the shell's CSS drops the "(0)" counter
        # a file arriving, not a setting: the widget is cleared after each file (take_upload)
        self.upload.observe(self.guard("Opening the image")(self._uploaded), names="value")
        self._example_images = [(p.stem.split("_", 1)[-1], str(p)) for p in sorted(IMAGES.glob("*.png"))]
        self.image_examples = W.Dropdown(options=[("Example image…", "")] + self._example_images, value="",
                                         layout=W.Layout(width="200px"))
        self.bind(self.image_examples, self._example_image, "Opening the example image")
        self.regions_slider = W.IntSlider(value=18, min=V.REGIONS_MIN, max=V.REGIONS_MAX, description="Regions",
                                          continuous_update=False)
        self.bind(self.regions_slider, lambda v: self._resegment(regions=int(v)), "Segmenting")
        self.method = W.ToggleButtons(options=[("SRM", "srm"), ("Graph", "graph"), ("Sketch", "sketch")], value="srm",
                                      tooltips=["Statistical region merging (§2.2.1)", "OpenCV graph segmentation"],
                                      style={"button_width": "64px"})
        self.bind(self.method, lambda v: self._resegment(method=v), "Segmenting")
        self.scale_width = W.BoundedFloatText(description="Image width m", min=0.0, max=100000.0, step=0.5,
                                              layout=W.Layout(width="190px"), style={"description_width": "initial"},
                                              tooltip="How wide the whole image is in reality, m")
        self.bind(self.scale_width, self._width_typed, "Setting the scale")
        self.measure_button = W.ToggleButton(value=False, description="Measure a length",
                                             tooltip="Click the two ends of a length you know, then type it",
                                             layout=W.Layout(width="auto"))
        self.bind(self.measure_button, self._measure_toggled, "Measuring")
        self.known_length = W.BoundedFloatText(description="its length m", min=0.0, max=100000.0, step=0.1,
                                               disabled=True, layout=W.Layout(width="170px"),
                                               style={"description_width": "initial"})
        self.bind(self.known_length, self._length_typed, "Setting the scale")
        self.scale_label = W.HTML("")
        self.raster_box = W.VBox([W.HBox([self.upload, self.image_examples, self.method, self.regions_slider],
                                         layout=W.Layout(align_items="center", flex_flow="row wrap")),
                                  W.HBox([self.scale_width, self.measure_button, self.known_length, self.scale_label],
                                         layout=W.Layout(align_items="center", flex_flow="row wrap"))])

        # vector controls
        self.palette = []
        for kind in KINDS:
            b = W.Button(description=f"+ {kind}", layout=W.Layout(width="auto"), tooltip=f"Add a {kind} wall component")
            b.on_click(self.guard("Adding a component")(lambda _b, k=kind: self.add_component(k)))
            self.palette.append(b)
        self.rotate_left = W.Button(description="⟲ 15°", layout=W.Layout(width="auto"), tooltip="Rotate left")
        self.rotate_right = W.Button(description="⟳ 15°", layout=W.Layout(width="auto"), tooltip="Rotate right")
        self.delete_button = W.Button(description="Delete", layout=W.Layout(width="auto"),
                                      tooltip="Delete the selected component (Delete key)")
        self.rotate_left.on_click(self.guard("Rotating")(lambda _b: self.rotate_selected(15.0)))
        self.rotate_right.on_click(self.guard("Rotating")(lambda _b: self.rotate_selected(-15.0)))
        self.delete_button.on_click(self.guard("Deleting")(lambda _b: self.delete_selected()))
        self.lengths = W.Text(description="Arms m", placeholder="e.g. 3, 2", continuous_update=False,
                              layout=W.Layout(width="200px"), style={"description_width": "55px"})
        self.bind(self.lengths, self._lengths_typed, "Setting the arm lengths")
        self._component_examples = [(p.stem.split("_", 1)[-1].replace("_", " "), str(p))
                                    for p in sorted(EXAMPLES.glob("*components*.json"))]
        self.component_sets = W.Dropdown(options=[("Example walls…", "")] + self._component_examples,
                                         value="", layout=W.Layout(width="220px"))
        self.bind(self.component_sets, self._component_set, "Opening the component set")
        self.vector_box = W.VBox([W.HBox(self.palette + [self.component_sets]),
                                  W.HBox([self.rotate_left, self.rotate_right, self.delete_button, self.lengths])],
                                 layout=W.Layout(display="none"))

        # program editor: one row per room, edited in place
        self.rooms_box = W.VBox(layout=W.Layout(max_height="220px", overflow="auto"))
        self.add_room = W.Button(description="Add room", layout=W.Layout(width="auto"))
        self.add_room.on_click(self.guard("Adding a room")(lambda _b: self._edit_program(V.add_room)))
        self.links_html = W.HTML()
        self.graph_canvas = Canvas(width=V.GRAPH_W, height=V.GRAPH_H,
                                   layout=W.Layout(width=f"{V.GRAPH_W}px", height=f"{V.GRAPH_H}px",
                                                   border="1px solid #ccd"))
        self.graph_canvas.on_client_ready(lambda: self._draw_graph(self.state, reconnected=True))
        self.graph_canvas.on_mouse_down(self.guard("Connecting")(self._graph_click))
        head = W.HTML("<div style='font:12px sans-serif;display:flex'><span style='width:124px'><b>Room</b></span>"
                      "<span style='width:70px'><b>Area m²</b></span><span style='width:64px'><b>Width m</b></span>"
                      "<span><b>Depth m</b></span></div>"
                      "<div style='font:11px sans-serif;color:#556'>Width × depth: the room's template rectangle "
                      "(optional)</div>")
        editor = W.VBox([W.HTML("<b>Program</b>"), head, self.rooms_box, self.add_room,
                         W.HTML("<b>Connections</b>: click two rooms to link or unlink them"),
                         self.graph_canvas, self.links_html],
                        layout=W.Layout(width="400px", min_width="400px"))

        # synthesis and results
        self.synthesize_button = W.Button(description="Synthesize", button_style="primary")
        self.synthesize_button.on_click(self.guard("Synthesize")(lambda _b: self.synthesize()))
        # Undo and Redo in view (Ctrl+Z and Ctrl+Y on the canvas were keys a person had to know of)
        self.make_undo_buttons()
        self.result_buttons = W.ToggleButtons(options=[], layout=W.Layout(display="none"))
        self.bind(self.result_buttons, lambda v: self._set_view(result=int(v)), "Showing a result")
        self.thumbs = W.HBox([], layout=W.Layout(flex_flow="row wrap", width="640px"))
        self.table = W.HTML()
        self.legend = W.HTML("")
        self.widget = W.VBox([W.HBox([self.mode_buttons, self.synthesize_button, self.undo_button, self.redo_button,
                                             self.result_buttons],
                                     layout=W.Layout(align_items="center", flex_flow="row wrap")),
                              self.raster_box, self.vector_box,
                              W.HBox([W.VBox([self.view.widget, self.legend, self.table, self.thumbs],
                                             layout=W.Layout(width="650px", min_width="650px")), editor]),
                              self.image_widget])
        try:
            self.commit(V.with_image_file(self.state, (IMAGES / "03_mondrian.png").read_bytes(), "03_mondrian.png"),
                        undoable=False, changed=False)
        except Exception as exc:
            log.exception("example image failed")
            self.commit(self.state, f"The example image could not be opened: {exc}", "error", changed=False)

    # ---- Page contract -------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        new, message = V.opened(self.state, doc)   # refuses, in plain words, before anything changes
        self._edit(new, message)

    def document(self):
        return self.state.doc

    def new_document(self):
        return V.new_document(self.state.doc)

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES.glob("*_program_*.json"))
                if "components" not in p.stem]

    def project_parts(self) -> dict:
        return {"irregular": self.state.doc}

    def set_project_parts(self, parts: dict) -> None:
        if parts.get("irregular") is not None:
            self.set_document(parts["irregular"])

    def exports(self) -> list:
        """The shown result's rooms (or the walls) as DXF, through ``lib.exchange``."""
        shown = V.shown_for_export(self.state)
        if shown is None:
            return []

        def run() -> bytes:
            from lib.exchange import export   # lazy: the exchange writers load only on request
            return export(shown, "dxf")
        s = self.state
        name = pathlib.Path(s.doc.image_name or s.doc.program.name or "irregular").stem or "irregular"
        return [("Rooms (DXF)" if shown is not s.doc.components else "Walls (DXF)", f"{name}.dxf", "image/vnd.dxf",
                 run)]

    def scene(self) -> list:
        s = self.state
        return V.scene(s.doc, s.result, s.view, s.seg, s.regions)

    def svg(self) -> Optional[str]:
        return to_svg(self.scene(), self.view.transform, self.view.width_px, self.view.height_px)

    def png(self) -> Optional[bytes]:
        return to_png(self.scene(), self.view.transform, self.view.width_px, self.view.height_px)

    def view_settings(self) -> dict:
        """The mode, the region count and method, and the canvas's zoom and pan, as plain JSON data."""
        return V.settings_of(self.state)

    def set_view_settings(self, settings: dict) -> None:
        """Show again what ``view_settings`` gave (from the browser: untrusted, checked in the view)."""
        self.commit(V.with_settings(self.state, settings), undoable=False, changed=False)

    def graph_layout(self) -> dict:
        return V.graph_positions(self.state.doc.program)

    # ---- state changes: the base's commit, with what Irregular counts as an undo step ------------
    def is_undo_step(self, old: IrregularState, new: IrregularState) -> bool:
        """A change of the document (not of the view, the regions found or a result)."""
        return new.doc is not old.doc

    def is_document_change(self, old: IrregularState, new: IrregularState) -> bool:
        """The document or a result changed, or a drag ended (its moves are saved once, at the end)."""
        dropped = old.before_drag is not None and new.before_drag is None and new.doc is not old.before_drag.doc
        return new.doc is not old.doc or new.raster is not old.raster or new.vector is not old.vector or dropped

    def noted(self, state: IrregularState, level: str, message: str) -> IrregularState:
        return replace(state, message=(level, message))

    def restored(self, past: IrregularState, current: IrregularState) -> IrregularState:
        """Undo and Redo bring back the document with its view and results; the zoom stays."""
        return replace(past, zoom=current.zoom, busy="", before_drag=None, view=replace(past.view, drag_from=None))

    def _edit(self, new: IrregularState, message: Optional[str] = None, **commit) -> None:
        """Commit ``new`` (a person's change). When its document changed, what belonged to the old
        one goes: its results, and the run still going for it (``drop_jobs``)."""
        if new.doc is not self.state.doc:
            self.drop_jobs()
            new = V.after_document_change(self.state, new)
        self.commit(new, message, **commit)

    def _set_view(self, message: Optional[str] = None, **changes) -> None:
        """A change of the view alone."""
        self._edit(replace(self.state, view=replace(self.state.view, **changes)), message)

    def _zoomed(self, transform: ViewTransform) -> None:
        """A zoom, pan or fit of the canvas: kept in the state for what it shows (and with the work
        in the browser, so a reload shows the same view)."""
        self.commit(replace(self.state, zoom=(self.state.fitted_to, transform)))

    def _mode_changed(self, mode) -> None:
        if mode not in V.MODES:
            raise ValueError(f"expected the mode raster or vector, got {mode!r}")
        self._set_view(mode=mode, measuring=False, measure=(), selected=None)

    # ---- raster input ----------------------------------------------------------------------------------
    def load_image_bytes(self, data: bytes, name: str = "image", quiet: bool = False) -> None:
        new = V.with_image_file(self.state, data, name)
        w, h = new.image_px
        self._edit(new, None if quiet else (
            f"Opened {name}: {w} × {h} px, {V.regions_text(new.seg)} at "
            f"{V.scale_text(new.doc.program.scale_m_per_px, w, h)}. Set the image's width if that is not right."))

    def load_image_file(self, path, quiet: bool = False) -> None:
        self.load_image_bytes(pathlib.Path(path).read_bytes(), pathlib.Path(path).name, quiet)

    def _uploaded(self, change) -> None:
        take_upload(self.upload, change, self.load_image_bytes, "upload")

    def _example_image(self, value) -> None:
        if value and not str(value).startswith(UPLOAD_KEY):
            self.load_image_file(value)

    def _resegment(self, **view_changes) -> None:
        s = replace(self.state, view=replace(self.state.view, **view_changes))
        if s.image is None:
            self._edit(s)
            return
        new = V.resegmented(s)
        self._edit(new, f"{V.regions_text(new.seg)} found by {V.METHOD_NAMES.get(new.view.method, new.view.method)}")

    def _set_scale(self, m_per_px: float, how: str) -> None:
        program, _ = V.set_scale(self.state.doc.program, m_per_px)
        new = V.resegmented(replace(self.state, doc=replace(self.state.doc, program=program),
                                    view=replace(self.state.view, measuring=False, measure=())))
        w, h = new.image_px
        self._edit(new, f"Scale set {how}: {V.scale_text(m_per_px, w, h)}; {V.regions_text(new.seg)}")

    def _width_typed(self, width_m) -> None:
        if not width_m:
            raise ValueError("expected the image's width in metres, above 0")
        self._set_scale(V.scale_from_width(self.state.image_px[0], float(width_m)),
                        f"from the image width {float(width_m):g} m")

    def _measure_toggled(self, on) -> None:
        if on and self.state.view.mode != "raster":
            raise ValueError("measure on the image, in raster mode")
        self._set_view("Click the two ends of a length you know on the image" if on else "Measuring stopped",
                       measuring=bool(on), measure=())

    def _length_typed(self, length_m) -> None:
        pts = self.state.view.measure
        if not length_m:
            return
        if len(pts) != 2:
            raise ValueError("click the two ends of the known length on the image first")
        scale = V.scale_from_length(pts[0], pts[1], self.state.doc.program.scale_m_per_px, float(length_m))
        self._set_scale(scale, f"from a known length of {float(length_m):g} m")

    # ---- vector input ------------------------------------------------------------------------------------
    def _set_components(self, cs: ComponentSet, message: Optional[str] = None, **view) -> None:
        s = self.state
        self._edit(V.with_components(replace(s, view=replace(s.view, **view)), cs), message)

    def _component_set(self, value) -> None:
        if value:
            cs = ComponentSet.from_json(pathlib.Path(value).read_text())
            self._set_components(cs, f"Opened {len(cs.components)} wall components", selected=None)

    def add_component(self, kind: str) -> None:
        cs, cid = V.add_component(self.state.doc.components, kind)
        self._set_components(cs, f"Added {cid}; drag it into place", selected=cid, mode="vector")

    def rotate_selected(self, degrees: float) -> None:
        self._set_components(V.rotate_component(self.state.doc.components, self.state.view.selected, degrees))

    def delete_selected(self) -> None:
        cid = self.state.view.selected
        cs = V.delete_component(self.state.doc.components, cid)
        self._set_components(cs, f"Deleted {cid}", selected=None)

    def _lengths_typed(self, text) -> None:
        if self.state.selected_component is None or not str(text).strip():
            return
        self._set_components(V.set_lengths(self.state.doc.components, self.state.view.selected, text))

    # ---- canvas input ---------------------------------------------------------------------------------
    def _mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        s = self.state
        v = s.view
        if v.mode == "raster":
            if v.measuring and kind == "click":
                pts = (v.measure + ((x, y),)) if len(v.measure) < 2 else ((x, y),)
                self.commit(replace(s, view=replace(v, measure=pts)),
                            "Now type the length between the two points" if len(pts) == 2
                            else "Click the other end of the known length")
            return
        cs = s.doc.components
        if cs is None:
            return
        if kind in ("click", "drag_start"):
            if kind == "drag_start" and event.get("start_px"):
                x, y = self.view.transform.to_world(*event["start_px"])  # where the press was
            cid = V.hit_component(cs, x, y, self.view.tolerance_m(8))
            dragging = kind == "drag_start" and cid is not None
            self.commit(replace(s, view=replace(v, selected=cid, drag_from=(x, y) if dragging else None),
                                before_drag=s if dragging else None))
        elif kind == "drag" and v.drag_from is not None:
            moved = V.drag_to(s, x, y, self.view.snap)
            if moved is not s:   # each move is drawn; the drag is one undo step, taken at its end
                self._edit(moved, undoable=False, changed=False)
        elif kind == "drag_end" and v.drag_from is not None:
            before = s.before_drag
            moved = before is not None and before.doc is not s.doc
            c = s.selected_component
            self.commit(replace(s, view=replace(v, drag_from=None), before_drag=None),
                        f"Moved {c.id} to ({c.x_m:g}, {c.y_m:g}) m; {len(s.regions)} enclosed regions"
                        if c is not None and moved else None, undo_to=before if moved else None)

    def _key(self, key, shift, ctrl, meta) -> bool:
        s = self.state
        if key in ("Delete", "Backspace") and s.view.mode == "vector" and s.selected_component is not None:
            self.delete_selected()
            return True
        if key == "Escape":
            self.view.machine.state = "idle"   # the drag in progress ends here, the release does nothing
            if s.before_drag is not None:      # a drag cancelled: the component goes back where it was
                back = s.before_drag
                self.drop_jobs()
                self.commit(replace(back, view=replace(back.view, selected=None), zoom=s.zoom),
                            "Drag cancelled; the component is back where it was", undoable=False)
                return True
            self._set_view("Cancelled", selected=None, measuring=False, measure=(), drag_from=None)
            return True
        return undo_or_redo(self, key, shift, ctrl, meta)

    # ---- program editor ----------------------------------------------------------------------------
    def _edit_program(self, fn, *args) -> None:
        program, what = fn(self.state.doc.program, *args)   # refuses in plain words: nothing changes
        s = self.state
        self._edit(replace(s, doc=replace(s.doc, program=program), view=replace(s.view, graph_pick=None)),
                   what + ("; Synthesize again" if s.result is not None else ""))

    def toggle_connection(self, a: str, b: str) -> None:
        self._edit_program(V.toggle_connection, a, b)

    def _graph_click(self, x, y) -> None:
        hit = V.graph_hit(self.graph_layout(), x, y)
        pick = self.state.view.graph_pick
        if hit is None or hit == pick:
            self._set_view(graph_pick=None)
        elif pick is None:
            self._set_view(f"{hit} picked; click another room to link or unlink it", graph_pick=hit)
        else:
            try:
                self._edit_program(V.toggle_connection, pick, hit)
            except ValueError:   # refused: said in the message, and the pick is dropped
                self._set_view(graph_pick=None)
                raise

    # ---- synthesis ---------------------------------------------------------------------------------
    def synthesize(self) -> None:
        s = self.state
        program = s.doc.program
        check_program_graph(program)  # a plain message before any work
        if s.view.mode == "raster":
            if s.seg is None:
                raise ValueError("open an image first")
            seg, units = s.seg, s.units

            def work(progress, cancel):
                u = units if units is not None else build_units(seg)
                return u, synthesize_raster(seg, program, units=u, progress=progress, cancel=cancel, time_limit_s=20.0)

            def done(out):
                u, res = out
                self.accept(replace(self.state, units=u, raster=res, busy="", view=replace(self.state.view, result=0)),
                            res.status, f"{len(res.layouts)} layout(s) in {res.seconds:.1f} s")
            label = "Synthesize layouts"
        else:
            cs = s.doc.components

            def work(progress, cancel):
                return synthesize_vector(program, cs, progress=progress, cancel=cancel, time_limit_s=10.0)

            def done(res):
                self.accept(replace(self.state, vector=res, busy=""), res.status,
                            f"{len(res.rooms)} rooms, mean m/A {res.mean_quality:.2f}, in {res.seconds:.1f} s")
            label = "Synthesize from walls"
        self.commit(replace(s, busy=label))
        # a newer run, an undo or an edit of the document makes this run's result stale: dropped
        self.start_job(work, done, label, on_failure=lambda: self.commit(replace(self.state, busy="")))

    def accept(self, state: IrregularState, status: str, what: str) -> None:
        """Show a synthesis's result (``state`` holds it), saying how it went and why it stopped short."""
        level, message = V.result_message(status, what)
        self.commit(state, message, level)

    # ---- render: every widget from the state ---------------------------------------------------------
    def render(self, s: IrregularState) -> None:
        """Every widget and both canvases from ``s``; what did not change since the state last
        drawn (``rendered``) is not sent again."""
        was, self.rendered = self.rendered, s
        self._render_inputs(s)
        self._render_program(s, was)
        self._render_results(s, was)
        self._render_canvas(s, was)
        if was is None or s.doc.program is not was.doc.program or s.view.graph_pick != was.view.graph_pick:
            self._draw_graph(s)

    def _render_inputs(self, s: IrregularState) -> None:
        v = s.view
        self.mode_buttons.value = v.mode
        self.undo_button.disabled = not self.history
        self.redo_button.disabled = not self.future
        self.raster_box.layout.display = "flex" if v.mode == "raster" else "none"
        self.vector_box.layout.display = "flex" if v.mode == "vector" else "none"
        name = s.doc.image_name
        example = next((p for label, p in self._example_images if pathlib.Path(p).name == name), None)
        opts = [("Example image…", "")] + self._example_images
        if name and example is None:
            opts.append((name, UPLOAD_KEY + name))   # the uploaded image, by its own name
        if self.image_examples.options != tuple(opts):
            self.image_examples.options = opts
        self.image_examples.value = example if example is not None else (UPLOAD_KEY + name if name else "")
        self.regions_slider.value = v.regions
        self.method.value = v.method
        w, h = s.image_px
        scale = s.doc.program.scale_m_per_px
        self.scale_width.value = round(w * scale, 3) if w else 0.0
        self.scale_width.disabled = not w
        self.measure_button.value = v.measuring
        self.known_length.disabled = len(v.measure) != 2
        self.known_length.value = round(math.dist(*v.measure), 3) if len(v.measure) == 2 else 0.0
        self.scale_label.value = (f"<span style='font:12px sans-serif;padding-left:6px'>Scale: "
                                  f"{V.scale_text(scale, w, h)}</span>")
        self.component_sets.value = ""   # a menu: what it opened is in the document now
        c = s.selected_component
        self.lengths.value = ", ".join(f"{x:g}" for x in c.lengths_m) if c else ""
        for b in (self.rotate_left, self.rotate_right, self.delete_button):
            b.disabled = c is None
        self.lengths.disabled = c is None
        self.legend.value = V.legend_html(s)

    def _render_program(self, s: IrregularState, was: Optional[IrregularState]) -> None:
        p = s.doc.program
        names = tuple(r.name for r in p.rooms)
        if was is None or names != tuple(r.name for r in was.doc.program.rooms):
            self.rooms_box.children = [self._room_row(name) for name in names]   # each row edits its room
        for row, r in zip(self.rooms_box.children, p.rooms):
            name, area, width, depth, _ = row.children
            name.value, area.value = r.name, float(r.area_m2)
            width.value, depth.value = V.optional_length_text(r.width_m), V.optional_length_text(r.depth_m)
        self.links_html.value = "<div style='font:12px sans-serif'>Connections: " + (", ".join(
            f"{html.escape(a)}–{html.escape(b)}" for a, b in p.adjacency) or "none") + "</div>"

    def _room_row(self, name: str) -> W.HBox:
        fields = (W.Text(continuous_update=False, layout=W.Layout(width="120px")),
                  W.BoundedFloatText(min=0.5, max=1000, step=0.5, layout=W.Layout(width="66px")),
                  # the template size is optional: a text field, because a cleared number field snaps
                  # back to its last number in the browser, and clearing must mean "not set"
                  W.Text(continuous_update=False, placeholder="none", layout=W.Layout(width="60px")),
                  W.Text(continuous_update=False, placeholder="none", layout=W.Layout(width="60px")))
        for fld, wdg in zip(("name", "area_m2", "width_m", "depth_m"), fields):
            self.bind(wdg, lambda v, fld=fld: self._edit_program(V.edit_room, name, fld, v), "Editing the room")
        delete = W.Button(description="✕", tooltip=f"Remove {name}", layout=W.Layout(width="34px", padding="0"))
        delete.on_click(self.guard("Removing the room")(lambda _b: self._edit_program(V.remove_room, name)))
        return W.HBox([*fields, delete])

    def _render_results(self, s: IrregularState, was: Optional[IrregularState]) -> None:
        v = s.view
        n = len(s.raster.layouts) if v.mode == "raster" and s.raster else 0
        opts = [(f"Result {i + 1}", i) for i in range(n)]
        if list(self.result_buttons.options) != opts:
            self.result_buttons.options = opts
        self.result_buttons.layout.display = "flex" if n > 1 else "none"
        if n:
            self.result_buttons.value = min(v.result, n - 1)
        self.synthesize_button.disabled = bool(s.busy)
        if was is None or s.raster is not was.raster or v.mode != was.view.mode:
            self._render_thumbnails(s)
        self.table.value = V.result_table_html(s)

    def _render_thumbnails(self, s: IrregularState) -> None:
        if not (s.view.mode == "raster" and s.raster and len(s.raster.layouts) > 1 and s.seg is not None):
            self.thumbs.children = []
            return
        h, w = s.seg.labels.shape
        t = ViewTransform.fit((0, 0, w * s.seg.scale_m_per_px, h * s.seg.scale_m_per_px), THUMB_W_PX, THUMB_H_PX)
        items = []
        for i, lay in enumerate(s.raster.layouts):
            c = Canvas(width=THUMB_W_PX, height=THUMB_H_PX,
                       layout=W.Layout(width=f"{THUMB_W_PX}px", height=f"{THUMB_H_PX}px", border="1px solid #ccd"))
            prims = V.thumbnail_scene(lay)
            _paint(c, t, prims)
            c.on_client_ready(lambda c=c, prims=prims: _paint(c, t, prims, reconnected=True))
            items.append(W.VBox([c, W.HTML(V.thumbnail_caption(i, lay))], layout=W.Layout(width="220px")))
        self.thumbs.children = items

    def _render_canvas(self, s: IrregularState, was: Optional[IrregularState]) -> None:
        self.view.home_box = s.fitted_to[0]
        transform = s.transform(self.view.width_px, self.view.height_px)
        if (was is not None and transform == self.view.transform and s.doc is was.doc and s.view == was.view
                and s.seg is was.seg and s.raster is was.raster and s.vector is was.vector):
            return   # nothing the canvas draws changed (a message, the busy mark, a refused field)
        self.view.transform = transform
        if s.seg is not None and (was is None or s.seg is not was.seg):
            self.image_widget.value = png_bytes(s.seg.image)   # the working image the regions are of
        self.view.redraw()

    def _draw(self, view: CanvasView) -> None:
        s = self.state
        if s.view.mode == "raster" and s.seg is not None:
            h, w = s.seg.labels.shape
            sc = s.seg.scale_m_per_px
            ax, ay = view.transform.to_screen(0, h * sc)
            bx, by = view.transform.to_screen(w * sc, 0)
            view.layer("grid").draw_image(self.image_widget, ax, ay, bx - ax, by - ay)
        draw_on_canvas(view.layer("plan"), view.transform, self.scene())

    def _draw_graph(self, s: IrregularState, reconnected: bool = False) -> None:
        _paint(self.graph_canvas, V.PixelTransform(),
               V.graph_scene(s.doc.program, V.graph_positions(s.doc.program), s.view.graph_pick), reconnected)
