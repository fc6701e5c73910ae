"""The plan editor for ``Building`` documents, on the canvas base.

Every edit is one command on one undo/redo stack: the stack holds (label, before, after)
documents, which the frozen model makes cheap. A drag shows a preview document while the
button is held; on release the preview is validated and either committed as one command or
dropped with a message, so an invalid drag never reaches the document.

After every edit the editor runs the checks registered with ``add_check`` and draws their
overlays; with none registered it draws the plan alone.
"""
from __future__ import annotations

import logging
import time
from dataclasses import replace
from typing import Callable, Optional

import ipywidgets as W

from lib import plan_edit as E
from lib.model import Building, DocumentError
from lib.render import Circle, Poly, draw_on_canvas, plan_scene, rect_poly, scene_bounds
from lib.widgets.canvas import CanvasView
from lib.widgets.page import plain_message

log = logging.getLogger(__name__)

TOOLS = (("Select", "select"), ("Boundary", "boundary"), ("Projection", "projection"), ("Room", "room"),
         ("Stair", "stair"), ("Void", "void"), ("Door", "door"), ("Window", "window"), ("Column", "column"),
         ("Beam", "beam"))
SELECT = "#1f6feb"
MAX_HISTORY = 200


class History:
    """Undo/redo over whole documents: ``push(label, before, after)``."""

    def __init__(self):
        self.items: list[tuple[str, object, object]] = []
        self.index = 0

    def push(self, label: str, before, after) -> None:
        del self.items[self.index:]
        self.items.append((label, before, after))
        if len(self.items) > MAX_HISTORY:
            del self.items[0]
        self.index = len(self.items)

    def can_undo(self) -> bool:
        return self.index > 0

    def can_redo(self) -> bool:
        return self.index < len(self.items)

    def undo(self):
        self.index -= 1
        label, before, _ = self.items[self.index]
        return label, before

    def redo(self):
        label, _, after = self.items[self.index]
        self.index += 1
        return label, after

    def clear(self) -> None:
        self.items.clear()
        self.index = 0


def _fnum(description: str, width: str = "150px") -> W.FloatText:
    return W.FloatText(description=description, step=0.05, continuous_update=False,
                       layout=W.Layout(width=width), style={"description_width": "62px"})


