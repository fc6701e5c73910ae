"""The Irregular tab (Hua 2016): an image or wall components plus a room program → irregular plans.

Raster mode: upload a PNG/JPEG or pick an example, steer the region count, see the regions over
the image, Synthesize (annealing in a worker thread, with progress and Cancel), browse several
results side by side, read desired against actual areas (Table 1) and per-room costs (Table 3).
Vector mode: place, drag and rotate wall components from a palette; the enclosed regions update
on every edit; Synthesize shows rooms with their template rectangles (Fig. 7f) and m/A (Table 4).
The page only draws and edits; all computing is in ``lib.solvers.irregular``.
"""
from __future__ import annotations

import dataclasses
import html
import math
import pathlib
from typing import Optional

import ipywidgets as W
import numpy as np
import shapely
from ipycanvas import Canvas, hold_canvas

from lib.interaction import ViewTransform
from lib.model import DocumentError, Program
from lib.render import Poly, Text, draw_on_canvas, to_svg
from lib.solvers.irregular import (Component, ComponentSet, ImageError, build_units, decode_image, detect_regions,
                                   segment_image, synthesize_raster, synthesize_vector)
from lib.solvers.irregular.raster import check_program_graph
from lib.solvers.irregular.synthetic import png_bytes
from lib.solvers.irregular.vector import KINDS
from lib.widgets.canvas import CanvasView
from lib.widgets.page import Page, take_upload

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "irregular"
IMAGES = ROOT / "examples" / "images"
FILLS = ("#f4d9a6", "#b9dcb4", "#a9c8ec", "#efb9cf", "#d9d79a", "#a8dcd6", "#e5c0a0", "#c9b8ea", "#f0a8a0",
         "#b0d0a0", "#d0b0d8", "#a0c0c0")
DEFAULT_LENGTHS = {"bar": (4.0,), "L": (3.0, 3.0), "T": (2.0, 2.0, 3.0), "cross": (2.0, 2.0, 2.0, 2.0),
                   "quad": (3.0, 2.5)}


def blank_program() -> Program:
    return Program.from_dict({"schema": 1, "rooms": [
        {"name": "Hall", "kind": "hall", "area_m2": 8, "width_m": 2.0, "depth_m": 4.0},
        {"name": "Living", "kind": "living", "area_m2": 18, "width_m": 4.0, "depth_m": 4.5},
        {"name": "Bedroom", "kind": "bedroom", "area_m2": 10, "width_m": 3.0, "depth_m": 3.3}],
        "adjacency": [["Hall", "Living"], ["Hall", "Bedroom"]], "scale_m_per_px": 0.06})


def _program_with(program: Program, rooms: list[dict], adjacency: list[list[str]]) -> Program:
    d = program.to_dict()
    d["rooms"] = rooms
    d["adjacency"] = adjacency
    return Program.from_dict(d)


def _poly_points(poly):
    if poly is None or poly.is_empty:
        return ()
    return tuple((float(x), float(y)) for x, y in poly.exterior.coords[:-1])


def room_table(rows, columns) -> str:
    head = "".join(f"<th style='padding:2px 8px;text-align:left'>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td style='padding:1px 8px'>{html.escape(str(v))}</td>" for v in r) + "</tr>"
                   for r in rows)
    return f"<table style='font:12px sans-serif;border-collapse:collapse'><tr>{head}</tr>{body}</table>"


def nearest_component(cs: ComponentSet, x: float, y: float, tol_m: float) -> Optional[str]:
    """Id of the component whose walls pass within ``tol_m`` of (x, y), the nearest one."""
    best, best_d = None, tol_m
    for c in cs.components:
        for (ax, ay), (bx, by) in c.segments():
            dx, dy = bx - ax, by - ay
            L2 = dx * dx + dy * dy
            t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / L2))
            d = math.hypot(ax + t * dx - x, ay + t * dy - y)
            if d <= best_d:
                best, best_d = c.id, d
    return best


