"""The plan editor for ``Building`` documents: one immutable state, one render.

The editor holds one :class:`lib.views.plan.PlanState` — the document, its analyses, the view
(level, selection, tool, colouring, stage), the document shown while a drag is held and the
latest message — and :meth:`PlanEditor.render` sets every widget from it: the canvas layers, the
tool buttons, the level picker, Undo/Redo/Delete and the properties panel, then the panels a
page adds with :meth:`add_renderer`. Every change builds a new state and renders: an edit from
the canvas, the keyboard or a field, an undo, an Open, a solver result. Fields never keep a
value of their own: a refused edit renders the state again, which puts the document's values
back (after a refused drag the panel shows where the element really is).

Edits are pure functions of :mod:`lib.views.plan`; the undo/redo stack holds whole documents,
which the frozen model makes cheap. A drag shows a preview document while the button is held;
on release the preview is validated and either committed as one command or dropped with a
message in plain words, so an invalid drag never reaches the document.

Keys on the focused canvas: Delete/Backspace delete the selection, Ctrl+Z undo, Ctrl+Shift+Z
and Ctrl+Y redo, Escape cancels the drag (a half-drawn room is dropped) or the tool, arrows
nudge the selection by the snap step (Shift: ten steps). The wheel zooms about the pointer.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import replace
from typing import Callable, Optional

import ipywidgets as W

from lib.model import Building, DocumentError
from lib.views import plan as V
from lib.views.draw import draw_on_canvas
from lib.views.plan import PlanResult, PlanState, PlanView
from lib.widgets.canvas import CanvasView
from lib.widgets.page import BuiltOnUse, plain_message

log = logging.getLogger(__name__)

TOOLS = (("Select", "select"), ("Boundary", "boundary"), ("Projection", "projection"), ("Room", "room"),
         ("Stair", "stair"), ("Void", "void"), ("Door", "door"), ("Window", "window"), ("Column", "column"),
         ("Beam", "beam"))
TOOL_TIPS = ["Select, move, resize (Esc)", "Draw the boundary", "Draw a projection", "Draw a room", "Draw a stair",
             "Draw a void", "Click a wall to add a door", "Click a wall to add a window",
             "Click to add a real column", "Drag to add a real beam"]
HINTS = {"select": "Click to select; drag an element to move it, drag a side to resize it",
         "door": "Click a wall to add a door", "window": "Click a wall to add a window",
         "column": "Click to place a real column", "beam": "Drag from one point to another to add a real beam"}
MAX_HISTORY = 200
WHEEL_ZOOM_PER_PX = 0.0015       # a 100 px wheel notch zooms by e^0.15 ≈ 1.16


def _same(a, b) -> bool:
    """Identity for documents and results (a deep comparison would cost more than a redraw),
    equality for the small values of the view."""
    if a is b:
        return True
    if isinstance(a, (Building, PlanResult)) or isinstance(b, (Building, PlanResult)):
        return False
    return a == b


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


def number_text(value: float) -> str:
    """A number as a field shows it: ``4.5``, ``0``, ``20000`` (no float noise, no trailing zeros)."""
    v = float(value)
    return f"{v:.10g}" if math.isfinite(v) else str(v)


def parse_number(text: str, what: str = "this field", lo: Optional[float] = None,
                 hi: Optional[float] = None) -> float:
    """The number typed in a field (a decimal comma is read as a point), or a plain refusal."""
    try:
        v = float(str(text).strip().replace(",", "."))
    except ValueError:
        raise ValueError(f"{what} needs a number, not “{str(text).strip()}”") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} needs a finite number, not “{str(text).strip()}”")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{what} must be between {lo:g} and {hi:g}, not {v:g}")
    return v


class NumberText(W.Text):
    """A number field that the mouse wheel never changes.

    ipywidgets' FloatText and BoundedFloatText are ``<input type="number">``, which Chromium steps
    on every wheel notch while it has the focus (a width went from 11 to 11.1 under a scroll),
    and the widget sends the stepped value as an edit. A text input ignores the wheel; the number
    is read when the field is committed (Enter, or leaving it) and a text that is no number, or
    is outside ``lo``–``hi``, is refused in words (:func:`parse_number`).
    """

    def __init__(self, value: float = 0.0, lo: Optional[float] = None, hi: Optional[float] = None, **kw):
        kw.setdefault("continuous_update", False)
        super().__init__(value=number_text(value), **kw)
        self._lo, self._hi = lo, hi

    @property
    def number(self) -> float:
        what = (self.description or "this field").strip()
        return parse_number(self.value, what, self._lo, self._hi)

    @number.setter
    def number(self, value: float) -> None:
        self.value = number_text(value)


def _fnum(description: str, width: str = "160px") -> NumberText:
    return NumberText(description=description, layout=W.Layout(width=width), style={"description_width": "72px"})


class PlanEditor(BuiltOnUse):
    """Edit a multi-storey plan: tools, selection, drags, keys, properties, levels, undo/redo.

    Parameters
    ----------
    building : Building
        The document to start with.
    report, report_error : callable
        Where the tab's messages go (plain sentences).
    on_change : callable, optional
        Called with the editor after the document changed (the shell refreshes Save).
    width_px, height_px : int
        Canvas size (px).
    """

    def __init__(self, building: Building, report: Callable[[str], None] = lambda m: None,
                 report_error: Callable[[str], None] = lambda m: None,
                 on_change: Optional[Callable[["PlanEditor"], None]] = None,
                 width_px: int = 760, height_px: int = 520):
        self.report = report
        self.report_error = report_error
        self.on_change = on_change
        self.history = History()
        self._replaced: list = []       # (before, after) of the steps that replaced the document
        self.checks: list[tuple[str, Callable, Callable]] = []
        self.analyzer: Optional[Callable[[Building], PlanResult]] = None
        self.adjuster: Optional[Callable[[Building, PlanResult], Optional[tuple]]] = None
        self.drag_check: Optional[Callable] = None
        self.target_panel: Optional[str] = None     # the page's panel a click on a grid element shows
        self._renderers: list[Callable[[PlanState], None]] = []
        self._gesture: Optional[dict] = None
        self._pointer_px: Optional[tuple[float, float]] = None
        self._rendering = False
        self._drawn: dict = {}
        self._said = 0
        self.last_redraw_s = 0.0
        self.state = PlanState(building.validated())

        self.view = CanvasView(width_px, height_px, on_error=lambda what, exc: self.report_error(
            f"{what} failed: {plain_message(exc)}"))
        self.view.on_draw(self._draw_plan, "plan")
        self.view.on_draw(self._draw_overlay, "overlay")
        self.view.on_draw(self._draw_interaction, "interaction")
        self.view.on_mouse(self._guarded_mouse)
        if hasattr(self.view, "on_key") and hasattr(self.view, "on_wheel"):
            self.view.on_key(self._on_key)
            self.view.on_wheel(lambda dx, dy: False)        # the canvas zooms about the pointer
        else:  # ipycanvas 0.14.3's own events on the top layer, same meanings
            top = self.view.layer("interaction")
            top.on_key_down(lambda *a: self.guard("Key", lambda: self._on_key(*a)))
            top.on_mouse_wheel(lambda dx, dy: self.guard("Zoom", lambda: self._on_wheel(dx, dy)))

        self.tools = W.ToggleButtons(options=TOOLS, value="select", style={"button_width": "84px"},
                                     tooltips=TOOL_TIPS)
        self.tools.observe(lambda ch: self._from_widget("Choose tool", lambda: self.set_tool(ch["new"])),
                           names="value")
        self.undo_button = W.Button(description="Undo", disabled=True, tooltip="Undo (Ctrl+Z)",
                                    layout=W.Layout(width="auto"))
        self.redo_button = W.Button(description="Redo", disabled=True, tooltip="Redo (Ctrl+Shift+Z or Ctrl+Y)",
                                    layout=W.Layout(width="auto"))
        self.delete_button = W.Button(description="Delete", disabled=True, tooltip="Delete the selection (Delete)",
                                      layout=W.Layout(width="auto"))
        self.undo_button.on_click(lambda _b: self.guard("Undo", self.undo))
        self.redo_button.on_click(lambda _b: self.guard("Redo", self.redo))
        self.delete_button.on_click(lambda _b: self.guard("Delete", self.delete_selected))

        self.level_picker = W.Dropdown(description="Level", layout=W.Layout(width="230px"),
                                       style={"description_width": "44px"})
        self.level_picker.observe(lambda ch: self._from_widget("Switch level", lambda: self.set_level(ch["new"])),
                                  names="value")
        self.add_level_button = W.Button(description="Add level", layout=W.Layout(width="auto"),
                                         tooltip="Add a level above this one with the same envelope")
        self.remove_level_button = W.Button(description="Remove level", layout=W.Layout(width="auto"),
                                            tooltip="Remove the level shown")
        self.add_level_button.on_click(lambda _b: self.guard("Add level", self.add_level))
        self.remove_level_button.on_click(lambda _b: self.guard("Remove level", self.remove_level))

        self._build_properties()
        self.side_panel = W.VBox([self.props_box], layout=W.Layout(width="330px", padding="0 0 0 10px"))
        self.toolbar = W.HBox([self.tools])
        self.bar2 = W.HBox([self.level_picker, self.add_level_button, self.remove_level_button,
                            self.undo_button, self.redo_button, self.delete_button])
        self.main_row = W.HBox([self.view.widget, self.side_panel])
        self.widget = W.VBox([self.toolbar, self.bar2, self.main_row])
        self.state = replace(self.state, result=self._analyze(self.state.building))
        self.view.fit(V.scene_bounds(self.state.building))
        self.render()

    def show_in_canvas_place(self, widget=None) -> None:
        """Show ``widget`` where the plan's canvas is (a page's 3D view), or the canvas again (None)."""
        main = self.view.widget if widget is None else widget
        if self.main_row.children[0] is not main:
            self.main_row.children = (main, self.side_panel)

    # ---- read-only views of the state (for pages and tests) -------------------------------
    @property
    def building(self) -> Building:
        return self.state.building

    @property
    def level_index(self) -> int:
        return self.state.view.level

    @property
    def tool(self) -> str:
        return self.state.view.tool

    @property
    def selected(self) -> Optional[str]:
        return self.state.view.selected

    @property
    def red_ids(self) -> set:
        return set(self.state.view.red)

    @property
    def flash_ids(self) -> set:
        return set(self.state.view.flash)

    @property
    def shown(self) -> Building:
        return self.state.shown

    @property
    def results(self) -> dict:
        return dict(self.state.result.checks)

    @property
    def rendering(self) -> bool:
        """True while render sets the widgets (their callbacks must not edit then)."""
        return self._rendering

    def reanalyze(self) -> None:
        """Run the analyses of the document again (after a page registers its analyzer)."""
        self.set_state(replace(self.state, result=self._analyze(self.state.building)))

    # ---- extension points -----------------------------------------------------------------
    def add_check(self, name: str, run: Callable[[Building], object], draw: Callable) -> None:
        """Register a check: ``run(building)`` after every edit, ``draw(view, result)`` on the overlay."""
        self.checks.append((name, run, draw))
        self.set_state(replace(self.state, result=self._analyze(self.state.building)))

    def set_drag_check(self, fn: Optional[Callable[[Building, str], set]]) -> None:
        self.drag_check = fn

    def add_renderer(self, fn: Callable[[PlanState], None]) -> None:
        """``fn(state)`` runs at the end of every render (a page's panels)."""
        self._renderers.append(fn)

    # ---- state changes --------------------------------------------------------------------
    def message(self, level: str, text: str) -> tuple[int, str, str]:
        """A new message value for the state (shown once by the next render)."""
        return (self.state.message[0] + 1, level, text)

    def set_state(self, state: PlanState) -> None:
        self.state = state
        self.render()

    def update_view(self, **changes) -> None:
        self.set_state(replace(self.state, view=replace(self.state.view, **changes)))

    def say(self, text: str, level: str = "info") -> None:
        view = self.state.view
        if level == "error":        # a refusal: the last adjustment's note is not news any more
            view = replace(view, note="", flash=frozenset())
        self.set_state(replace(self.state, view=view, message=self.message(level, text)))

    def _analyze(self, building: Building, known: Optional[PlanResult] = None) -> PlanResult:
        """The analyses of ``building``: the page's analyzer (or ``known``, already computed for
        it), then the registered checks."""
        if known is not None:
            result = known
        else:
            result = self.analyzer(building) if self.analyzer is not None else PlanResult()
        checks = []
        for name, run, _ in self.checks:
            try:
                checks.append((name, run(building)))
            except Exception as exc:
                log.exception("check %s failed", name)
                checks.append((name, None))
                self.report_error(f"Check '{name}' failed: {plain_message(exc)}")
        return replace(result, checks=tuple(checks))

    def _view_for(self, building: Building, view: PlanView, **changes) -> PlanView:
        view = replace(view, **changes)
        level = min(max(view.level, 0), len(building.levels) - 1)
        sel = view.selected
        if sel is not None and sel != "boundary":
            found = building.find(sel)
            if found is None or found[0] != level:
                sel = None
        # an edit builds a new grid: what was explained on the old one is gone with it
        return replace(view, level=level, selected=sel, hover=None, hover_side=None, target=None, red=frozenset(),
                       explained=None)

    def set_building(self, building: Building, label: str = "Open") -> None:
        """Replace the document (Open, New, Examples, Restore, a plan sent from another tab) as
        one undoable step: Undo brings back the plan shown before, Redo the new one again. The
        view is fitted to the new plan (and again when Undo or Redo crosses the replacement).
        What the consistency check adjusts on opening is part of that step (the plan opened is
        never shown unadjusted), and the message says what it changed and why."""
        building = building.validated()
        old_doc = self.state.building
        self._gesture = None
        old = self.state.view      # how the user looks at plans stays; what is selected goes
        view = PlanView(tool=old.tool, colour=old.colour, show_grid=old.show_grid, panel=old.panel,
                        three_d=old.three_d)
        result = self._analyze(building)
        text, flash, note = f"{label}", frozenset(), ""
        fix = self.adjuster(building, result) if self.adjuster is not None else None
        if fix is not None:
            fixed, fix_label, fix_text, ids = fix[:4]
            known = fix[4] if len(fix) > 4 else None
            building, result = fixed, self._analyze(fixed, known)
            text, flash, note = f"{label}; {fix_text}", frozenset(ids), fix_text
        if building != old_doc:
            # one step, the adjustment included: one Undo brings back the plan shown before
            self.history.push(label, old_doc, building)
            self._replaced = self._replaced[-MAX_HISTORY:] + [(old_doc, building)]
        self.state = PlanState(building, result, replace(view, flash=flash, note=note), None,
                               self.message("info", text))
        self.view.fit(V.scene_bounds(building))        # redraws every layer from the new state
        self._notify()
        self.render()

    def _dropped(self) -> str:
        """Words for the results of the previous plan that an edit drops (never shown for the new one)."""
        r = self.state.result
        gone = [what for what, value in (("the stabilization waiting for Accept", r.optimized),
                                         ("the FE check", r.fe),
                                         ("the tilting table", getattr(r, "lateral", None))) if value is not None]
        return f"; {' and '.join(gone)} of the plan before this change {'were' if len(gone) > 1 else 'was'} " \
               "discarded" if gone else ""

    def apply(self, new: Building, label: str, element_id: Optional[str] = None, **view_changes) -> bool:
        """Validate and commit ``new`` as one undoable command; False (and a message) if refused.

        ``view_changes`` (``selected=…``, ``level=…``) apply with the edit; what the consistency
        check then adjusts is its own undo step, and the message says what it changed.
        """
        old = self.state.building
        try:
            new = new.validated()
        except (DocumentError, ValueError) as exc:
            # what the consistency check changed last is not news after a refusal: it goes
            self.set_state(replace(self.state, preview=None,
                                   view=replace(self.state.view, red=frozenset(), flash=frozenset(), note=""),
                                   message=self.message("error", V.refusal_message(label, element_id, exc, old))))
            return False
        if new == old:
            self.set_state(replace(self.state, preview=None, view=replace(self.state.view, red=frozenset())))
            return False
        self.history.push(label, old, new)
        result = self._analyze(new)
        text, flash, note = label + self._dropped(), frozenset(), ""
        fix = self.adjuster(new, result) if self.adjuster is not None else None
        if fix is not None:
            fixed, fix_label, fix_text, ids = fix[:4]
            known = fix[4] if len(fix) > 4 else None
            self.history.push(fix_label, new, fixed)
            new, result = fixed, self._analyze(fixed, known)
            text, flash, note = f"{text}; {fix_text}", frozenset(ids), fix_text
        view = self._view_for(new, self.state.view, flash=flash, note=note, **view_changes)
        self.state = PlanState(new, result, view, None, self.message("info", text))
        self._notify()
        self.render()
        return True

    def undo(self) -> None:
        if not self.history.can_undo():
            return
        step = self.history.index - 1
        label, doc = self.history.undo()
        self._restore(doc, f"Undid: {label}", refit=self._is_replacement(step))

    def redo(self) -> None:
        if not self.history.can_redo():
            return
        step = self.history.index
        label, doc = self.history.redo()
        self._restore(doc, f"Redid: {label}", refit=self._is_replacement(step))

    def _is_replacement(self, step: int) -> bool:
        """Whether history step ``step`` replaced the document (Open, New, …), by identity of its
        documents (the history drops its oldest steps, so indices alone would drift)."""
        if not 0 <= step < len(self.history.items):
            return False
        _, before, after = self.history.items[step]
        return any(b is before and a is after for b, a in self._replaced)

    def _restore(self, doc: Building, text: str, refit: bool = False) -> None:
        # undo and redo never adjust: after Undo of an adjustment the plan stays as it was
        self._gesture = None
        text += self._dropped()
        self.state = PlanState(doc, self._analyze(doc),
                               self._view_for(doc, self.state.view, flash=frozenset(), note=""),
                               None, self.message("info", text))
        if refit:       # back to (or again to) a whole other plan: show all of it
            self.view.fit(V.scene_bounds(doc))
        self._notify()
        self.render()

    def _notify(self) -> None:
        if self.on_change:
            self.on_change(self)

    def flash(self, ids) -> None:
        self.update_view(flash=frozenset(ids))

    # ---- render: every widget from the state ----------------------------------------------
    def render(self) -> None:
        t0 = time.perf_counter()
        s = self.state
        self._rendering = True
        try:
            self._render_canvas(s)
            self.tools.value = s.view.tool
            opts = tuple((f"{i}: {lv.id} ({'ground floor' if i == 0 else f'floor {i}'})", i)
                         for i, lv in enumerate(s.building.levels))
            if tuple(self.level_picker.options) != opts:
                self.level_picker.options = opts
            self.level_picker.value = s.view.level
            self.remove_level_button.disabled = len(s.building.levels) <= 1
            self.undo_button.disabled = not self.history.can_undo()
            self.redo_button.disabled = not self.history.can_redo()
            self.delete_button.disabled = s.view.selected in (None, "boundary")
            self._render_properties(s)
            for fn in self._renderers:
                fn(s)
        finally:
            self._rendering = False
        seq, level, text = s.message
        if seq != self._said and text:
            self._said = seq
            (self.report_error if level == "error" else self.report)(text)
        self.last_redraw_s = time.perf_counter() - t0

    def _render_canvas(self, s: PlanState) -> None:
        v = s.view
        g = self._gesture or {}
        keys = {"plan": (s.shown, v.level),
                "overlay": (s.building, s.result, v.level, v.colour, v.show_grid, v.stage, v.target, v.explained),
                "interaction": (s.shown, v.level, v.selected, v.hover, v.red, v.flash, g.get("line"), g.get("rubber"))}
        stale = [name for name, key in keys.items()
                 if name not in self._drawn or not all(_same(a, b) for a, b in zip(key, self._drawn[name]))]
        if stale:
            self.view.redraw(*stale)
        self._drawn = keys

    def redraw(self) -> None:
        """Draw every layer again from the state."""
        self.view.redraw()

    def _draw_plan(self, view: CanvasView) -> None:
        b = self.state.shown
        wall_px = max(2.0, b.materials.wall_thickness_m * view.transform.scale_px_per_m * 0.5)
        draw_on_canvas(view.layer("plan"), view.transform, V.plan_prims(b, self.state.view, wall_px))

    def _draw_overlay(self, view: CanvasView) -> None:
        s = self.state
        draw_on_canvas(view.layer("overlay"), view.transform, V.overlay_prims(s.building, s.result, s.view))
        for name, result in s.result.checks:
            draw = next((d for n, _, d in self.checks if n == name), None)
            if draw is not None and result is not None:
                draw(view, result)

    def _draw_interaction(self, view: CanvasView) -> None:
        g = self._gesture or {}
        draw_on_canvas(view.layer("interaction"), view.transform,
                       V.interaction_prims(self.state.shown, self.state.view, g.get("line"), g.get("rubber")))

    # ---- mouse ----------------------------------------------------------------------------
    def _guarded_mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        self._pointer_px = (event.get("x_px", 0.0), event.get("y_px", 0.0))
        try:
            self._on_mouse(kind, x, y, event)
        except Exception as exc:
            log.exception("mouse %s failed", kind)
            self._gesture = None
            self.view.machine.state = "idle"
            self.set_state(replace(self.state, preview=None, view=replace(self.state.view, red=frozenset()),
                                   message=self.message("error", f"That action failed: {plain_message(exc)}; "
                                                                 "the plan is as it was")))

    def _tol(self, px: float = 7.0) -> float:
        return self.view.tolerance_m(px)

    def _on_mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        s = self.state
        v = s.view
        if kind == "hover":
            hit = V.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected, "pick")
            target = V.grid_target(s.result, v, x, y, self._tol())
            ident = hit.element_id if hit else None
            side = hit.side if hit else None
            if ident != v.hover or target != v.target or side != v.hover_side:
                self.update_view(hover=ident, target=target, hover_side=side)
            return
        if kind == "down":
            self._gesture = {"x": x, "y": y}
            if v.tool == "select":
                self._gesture["hit"] = V.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected,
                                                     "grab")
            return
        if self._gesture is None:
            return
        if kind == "drag":
            self._drag_to(x, y)
        elif kind == "drag_end":
            self._finish_drag(x, y)
        elif kind == "click":
            self._gesture = None
            self._click(x, y)
        elif kind == "up":
            self._gesture = None

    def _drag_to(self, x: float, y: float) -> None:
        d = self._gesture
        s = self.state
        v = s.view
        g = self.view.grid_m
        if v.tool == "select":
            hit = d.get("hit")
            if hit is None or (hit.element_id == "boundary" and hit.side is None):
                return
            try:
                if hit.side is not None:
                    value = x if hit.side in ("east", "west") else y
                    preview = V.resize_element(s.building, v.level, hit.element_id, hit.side, value, g)
                else:
                    preview = V.move_element(s.building, v.level, hit.element_id, x - d["x"], y - d["y"], g)
            except (KeyError, ValueError):
                return
            red = frozenset(self.drag_check(preview, hit.element_id) or ()) if self.drag_check else frozenset()
            self.set_state(replace(s, preview=preview, view=replace(v, selected=hit.element_id, red=red)))
        elif v.tool == "beam":
            snap = self.view.snap
            d["line"] = ((snap(d["x"]), snap(d["y"])), (snap(x), snap(y)))
            self.render()
        elif v.tool in ("boundary", *V.RECT_KINDS):
            snap = self.view.snap
            d["rubber"] = (min(snap(d["x"]), snap(x)), min(snap(d["y"]), snap(y)),
                           max(snap(d["x"]), snap(x)), max(snap(d["y"]), snap(y)))
            self.render()

    def _finish_drag(self, x: float, y: float) -> None:
        d, self._gesture = self._gesture, None
        s = self.state
        v = s.view
        g = self.view.grid_m
        if v.tool == "select":
            hit = d.get("hit")
            if s.preview is None or hit is None:
                self.set_state(replace(s, preview=None, view=replace(v, red=frozenset())))
                return
            what = "Resize" if hit.side else "Move"
            self.apply(s.preview, f"{what} {hit.element_id}", hit.element_id, selected=hit.element_id)
            return
        if v.tool == "beam":
            try:
                new, ident = V.add_beam(s.building, v.level, (d["x"], d["y"]), (x, y), g)
            except ValueError as exc:
                self.say(f"Add beam: {exc}", "error")
                return
            self.apply(new, f"Add beam {ident}", selected=ident)
            return
        if v.tool in ("boundary", *V.RECT_KINDS):
            rubber = d.get("rubber")
            if rubber is None:
                return
            try:
                new, ident = V.add_rect_element(s.building, v.level, v.tool, rubber)
            except ValueError as exc:
                self.say(f"Add {v.tool}: {exc}", "error")
                return
            label = "Set the boundary" if v.tool == "boundary" else f"Add {v.tool} {ident}"
            self.apply(new, label, selected=ident)

    def _click(self, x: float, y: float) -> None:
        s = self.state
        v = s.view
        g = self.view.grid_m
        if v.tool == "select":
            hit = V.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected, "pick")
            changes = {"selected": hit.element_id if hit else None, "explained": self._grid_id_at(x, y)}
            if changes["explained"] is not None:
                # a click on the grid's column or beam explains it; the room or boundary whose side
                # lies under it is not selected too (its outline would hide what is explained), but
                # a stored column or beam, or an opening, is (it is what was aimed at)
                found = self.building.find(hit.element_id) if hit and hit.element_id != "boundary" else None
                if found is None or found[1] not in ("columns", "beams", "openings"):
                    changes["selected"] = None
                    if self.target_panel is not None:      # what was clicked is the load's member
                        changes["panel"] = self.target_panel
            self.update_view(**changes)
        elif v.tool == "column":
            new, ident = V.add_column_at(s.building, v.level, x, y, g)
            self.apply(new, f"Add column {ident}", selected=ident)
        elif v.tool in ("door", "window"):
            try:
                new, ident = V.add_opening_at(s.building, v.level, v.tool, x, y, self._tol(10), g)
            except ValueError as exc:
                self.say(f"Add {v.tool}: {exc}", "error")
                return
            self.apply(new, f"Add {v.tool} {ident}", selected=ident)
        else:
            self.say(f"Drag on the canvas to draw a {v.tool}")

    def _grid_id_at(self, x: float, y: float) -> Optional[str]:
        """The id of the grid column or beam drawn under a click (its load is then explained)."""
        s = self.state
        target = V.grid_target(s.result, s.view, x, y, self._tol())
        if target is None:
            return None
        grid, _ = V.shown_grid(s.result, s.view)
        kind, i = target
        items = grid.columns if kind == "column" else grid.beams
        return items[i].id if i < len(items) else None

    # ---- keys and wheel -------------------------------------------------------------------
    def cancel_gesture(self) -> bool:
        """Escape: drop the drag in progress (a half-drawn room, a move); True if there was one."""
        if self._gesture is None and self.state.preview is None:
            return False
        d, self._gesture = self._gesture or {}, None
        self.view.machine.state = "idle"          # the coming mouse-up is then no gesture at all
        what = "the move" if self.state.preview is not None else (
            f"the {self.state.view.tool} being drawn" if d.get("rubber") or d.get("line") else "the press")
        self.set_state(replace(self.state, preview=None, view=replace(self.state.view, red=frozenset()),
                               message=self.message("info", f"Cancelled {what}; the plan is as it was")))
        return True

    def _on_key(self, key: str, shift: bool = False, ctrl: bool = False, meta: bool = False) -> bool:
        command = ctrl or meta
        k = key.lower() if len(key) == 1 else key
        if key in ("Delete", "Backspace"):
            self.delete_selected()
        elif command and k == "z":
            self.redo() if shift else self.undo()
        elif command and k == "y":
            self.redo()
        elif key == "Escape":
            if not self.cancel_gesture():
                if self.tool != "select":
                    self.set_tool("select")
                elif self.selected is not None:
                    self.update_view(selected=None)
        elif key in ("ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown"):
            step = self.view.grid_m * (10 if shift else 1)
            dx = {"ArrowLeft": -step, "ArrowRight": step}.get(key, 0.0)
            dy = {"ArrowDown": -step, "ArrowUp": step}.get(key, 0.0)
            self.nudge(dx, dy)
        else:
            return False
        return True

    def _on_wheel(self, dx: float, dy: float) -> bool:
        factor = math.exp(-WHEEL_ZOOM_PER_PX * max(-400.0, min(400.0, float(dy))))
        self.view.zoom(factor, self._pointer_px)
        return True

    def nudge(self, dx_m: float, dy_m: float) -> None:
        ident = self.selected
        if ident is None:
            return
        if ident == "boundary":
            self.say("The boundary moves side by side: drag one of its sides", "error")
            return
        new = V.nudge_element(self.building, self.level_index, ident, dx_m, dy_m, self.view.grid_m)
        self.apply(new, f"Nudge {ident}", ident)

    # ---- commands -------------------------------------------------------------------------
    def select(self, ident: Optional[str]) -> None:
        """Select an element by id (switching to its level)."""
        level = self.level_index
        if ident and ident != "boundary":
            found = self.building.find(ident)
            if found is not None:
                level = found[0]
        self.update_view(selected=ident, level=level, target=None)

    def set_tool(self, tool: str) -> None:
        if tool not in V.TOOLS:
            raise ValueError(f"no tool {tool!r}")
        self._gesture = None
        self.set_state(replace(self.state, preview=None, view=replace(self.state.view, tool=tool),
                               message=self.message("info", HINTS.get(tool, f"Drag on the canvas to draw a {tool}"))))

    def set_level(self, level) -> None:
        if level is None or level == self.level_index:
            return
        self.update_view(level=int(level), selected=None, hover=None, target=None, explained=None)

    def delete_selected(self) -> None:
        ident = self.selected
        if ident is None:
            return
        if ident == "boundary":
            self.say("The boundary cannot be deleted; draw a new one with the Boundary tool", "error")
            return
        self.apply(V.delete_element(self.building, ident), f"Delete {ident}", ident, selected=None)

    def add_level(self) -> None:
        new, index = V.add_level(self.building, self.level_index)
        self.apply(new, f"Add level {new.levels[index].id}", level=index, selected=None)

    def remove_level(self) -> None:
        lv = self.building.levels[self.level_index]
        self.apply(V.remove_level(self.building, self.level_index), f"Remove level {lv.id}",
                   level=max(self.level_index - 1, 0), selected=None)

    def guard(self, action: str, fn) -> None:
        """Run ``fn``; on an exception say what failed and keep the plan as it was."""
        try:
            fn()
        except Exception as exc:
            log.exception("%s failed", action)
            self._gesture = None
            self.set_state(replace(self.state, preview=None, view=replace(self.state.view, note="", flash=frozenset()),
                                   message=self.message("error", f"{action}: {plain_message(exc)}; "
                                                                 "the plan is as it was")))

    def _from_widget(self, action: str, fn) -> None:
        """A widget's callback: ignored while render sets the widget, guarded otherwise."""
        if not self._rendering:
            self.guard(action, fn)

    # ---- properties panel -----------------------------------------------------------------
    def _build_properties(self) -> None:
        self.prop_title = W.HTML("<b>Nothing selected</b>")
        self.props_box = W.VBox([self.prop_title])

    _BUILT_ON_USE = dict.fromkeys(("prop_rect", "prop_rows", "prop_name", "prop_direction", "prop_landing",
                                   "prop_height", "prop_offset", "prop_width", "prop_oheight", "prop_sill",
                                   "prop_info"), "_build_property_fields")

    def _build_property_fields(self) -> None:
        """The fields of the properties panel, when an element is first selected."""
        self.prop_rect = [_fnum(n) for n in ("x0 (m)", "y0 (m)", "x1 (m)", "y1 (m)")]
        self.prop_rows = (W.HBox(self.prop_rect[:2]), W.HBox(self.prop_rect[2:]))
        self.prop_name = W.Text(description="Name", continuous_update=False, layout=W.Layout(width="310px"),
                                style={"description_width": "72px"})
        self.prop_direction = W.Dropdown(description="Run", options=[("north (+y)", "+y"), ("south (−y)", "-y"),
                                                                     ("east (+x)", "+x"), ("west (−x)", "-x")],
                                         layout=W.Layout(width="230px"), style={"description_width": "72px"})
        self.prop_landing = NumberText(description="Landing", lo=0.05, hi=0.95, layout=W.Layout(width="160px"),
                                       style={"description_width": "72px"},
                                       tooltip="Landing height as a fraction of the storey height")
        self.prop_height = _fnum("Storey (m)")
        self.prop_height.tooltip = "Storey height (m)"
        self.prop_offset = _fnum("Offset (m)")
        self.prop_width = _fnum("Width (m)")
        self.prop_oheight = _fnum("Height (m)")
        self.prop_sill = _fnum("Sill (m)")
        self.prop_info = W.HTML("")
        for wdg in (*self.prop_rect, self.prop_name, self.prop_direction, self.prop_landing, self.prop_height,
                    self.prop_offset, self.prop_width, self.prop_oheight, self.prop_sill):
            wdg.observe(lambda _ch: self._from_widget("Edit property", self._apply_properties), names="value")

    def _render_properties(self, s: PlanState) -> None:
        doc = s.shown
        ident = s.view.selected
        lv = doc.levels[s.view.level]
        rows: list = [self.prop_title]
        if ident is None:
            self.prop_title.value = ("<b>Nothing selected</b><div style='font-size:12px;line-height:1.35'>Click an "
                                     "element; drag to move it, drag a side to resize it; Delete removes it, the "
                                     "arrow keys nudge it, Esc cancels a drag.</div>")
        elif ident == "boundary":
            self.prop_title.value = f"<b>Boundary</b> of level {lv.id}"
            self._set_rect_fields(lv.boundary)
            self.prop_height.number = lv.height_m
            rows += [*self.prop_rows, self.prop_height]
        else:
            found = doc.find(ident)
            if found is None:
                self.prop_title.value = "<b>Nothing selected</b>"
            else:
                _, kind, el = found
                self.prop_title.value = f"<b>{V.KIND_WORDS.get(kind, kind).capitalize()} {el.id}</b>"
                if kind == "columns":
                    self.prop_rect[0].description, self.prop_rect[1].description = "x (m)", "y (m)"
                    self.prop_rect[0].number, self.prop_rect[1].number = el.x, el.y
                    rows += [self.prop_rows[0]]
                elif kind == "beams":
                    self._set_rect_fields((el.x0, el.y0, el.x1, el.y1))
                    self.prop_info.value = f"<small>{el.length_m:.2f} m long</small>"
                    rows += [*self.prop_rows, self.prop_info]
                elif kind == "openings":
                    self.prop_title.value = f"<b>{el.kind.capitalize()} {el.id}</b> on {el.host}, {el.side} side"
                    self.prop_offset.number, self.prop_width.number = el.offset_m, el.width_m
                    self.prop_oheight.number, self.prop_sill.number = el.height_m, el.sill_m
                    rows += [self.prop_offset, self.prop_width, self.prop_oheight, self.prop_sill]
                else:
                    self._set_rect_fields(el.rect)
                    x0, y0, x1, y1 = el.rect
                    self.prop_info.value = (f"<small>{x1 - x0:.2f} m × {y1 - y0:.2f} m = "
                                            f"{(x1 - x0) * (y1 - y0):.2f} m²</small>")
                    rows += [*self.prop_rows, self.prop_info]
                    if kind == "rooms":
                        self.prop_name.value = el.name
                        rows.insert(1, self.prop_name)
                    if kind == "stairs":
                        self.prop_direction.value = el.direction
                        self.prop_landing.number = el.landing_ratio
                        rows += [self.prop_direction, self.prop_landing]
        if tuple(self.props_box.children) != tuple(rows):
            self.props_box.children = rows

    def _set_rect_fields(self, r) -> None:
        for wdg, name in zip(self.prop_rect, ("x0 (m)", "y0 (m)", "x1 (m)", "y1 (m)")):
            wdg.description = name
        for wdg, v in zip(self.prop_rect, r):
            wdg.number = round(v, 4)

    def _apply_properties(self) -> None:
        ident = self.selected
        b = self.building
        if ident is None:
            return
        def rect():
            return tuple(w.number for w in self.prop_rect)
        if ident == "boundary":
            values = {"rect": rect(), "height_m": self.prop_height.number}
        else:
            found = b.find(ident)
            if found is None:
                return
            kind = found[1]
            if kind == "columns":
                values = {"x": self.prop_rect[0].number, "y": self.prop_rect[1].number}
            elif kind == "openings":
                values = {"offset_m": self.prop_offset.number, "width_m": self.prop_width.number,
                          "height_m": self.prop_oheight.number, "sill_m": self.prop_sill.number}
            else:
                values = {"rect": rect()}
                if kind == "rooms":
                    values["name"] = self.prop_name.value
                if kind == "stairs":
                    values.update(direction=self.prop_direction.value, landing_ratio=self.prop_landing.number)
        new = V.edit_properties(b, self.level_index, ident, values)
        if new != b:
            self.apply(new, f"Edit {ident}", ident)