class PlanEditor:
    """Edit a multi-storey plan: tools, selection, drags, properties, levels, undo/redo.

    Parameters
    ----------
    building : Building
        The document to start with.
    report, report_error : callable
        Status-line callbacks (plain sentences).
    on_change : callable, optional
        Called with the editor after the document changed (the shell refreshes Save).
    """

    def __init__(self, building: Building, report: Callable[[str], None] = lambda m: None,
                 report_error: Callable[[str], None] = lambda m: None,
                 on_change: Optional[Callable[["PlanEditor"], None]] = None,
                 width_px: int = 760, height_px: int = 520):
        self.report = report
        self.report_error = report_error
        self.on_change = on_change
        self.building = building.validated()
        self.level_index = 0
        self.tool = "select"
        self.selected: Optional[str] = None
        self.history = History()
        self.checks: list[tuple[str, Callable, Callable]] = []
        self.results: dict[str, object] = {}
        self.drag_check: Optional[Callable] = None
        self.red_ids: set[str] = set()
        self.flash_ids: set[str] = set()
        self._select_listeners: list[Callable] = []
        self._preview: Optional[Building] = None
        self._drag: Optional[dict] = None
        self._hover: Optional[str] = None
        self._syncing = False
        self.last_redraw_s = 0.0

        self.view = CanvasView(width_px, height_px, on_error=lambda what, exc: self.report_error(
            f"{what} failed: {plain_message(exc)}"))
        self.view.on_draw(self._draw_plan, "plan")
        self.view.on_draw(self._draw_overlay, "overlay")
        self.view.on_draw(self._draw_interaction, "interaction")
        self.view.on_mouse(self._on_mouse)

        self.tools = W.ToggleButtons(options=TOOLS, value="select", style={"button_width": "84px"},
                                     tooltips=["Select, move, resize", "Draw the boundary", "Draw a projection",
                                               "Draw a room", "Draw a stair", "Draw a void", "Click a wall to add a door",
                                               "Click a wall to add a window", "Click to add a real column",
                                               "Drag to add a real beam"])
        self.tools.observe(lambda ch: self._guard("Choose tool", lambda: self._tool_changed(ch)), names="value")
        self.undo_button = W.Button(description="Undo", disabled=True, layout=W.Layout(width="auto"))
        self.redo_button = W.Button(description="Redo", disabled=True, layout=W.Layout(width="auto"))
        self.delete_button = W.Button(description="Delete", disabled=True, layout=W.Layout(width="auto"))
        self.undo_button.on_click(lambda _b: self._guard("Undo", self.undo))
        self.redo_button.on_click(lambda _b: self._guard("Redo", self.redo))
        self.delete_button.on_click(lambda _b: self._guard("Delete", self.delete_selected))

        self.level_picker = W.Dropdown(description="Level", layout=W.Layout(width="210px"),
                                       style={"description_width": "40px"})
        self.level_picker.observe(lambda ch: self._guard("Switch level", lambda: self._level_changed(ch)),
                                  names="value")
        self.add_level_button = W.Button(description="Add level", layout=W.Layout(width="auto"),
                                         tooltip="Add a level above this one with the same envelope")
        self.remove_level_button = W.Button(description="Remove level", layout=W.Layout(width="auto"))
        self.add_level_button.on_click(lambda _b: self._guard("Add level", self.add_level))
        self.remove_level_button.on_click(lambda _b: self._guard("Remove level", self.remove_level))

        self._build_properties()
        self.side_panel = W.VBox([self.props_box], layout=W.Layout(width="330px", padding="0 0 0 10px"))
        self.toolbar = W.HBox([self.tools])
        self.bar2 = W.HBox([self.level_picker, self.add_level_button, self.remove_level_button,
                            self.undo_button, self.redo_button, self.delete_button])
        self.widget = W.VBox([self.toolbar, self.bar2, W.HBox([self.view.widget, self.side_panel])])
        self._sync_levels()
        self.view.fit(scene_bounds(self.building))
        self.run_checks()
        self.redraw()

    # ---- extension points ---------------------------------------------------------------
    def add_check(self, name: str, run: Callable[[Building], object], draw: Callable) -> None:
        """Register a check: ``run(building)`` after every edit, ``draw(view, result)`` on the overlay."""
        self.checks.append((name, run, draw))
        self.run_checks()
        self.redraw()

    def set_drag_check(self, fn: Optional[Callable[[Building, str], set]]) -> None:
        self.drag_check = fn

    def on_select(self, fn: Callable[[Optional[str]], None]) -> None:
        self._select_listeners.append(fn)

    def flash(self, ids) -> None:
        self.flash_ids = set(ids)
        self.view.redraw("interaction")

    # ---- document ------------------------------------------------------------------------------
    def set_building(self, building: Building, label: str = "Open") -> None:
        """Replace the document (Open, New, Examples): clears undo, fits the view."""
        building = building.validated()
        self.building = building
        self.history.clear()
        self.level_index = 0
        self.selected = None
        self._sync_levels()
        self.run_checks()
        self.view.fit(scene_bounds(building))
        self._changed()

    def apply(self, new: Building, label: str) -> bool:
        """Validate and commit ``new`` as one undoable command; False (and a message) if refused."""
        try:
            new = new.validated()
        except DocumentError as exc:
            self.report_error(f"{label} was not applied: {exc}")
            self.redraw()
            return False
        if new == self.building:
            self.redraw()
            return False
        self.history.push(label, self.building, new)
        self.building = new
        self._after_edit(label)
        return True

    def undo(self) -> None:
        if not self.history.can_undo():
            return
        label, doc = self.history.undo()
        self.building = doc
        self._after_edit(f"Undid: {label}")

    def redo(self) -> None:
        if not self.history.can_redo():
            return
        label, doc = self.history.redo()
        self.building = doc
        self._after_edit(f"Redid: {label}")

    def _after_edit(self, message: str) -> None:
        self.level_index = min(self.level_index, len(self.building.levels) - 1)
        if self.selected and self.selected != "boundary" and self.building.find(self.selected) is None:
            self.selected = None
        self._sync_levels()
        self.run_checks()
        self._changed()
        self.report(message)

    def _changed(self) -> None:
        self.redraw()
        self._sync_properties()
        self.undo_button.disabled = not self.history.can_undo()
        self.redo_button.disabled = not self.history.can_redo()
        self.delete_button.disabled = self.selected in (None, "boundary")
        if self.on_change:
            self.on_change(self)

    def run_checks(self) -> None:
        doc = self.building
        for name, run, _ in self.checks:
            try:
                self.results[name] = run(doc)
            except Exception as exc:
                log.exception("check %s failed", name)
                self.results[name] = None
                self.report_error(f"Check '{name}' failed: {plain_message(exc)}")

    # ---- drawing ---------------------------------------------------------------------------------
    def redraw(self) -> None:
        t0 = time.perf_counter()
        self.view.redraw()
        self.last_redraw_s = time.perf_counter() - t0

    @property
    def shown(self) -> Building:
        return self._preview if self._preview is not None else self.building

    def _draw_plan(self, view: CanvasView) -> None:
        b = self.shown
        c = view.layer("plan")
        wall_px = max(2.0, b.materials.wall_thickness_m * view.transform.scale_px_per_m * 0.5)
        if self.level_index > 0:  # the level below, as a ghost, to align walls
            below = b.levels[self.level_index - 1]
            draw_on_canvas(c, view.transform, [rect_poly(r, stroke="#b8c0d0", width_px=1, dash=True)
                                               for r in [below.boundary, *[x.rect for x in below.rooms]]])
        draw_on_canvas(c, view.transform, plan_scene(b, self.level_index, wall_px))

    def _draw_overlay(self, view: CanvasView) -> None:
        for name, _, draw in self.checks:
            result = self.results.get(name)
            if result is not None:
                draw(view, result)

    def _draw_interaction(self, view: CanvasView) -> None:
        c = view.layer("interaction")
        prims = []
        b = self.shown
        for ident in self.red_ids:
            r = E.element_rect(b, self.level_index, ident)
            if r:
                prims.append(rect_poly(r, fill="#e5484d", stroke="#c0262d", width_px=3, alpha=0.35))
        for ident in self.flash_ids:
            r = E.element_rect(b, self.level_index, ident)
            if r:
                prims.append(rect_poly(r, stroke="#f5a524", width_px=4))
        if self._hover and self._hover != self.selected:
            prims.extend(self._outline(b, self._hover, "#8fb6f0", 2))
        if self.selected:
            prims.extend(self._outline(b, self.selected, SELECT, 3))
        if self._drag and self._drag.get("line"):
            prims.append(Poly(self._drag["line"], stroke=SELECT, width_px=3, closed=False, dash=True))
        if self._drag and self._drag.get("rubber"):
            prims.append(rect_poly(self._drag["rubber"], fill="#1f6feb", stroke=SELECT, width_px=2, alpha=0.25))
            prims.append(rect_poly(self._drag["rubber"], stroke=SELECT, width_px=2, dash=True))
        draw_on_canvas(c, view.transform, prims)

    def _outline(self, b: Building, ident: str, color: str, width: float):
        lv = b.levels[self.level_index]
        found = b.find(ident)
        if found is not None and found[1] == "columns":
            return [Circle((found[2].x, found[2].y), 9, stroke=color, width_px=width)]
        if found is not None and found[1] == "beams":
            bm = found[2]
            return [Poly(((bm.x0, bm.y0), (bm.x1, bm.y1)), stroke=color, width_px=width + 4, closed=False)]
        if found is not None and found[1] == "openings":
            host = lv.host_rect(found[2].host)
            if host is None:
                return []
            a, bb = found[2].segment(host)
            return [Poly((a, bb), stroke=color, width_px=width + 5, closed=False)]
        r = E.element_rect(b, self.level_index, ident)
        return [rect_poly(r, stroke=color, width_px=width, dash=ident == "boundary")] if r else []

    # ---- mouse ----------------------------------------------------------------------------------
    def _on_mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        tol = self.view.tolerance_m(7)
        g = self.view.grid_m
        if kind == "hover":
            hit = E.hit_element(self.building, self.level_index, x, y, tol)
            ident = hit.element_id if hit else None
            if ident != self._hover:
                self._hover = ident
                self.view.redraw("interaction")
            return
        if kind == "down":
            self._drag = {"x": x, "y": y}
            if self.tool == "select":
                hit = E.hit_element(self.building, self.level_index, x, y, tol)
                self._drag["hit"] = hit
            return
        if self._drag is None:
            return
        if kind == "drag_start":
            return
        if kind == "drag":
            self._drag_to(x, y, g)
            return
        if kind == "drag_end":
            self._finish_drag(x, y, g)
            return
        if kind == "click":
            self._click(x, y, tol, g)
            self._drag = None
            return
        if kind == "up":
            self._drag = None

    def _drag_to(self, x: float, y: float, g: float) -> None:
        d = self._drag
        if self.tool == "select":
            hit = d.get("hit")
            if hit is None or (hit.element_id == "boundary" and hit.side is None):
                return
            if hit.side is not None:
                value = x if hit.side in ("east", "west") else y
                self._preview = E.resize_element(self.building, self.level_index, hit.element_id, hit.side, value, g)
            else:
                self._preview = E.move_element(self.building, self.level_index, hit.element_id,
                                               x - d["x"], y - d["y"], g)
            if self.selected != hit.element_id:
                self._select(hit.element_id)
            if self.drag_check is not None:
                self.red_ids = set(self.drag_check(self._preview, hit.element_id) or ())
            self.redraw()
            self._sync_properties(self._preview)
        elif self.tool == "beam":
            d["line"] = ((self.view.snap(d["x"]), self.view.snap(d["y"])), (self.view.snap(x), self.view.snap(y)))
            self.view.redraw("interaction")
        elif self.tool in ("boundary", *E.RECT_KINDS):
            d["rubber"] = (min(self.view.snap(d["x"]), self.view.snap(x)), min(self.view.snap(d["y"]), self.view.snap(y)),
                           max(self.view.snap(d["x"]), self.view.snap(x)), max(self.view.snap(d["y"]), self.view.snap(y)))
            self.view.redraw("interaction")

    def _finish_drag(self, x: float, y: float, g: float) -> None:
        d, self._drag = self._drag, None
        self.red_ids = set()
        if self.tool == "select":
            self._drag_to_final(d, x, y, g)
            return
        if self.tool == "beam":
            new, ident = E.add_beam(self.building, self.level_index, (d["x"], d["y"]), (x, y), g)
            if self.apply(new, f"Add beam {ident}"):
                self._select(ident)
            return
        if self.tool in ("boundary", *E.RECT_KINDS):
            rubber = d.get("rubber")
            if rubber is None:
                return
            new, ident = E.add_rect_element(self.building, self.level_index, self.tool, rubber)
            label = "Set the boundary" if self.tool == "boundary" else f"Add {self.tool} {ident}"
            if self.apply(new, label):
                self._select(ident)

    def _drag_to_final(self, d: dict, x: float, y: float, g: float) -> None:
        preview, self._preview = self._preview, None
        hit = d.get("hit")
        if preview is None or hit is None:
            self.redraw()
            return
        what = "Resize" if hit.side else "Move"
        self.apply(preview, f"{what} {hit.element_id}")

    def _click(self, x: float, y: float, tol: float, g: float) -> None:
        if self.tool == "select":
            hit = E.hit_element(self.building, self.level_index, x, y, tol)
            self._select(hit.element_id if hit else None)
        elif self.tool == "column":
            new, ident = E.add_column_at(self.building, self.level_index, x, y, g)
            if self.apply(new, f"Add column {ident}"):
                self._select(ident)
        elif self.tool in ("door", "window"):
            new, ident = E.add_opening_at(self.building, self.level_index, self.tool, x, y, self.view.tolerance_m(10), g)
            if self.apply(new, f"Add {self.tool} {ident}"):
                self._select(ident)
        else:
            self.report(f"Drag on the canvas to draw a {self.tool}")

    def _select(self, ident: Optional[str]) -> None:
        self.selected = ident
        self.delete_button.disabled = ident in (None, "boundary")
        self._sync_properties()
        self.view.redraw("interaction")
        for fn in self._select_listeners:
            fn(ident)

    def select(self, ident: Optional[str]) -> None:
        """Select an element by id (switching to its level)."""
        if ident and ident != "boundary":
            found = self.building.find(ident)
            if found and found[0] != self.level_index:
                self.level_index = found[0]
                self._sync_levels()
                self.redraw()
        self._select(ident)

    # ---- commands from buttons ----------------------------------------------------------------
    def delete_selected(self) -> None:
        if self.selected in (None, "boundary"):
            return
        ident = self.selected
        if self.apply(self.building.without_element(ident), f"Delete {ident}"):
            self._select(None)

    def add_level(self) -> None:
        new, index = E.add_level(self.building, self.level_index)
        if self.apply(new, f"Add level {new.levels[index].id}"):
            self.level_index = index
            self._sync_levels()
            self.redraw()

    def remove_level(self) -> None:
        lv = self.building.levels[self.level_index]
        self.apply(E.remove_level(self.building, self.level_index), f"Remove level {lv.id}")

    def _guard(self, action: str, fn) -> None:
        try:
            fn()
        except Exception as exc:
            log.exception("%s failed", action)
            self._preview = None
            self.report_error(f"{action} failed: {plain_message(exc)}")
            self.redraw()

    def _tool_changed(self, change) -> None:
        self.tool = change["new"]
        hints = {"select": "Click to select; drag an element to move it, drag a side to resize it",
                 "door": "Click a wall of the boundary or a projection to add a door",
                 "window": "Click a wall of the boundary or a projection to add a window",
                 "column": "Click to place a real column", "beam": "Drag from one point to another to add a real beam"}
        self.report(hints.get(self.tool, f"Drag on the canvas to draw a {self.tool}"))

    def _level_changed(self, change) -> None:
        if self._syncing or change["new"] is None:
            return
        self.level_index = change["new"]
        self._select(None)
        self.redraw()

    def _sync_levels(self) -> None:
        self._syncing = True
        try:
            opts = [(f"{i}: {lv.id} ({'ground' if i == 0 else f'floor {i}'})", i)
                    for i, lv in enumerate(self.building.levels)]
            self.level_picker.options = opts
            self.level_picker.value = self.level_index
            self.remove_level_button.disabled = len(self.building.levels) <= 1
        finally:
            self._syncing = False

    # ---- properties panel --------------------------------------------------------------------------
    def _build_properties(self) -> None:
        self.prop_title = W.HTML("<b>Nothing selected</b>")
        self.prop_rect = [_fnum(n) for n in ("x0 (m)", "y0 (m)", "x1 (m)", "y1 (m)")]
        self.prop_name = W.Text(description="Name", continuous_update=False, layout=W.Layout(width="300px"),
                                style={"description_width": "62px"})
        self.prop_direction = W.Dropdown(description="Run", options=[("north (+y)", "+y"), ("south (−y)", "-y"),
                                                                     ("east (+x)", "+x"), ("west (−x)", "-x")],
                                         layout=W.Layout(width="220px"), style={"description_width": "62px"})
        self.prop_landing = W.BoundedFloatText(description="Landing", min=0.05, max=0.95, step=0.05,
                                               continuous_update=False, layout=W.Layout(width="150px"),
                                               style={"description_width": "62px"})
        self.prop_height = _fnum("Height (m)")
        self.prop_offset = _fnum("Offset (m)")
        self.prop_width = _fnum("Width (m)")
        self.prop_oheight = _fnum("Height (m)")
        self.prop_sill = _fnum("Sill (m)")
        self.prop_info = W.HTML("")
        for wdg in (*self.prop_rect, self.prop_name, self.prop_direction, self.prop_landing, self.prop_height,
                    self.prop_offset, self.prop_width, self.prop_oheight, self.prop_sill):
            wdg.observe(self._prop_edited, names="value")
        self.props_box = W.VBox([self.prop_title])

    def _sync_properties(self, doc: Optional[Building] = None) -> None:
        doc = doc or self.building
        self._syncing = True
        try:
            rows: list = [self.prop_title]
            ident = self.selected
            lv = doc.levels[self.level_index]
            if ident is None:
                self.prop_title.value = "<b>Nothing selected</b><br><small>Click an element; drag to move, drag a side to resize.</small>"
            elif ident == "boundary":
                self.prop_title.value = f"<b>Boundary</b> of level {lv.id}"
                self._set_rect_fields(lv.boundary)
                self.prop_height.value = lv.height_m
                rows += [W.HBox(self.prop_rect[:2]), W.HBox(self.prop_rect[2:]), self.prop_height]
            else:
                found = doc.find(ident)
                if found is None:
                    self.prop_title.value = "<b>Nothing selected</b>"
                else:
                    _, kind, el = found
                    self.prop_title.value = f"<b>{kind[:-1].capitalize()} {el.id}</b>"
                    if kind == "columns":
                        self.prop_rect[0].value, self.prop_rect[1].value = el.x, el.y
                        rows += [W.HBox(self.prop_rect[:2])]
                        self.prop_rect[0].description, self.prop_rect[1].description = "x (m)", "y (m)"
                    elif kind == "beams":
                        self._set_rect_fields((el.x0, el.y0, el.x1, el.y1))
                        self.prop_info.value = f"<small>{el.length_m:.2f} m long</small>"
                        rows += [W.HBox(self.prop_rect[:2]), W.HBox(self.prop_rect[2:]), self.prop_info]
                    elif kind == "openings":
                        self.prop_title.value = f"<b>{el.kind.capitalize()} {el.id}</b> on {el.host}, {el.side} side"
                        self.prop_offset.value, self.prop_width.value = el.offset_m, el.width_m
                        self.prop_oheight.value, self.prop_sill.value = el.height_m, el.sill_m
                        rows += [self.prop_offset, self.prop_width, self.prop_oheight, self.prop_sill]
                    else:
                        self._set_rect_fields(el.rect)
                        x0, y0, x1, y1 = el.rect
                        self.prop_info.value = f"<small>{x1 - x0:.2f} m × {y1 - y0:.2f} m = {(x1 - x0) * (y1 - y0):.2f} m²</small>"
                        rows += [W.HBox(self.prop_rect[:2]), W.HBox(self.prop_rect[2:]), self.prop_info]
                        if kind == "rooms":
                            self.prop_name.value = el.name
                            rows.insert(1, self.prop_name)
                        if kind == "stairs":
                            self.prop_direction.value = el.direction
                            self.prop_landing.value = el.landing_ratio
                            rows += [self.prop_direction, self.prop_landing]
            self.props_box.children = rows
        finally:
            self._syncing = False

    def _set_rect_fields(self, r) -> None:
        for wdg, name in zip(self.prop_rect, ("x0 (m)", "y0 (m)", "x1 (m)", "y1 (m)")):
            wdg.description = name
        for wdg, v in zip(self.prop_rect, r):
            wdg.value = round(v, 4)

    def _prop_edited(self, change) -> None:
        if self._syncing:
            return
        self._guard("Edit property", self._apply_properties)

    def _apply_properties(self) -> None:
        ident = self.selected
        b = self.building
        lv = b.levels[self.level_index]
        rect = tuple(w.value for w in self.prop_rect)
        if ident == "boundary":
            new = b.with_level(self.level_index, replace(lv, boundary=rect, height_m=self.prop_height.value))
        else:
            found = b.find(ident)
            if found is None:
                return
            i, kind, el = found
            if kind == "columns":
                el2 = replace(el, x=self.prop_rect[0].value, y=self.prop_rect[1].value)
            elif kind == "beams":
                el2 = replace(el, x0=rect[0], y0=rect[1], x1=rect[2], y1=rect[3])
            elif kind == "openings":
                el2 = replace(el, offset_m=self.prop_offset.value, width_m=self.prop_width.value,
                              height_m=self.prop_oheight.value, sill_m=self.prop_sill.value)
            else:
                el2 = replace(el, rect=rect)
                if kind == "rooms":
                    el2 = replace(el2, name=self.prop_name.value)
                if kind == "stairs":
                    el2 = replace(el2, direction=self.prop_direction.value, landing_ratio=self.prop_landing.value)
            new = b.with_element(i, kind, el2)
        if not self.apply(new, f"Edit {ident}"):
            self._sync_properties()
