"""The Irregular tab (Hua 2016): an image or wall components plus a room program → irregular plans.

Wiring only. The page holds one immutable :class:`IrregularState` — the document
(:class:`~lib.views.irregular.IrregularDocument`: program with its scale, wall components,
image), what is derived from it (the image's regions, the regions the walls enclose), the
latest results, and the view state (mode, region count, method, the result shown, the selected
component, the length being measured) — and one :meth:`IrregularPage.render` that sets every
widget from it after every change. Edits go through :mod:`lib.views.irregular`; the canvas,
SVG and PNG draw its ``scene`` with :mod:`lib.views.draw`; all computing is in
``lib.solvers.irregular``.

Raster mode (§2.2): upload a PNG/JPEG or pick an example, set the scale (the image's width in
metres, or two clicks on a known length), steer the region count, Synthesize, browse several
results, read desired against actual areas (Table 1) and each room's shape error g (Table 3).
Vector mode (§2.3): place, drag and rotate wall components; Synthesize shows rooms with their
template rectangles (Fig. 7f) and the template overlap m/A (Table 4).
"""
from __future__ import annotations

import dataclasses
import html
import logging
import pathlib
from dataclasses import dataclass, field, replace
from typing import Optional

import ipywidgets as W
import numpy as np
from ipycanvas import Canvas, hold_canvas

from lib.views.interaction import ViewTransform
from lib.model import Program
from lib.solvers.irregular import (ComponentSet, ImageError, build_units, decode_image, detect_regions, segment_image,
                                   synthesize_raster, synthesize_vector)
from lib.solvers.irregular.raster import check_program_graph
from lib.solvers.irregular.synthetic import png_bytes
from lib.solvers.irregular.vector import KINDS
from lib.views import irregular as V
from lib.views.draw import Poly, Text, draw_on_canvas, to_png, to_svg
from lib.views.irregular import IrregularDocument
from lib.widgets.canvas import CanvasView, canvas_input, undo_or_redo
from lib.widgets.page import Page, make_room_for_a_newer_run, run_job, take_upload

log = logging.getLogger("archistat")

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "irregular"
IMAGES = ROOT / "examples" / "images"
FILLS = V.FILLS
HISTORY_LENGTH = 50
UPLOAD_KEY = "upload:"
RESULT_WORDS = {"topology_unsatisfied": "no layout met every required connection; the best attempt is shown",
                "time_limit": "it stopped at its time limit before any layout met every connection",
                "cancelled": "it was cancelled", "low_quality": "the rooms fit their templates less well than "
                "the target (mean m/A below 0.85)", "no_match": "the walls enclose no arrangement with every "
                "required connection; move or add components and try again"}
M_OVER_A = ("m/A: the share of a room's template rectangle (its wished width × depth, Fig. 7f) that the room "
            "covers; 1 is a perfect fit (Table 4)")
SHAPE_G = "g: how far a room's shape is from its template (eq. 4/5, Table 3); 0 is a perfect fit"


def blank_program() -> Program:
    return Program.from_dict({"schema": 1, "rooms": [
        {"name": "Hall", "kind": "hall", "area_m2": 8, "width_m": 2.0, "depth_m": 4.0},
        {"name": "Living", "kind": "living", "area_m2": 18, "width_m": 4.0, "depth_m": 4.5},
        {"name": "Bedroom", "kind": "bedroom", "area_m2": 10, "width_m": 3.0, "depth_m": 3.3}],
        "adjacency": [["Hall", "Living"], ["Hall", "Bedroom"]], "scale_m_per_px": 0.06})


nearest_component = V.hit_component   # kept for notebooks written against the older page


METHOD_NAMES = {"srm": "statistical region merging", "graph": "graph segmentation",
                "sketch": "reading the strokes of a hand-drawn plan as walls"}


def _regions(seg) -> str:
    """"5 regions", and what segmentation chose on the way (a sketch read as walls, doors closed)."""
    n = len(seg.regions)
    doors = len(getattr(seg, "doors", ()))
    text = f"{n} region{'s' * (n != 1)}" + (f" and {doors} door{'s' * (doors != 1)}" if doors else "")
    notes = " ".join(getattr(seg, "notes", ()))
    return f"{text} ({notes.rstrip('.')})" if notes else text


def room_table(rows, columns) -> str:
    head = "".join(f"<th style='padding:2px 8px;text-align:left'>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td style='padding:1px 8px'>{html.escape(str(v))}</td>" for v in r) + "</tr>"
                   for r in rows)
    return f"<table style='font:12px sans-serif;border-collapse:collapse'><tr>{head}</tr>{body}</table>"


