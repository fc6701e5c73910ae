"""The Precast tab: program editor, layout canvas (drag walls, swap rooms), casting and 3D views.

A thin view over ``lib.solvers.precast``: the page holds a ``Program`` and the latest
``LayoutResult`` (with an undo history), draws them, and runs the solver in the
background after every Generate, wall drag or swap.
"""
from __future__ import annotations

import base64
import html
import json

import math
import re
import pathlib
from dataclasses import replace
from typing import Optional

import ipywidgets as W
import numpy as np

from lib.model import DocumentError, Program, ProgramRoom, Weights
from lib.model.program import ROOM_KINDS
from lib.solvers.precast import (LayoutResult, find_segment, generate_layout, layout_variations, move_wall,
                                 swap_rooms)
from lib.solvers.precast.partition import check_program
from lib.widgets.canvas import CanvasView
from lib.widgets.page import Page
from lib.widgets.precast_draw import hex_rgb, iso_walls, layout_svg, panel_strips, room_colour

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "programs"
DEFAULT_EXAMPLE = EXAMPLES_DIR / "02_two_bedroom_flat.json"
MODES = ("Layout", "Casting", "3D", "Steps")
TIME_LIMIT_S = 8.0
FIRST_VIEW_TIME_LIMIT_S = 2.0
HISTORY_LENGTH = 50   # undo steps kept (each holds a layout and its casting)


def blank_program() -> Program:
    return Program(rooms=(ProgramRoom("living", 24.0, "living"), ProgramRoom("kitchen", 10.0, "kitchen"),
                          ProgramRoom("bedroom", 14.0, "bedroom"), ProgramRoom("bath", 5.0, "bath")),
                   adjacency=(("living", "kitchen"), ("living", "bedroom"), ("bedroom", "bath")),
                   outline_m=(9.0, 6.0), name="New program")