def _paint_thumbnail(c: Canvas, t: ViewTransform, prims, reconnected: bool = False) -> None:
    if reconnected:
        c._canvas_manager._current_canvas = None  # see lib.widgets.canvas (Voila reconnects)
    with hold_canvas():
        c.clear()
        draw_on_canvas(c, t, prims)


class IrregularPage(Page):
    title = "Irregular"
    document_types = ("program",)

    def __init__(self, app):
        super().__init__(app)
        self.program = Program.from_json((EXAMPLES / "02_program_II.json").read_text())
        self.mode = "raster"
        # raster state
        self.image_rgb: Optional[np.ndarray] = None
        self.image_name = ""
        self.seg = None
        self.units = None
        self.raster_result = None
        self.result_index = 0
        # vector state
        self.components = ComponentSet.from_json((EXAMPLES / "03_components_bars_T_L.json").read_text())
        self.regions = detect_regions(self.components)
        self.selected: Optional[str] = None
        self.vector_result = None
        self._drag_from = None

        self.view = CanvasView(width_px=640, height_px=440, on_error=lambda what, exc: self.error(f"{what} failed: {exc}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw)
        self.view.on_mouse(self.guarded("Editing the walls")(self._mouse))
        self.image_widget = W.Image(format="png", layout=W.Layout(display="none"))

        self.mode_buttons = W.ToggleButtons(options=[("Raster (image)", "raster"), ("Vector (walls)", "vector")],
                                            value="raster")
        self.mode_buttons.observe(self.guarded("Switching mode")(self._mode_changed), names="value")

        # raster controls
        self.upload = W.FileUpload(accept=".png,.jpg,.jpeg", multiple=False, description="Image…")
        self.upload.observe(self.guarded("Opening the image")(self._uploaded), names="value")
        self.image_examples = W.Dropdown(options=[("Example image…", None)] + [
            (p.stem.split("_", 1)[-1], str(p)) for p in sorted(IMAGES.glob("*.png"))], value=None,
            layout=W.Layout(width="180px"))
        self.image_examples.observe(self.guarded("Opening the example image")(self._example_image), names="value")
        self.regions_slider = W.IntSlider(value=18, min=3, max=60, description="Regions", continuous_update=False)
        self.regions_slider.observe(self.guarded("Segmenting")(lambda _c: self._segment()), names="value")
        self.method = W.ToggleButtons(options=[("SRM", "srm"), ("Graph", "graph")], value="srm")
        self.method.observe(self.guarded("Segmenting")(lambda _c: self._segment()), names="value")
        self.raster_box = W.VBox([W.HBox([self.upload, self.image_examples, self.method]), self.regions_slider])

        # vector controls
        self.palette = []
        for kind in KINDS:
            b = W.Button(description=f"+ {kind}", layout=W.Layout(width="auto"), tooltip=f"Add a {kind} wall component")
            b.on_click(self.guarded("Adding a component")(lambda _b, k=kind: self.add_component(k)))
            self.palette.append(b)
        self.rotate_left = W.Button(description="⟲ 15°", layout=W.Layout(width="auto"))
        self.rotate_right = W.Button(description="⟳ 15°", layout=W.Layout(width="auto"))
        self.delete_button = W.Button(description="Delete", layout=W.Layout(width="auto"))
        self.rotate_left.on_click(self.guarded("Rotating")(lambda _b: self.rotate_selected(15.0)))
        self.rotate_right.on_click(self.guarded("Rotating")(lambda _b: self.rotate_selected(-15.0)))
        self.delete_button.on_click(self.guarded("Deleting")(lambda _b: self.delete_selected()))
        self.lengths = W.Text(description="Arms (m)", placeholder="e.g. 3, 2", continuous_update=False,
                              layout=W.Layout(width="220px"))
        self.lengths.observe(self.guarded("Setting the arm lengths")(self._lengths_changed), names="value")
        self.component_sets = W.Dropdown(options=[("Component set…", None)] + [
            (p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES.glob("*components*.json"))],
            value=None, layout=W.Layout(width="220px"))
        self.component_sets.observe(self.guarded("Opening the component set")(self._component_set), names="value")
        self.save_components = W.HTML("")
        self.vector_box = W.VBox([W.HBox(self.palette + [self.component_sets, self.save_components]),
                                  W.HBox([self.rotate_left, self.rotate_right, self.delete_button, self.lengths])],
                                 layout=W.Layout(display="none"))

        # program editor
        self.room_select = W.Select(options=[], rows=8, layout=W.Layout(width="150px"))
        self.room_select.observe(self.guarded("Selecting a room")(self._room_selected), names="value")
        self.room_name = W.Text(description="Name", layout=W.Layout(width="200px"))
        self.room_area = W.BoundedFloatText(description="Area m²", min=0.5, max=1000, value=10,
                                            layout=W.Layout(width="200px"))
        self.room_width = W.BoundedFloatText(description="Width m", min=0.0, max=100, value=0,
                                             layout=W.Layout(width="200px"))
        self.room_depth = W.BoundedFloatText(description="Depth m", min=0.0, max=100, value=0,
                                             layout=W.Layout(width="200px"))
        self.add_room = W.Button(description="Add", layout=W.Layout(width="auto"))
        self.update_room = W.Button(description="Update", layout=W.Layout(width="auto"))
        self.remove_room = W.Button(description="Remove", layout=W.Layout(width="auto"))
        self.add_room.on_click(self.guarded("Adding a room")(lambda _b: self._edit_room("add")))
        self.update_room.on_click(self.guarded("Updating the room")(lambda _b: self._edit_room("update")))
        self.remove_room.on_click(self.guarded("Removing the room")(lambda _b: self._edit_room("remove")))
        self.link_a = W.Dropdown(options=[], layout=W.Layout(width="120px"))
        self.link_b = W.Dropdown(options=[], layout=W.Layout(width="120px"))
        self.connect = W.Button(description="Connect", layout=W.Layout(width="auto"))
        self.disconnect = W.Button(description="Disconnect", layout=W.Layout(width="auto"))
        self.connect.on_click(self.guarded("Connecting")(lambda _b: self._edit_link(True)))
        self.disconnect.on_click(self.guarded("Disconnecting")(lambda _b: self._edit_link(False)))
        self.links_html = W.HTML()
        self.graph_canvas = Canvas(width=360, height=200, layout=W.Layout(width="360px", height="200px",
                                                                           border="1px solid #ccd"))
        self.graph_canvas.on_client_ready(lambda: self._draw_graph(reconnected=True))
        editor = W.VBox([W.HTML("<b>Program</b>"), W.HBox([self.room_select, W.VBox(
            [self.room_name, self.room_area, self.room_width, self.room_depth,
             W.HBox([self.add_room, self.update_room, self.remove_room])])]),
            W.HBox([self.link_a, self.link_b, self.connect, self.disconnect]), self.links_html, self.graph_canvas],
            layout=W.Layout(width="380px"))

        # synthesis and results
        self.synthesize_button = W.Button(description="Synthesize", button_style="primary")
        self.synthesize_button.on_click(self.guarded("Synthesize")(lambda _b: self.synthesize()))
        self.result_buttons = W.ToggleButtons(options=[], layout=W.Layout(display="none"))
        self.result_buttons.observe(self.guarded("Showing a result")(self._result_chosen), names="value")
        self.thumbs = W.HBox([])
        self.table = W.HTML()
        self.widget = W.VBox([self.mode_buttons, self.raster_box, self.vector_box,
                              W.HBox([self.view.widget, editor]),
                              W.HBox([self.synthesize_button, self.result_buttons]), self.thumbs, self.table,
                              self.image_widget])
        self._refresh_editor()
        self._refresh_save_link()
        self.load_image_file(IMAGES / "03_mondrian.png", quiet=True)

    # ---- document contract ---------------------------------------------------------------------
    def set_document(self, doc) -> None:
        if not isinstance(doc, Program):
            raise ValueError(f"the Irregular tab opens room programs, not {type(doc).__name__} documents")
        self.program = doc
        self.raster_result = None
        self.vector_result = None
        self.regions_slider.value = max(3, min(60, int(round(2.5 * len(doc.rooms)))))
        self._refresh_editor()
        self._refresh_results()
        self.view.redraw()

    def document(self):
        return self.program

    def new_document(self):
        return blank_program()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES.glob("*_program_*.json"))
                if "components" not in p.stem]

    def svg(self) -> Optional[str]:
        return to_svg(self.scene(), self.view.transform, self.view.width_px, self.view.height_px)

    # ---- raster input ----------------------------------------------------------------------------
    def load_image_bytes(self, data: bytes, name: str = "image", quiet: bool = False) -> None:
        rgb = decode_image(data)  # refuses bombs, truncation and non-images before decoding
        self.image_rgb = rgb
        self.image_name = name
        self.raster_result = None
        self._segment()
        if not quiet:
            self.status(f"Opened {name}: {rgb.shape[1]} x {rgb.shape[0]} px, {len(self.seg.regions)} regions")

    def load_image_file(self, path, quiet: bool = False) -> None:
        self.load_image_bytes(pathlib.Path(path).read_bytes(), pathlib.Path(path).name, quiet)

    def _uploaded(self, change) -> None:
        take_upload(self.upload, change, self.load_image_bytes, "upload")

    def _example_image(self, change) -> None:
        if change["new"]:
            self.load_image_file(change["new"])

    def _segment(self) -> None:
        if self.image_rgb is None:
            return
        seg = segment_image(self.image_rgb, regions=int(self.regions_slider.value),
                            scale_m_per_px=self.program.scale_m_per_px, method=self.method.value)
        self.seg, self.units, self.raster_result = seg, None, None
        self.image_widget.value = png_bytes(seg.image)
        h, w = seg.labels.shape
        self.view.fit((0, 0, w * seg.scale_m_per_px, h * seg.scale_m_per_px))
        self._refresh_results()

    # ---- vector input ------------------------------------------------------------------------------
    def _set_components(self, cs: ComponentSet) -> None:
        self.components = cs
        self.regions = detect_regions(cs)
        self._refresh_save_link()
        self.vector_result = None
        self._refresh_results()
        self.view.redraw()

    def _refresh_save_link(self) -> None:
        from lib.widgets.app import download_link  # the shell's data-URL anchor; no file is written
        self.save_components.value = download_link("Save walls", "components.json", "application/json",
                                                   self.components.to_json().encode("utf-8"))

    def _component_set(self, change) -> None:
        if change["new"]:
            cs = ComponentSet.from_json(pathlib.Path(change["new"]).read_text())
            self.selected = None
            self._set_components(cs)
            self.view.fit(cs.boundary_m)

    def add_component(self, kind: str) -> None:
        x0, y0, x1, y1 = self.components.boundary_m
        ids = {c.id for c in self.components.components}
        k = 1
        while f"{kind}{k}" in ids:
            k += 1
        comp = Component(f"{kind}{k}", kind, round((x0 + x1) / 2, 2), round((y0 + y1) / 2, 2), 0.0,
                         DEFAULT_LENGTHS[kind])
        self.selected = comp.id
        self._set_components(dataclasses.replace(self.components, components=self.components.components + (comp,)))
        self._show_selected()

    def _selected_component(self) -> Optional[Component]:
        return next((c for c in self.components.components if c.id == self.selected), None)

    def rotate_selected(self, degrees: float) -> None:
        c = self._selected_component()
        if c is None:
            raise ValueError("select a component first (click one of its walls)")
        self._set_components(self.components.with_component(
            dataclasses.replace(c, angle_deg=(c.angle_deg + degrees) % 360.0)))

    def delete_selected(self) -> None:
        c = self._selected_component()
        if c is None:
            raise ValueError("select a component first (click one of its walls)")
        self.selected = None
        self._set_components(dataclasses.replace(
            self.components, components=tuple(x for x in self.components.components if x.id != c.id)))
        self._show_selected()

    def _lengths_changed(self, change) -> None:
        c = self._selected_component()
        if c is None or not change["new"].strip():
            return
        try:
            values = tuple(float(v) for v in change["new"].replace(";", ",").split(","))
        except ValueError:
            raise ValueError(f"expected arm lengths in metres separated by commas, got {change['new']!r}") from None
        if len(values) != KINDS[c.kind] or not all(0 < v < 100 and math.isfinite(v) for v in values):
            raise ValueError(f"a {c.kind} needs {KINDS[c.kind]} positive lengths under 100 m")
        self._set_components(self.components.with_component(dataclasses.replace(c, lengths_m=values)))

    def _show_selected(self) -> None:
        c = self._selected_component()
        self.lengths.value = ", ".join(f"{v:g}" for v in c.lengths_m) if c else ""

    def _mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        if self.mode != "vector":
            return
        if kind in ("click", "drag_start"):
            if kind == "drag_start" and event.get("start_px"):
                x, y = self.view.transform.to_world(*event["start_px"])  # where the press was
            self.selected = nearest_component(self.components, x, y, self.view.tolerance_m(8))
            self._show_selected()
            self._drag_from = (x, y) if (kind == "drag_start" and self.selected) else None
            self.view.redraw("overlay")
        elif kind == "drag" and self._drag_from is not None:
            c = self._selected_component()
            dx, dy = x - self._drag_from[0], y - self._drag_from[1]
            moved = dataclasses.replace(c, x_m=self.view.snap(c.x_m + dx), y_m=self.view.snap(c.y_m + dy))
            if (moved.x_m, moved.y_m) != (c.x_m, c.y_m):
                self._drag_from = (self._drag_from[0] + moved.x_m - c.x_m, self._drag_from[1] + moved.y_m - c.y_m)
                self._set_components(self.components.with_component(moved))
        elif kind == "drag_end":
            self._drag_from = None

    # ---- program editor --------------------------------------------------------------------------
    def _refresh_editor(self) -> None:
        names = [r.name for r in self.program.rooms]
        self.room_select.options = names
        self.link_a.options = names
        self.link_b.options = names
        if len(names) > 1:
            self.link_b.value = names[1]
        self.links_html.value = "<div style='font:12px sans-serif'>Connections: " + (", ".join(
            f"{html.escape(a)}–{html.escape(b)}" for a, b in self.program.adjacency) or "none") + "</div>"
        self._draw_graph()

    def graph_layout(self) -> dict[str, tuple[float, float]]:
        """Node positions (px) of the connection graph: rooms on a circle, in program order."""
        names = [r.name for r in self.program.rooms]
        n = len(names)
        cx, cy, rad = 180.0, 100.0, 75.0
        return {nm: (cx + rad * math.cos(2 * math.pi * k / max(n, 1) - math.pi / 2),
                     cy + rad * math.sin(2 * math.pi * k / max(n, 1) - math.pi / 2)) for k, nm in enumerate(names)}

    def _draw_graph(self, reconnected: bool = False) -> None:
        pos = self.graph_layout()
        c = self.graph_canvas
        if reconnected:
            c._canvas_manager._current_canvas = None  # see lib.widgets.canvas (Voila reconnects)
        with hold_canvas():
            c.clear()
            c.stroke_style = "#7a8499"
            c.line_width = 1.5
            if self.program.adjacency:
                c.begin_path()
                for a, b in self.program.adjacency:
                    c.move_to(*pos[a])
                    c.line_to(*pos[b])
                c.stroke()
            c.font = "11px sans-serif"
            c.text_align = "center"
            c.text_baseline = "middle"
            for k, (nm, (x, y)) in enumerate(pos.items()):
                c.fill_style = FILLS[k % len(FILLS)]
                c.fill_circle(x, y, 13)
                c.stroke_style = "#2b2f3a"
                c.stroke_circle(x, y, 13)
                c.fill_style = "#1b1f24"
                c.fill_text(nm[:4], x, y)

    def _room_selected(self, change) -> None:
        if change["new"] is None:
            return
        r = self.program.room(change["new"])
        self.room_name.value = r.name
        self.room_area.value = r.area_m2
        self.room_width.value = r.width_m or 0.0
        self.room_depth.value = r.depth_m or 0.0

    def _edit_room(self, action: str) -> None:
        rooms = [r.to_dict() for r in self.program.rooms]
        adjacency = [list(p) for p in self.program.adjacency]
        entry = {"name": self.room_name.value.strip(), "area_m2": float(self.room_area.value),
                 "width_m": float(self.room_width.value) or None, "depth_m": float(self.room_depth.value) or None}
        current = self.room_select.value
        if action == "add":
            entry["kind"] = "room"
            rooms.append(entry)
        elif current is None:
            raise ValueError("select a room in the list first")
        elif action == "update":
            for r in rooms:
                if r["name"] == current:
                    r.update(entry)
                    r["id"] = entry["name"]
            adjacency = [[entry["name"] if n == current else n for n in p] for p in adjacency]
        else:
            if len(rooms) == 1:
                raise ValueError("a program needs at least one room")
            rooms = [r for r in rooms if r["name"] != current]
            adjacency = [p for p in adjacency if current not in p]
        try:
            self.program = _program_with(self.program, rooms, adjacency)
        except DocumentError as exc:
            raise ValueError(str(exc)) from None
        self._refresh_editor()
        self.changed()
        self.status(f"Program: {len(self.program.rooms)} rooms, {len(self.program.adjacency)} connections")

    def _edit_link(self, connect: bool) -> None:
        a, b = self.link_a.value, self.link_b.value
        if a is None or b is None or a == b:
            raise ValueError("choose two different rooms")
        pairs = [list(p) for p in self.program.adjacency if {a, b} != set(p)]
        if connect:
            pairs.append([a, b])
        self.program = _program_with(self.program, [r.to_dict() for r in self.program.rooms], pairs)
        self._refresh_editor()
        self.changed()

    # ---- synthesis ---------------------------------------------------------------------------------
    def synthesize(self) -> None:
        check_program_graph(self.program)  # a plain message before any work
        program = self.program
        if self.mode == "raster":
            if self.seg is None:
                raise ValueError("open an image first")
            seg = self.seg
            units = self.units

            def work(progress, cancel):
                u = units if units is not None else build_units(seg)
                return u, synthesize_raster(seg, program, units=u, progress=progress, cancel=cancel,
                                            time_limit_s=20.0)

            def done(out):
                self.units, res = out
                self.raster_result = res
                self.result_index = 0
                self._refresh_results()
                self.view.redraw()
                if res.status != "ok":
                    self.error(f"No layout met every connection ({res.status.replace('_', ' ')}); "
                               f"the best attempt is shown. Try more regions or another image.")
            self.run_in_background(work, done, "Synthesize layouts")
        else:
            cs = self.components

            def work(progress, cancel):
                return synthesize_vector(program, cs, progress=progress, cancel=cancel, time_limit_s=10.0)

            def done(res):
                self.vector_result = res
                self._refresh_results()
                self.view.redraw()
                if res.status == "no_match":
                    self.error("The walls enclose no arrangement with every required connection; "
                               "move or add components and try again.")
            self.run_in_background(work, done, "Synthesize from walls")

    def _result_chosen(self, change) -> None:
        if change["new"] is not None:
            self.result_index = int(change["new"])
            self._refresh_table()
            self.view.redraw()

    def _mode_changed(self, change) -> None:
        self.mode = change["new"]
        self.raster_box.layout.display = "flex" if self.mode == "raster" else "none"
        self.vector_box.layout.display = "flex" if self.mode == "vector" else "none"
        if self.mode == "vector":
            self.view.fit(self.components.boundary_m)
        elif self.seg is not None:
            h, w = self.seg.labels.shape
            self.view.fit((0, 0, w * self.seg.scale_m_per_px, h * self.seg.scale_m_per_px))
        self._refresh_results()

    # ---- drawing -------------------------------------------------------------------------------------
    def _layout_rooms(self):
        """(name, polygon, label) of the shown result."""
        if self.mode == "raster" and self.raster_result and self.raster_result.layouts:
            lay = self.raster_result.layouts[min(self.result_index, len(self.raster_result.layouts) - 1)]
            return [(r.name, r.polygon, f"{r.name} {r.area_m2:.1f}") for r in lay.rooms]
        if self.mode == "vector" and self.vector_result and self.vector_result.rooms:
            return [(r.name, r.polygon, f"{r.name} {r.quality:.2f}") for r in self.vector_result.rooms]
        return []

    def scene(self) -> list:
        prims = []
        if self.mode == "raster" and self.seg is not None:
            for reg in self.seg.regions:
                pts = _poly_points(reg.polygon)
                if pts:
                    prims.append(Poly(pts, stroke="#ffffff", width_px=1.5))
                    prims.append(Poly(pts, stroke="#303040", width_px=0.8, dash=True))
        if self.mode == "vector":
            prims.append(Poly(tuple((x, y) for x, y in (
                (self.components.boundary_m[0], self.components.boundary_m[1]),
                (self.components.boundary_m[2], self.components.boundary_m[1]),
                (self.components.boundary_m[2], self.components.boundary_m[3]),
                (self.components.boundary_m[0], self.components.boundary_m[3]))), fill="#ffffff"))
            if not (self.vector_result and self.vector_result.rooms):
                for k, reg in enumerate(self.regions):
                    pts = _poly_points(reg)
                    if pts:
                        prims.append(Poly(pts, fill="#eef2f8", stroke="#c8d0e0", width_px=1))
        for k, (name, poly, label) in enumerate(self._layout_rooms()):
            pts = _poly_points(poly)
            if pts:
                prims.append(Poly(pts, fill=FILLS[k % len(FILLS)], stroke="#2b2f3a", width_px=1.5, alpha=0.85))
        if self.mode == "vector":
            if self.vector_result and self.vector_result.rooms:
                for r in self.vector_result.rooms:
                    prims.append(Poly(_poly_points(r.template), stroke="#b03030", width_px=1.2, dash=True))
                walls = self.vector_result.components
            else:
                walls = self.components
            x0, y0, x1, y1 = walls.boundary_m
            prims.append(Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), stroke="#2b2f3a", width_px=3))
            outline = shapely.box(x0, y0, x1, y1)
            for c in walls.components:
                for a, b in c.segments():
                    # walls end at the outline, as in detect_regions; the part outside is faint
                    seg = shapely.LineString([a, b])
                    inside = seg.intersection(outline)
                    prims.append(Poly((a, b), stroke="#c0c6d2", width_px=1.5, closed=False))
                    for part in shapely.get_parts(inside):
                        if part.geom_type == "LineString" and part.length > 0:
                            prims.append(Poly(tuple(part.coords), stroke="#2b2f3a", width_px=3, closed=False))
        for name, poly, label in self._layout_rooms():
            if poly is not None and not poly.is_empty:
                p = poly.representative_point()
                prims.append(Text((p.x, p.y), label, size_px=11))
        return prims

    def _draw(self, view: CanvasView) -> None:
        if self.mode == "raster" and self.seg is not None and self.image_widget.value:
            h, w = self.seg.labels.shape
            s = self.seg.scale_m_per_px
            ax, ay = view.transform.to_screen(0, h * s)
            bx, by = view.transform.to_screen(w * s, 0)
            view.layer("grid").draw_image(self.image_widget, ax, ay, bx - ax, by - ay)
        draw_on_canvas(view.layer("plan"), view.transform, self.scene())
        c = self._selected_component() if self.mode == "vector" else None
        if c is not None:
            ov = view.layer("overlay")
            draw_on_canvas(ov, view.transform, [Poly((a, b), stroke="#e07020", width_px=5, closed=False)
                                                for a, b in c.segments()])

    def _refresh_results(self) -> None:
        n = 0
        if self.mode == "raster" and self.raster_result:
            n = len(self.raster_result.layouts)
        self.result_buttons.options = [(f"Result {i + 1}", i) for i in range(n)]
        self.result_buttons.layout.display = "flex" if n > 1 else "none"
        if n:
            self.result_buttons.value = min(self.result_index, n - 1)
        self._draw_thumbnails()
        self._refresh_table()

    def _draw_thumbnails(self) -> None:
        if not (self.mode == "raster" and self.raster_result and len(self.raster_result.layouts) > 1):
            self.thumbs.children = []
            return
        h, w = self.seg.labels.shape
        box = (0, 0, w * self.seg.scale_m_per_px, h * self.seg.scale_m_per_px)
        canvases = []
        for i, lay in enumerate(self.raster_result.layouts):
            c = Canvas(width=210, height=140, layout=W.Layout(width="210px", height="140px", border="1px solid #ccd"))
            t = ViewTransform.fit(box, 210, 140)
            prims = [Poly(_poly_points(r.polygon), fill=FILLS[k % len(FILLS)], stroke="#2b2f3a")
                     for k, r in enumerate(lay.rooms) if not r.polygon.is_empty]
            prims += [Text((r.polygon.representative_point().x, r.polygon.representative_point().y), r.name[:3],
                           size_px=9) for r in lay.rooms if not r.polygon.is_empty]
            _paint_thumbnail(c, t, prims)
            c.on_client_ready(lambda c=c, t=t, prims=prims: _paint_thumbnail(c, t, prims, reconnected=True))
            caption = (f"<small>Result {i + 1}: G {lay.geometric_cost:.2f}, areas off by "
                       f"{100 * lay.mean_area_error:.0f} % on average</small>")
            canvases.append(W.VBox([c, W.HTML(caption)]))
        self.thumbs.children = canvases

    def _refresh_table(self) -> None:
        if self.mode == "raster" and self.raster_result and self.raster_result.layouts:
            lay = self.raster_result.layouts[min(self.result_index, len(self.raster_result.layouts) - 1)]
            rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{100 * r.area_error:+.0f} %",
                     f"{r.shape_cost:.2f}", "whole region" if r.part is None else "split part") for r in lay.rooms]
            rows.append(("Sum", "", "", f"mean |{100 * lay.mean_area_error:.0f} %|", f"{lay.shape_cost:.2f}",
                         f"topology error {lay.topology_error}"))
            self.table.value = room_table(rows, ["Room", "Desired m² (Table 1)", "Actual m²", "Area error",
                                                 "Shape error g (Table 3)", "Region"])
        elif self.mode == "vector" and self.vector_result and self.vector_result.rooms:
            res = self.vector_result
            rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{r.quality:.2f}", f"{r.cost:.1f}")
                    for r in res.rooms]
            rows.append(("Mean", "", "", f"{res.mean_quality:.2f}", f"{res.iterations} moves, {res.seconds:.1f} s"))
            self.table.value = room_table(rows, ["Room", "Desired m²", "Actual m²", "m/A (Table 4)", "Cost eq. 9"])
        else:
            self.table.value = ""