def _paint(c: Canvas, t, prims, reconnected: bool = False) -> None:
    if reconnected:
        c._canvas_manager._current_canvas = None  # see lib.widgets.canvas (Voila reconnects)
    with hold_canvas():
        c.clear()
        draw_on_canvas(c, t, prims)


@dataclass(frozen=True)
class IrregularState:
    """Everything the Irregular tab shows.

    ``doc`` is the document; ``image`` the decoded RGB of ``doc``'s image; ``seg`` its regions
    at the program's scale; ``regions`` what the components enclose; ``raster`` / ``vector`` the
    latest results (for this document only: any edit clears them); ``view`` the view state.
    """

    doc: IrregularDocument
    view: V.IrregularView = field(default_factory=V.IrregularView)
    image: Optional[np.ndarray] = field(default=None, compare=False, repr=False)
    seg: object = field(default=None, compare=False, repr=False)
    units: object = field(default=None, compare=False, repr=False)
    regions: tuple = field(default=(), compare=False, repr=False)
    raster: object = None
    vector: object = None
    busy: str = ""
    message: tuple = ("info", "")

    @property
    def result(self):
        return self.raster if self.view.mode == "raster" else self.vector


class IrregularPage(Page):
    title = "Irregular"
    document_types = ("program", "components", "irregular")
    project_keys = ("irregular",)

    def __init__(self, app):
        super().__init__(app)
        program = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
        components = ComponentSet.from_json((EXAMPLES / "03_components_bars_T_L.json").read_text())
        self.state = IrregularState(IrregularDocument(program, components), regions=detect_regions(components))
        self.history: list[IrregularState] = []
        self.future: list[IrregularState] = []
        self._job = 0
        self._rendering = False
        self._rows_key: tuple = ()
        self._fit_key = None
        self._thumbs_of = None
        self._image_of = None

        self.view = CanvasView(width_px=640, height_px=440, on_error=lambda what, exc: self.error(f"{what} failed: {exc}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw)
        self.view.on_mouse(self.guarded("Editing")(self._mouse))
        canvas_input(self.view, self._key, self.error)
        self.image_widget = W.Image(format="png", layout=W.Layout(display="none"))

        self.mode_buttons = W.ToggleButtons(options=[("Raster (image)", "raster"), ("Vector (walls)", "vector")],
                                            value="raster", style={"button_width": "120px"})
        self.mode_buttons.observe(self._on_widget(self._mode_changed, "Switching mode"), names="value")

        # raster controls
        self.upload = W.FileUpload(accept=".png,.jpg,.jpeg", multiple=False, description="Upload image",
                                   layout=W.Layout(width="auto"))
        self.upload.add_class("archistat-upload-image")   # the shell's CSS drops the "(0)" counter
        self.upload.observe(self.guarded("Opening the image")(self._uploaded), names="value")
        self._example_images = [(p.stem.split("_", 1)[-1], str(p)) for p in sorted(IMAGES.glob("*.png"))]
        self.image_examples = W.Dropdown(options=[("Example image…", "")] + self._example_images, value="",
                                         layout=W.Layout(width="200px"))
        self.image_examples.observe(self._on_widget(self._example_image, "Opening the example image"), names="value")
        self.regions_slider = W.IntSlider(value=18, min=3, max=60, description="Regions", continuous_update=False)
        self.regions_slider.observe(self._on_widget(lambda v: self._resegment(regions=int(v)), "Segmenting"),
                                    names="value")
        self.method = W.ToggleButtons(options=[("SRM", "srm"), ("Graph", "graph"), ("Sketch", "sketch")], value="srm",
                                      tooltips=["Statistical region merging (§2.2.1)", "OpenCV graph segmentation"],
                                      style={"button_width": "64px"})
        self.method.observe(self._on_widget(lambda v: self._resegment(method=v), "Segmenting"), names="value")
        self.scale_width = W.BoundedFloatText(description="Image width m", min=0.0, max=100000.0, step=0.5,
                                              layout=W.Layout(width="190px"), style={"description_width": "initial"},
                                              tooltip="How wide the whole image is in reality, m")
        self.scale_width.observe(self._on_widget(self._width_typed, "Setting the scale"), names="value")
        self.measure_button = W.ToggleButton(value=False, description="Measure a length",
                                             tooltip="Click the two ends of a length you know, then type it",
                                             layout=W.Layout(width="auto"))
        self.measure_button.observe(self._on_widget(self._measure_toggled, "Measuring"), names="value")
        self.known_length = W.BoundedFloatText(description="its length m", min=0.0, max=100000.0, step=0.1,
                                               disabled=True, layout=W.Layout(width="170px"),
                                               style={"description_width": "initial"})
        self.known_length.observe(self._on_widget(self._length_typed, "Setting the scale"), names="value")
        self.scale_label = W.HTML("")
        self.raster_box = W.VBox([W.HBox([self.upload, self.image_examples, self.method, self.regions_slider],
                                         layout=W.Layout(align_items="center", flex_flow="row wrap")),
                                  W.HBox([self.scale_width, self.measure_button, self.known_length, self.scale_label],
                                         layout=W.Layout(align_items="center", flex_flow="row wrap"))])

        # vector controls
        self.palette = []
        for kind in KINDS:
            b = W.Button(description=f"+ {kind}", layout=W.Layout(width="auto"), tooltip=f"Add a {kind} wall component")
            b.on_click(self.guarded("Adding a component")(lambda _b, k=kind: self.add_component(k)))
            self.palette.append(b)
        self.rotate_left = W.Button(description="⟲ 15°", layout=W.Layout(width="auto"), tooltip="Rotate left")
        self.rotate_right = W.Button(description="⟳ 15°", layout=W.Layout(width="auto"), tooltip="Rotate right")
        self.delete_button = W.Button(description="Delete", layout=W.Layout(width="auto"),
                                      tooltip="Delete the selected component (Delete key)")
        self.rotate_left.on_click(self.guarded("Rotating")(lambda _b: self.rotate_selected(15.0)))
        self.rotate_right.on_click(self.guarded("Rotating")(lambda _b: self.rotate_selected(-15.0)))
        self.delete_button.on_click(self.guarded("Deleting")(lambda _b: self.delete_selected()))
        self.lengths = W.Text(description="Arms m", placeholder="e.g. 3, 2", continuous_update=False,
                              layout=W.Layout(width="200px"), style={"description_width": "55px"})
        self.lengths.observe(self._on_widget(self._lengths_typed, "Setting the arm lengths"), names="value")
        self._component_examples = [(p.stem.split("_", 1)[-1].replace("_", " "), str(p))
                                    for p in sorted(EXAMPLES.glob("*components*.json"))]
        self.component_sets = W.Dropdown(options=[("Example walls…", "")] + self._component_examples,
                                         value="", layout=W.Layout(width="220px"))
        self.component_sets.observe(self._on_widget(self._component_set, "Opening the component set"), names="value")
        self.vector_box = W.VBox([W.HBox(self.palette + [self.component_sets]),
                                  W.HBox([self.rotate_left, self.rotate_right, self.delete_button, self.lengths])],
                                 layout=W.Layout(display="none"))

        # program editor: one row per room, edited in place
        self.rooms_box = W.VBox(layout=W.Layout(max_height="220px", overflow="auto"))
        self.add_room = W.Button(description="Add room", layout=W.Layout(width="auto"))
        self.add_room.on_click(self.guarded("Adding a room")(lambda _b: self._edit_program(V.add_room)))
        self.links_html = W.HTML()
        self.graph_canvas = Canvas(width=V.GRAPH_W, height=V.GRAPH_H,
                                   layout=W.Layout(width=f"{V.GRAPH_W}px", height=f"{V.GRAPH_H}px",
                                                   border="1px solid #ccd"))
        self.graph_canvas.on_client_ready(lambda: self._draw_graph(reconnected=True))
        self.graph_canvas.on_mouse_down(self.guarded("Connecting")(self._graph_click))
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
        self.synthesize_button.on_click(self.guarded("Synthesize")(lambda _b: self.synthesize()))
        self.result_buttons = W.ToggleButtons(options=[], layout=W.Layout(display="none"))
        self.result_buttons.observe(self._on_widget(lambda v: self._set_view(result=int(v)), "Showing a result"),
                                    names="value")
        self.thumbs = W.HBox([], layout=W.Layout(flex_flow="row wrap", width="640px"))
        self.table = W.HTML()
        self.legend = W.HTML("")
        self.widget = W.VBox([W.HBox([self.mode_buttons, self.synthesize_button, self.result_buttons],
                                     layout=W.Layout(align_items="center", flex_flow="row wrap")),
                              self.raster_box, self.vector_box,
                              W.HBox([W.VBox([self.view.widget, self.legend, self.table, self.thumbs],
                                             layout=W.Layout(width="650px", min_width="650px")), editor]),
                              self.image_widget])
        try:
            self.state = self._with_image(self.state, (IMAGES / "03_mondrian.png").read_bytes(), "03_mondrian.png")
        except Exception as exc:
            log.exception("example image failed")
            self.state = replace(self.state, message=("error", f"The example image could not be opened: {exc}"))
        self.render()

    # ---- Page contract -------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        s = self.state
        if isinstance(doc, Program):
            regions = max(3, min(60, round(2.5 * len(doc.rooms))))   # the paper: 2–3 regions a room
            auto = f"; the region count is now {regions} (2.5 a room)" if regions != s.view.regions else ""
            self._commit(self._resegmented(replace(s, doc=replace(s.doc, program=doc),
                                                   view=replace(s.view, regions=regions))),
                         f"Opened the program {doc.name or ''}: {len(doc.rooms)} rooms, "
                         f"{len(doc.adjacency)} connections; the image and walls stay{auto}".replace("  ", " "),
                         new_doc=True)
        elif isinstance(doc, ComponentSet):
            self._commit(self._with_components(replace(s, view=replace(s.view, mode="vector", selected=None)),
                                               doc), f"Opened {len(doc.components)} wall components", new_doc=True)
        elif isinstance(doc, IrregularDocument):
            new = replace(s, doc=replace(doc, image_name="", image_png_base64=""), image=None, seg=None)
            data = V.image_bytes(doc)
            if data:
                new = self._with_image(new, data, doc.image_name or "image")
            if doc.components is not None:
                new = self._with_components(new, doc.components)
            new = replace(new, doc=replace(new.doc, program=doc.program))
            self._commit(self._resegmented(new) if new.image is not None else new,
                         f"Opened {doc.image_name or 'the document'}: {len(doc.program.rooms)} rooms"
                         + (f", {len(doc.components.components)} wall components" if doc.components else ""),
                         new_doc=True)
        else:
            raise ValueError(f"the Irregular tab opens room programs, wall components and irregular documents, "
                             f"not {type(doc).__name__} documents")

    def document(self):
        return self.state.doc

    def new_document(self):
        cs = self.state.doc.components
        return IrregularDocument(blank_program(), ComponentSet(cs.boundary_m if cs else (0.0, 0.0, 12.0, 9.0), ()))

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
        s = self.state
        if s.view.mode == "raster" and s.raster is not None and s.raster.layouts:
            shown = s.raster.layouts[min(s.view.result, len(s.raster.layouts) - 1)]   # the result on screen
        elif s.view.mode == "vector" and s.vector is not None and s.vector.rooms:
            shown = s.vector
        elif s.view.mode == "vector" and s.doc.components is not None:
            shown = s.doc.components
        else:
            return []

        def run() -> bytes:
            from lib.exchange import export   # lazy: the exchange writers load only on request
            return export(shown, "dxf")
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

    # ---- compatibility views of the state --------------------------------------------------------
    program = property(lambda self: self.state.doc.program)
    components = property(lambda self: self.state.doc.components)
    seg = property(lambda self: self.state.seg)
    units = property(lambda self: self.state.units)
    raster_result = property(lambda self: self.state.raster)
    vector_result = property(lambda self: self.state.vector)
    result_index = property(lambda self: self.state.view.result)
    regions = property(lambda self: self.state.regions)
    mode = property(lambda self: self.state.view.mode)
    selected = property(lambda self: self.state.view.selected)
    image_name = property(lambda self: self.state.doc.image_name)
    image_rgb = property(lambda self: self.state.image)

    def _selected_component(self):
        return V.component(self.state.doc.components, self.state.view.selected) if self.state.doc.components else None

    def graph_layout(self) -> dict:
        return V.graph_positions(self.state.doc.program)

    # ---- state changes -----------------------------------------------------------------------------
    def _commit(self, state: IrregularState, message: Optional[str] = None, level: str = "info",
                new_doc: bool = False) -> None:
        old = self.state
        doc_changed = state.doc is not old.doc
        if doc_changed:
            self.history = (self.history + [old])[-HISTORY_LENGTH:]
            self.future = []
            self._job += 1   # a result still running belongs to the old document: it is dropped
            if state.raster is old.raster and state.vector is old.vector:
                state = replace(state, raster=None, vector=None, units=None if state.seg is not old.seg
                                else state.units, view=replace(state.view, result=0), busy="")
        if message is not None:
            state = replace(state, message=(level, message))
        self.state = state
        self.render()
        if message:
            (self.error if level == "error" else self.status)(message)
        if doc_changed or state.raster is not old.raster or state.vector is not old.vector:
            self.changed()

    def _on_widget(self, fn, action: str):
        guarded = self.guarded(action)(fn)

        def handler(change):
            if not self._rendering:
                guarded(change["new"])
        return handler

    def _set_view(self, **changes) -> None:
        self._commit(replace(self.state, view=replace(self.state.view, **changes)))

    def _refuse(self, exc_text: str):
        self.render()   # every widget shows the document again
        raise ValueError(exc_text)

    def undo(self) -> None:
        if not self.history:
            raise ValueError("nothing to undo")
        prev = self.history.pop()
        self.future.append(self.state)
        self._job += 1
        self.state = replace(prev, busy="")
        self.render()
        self.changed()
        self.status("Undone")

    def redo(self) -> None:
        if not self.future:
            raise ValueError("nothing to redo")
        nxt = self.future.pop()
        self.history.append(self.state)
        self._job += 1
        self.state = replace(nxt, busy="")
        self.render()
        self.changed()
        self.status("Redone")

    # ---- derived data ---------------------------------------------------------------------------------
    def _with_image(self, s: IrregularState, data: bytes, name: str) -> IrregularState:
        """The state with a new image, segmented; raises with a plain sentence and changes nothing."""
        try:
            rgb = decode_image(data)   # refuses bombs, truncation and non-images before decoding
        except ImageError as exc:
            raise ValueError(f"{name}: {exc}; the previous image stays") from None
        png = data if data[:8] == b"\x89PNG\r\n\x1a\n" else png_bytes(rgb)
        new = replace(s, doc=V.with_image(s.doc, name, png), image=rgb)
        return self._resegmented(new)

    def _resegmented(self, s: IrregularState) -> IrregularState:
        if s.image is None:
            return replace(s, seg=None, units=None, raster=None)
        # the program gives the scale and the door width that closes a sketch's door gaps
        seg = segment_image(s.image, regions=int(s.view.regions), program=s.doc.program, method=s.view.method)
        return replace(s, seg=seg, units=None, raster=None, view=replace(s.view, result=0, measure=()))

    def _with_components(self, s: IrregularState, cs: ComponentSet) -> IrregularState:
        return replace(s, doc=replace(s.doc, components=cs), regions=detect_regions(cs), vector=None)

    def _image_px(self, s: Optional[IrregularState] = None) -> tuple[int, int]:
        s = s or self.state
        return (int(s.image.shape[1]), int(s.image.shape[0])) if s.image is not None else (0, 0)

    # ---- raster input ----------------------------------------------------------------------------------
    def load_image_bytes(self, data: bytes, name: str = "image", quiet: bool = False) -> None:
        new = self._with_image(self.state, data, name)
        w, h = self._image_px(new)
        self._commit(new, None if quiet else (
            f"Opened {name}: {w} × {h} px, {_regions(new.seg)} at "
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
            self._commit(s)
            return
        new = self._resegmented(s)
        self._commit(replace(new, raster=None), f"{_regions(new.seg)} found "
                     f"by {METHOD_NAMES.get(new.view.method, new.view.method)}")

    def _set_scale(self, m_per_px: float, how: str) -> None:
        program, _ = V.set_scale(self.state.doc.program, m_per_px)
        new = self._resegmented(replace(self.state, doc=replace(self.state.doc, program=program),
                                        view=replace(self.state.view, measuring=False, measure=())))
        w, h = self._image_px(new)
        self._commit(new, f"Scale set {how}: {V.scale_text(m_per_px, w, h)}; {_regions(new.seg)}")

    def _width_typed(self, width_m) -> None:
        w, _ = self._image_px()
        if not width_m:
            self._refuse("expected the image's width in metres, above 0")
        try:
            scale = V.scale_from_width(w, float(width_m))
        except ValueError as exc:
            self._refuse(str(exc))
        self._set_scale(scale, f"from the image width {float(width_m):g} m")

    def _measure_toggled(self, on) -> None:
        if on and self.state.view.mode != "raster":
            self._refuse("measure on the image, in raster mode")
        self._commit(replace(self.state, view=replace(self.state.view, measuring=bool(on), measure=())),
                     "Click the two ends of a length you know on the image" if on else "Measuring stopped")

    def _length_typed(self, length_m) -> None:
        pts = self.state.view.measure
        if not length_m:
            return
        if len(pts) != 2:
            self._refuse("click the two ends of the known length on the image first")
        try:
            scale = V.scale_from_length(pts[0], pts[1], self.state.doc.program.scale_m_per_px, float(length_m))
        except ValueError as exc:
            self._refuse(str(exc))
        self._set_scale(scale, f"from a known length of {float(length_m):g} m")

    # ---- vector input ------------------------------------------------------------------------------------
    def _set_components(self, cs: ComponentSet, message: Optional[str] = None, **view) -> None:
        s = self.state
        self._commit(self._with_components(replace(s, view=replace(s.view, **view)), cs), message)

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
        if self._selected_component() is None or not str(text).strip():
            return
        try:
            cs = V.set_lengths(self.state.doc.components, self.state.view.selected, text)
        except ValueError as exc:
            self._refuse(str(exc))
        self._set_components(cs)

    # ---- canvas input ---------------------------------------------------------------------------------
    def _mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        s = self.state
        v = s.view
        if v.mode == "raster":
            if v.measuring and kind == "click":
                pts = (v.measure + ((x, y),)) if len(v.measure) < 2 else ((x, y),)
                self._commit(replace(s, view=replace(v, measure=pts)),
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
            if dragging:   # the whole drag is one undo step
                self.history = (self.history + [s])[-HISTORY_LENGTH:]
                self.future = []
            self.state = replace(s, view=replace(v, selected=cid, drag_from=(x, y) if dragging else None))
            self.render()
        elif kind == "drag" and v.drag_from is not None:
            c = self._selected_component()
            dx, dy = x - v.drag_from[0], y - v.drag_from[1]
            nx, ny = self.view.snap(c.x_m + dx), self.view.snap(c.y_m + dy)
            if (nx, ny) != (c.x_m, c.y_m):
                self._job += 1
                moved = self._with_components(s, V.move_component(cs, c.id, nx, ny))
                self.state = replace(moved, view=replace(v, drag_from=(v.drag_from[0] + nx - c.x_m,
                                                                       v.drag_from[1] + ny - c.y_m)))
                self.render()
        elif kind == "drag_end" and v.drag_from is not None:
            self.state = replace(s, view=replace(v, drag_from=None))
            c = self._selected_component()
            self.changed()
            if c is not None:
                self.status(f"Moved {c.id} to ({c.x_m:g}, {c.y_m:g}) m; {len(self.state.regions)} enclosed regions")

    def _key(self, key, shift, ctrl, meta) -> bool:
        v = self.state.view
        if key in ("Delete", "Backspace") and v.mode == "vector" and self._selected_component() is not None:
            self.delete_selected()
            return True
        if key == "Escape":
            self.view.machine.state = "idle"
            self._commit(replace(self.state, view=replace(v, selected=None, measuring=False, measure=(),
                                                          drag_from=None)), "Cancelled")
            return True
        return undo_or_redo(self, key, shift, ctrl, meta)

    # ---- program editor ----------------------------------------------------------------------------
    def _edit_program(self, fn, *args) -> None:
        try:
            program, what = fn(self.state.doc.program, *args)
        except ValueError as exc:
            self._refuse(str(exc))
        self._commit(replace(self.state, doc=replace(self.state.doc, program=program),
                             view=replace(self.state.view, graph_pick=None)),
                     what + ("; Synthesize again" if self.state.result is not None else ""))

    def _graph_click(self, x, y) -> None:
        pos = self.graph_layout()
        hit = V.graph_hit(pos, x, y)
        pick = self.state.view.graph_pick
        if hit is None or hit == pick:
            self._set_view(graph_pick=None)
        elif pick is None:
            self._set_view(graph_pick=hit)
            self.status(f"{hit} picked; click another room to link or unlink it")
        else:
            self._edit_program(V.toggle_connection, pick, hit)

    def toggle_connection(self, a: str, b: str) -> None:
        self._edit_program(V.toggle_connection, a, b)

    # ---- synthesis ---------------------------------------------------------------------------------
    def synthesize(self) -> None:
        s = self.state
        check_program_graph(s.doc.program)  # a plain message before any work
        program = s.doc.program
        self._job += 1
        job = self._job
        make_room_for_a_newer_run(self.app)
        if s.view.mode == "raster":
            if s.seg is None:
                raise ValueError("open an image first")
            seg, units = s.seg, s.units

            def work(progress, cancel):
                u = units if units is not None else build_units(seg)
                return u, synthesize_raster(seg, program, units=u, progress=progress, cancel=cancel, time_limit_s=20.0)

            def done(out):
                u, res = out
                self._accept(replace(self.state, units=u, raster=res, busy="", view=replace(self.state.view, result=0)),
                             res.status, f"{len(res.layouts)} layout(s) in {res.seconds:.1f} s")
            label = "Synthesize layouts"
        else:
            cs = s.doc.components

            def work(progress, cancel):
                return synthesize_vector(program, cs, progress=progress, cancel=cancel, time_limit_s=10.0)

            def done(res):
                self._accept(replace(self.state, vector=res, busy=""), res.status,
                             f"{len(res.rooms)} rooms, mean m/A {res.mean_quality:.2f}, in {res.seconds:.1f} s")
            label = "Synthesize from walls"
        self._commit(replace(s, busy=label))
        run_job(self, work, done, label, lambda: job == self._job,
                lambda: self._commit(replace(self.state, busy="")))

    def _accept(self, state: IrregularState, status: str, what: str) -> None:
        if status == "ok":
            self._commit(state, what)
        else:
            self._commit(state, f"{what}: {RESULT_WORDS.get(status, status.replace('_', ' '))}", level="error")

    def _mode_changed(self, mode) -> None:
        self._commit(replace(self.state, view=replace(self.state.view, mode=mode, measuring=False, measure=(),
                                                      selected=None)))

    # ---- render: every widget from the state ---------------------------------------------------------
    def render(self, state: Optional[IrregularState] = None) -> None:
        s = state or self.state
        self._rendering = True
        try:
            self._render_inputs(s)
            self._render_program(s)
            self._render_results(s)
        finally:
            self._rendering = False
        self._render_canvas(s)
        self._draw_graph()

    def _render_inputs(self, s: IrregularState) -> None:
        v = s.view
        self.mode_buttons.value = v.mode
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
        w, h = self._image_px(s)
        scale = s.doc.program.scale_m_per_px
        self.scale_width.value = round(w * scale, 3) if w else 0.0
        self.scale_width.disabled = not w
        self.measure_button.value = v.measuring
        self.known_length.disabled = len(v.measure) != 2
        self.known_length.value = round(__import__("math").dist(*v.measure), 3) if len(v.measure) == 2 else 0.0
        self.scale_label.value = (f"<span style='font:12px sans-serif;padding-left:6px'>Scale: "
                                  f"{V.scale_text(scale, w, h)}</span>")
        self.component_sets.value = ""   # a menu: what it opened is in the document now
        c = V.component(s.doc.components, v.selected) if s.doc.components else None
        self.lengths.value = ", ".join(f"{x:g}" for x in c.lengths_m) if c else ""
        for b in (self.rotate_left, self.rotate_right, self.delete_button):
            b.disabled = c is None
        self.lengths.disabled = c is None
        if v.mode == "raster":
            self.legend.value = ("<small>Dashed: the regions found in the image. "
                                 + ("Doors (green leaf and arc): one for each required connection. "
                                    if s.raster and s.raster.layouts else "")
                                 + ("Click the two ends of a known length. " if v.measuring else "")
                                 + "Wheel: zoom · Esc: cancel · Ctrl+Z: undo</small>")
        else:
            self.legend.value = ("<small>Drag a wall component to move it; click to select. Red dashes: the "
                                 "rooms' template rectangles (Fig. 7f). "
                                 + ("Doors (green): the required connections. " if s.vector and s.vector.rooms else "")
                                 + "Wheel: zoom · Delete · Esc · Ctrl+Z</small>")

    def _render_program(self, s: IrregularState) -> None:
        p = s.doc.program
        key = tuple(r.name for r in p.rooms)
        if key != self._rows_key:
            self.rooms_box.children = [self._room_row(r.name) for r in p.rooms]
            self._rows_key = key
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
            wdg.observe(self._on_widget(lambda v, fld=fld, name=name: self._edit_program(V.edit_room, name, fld, v),
                                        "Editing the room"), names="value")
        delete = W.Button(description="✕", tooltip=f"Remove {name}", layout=W.Layout(width="34px", padding="0"))
        delete.on_click(self.guarded("Removing the room")(lambda _b, name=name: self._edit_program(V.remove_room, name)))
        return W.HBox([*fields, delete])

    def _render_results(self, s: IrregularState) -> None:
        v = s.view
        n = len(s.raster.layouts) if v.mode == "raster" and s.raster else 0
        opts = [(f"Result {i + 1}", i) for i in range(n)]
        if list(self.result_buttons.options) != opts:
            self.result_buttons.options = opts
        self.result_buttons.layout.display = "flex" if n > 1 else "none"
        if n:
            self.result_buttons.value = min(v.result, n - 1)
        self.synthesize_button.disabled = bool(s.busy)
        self._render_thumbnails(s)
        self._render_table(s)

    def _render_thumbnails(self, s: IrregularState) -> None:
        key = (id(s.raster), s.view.mode)
        if key == self._thumbs_of:
            return
        self._thumbs_of = key
        if not (s.view.mode == "raster" and s.raster and len(s.raster.layouts) > 1 and s.seg is not None):
            self.thumbs.children = []
            return
        h, w = s.seg.labels.shape
        box = (0, 0, w * s.seg.scale_m_per_px, h * s.seg.scale_m_per_px)
        items = []
        for i, lay in enumerate(s.raster.layouts):
            c = Canvas(width=210, height=140, layout=W.Layout(width="210px", height="140px", border="1px solid #ccd"))
            t = ViewTransform.fit(box, 210, 140)
            prims = [Poly(V.poly_points(r.polygon), fill=FILLS[k % len(FILLS)], stroke="#2b2f3a")
                     for k, r in enumerate(lay.rooms) if not r.polygon.is_empty]
            prims += [Text((r.polygon.representative_point().x, r.polygon.representative_point().y), r.name,
                           size_px=9) for r in lay.rooms if not r.polygon.is_empty]
            _paint(c, t, prims)
            c.on_client_ready(lambda c=c, t=t, prims=prims: _paint(c, t, prims, reconnected=True))
            caption = (f"<small>Result {i + 1}: shape error G = {V.shape_errors(lay)[1]} (sum of g over the rooms), "
                       f"areas off by {100 * lay.mean_area_error:.0f} % on average</small>")
            items.append(W.VBox([c, W.HTML(caption)], layout=W.Layout(width="220px")))
        self.thumbs.children = items

    def _render_table(self, s: IrregularState) -> None:
        v = s.view
        if v.mode == "raster" and s.raster and s.raster.layouts:
            lay = s.raster.layouts[min(v.result, len(s.raster.layouts) - 1)]
            g_rooms, g_sum = V.shape_errors(lay)   # the caption under the result prints the same G
            rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{round(100 * r.area_error):+d} %",
                     g, ("whole region" if r.part is None else "split part")
                     + (f", {r.trimmed_m2:.1f} m² left unlabelled" if r.trimmed_m2 > 0.05 else ""))
                    for r, g in zip(lay.rooms, g_rooms)]
            rows.append(("Sum", "", "", f"mean |{100 * lay.mean_area_error:.0f} %|", g_sum,
                         f"missing connections: {lay.topology_error}"))
            self.table.value = room_table(rows, ["Room", "Desired m² (Table 1)", "Actual m²", "Area error",
                                                 "Shape error g (Table 3)", "Region"]) + \
                f"<div style='font:11px sans-serif;color:#556'>{html.escape(SHAPE_G)}</div>"
        elif v.mode == "vector" and s.vector and s.vector.rooms:
            res = s.vector
            rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{r.quality:.2f}", f"{r.cost:.1f}")
                    for r in res.rooms]
            rows.append(("Mean", "", "", f"{res.mean_quality:.2f}", f"{res.iterations} moves, {res.seconds:.1f} s"))
            self.table.value = room_table(rows, ["Room", "Desired m²", "Actual m²", "Template overlap m/A (Table 4)",
                                                 "Cost (eq. 9) m²"]) + \
                f"<div style='font:11px sans-serif;color:#556'>{html.escape(M_OVER_A)}</div>"
        else:
            self.table.value = ("<i style='font:12px sans-serif'>Synthesizing…</i>" if s.busy else "")

    def _render_canvas(self, s: IrregularState) -> None:
        if s.view.mode == "vector" and s.doc.components is not None:
            box = tuple(s.doc.components.boundary_m)
        elif s.seg is not None:
            h, w = s.seg.labels.shape
            box = (0.0, 0.0, w * s.seg.scale_m_per_px, h * s.seg.scale_m_per_px)
        else:
            box = (0.0, 0.0, 12.0, 9.0)
        key = (s.view.mode, box)
        if key != self._fit_key:
            self._fit_key = key
            self.view.home_box = box
            self.view.transform = ViewTransform.fit(box, self.view.width_px, self.view.height_px)
        if s.seg is not None and self._image_of is not s.seg:
            self._image_of = s.seg
            self.image_widget.value = png_bytes(s.seg.image)
        self.view.redraw()

    def _draw(self, view: CanvasView) -> None:
        s = self.state
        if s.view.mode == "raster" and s.seg is not None and self.image_widget.value:
            h, w = s.seg.labels.shape
            sc = s.seg.scale_m_per_px
            ax, ay = view.transform.to_screen(0, h * sc)
            bx, by = view.transform.to_screen(w * sc, 0)
            view.layer("grid").draw_image(self.image_widget, ax, ay, bx - ax, by - ay)
        draw_on_canvas(view.layer("plan"), view.transform, self.scene())

    def _draw_graph(self, reconnected: bool = False) -> None:
        s = self.state
        _paint(self.graph_canvas, V.PixelTransform(),
               V.graph_scene(s.doc.program, self.graph_layout(), s.view.graph_pick), reconnected)