class PrecastPage(Page):
    """Precast tab for ``Program`` documents (Liu et al. 2013)."""

    title = "Precast"
    document_types = ("program",)

    def __init__(self, app):
        super().__init__(app)
        self.program: Program = Program.from_json(DEFAULT_EXAMPLE.read_text())
        self.result: Optional[LayoutResult] = None
        self.history: list[LayoutResult] = []
        self.variations: list[LayoutResult] = []
        self.storey = 0
        self.selected: Optional[str] = None
        self._drag = None
        self._graph_pos: dict[str, tuple[float, float]] = {}
        self._graph_pick: Optional[str] = None
        self._graph_drag: Optional[str] = None
        self._syncing = False

        # ---- program editor -------------------------------------------------------------
        self.rooms_box = W.VBox(layout=W.Layout(max_height="300px", overflow="auto"))
        self.add_room_button = W.Button(description="Add room", layout=W.Layout(width="auto"))
        self.add_room_button.on_click(self.guarded("Add room")(lambda _b: self._add_room()))
        self.outline_w = W.BoundedFloatText(description="Width m", min=1, max=200, step=0.1,
                                            layout=W.Layout(width="150px"), style={"description_width": "60px"})
        self.outline_h = W.BoundedFloatText(description="Depth m", min=1, max=200, step=0.1,
                                            layout=W.Layout(width="150px"), style={"description_width": "60px"})
        self.storeys = W.BoundedIntText(description="Storeys", min=1, max=10, layout=W.Layout(width="130px"),
                                        style={"description_width": "60px"})
        self.panels = W.Text(description="Panels m", continuous_update=False, layout=W.Layout(width="230px"),
                             style={"description_width": "60px"})
        self.thickness = W.BoundedFloatText(description="Wall m", min=0.05, max=1.0, step=0.01,
                                            layout=W.Layout(width="140px"), style={"description_width": "60px"})
        self.lambdas = {k: W.FloatSlider(value=1.0, min=0.0, max=5.0, step=0.1, description=f"λ {k}",
                                         continuous_update=False, layout=W.Layout(width="260px"))
                        for k in ("area", "aspect", "boundary", "precast")}
        for wdg in (self.outline_w, self.outline_h, self.storeys, self.panels, self.thickness,
                    *self.lambdas.values()):
            wdg.observe(self.guarded("Edit program")(self._settings_changed), names="value")
        self.graph = CanvasView(width_px=360, height_px=280, on_error=lambda a, e: self.error(f"{a} failed: {e}"))
        self.graph.draw_grid = False
        self.graph.fit((0, 0, 10, 8))
        self.graph.on_draw(self._draw_graph)
        self.graph.on_mouse(self._graph_mouse)

        # ---- layout view ------------------------------------------------------------------
        self.view = CanvasView(width_px=760, height_px=520, on_error=lambda a, e: self.error(f"{a} failed: {e}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw_view, layer="plan")
        self.view.on_draw(self._draw_overlay, layer="overlay")
        self.view.on_mouse(self._view_mouse)
        self.generate_button = W.Button(description="Generate", button_style="primary",
                                        tooltip="Partition, optimize, regenerate and cast the program")
        self.generate_button.on_click(self.guarded("Generate layout")(lambda _b: self.generate()))
        self.variations_button = W.Button(description="Variations", tooltip="Three variations side by side (Fig. 6)")
        self.variations_button.on_click(self.guarded("Variations")(lambda _b: self.make_variations()))
        self.undo_button = W.Button(description="Undo", disabled=True)
        self.undo_button.on_click(self.guarded("Undo")(lambda _b: self.undo()))
        self.send_button = W.Button(description="Send to Structure", disabled=True,
                                    tooltip="Open this layout as a building in the Structure tab")
        self.send_button.on_click(self.guarded("Send to Structure")(lambda _b: self.send_to_structure()))
        # the header's Save keeps the program; the layout itself is kept and reopened here
        self.layout_link = W.HTML("")
        self.layout_upload = W.FileUpload(accept=".json,application/json", multiple=False, description="Open layout",
                                          tooltip="Reopen a layout saved with Download layout JSON",
                                          layout=W.Layout(width="auto"))
        self.layout_upload.observe(self.guarded("Open layout")(self._layout_uploaded), names="value")
        self.storey_buttons = W.ToggleButtons(options=[("Storey 0", 0)], value=0,
                                              style={"button_width": "80px"})
        self.storey_buttons.observe(self.guarded("Show storey")(self._storey_changed), names="value")
        self.mode = W.ToggleButtons(options=MODES, value="Layout", style={"button_width": "80px"})
        self.mode.observe(self.guarded("Change view")(lambda _c: self._mode_changed()), names="value")
        self.step = W.IntSlider(value=0, min=0, max=0, description="Step", continuous_update=True,
                                layout=W.Layout(width="360px", display="none"))
        self.step.observe(self.guarded("Show step")(lambda _c: self.view.redraw()), names="value")
        self.play = W.Play(value=0, min=0, max=0, interval=800, layout=W.Layout(display="none"),
                           description="Watch the steps of Fig. 4")
        W.jslink((self.play, "value"), (self.step, "value"))
        self.step_label = W.HTML("")
        self.which = W.ToggleButtons(options=["Optimized", "Direct"], value="Optimized",
                                     style={"button_width": "80px"}, layout=W.Layout(display="none"))
        self.which.observe(self.guarded("Show casting")(lambda _c: self.view.redraw()), names="value")
        self.info = W.HTML("Press <b>Generate</b> to lay out the program.")
        self.variations_box = W.HBox(layout=W.Layout(flex_flow="row wrap"))

        settings = W.VBox([W.HBox([self.outline_w, self.outline_h, self.storeys]),
                           W.HBox([self.panels, self.thickness]),
                           *self.lambdas.values()])
        editor = W.VBox([W.HTML("<b>Rooms</b> (name, kind, area m², storey)"), self.rooms_box, self.add_room_button,
                         W.HTML("<b>Connections</b>: click two rooms to link or unlink them, drag to arrange"),
                         self.graph.widget, settings], layout=W.Layout(width="420px"))
        main = W.VBox([W.HBox([self.generate_button, self.variations_button, self.undo_button, self.send_button,
                               self.layout_upload, self.layout_link], layout=W.Layout(align_items="center")),
                       W.HBox([self.storey_buttons, self.mode]),
                       W.HBox([self.play, self.step, self.step_label, self.which]),
                       self.view.widget, self.info,
                       W.HTML("<small>Drag an inner wall to move it; click two rooms to swap them.</small>"),
                       self.variations_box])
        self.widget = W.HBox([editor, main])
        self._load_program_into_widgets()
        # the default example's layout, casting and 3D are there on first view (a few tens of ms)
        self.guarded("Generate layout")(self._generate_now)(FIRST_VIEW_TIME_LIMIT_S)

    # ---- Page contract ------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        if not isinstance(doc, Program):
            raise ValueError("the Precast tab opens program documents")
        check_program(doc)
        self.program = doc
        self.result = None
        self.history = []
        self.variations = []
        self.variations_box.children = ()
        self._graph_pos = {}
        self._load_program_into_widgets()
        self.generate()

    def document(self):
        return self.program

    def new_document(self):
        return blank_program()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def svg(self) -> Optional[str]:
        if self.result is None:
            return None
        casting = self.result.casting if self.mode.value == "Casting" else None
        return layout_svg(self._shown_layout(), self.storey, casting,
                          optimized=not (casting and self.which.value == "Direct"))

    # ---- program editing ---------------------------------------------------------------------------
    def _load_program_into_widgets(self) -> None:
        self._syncing = True
        try:
            p = self.program
            W_, H_ = p.outline_m or (10.0, 8.0)
            self.outline_w.value, self.outline_h.value = float(W_), float(H_)
            self.storeys.value = p.storeys
            self.panels.value = ", ".join(f"{w:g}" for w in p.panels_m)
            self.thickness.value = p.wall_thickness_m
            for k, s in self.lambdas.items():
                s.value = getattr(p.weights, k)
            self._rebuild_room_rows()
            self.storey_buttons.options = [(f"Storey {s}", s) for s in range(p.storeys)]
            self.storey = min(self.storey, p.storeys - 1)
            self.storey_buttons.value = self.storey
        finally:
            self._syncing = False
        self.graph.redraw()

    def _rebuild_room_rows(self) -> None:
        rows = []
        for i, r in enumerate(self.program.rooms):
            name = W.Text(value=r.name, continuous_update=False, layout=W.Layout(width="110px"))
            kind = W.Dropdown(options=ROOM_KINDS, value=r.kind, layout=W.Layout(width="95px"))
            area = W.BoundedFloatText(value=r.area_m2, min=0.5, max=10000, step=0.5, layout=W.Layout(width="75px"))
            storey = W.BoundedIntText(value=r.storey, min=0, max=9, layout=W.Layout(width="50px"))
            delete = W.Button(description="✕", tooltip=f"Remove {r.name}", layout=W.Layout(width="32px"))
            for field, wdg in (("name", name), ("kind", kind), ("area_m2", area), ("storey", storey)):
                handler = self.guarded("Edit room")(
                    lambda ch, i=i, field=field: self._edit_room(i, field, ch["new"]))
                wdg.observe(handler, names="value")
            delete.on_click(self.guarded("Remove room")(lambda _b, i=i: self._remove_room(i)))
            rows.append(W.HBox([name, kind, area, storey, delete]))
        self.rooms_box.children = rows

    def _set_program(self, program: Program) -> None:
        """Validate an edited program through its JSON reader (every document check runs)."""
        self.program = Program.from_dict(program.to_dict())
        self.changed()
        self.graph.redraw()

    def _edit_room(self, i: int, field: str, value) -> None:
        if self._syncing:
            return
        rooms = list(self.program.rooms)
        old = rooms[i]
        adjacency = self.program.adjacency
        if field == "name":
            value = str(value).strip()
            if not value:
                raise ValueError("a room needs a name")
            if value in {r.name for r in rooms if r is not old}:
                raise ValueError(f"there is already a room named {value!r}")
            adjacency = tuple(tuple(value if n == old.name else n for n in pair) for pair in adjacency)
            rooms[i] = replace(old, name=value, id=value)
            if old.name in self._graph_pos:
                self._graph_pos[value] = self._graph_pos.pop(old.name)
        else:
            rooms[i] = replace(old, **{field: value})
        try:
            self._set_program(replace(self.program, rooms=tuple(rooms), adjacency=adjacency))
        except DocumentError:
            self._load_program_into_widgets()
            raise
        self.status(f"Room {rooms[i].name} changed; press Generate for a new layout")

    def _add_room(self) -> None:
        names = {r.name for r in self.program.rooms}
        n = 1
        while f"room{n}" in names:
            n += 1
        room = ProgramRoom(f"room{n}", 9.0, "room", min(self.storey, self.program.storeys - 1))
        self._set_program(replace(self.program, rooms=self.program.rooms + (room,)))
        self._rebuild_room_rows()
        self.status(f"Added {room.name}; connect it in the graph")

    def _remove_room(self, i: int) -> None:
        if len(self.program.rooms) <= 1:
            raise ValueError("a program needs at least one room")
        gone = self.program.rooms[i].name
        rooms = self.program.rooms[:i] + self.program.rooms[i + 1:]
        adjacency = tuple(p for p in self.program.adjacency if gone not in p)
        self._set_program(replace(self.program, rooms=rooms, adjacency=adjacency))
        self._rebuild_room_rows()
        self.status(f"Removed {gone}")

    def _settings_changed(self, _change) -> None:
        if self._syncing:
            return
        try:
            panels = tuple(float(v) for v in self.panels.value.replace(";", ",").split(",") if v.strip())
        except ValueError:
            raise ValueError(f"expected panel widths in metres separated by commas, got {self.panels.value!r}")
        storeys = int(self.storeys.value)
        rooms = self.program.rooms
        if any(r.storey >= storeys for r in rooms):
            rooms = tuple(replace(r, storey=min(r.storey, storeys - 1)) for r in rooms)
        weights = Weights(**{k: float(s.value) for k, s in self.lambdas.items()})
        try:
            outline = (float(self.outline_w.value), float(self.outline_h.value))
            self._set_program(replace(self.program, outline_m=outline, storeys=storeys, panels_m=panels,
                                      wall_thickness_m=float(self.thickness.value), weights=weights, rooms=rooms))
        except DocumentError:
            self._load_program_into_widgets()
            raise
        self._syncing = True
        try:
            self.storey_buttons.options = [(f"Storey {s}", s) for s in range(storeys)]
        finally:
            self._syncing = False
        self.status("Program changed; press Generate for a new layout")

    def toggle_connection(self, a: str, b: str) -> None:
        """Add the connection a–b, or remove it if present."""
        if a == b:
            raise ValueError("a room cannot connect to itself")
        pairs = list(self.program.adjacency)
        key = {a, b}
        kept = [p for p in pairs if set(p) != key]
        if len(kept) == len(pairs):
            kept.append((a, b))
            msg = f"Connected {a} and {b}"
        else:
            msg = f"Disconnected {a} and {b}"
        self._set_program(replace(self.program, adjacency=tuple(kept)))
        self.status(msg)

    # ---- connection graph canvas ------------------------------------------------------------------------
    def graph_positions(self) -> dict[str, tuple[float, float]]:
        names = [r.name for r in self.program.rooms]
        missing = [n for n in names if n not in self._graph_pos]
        for k, n in enumerate(missing):
            a = 2 * math.pi * (names.index(n)) / max(1, len(names))
            self._graph_pos[n] = (5.0 + 3.8 * math.cos(a), 4.0 + 3.2 * math.sin(a))
        return {n: self._graph_pos[n] for n in names}

    def _graph_hit(self, x, y) -> Optional[str]:
        best, dist = None, 0.6
        for n, (px, py) in self.graph_positions().items():
            d = math.hypot(px - x, py - y)
            if d < dist:
                best, dist = n, d
        return best

    def _graph_mouse(self, kind, x, y, event) -> None:
        if kind == "click":
            hit = self._graph_hit(x, y)
            if hit is None:
                self._graph_pick = None
            elif self._graph_pick is None:
                self._graph_pick = hit
                self.status(f"{hit} picked; click another room to link or unlink it")
            elif hit == self._graph_pick:
                self._graph_pick = None
            else:
                a, self._graph_pick = self._graph_pick, None
                self.toggle_connection(a, hit)
            self.graph.redraw()
        elif kind == "drag_start":
            sx, sy = self.graph.transform.to_world(*event["start_px"])
            self._graph_drag = self._graph_hit(sx, sy)
        elif kind == "drag" and self._graph_drag:
            self._graph_pos[self._graph_drag] = (x, y)
            self.graph.redraw("plan")
        elif kind == "drag_end":
            self._graph_drag = None

    def _draw_graph(self, view) -> None:
        c = view.layer("plan")
        pos = self.graph_positions()
        tr = view.transform
        segs = []
        missing = set(map(frozenset, self.result.missing_adjacencies)) if self.result else set()
        ok, bad = [], []
        for a, b in self.program.adjacency:
            (ax, ay), (bx, by) = tr.to_screen(*pos[a]), tr.to_screen(*pos[b])
            (bad if frozenset((a, b)) in missing else ok).append([[ax, ay], [bx, by]])
        c.line_width = 2
        if ok:
            c.stroke_style = "#6b7a90"
            c.stroke_line_segments(np.array(ok, dtype=float))
        if bad:
            c.stroke_style = "#d62828"
            c.stroke_line_segments(np.array(bad, dtype=float))
        total = max(sum(r.area_m2 for r in self.program.rooms), 1.0)
        xs, ys, rs, cols = [], [], [], []
        for r in self.program.rooms:
            px, py = tr.to_screen(*pos[r.name])
            xs.append(px)
            ys.append(py)
            rs.append(8 + 40 * math.sqrt(r.area_m2 / total))
            cols.append(hex_rgb(room_colour(r.kind)))
        c.fill_styled_circles(np.array(xs), np.array(ys), np.array(rs), np.array(cols))
        c.stroke_style = "#333"
        c.line_width = 1
        c.stroke_circles(np.array(xs), np.array(ys), np.array(rs))
        if self._graph_pick:
            px, py = tr.to_screen(*pos[self._graph_pick])
            c.stroke_style = "#1d4ed8"
            c.line_width = 3
            c.stroke_circle(px, py, 12 + 40 * math.sqrt(self.program.room(self._graph_pick).area_m2 / total))
        c.fill_style = "#111"
        c.font = "11px sans-serif"
        c.text_align = "center"
        for r, px, py in zip(self.program.rooms, xs, ys):
            c.fill_text(r.name, px, py + 4)

    # ---- solver runs ------------------------------------------------------------------------------------
    def generate(self) -> None:
        program = self.program
        check_program(program)
        self.run_in_background(lambda progress, cancel: generate_layout(program, time_limit_s=TIME_LIMIT_S,
                                                                          cancel=cancel, progress=progress),
                               self._accept, "Generate layout")

    def _generate_now(self, time_limit_s: float) -> None:
        """Lay out the program in this thread (for the page's first view, before the shell exists)."""
        self._accept(generate_layout(self.program, time_limit_s=time_limit_s), notify=False)

    def move_wall_at(self, storey: int, x_m: float, y_m: float, offset_m: float) -> None:
        layout = self._current_layout()
        from lib.solvers.precast import apply_wall_move
        seg = find_segment(layout, storey, x_m, y_m, tolerance_m=max(0.3, self.view.tolerance_m(8)))
        apply_wall_move(layout, seg, offset_m)  # refuse at once, in plain words, before any work
        self.run_in_background(lambda progress, cancel: move_wall(layout, storey, x_m, y_m, offset_m,
                                                                  time_limit_s=TIME_LIMIT_S, cancel=cancel,
                                                                  progress=progress),
                               self._accept, "Move wall")

    def swap(self, a: str, b: str) -> None:
        layout = self._current_layout()
        from lib.solvers.precast import apply_swap
        apply_swap(layout, a, b)  # refuse early with a plain message
        self.run_in_background(lambda progress, cancel: swap_rooms(layout, a, b, time_limit_s=TIME_LIMIT_S,
                                                                   cancel=cancel, progress=progress),
                               self._accept, f"Swap {a} and {b}")

    def make_variations(self) -> None:
        program = self.program
        check_program(program)
        self.run_in_background(lambda progress, cancel: layout_variations(program, 3, seed=len(self.variations),
                                                                          time_limit_s=3 * TIME_LIMIT_S,
                                                                          cancel=cancel, progress=progress),
                               self._show_variations, "Variations")

    def _current_layout(self):
        if self.result is None:
            raise ValueError("generate a layout first")
        return self.result.layout

    def _accept(self, result: LayoutResult, notify: bool = True) -> None:
        if self.result is not None:
            self.history = (self.history + [self.result])[-HISTORY_LENGTH:]
        self.result = result
        self.undo_button.disabled = not self.history
        self.send_button.disabled = False
        self.step.max = max(0, len(result.regeneration.steps) if result.regeneration else 0)
        self.play.max = self.step.max
        self.step.value = self.step.max
        self._mode_changed()
        self._update_info()
        self.graph.redraw()
        if notify:
            self.changed()

    def undo(self) -> None:
        if not self.history:
            raise ValueError("nothing to undo")
        self.result = self.history.pop()
        self.undo_button.disabled = not self.history
        self._update_info()
        self.view.redraw()
        self.graph.redraw()
        self.status("Undone")

    def send_to_structure(self) -> None:
        self._current_layout()
        self.app.send(self.result.building())
        self.status("Layout sent to the Structure tab as a building")

    def _show_variations(self, results) -> None:
        self.variations = list(results)
        boxes = []
        for k, res in enumerate(self.variations):
            view = CanvasView(width_px=230, height_px=170)
            view.draw_grid = False
            W_, H_ = res.layout.outline_m
            view.fit((-0.3, -0.3, W_ + 0.3, H_ + 0.3))
            view.on_draw(lambda v, res=res: self._draw_rooms(v, res.layout, self.storey, labels=False))
            view.redraw()
            use = W.Button(description=f"Use variation {k + 1}", layout=W.Layout(width="auto"))
            use.on_click(self.guarded("Use variation")(lambda _b, res=res: self._accept(res)))
            c = res.casting
            boxes.append(W.VBox([view.canvas, W.HTML(f"<small>{c.cuts_optimized} cuts, "
                                                     f"{len(res.missing_adjacencies)} missing</small>"), use]))
        self.variations_box.children = boxes

    def layout_json(self) -> Optional[str]:
        """The current layout as the CLI's ``layout`` JSON (with its program): what Open layout reads."""
        return json.dumps(self.result.to_dict(), indent=1) if self.result is not None else None

    def open_layout(self, text: str) -> None:
        """Show a saved layout again: its program goes to the editor, the layout is cast as it is."""
        from lib.model import parse_json
        from lib.solvers.precast import Layout, run_pipeline
        layout = Layout.from_dict(parse_json(text))
        check_program(layout.program)
        self.program = layout.program
        self._graph_pos = {}
        self.variations = []
        self.variations_box.children = ()
        self._load_program_into_widgets()
        self.run_in_background(lambda progress, cancel: run_pipeline(layout, optimize=False, time_limit_s=TIME_LIMIT_S,
                                                                     cancel=cancel, progress=progress),
                               self._accept, "Open layout")

    def _layout_uploaded(self, change) -> None:
        files = change["new"]
        if not files:
            return
        f = files[0]
        try:
            text = bytes(f["content"]).decode("utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"{f.get('name', 'the file')} is not a text file") from None
        try:
            self.open_layout(text)
        finally:
            self.layout_upload.value = ()

    def _update_layout_link(self) -> None:
        text = self.layout_json()
        if text is None:
            self.layout_link.value = ""
            return
        name = re.sub(r"[^A-Za-z0-9]+", "_", self.program.name or "").strip("_").lower()
        b64 = base64.b64encode(text.encode("utf-8")).decode("ascii")
        self.layout_link.value = (f'<a class="archistat-link" download="{html.escape(name or "layout")}_layout.json" '
                                  f'href="data:application/json;base64,{b64}">Download layout JSON</a>')

    def _update_info(self) -> None:
        self._update_layout_link()
        r = self.result
        if r is None:
            self.info.value = ""
            return
        c = r.casting
        miss = ", ".join(f"{a}–{b}" for a, b in r.missing_adjacencies) or "none"
        routes = "; ".join(" → ".join(route) for route in r.routes if len(route) > 2)
        cost = f"C {r.proxy.cost_before:.2f} → {r.proxy.cost_after:.2f}" if r.proxy else ""
        self.info.value = (f"<b>Cuts</b> direct {c.cuts_direct} → optimized {c.cuts_optimized} "
                           f"({c.panels and sum(c.panels)} panels, {c.special_panels} above/below openings, "
                           f"walls moved ≤ {c.max_shift_m:.2f} m) · {cost} · <b>missing connections</b>: {miss}"
                           + (f" · restored through {routes}" if routes else "")
                           + "".join(f"<br>{html.escape(s)}" for s in r.impossible))

    # ---- layout canvas --------------------------------------------------------------------------------------
    def _storey_changed(self, change) -> None:
        if self._syncing:
            return
        self.storey = int(change["new"])
        self.selected = None
        self.view.redraw()

    def _mode_changed(self) -> None:
        self.step.layout.display = "flex" if self.mode.value == "Steps" else "none"
        self.play.layout.display = self.step.layout.display
        self.step_label.layout.display = self.step.layout.display
        self.which.layout.display = "flex" if self.mode.value == "Casting" else "none"
        if self.mode.value == "3D":
            self._fit_3d()
        elif self.result is not None:
            W_, H_ = self.result.layout.outline_m
            self.view.fit((-0.5, -0.5, W_ + 0.5, H_ + 0.5))
        else:
            self.view.redraw()

    def _fit_3d(self) -> None:
        if self.result is None:
            return
        floor, boxes = iso_walls(self.result.layout, self.storey)
        pts = np.vstack([floor] + [f for b in boxes for f in b["faces"]])
        self.view.fit((pts[:, 0].min() - 0.5, pts[:, 1].min() - 0.5, pts[:, 0].max() + 0.5, pts[:, 1].max() + 0.5))

    def _shown_layout(self):
        r = self.result
        if r is None:
            return None
        mode = self.mode.value
        if mode == "Casting" and self.which.value == "Direct":
            return r.regeneration.layout if r.regeneration is not None else r.start
        if mode == "Steps" and r.regeneration is not None:
            k = self.step.value
            if k == 0:
                self.step_label.value = "before the optimization"
                return r.start
            step = r.regeneration.steps[min(k, len(r.regeneration.steps)) - 1]
            self.step_label.value = step.label
            return step.layout
        return r.layout

    def _draw_rooms(self, view, layout, storey, labels=True, alpha=1.0) -> None:
        c = view.layer("plan")
        tr = view.transform
        xs, ys, ws, hs, cols = [], [], [], [], []
        for i in layout.storey_rooms(storey):
            r = layout.rooms[i]
            for p in r.parts:
                x0, y0 = tr.to_screen(p[0], p[3])
                x1, y1 = tr.to_screen(p[2], p[1])
                xs.append(x0)
                ys.append(y0)
                ws.append(x1 - x0)
                hs.append(y1 - y0)
                cols.append(hex_rgb(room_colour(r.kind)))
        if xs:
            c.fill_styled_rects(np.array(xs), np.array(ys), np.array(ws), np.array(hs), np.array(cols), alpha)
            c.stroke_style = "#8a8f98"
            c.line_width = 1
            c.stroke_rects(np.array(xs), np.array(ys), np.array(ws), np.array(hs))
        if labels:
            c.fill_style = "#111"
            c.font = "12px sans-serif"
            c.text_align = "center"
            for i in layout.storey_rooms(storey):
                r = layout.rooms[i]
                big = max(r.parts, key=lambda p: (p[2] - p[0]) * (p[3] - p[1]))
                px, py = tr.to_screen((big[0] + big[2]) / 2, (big[1] + big[3]) / 2)
                c.fill_text(r.name, px, py)
                c.fill_text(f"{r.area_m2:.1f}/{r.target_m2:.0f} m²", px, py + 14)

    def _draw_walls(self, view, layout, storey) -> None:
        from lib.solvers.precast import wall_segments
        c = view.layer("plan")
        tr = view.transform
        segs = [[tr.to_screen(w.x0, w.y0), tr.to_screen(w.x1, w.y1)] for w in wall_segments(layout, storey)]
        if segs:
            c.stroke_style = "#9aa3ad" if self.mode.value == "Casting" else "#2b2f36"
            c.line_width = max(2.0, layout.program.wall_thickness_m * tr.scale_px_per_m)
            c.line_cap = "square"
            c.stroke_line_segments(np.array(segs, dtype=float))

    def _draw_view(self, view) -> None:
        if self.result is None:
            return
        mode = self.mode.value
        if mode == "3D":
            self._draw_3d(view)
            return
        layout = self._shown_layout()
        if mode == "Steps" and self.step.value in (1, 2):   # proxies may overlap: see-through
            self._draw_rooms(view, layout, self.storey, alpha=0.55)
        else:
            self._draw_rooms(view, layout, self.storey)
            self._draw_walls(view, layout, self.storey)
        if mode == "Casting":
            self._draw_panels(view)

    def _draw_overlay(self, view) -> None:
        if self.result is None:
            return
        o = view.layer("overlay")
        tr = view.transform
        if self.selected and self.mode.value == "Layout":
            r = self.result.layout.room(self.selected)
            o.stroke_style = "#1d4ed8"
            o.line_width = 3
            for p in r.parts:
                x0, y0 = tr.to_screen(p[0], p[3])
                x1, y1 = tr.to_screen(p[2], p[1])
                o.stroke_rect(x0, y0, x1 - x0, y1 - y0)
        if self._drag is not None:
            seg, offset = self._drag
            dx, dy = (0, offset) if seg.is_horizontal else (offset, 0)
            a, b = tr.to_screen(seg.x0 + dx, seg.y0 + dy), tr.to_screen(seg.x1 + dx, seg.y1 + dy)
            o.stroke_style = "#e76f51"
            o.line_width = 4
            o.stroke_line(a[0], a[1], b[0], b[1])

    def _draw_panels(self, view) -> None:
        c = view.layer("plan")
        tr = view.transform
        strips = panel_strips(self.result.casting, self.storey, optimized=self.which.value != "Direct")
        for cut, colour in ((False, (91, 107, 127)), (True, (214, 40, 40))):
            sel = [s for s in strips if s[4] == cut]
            if not sel:
                continue
            a = np.array([tr.to_screen(s[0], s[3]) for s in sel])
            b = np.array([tr.to_screen(s[2], s[1]) for s in sel])
            w, h = np.maximum(b[:, 0] - a[:, 0], 1.0), np.maximum(b[:, 1] - a[:, 1], 1.0)
            c.fill_style = "#%02x%02x%02x" % colour
            c.fill_rects(a[:, 0], a[:, 1], w, h)
            c.stroke_style = "#ffffff"
            c.line_width = 1
            c.stroke_rects(a[:, 0], a[:, 1], w, h)

    def _draw_3d(self, view) -> None:
        c = view.layer("plan")
        tr = view.transform
        floor, boxes = iso_walls(self.result.layout, self.storey, casting=self.result.casting)

        def screen(poly):
            return np.array([tr.to_screen(x, y) for x, y in poly])

        c.fill_style = "#f4f1ea"
        c.fill_polygon(screen(floor))
        for b in boxes:   # painter's order: far to near, each wall with its panels
            faces = [screen(f) for f in b["faces"]]
            c.fill_styled_polygons(faces, np.array([hex_rgb(col) for col in b["colours"]]))
            if b["panels"]:
                quads = [screen(q) for q, _ in b["panels"]]
                cols = np.array([(214, 40, 40) if cut else (201, 196, 187) for _, cut in b["panels"]])
                c.fill_styled_polygons(quads, cols)
                c.stroke_style = "#7d776d"
                c.line_width = 0.6
                c.stroke_polygons(quads)
            c.stroke_style = "#6b665e"
            c.line_width = 0.6
            c.stroke_polygons(faces)

    def room_at(self, x_m: float, y_m: float) -> Optional[str]:
        if self.result is None:
            return None
        lay = self.result.layout
        for i in lay.storey_rooms(self.storey):
            r = lay.rooms[i]
            if any(p[0] <= x_m <= p[2] and p[1] <= y_m <= p[3] for p in r.parts):
                return r.name
        return None

    def _view_mouse(self, kind, x, y, event) -> None:
        if self.result is None or self.mode.value != "Layout":
            return
        if kind == "drag_start":
            sx, sy = self.view.transform.to_world(*event["start_px"])
            try:
                seg = find_segment(self.result.layout, self.storey, sx, sy,
                                   tolerance_m=max(0.15, self.view.tolerance_m(8)))
            except ValueError:
                self._drag = None
                return
            self._drag = (seg, 0.0)
        elif kind == "drag" and self._drag is not None:
            seg, _ = self._drag
            sx, sy = self.view.transform.to_world(*event["start_px"])
            offset = (y - sy) if seg.is_horizontal else (x - sx)
            self._drag = (seg, round(offset / 0.05) * 0.05)
            self.view.redraw("overlay")
        elif kind == "drag_end" and self._drag is not None:
            seg, offset = self._drag
            self._drag = None
            self.view.redraw("overlay")
            if abs(offset) < 0.05 - 1e-9:
                return
            self.move_wall_at(self.storey, (seg.x0 + seg.x1) / 2, (seg.y0 + seg.y1) / 2, offset)
        elif kind == "click":
            hit = self.room_at(x, y)
            if hit is None or hit == self.selected:
                self.selected = None
            elif self.selected is None:
                self.selected = hit
                self.status(f"{hit} selected; click another room to swap them")
            else:
                a, self.selected = self.selected, None
                self.view.redraw("overlay")
                self.swap(a, hit)
            self.view.redraw("overlay")
