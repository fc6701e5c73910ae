"""The plan editor for ``Building`` documents, as a page on the page base.

:class:`PlanEditor` is a :class:`lib.widgets.page.Page` whose one state is a
:class:`lib.views.plan.PlanState` — the document, its analyses, the view (level, selection,
tool, colouring, stage, zoom and pan, the options of the tab), the document shown while a drag
is held, what is being drawn and the latest message. :meth:`commit` is the one way it changes
and :meth:`PlanEditor.render` sets every widget from it, once per change: the canvas layers,
the tool buttons, the level picker, Undo/Redo/Delete and the properties panel (a subclass adds
its panels in ``render``). Widgets reach the state only through ``bind`` (a refused edit draws
the state again, which puts the document's values back), buttons through ``guard``.

Edits are pure functions of :mod:`lib.views.plan_edits`, hit tests of :mod:`lib.views.plan_hit`
and the drawing of :mod:`lib.views.plan_scene`; Undo and Redo are the base's ``history`` and
``future`` of whole states, which the frozen model makes cheap. An edit the consistency
check adjusts is two steps (the edit, then the adjustment). A drag shows a preview document
while the button is held; on release the preview is validated and either committed as one
step or dropped with a message in plain words, so an invalid drag never reaches the document.

Keys on the focused canvas: Delete/Backspace delete the selection, Ctrl+Z undo, Ctrl+Shift+Z
and Ctrl+Y redo, Escape cancels the drag (a half-drawn room is dropped) or the tool, arrows
nudge the selection by the snap step (Shift: ten steps). The wheel zooms about the pointer;
zoom and pan are kept in the state (``view.transform``) and come back after a reload
(``view_settings``).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import replace
from typing import Optional

import ipywidgets as W

from lib.model import Building, DocumentError
from lib.views import plan as V
from lib.views import plan_edits as E
from lib.views import plan_hit as H
from lib.views import plan_scene as S
from lib.views.draw import draw_on_canvas
from lib.views.interaction import ViewTransform
from lib.views.plan import PlanResult, PlanState, PlanView
from lib.widgets.canvas import CanvasView, canvas_input
from lib.widgets.page import Page, plain_message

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
#: The view's fields a person sets and a reload shows again (``view_settings``), besides the zoom.
SETTINGS = ("level", "colour", "show_grid", "three_d", "panel", "all_floors", "time_limit_s")
TIME_LIMIT_RANGE_S = (1.0, 600.0)


def _same(a, b) -> bool:
    """Identity for documents and results (a deep comparison would cost more than a redraw),
    equality for the small values of the view."""
    if a is b:
        return True
    if isinstance(a, (Building, PlanResult)) or isinstance(b, (Building, PlanResult)):
        return False
    return a == b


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


class PlanEditor(Page):
    """Edit a multi-storey plan: tools, selection, drags, keys, properties, levels, undo/redo.

    A subclass analyses the plan after every edit (``analyze``), says what the consistency check
    would change (``adjust``), marks elements red during a drag (``drag_marks``), adds its own
    widgets (``build_panels``, called before the first render) and sets them in ``render``.

    Parameters
    ----------
    app : shell
        The app shell (``lib.widgets.app.App``, or ``lib.widgets.page.FakeApp`` on its own).
    building : Building
        The document to start with.
    width_px, height_px : int
        Canvas size (px).
    """

    title = "Plan"
    document_types = ("building",)
    project_keys = ("building",)
    #: The side panel a click on a column or beam of the structural grid shows (None: none).
    explain_panel: Optional[str] = None

    def __init__(self, app, building: Building, width_px: int = 760, height_px: int = 520):
        super().__init__(app, PlanState(building.validated()))
        self._press: Optional[dict] = None        # the mouse press a gesture started from (input, not state)
        self._drawn: dict = {}                    # what each canvas layer was last drawn from (render compares)
        self.last_redraw_s = 0.0

        self.view = CanvasView(width_px, height_px, on_error=lambda what, exc: self.error(
            f"{what} failed: {plain_message(exc)}"))
        self.view.on_draw(self._draw_plan, "plan")
        self.view.on_draw(self._draw_overlay, "overlay")
        self.view.on_draw(self._draw_interaction, "interaction")
        self.view.on_mouse(self.guard("That action", on_error=self._drop_gesture)(self._on_mouse))
        self.view.on_transform(self.guard("Zoom")(self._zoomed))
        canvas_input(self.view, self._on_key, self.error)

        self.tools = W.ToggleButtons(options=TOOLS, value="select", style={"button_width": "84px"},
                                     tooltips=TOOL_TIPS)
        self.bind(self.tools, self.set_tool, "Choose tool")
        self.make_undo_buttons("Undo (Ctrl+Z)", "Redo (Ctrl+Shift+Z or Ctrl+Y)")
        self.delete_button = W.Button(description="Delete", disabled=True, tooltip="Delete the selection (Delete)",
                                      layout=W.Layout(width="auto"))
        self.delete_button.on_click(self.guard("Delete")(lambda _b: self.delete_selected()))

        self.level_picker = W.Dropdown(description="Level", layout=W.Layout(width="230px"),
                                       style={"description_width": "44px"})
        self.bind(self.level_picker, self.set_level, "Switch level")
        self.add_level_button = W.Button(description="Add level", layout=W.Layout(width="auto"),
                                         tooltip="Add a level above this one with the same envelope")
        self.remove_level_button = W.Button(description="Remove level", layout=W.Layout(width="auto"),
                                            tooltip="Remove the level shown")
        self.add_level_button.on_click(self.guard("Add level")(lambda _b: self.add_level()))
        self.remove_level_button.on_click(self.guard("Remove level")(lambda _b: self.remove_level()))

        self._build_properties()
        self.side_panel = W.VBox([self.props_box], layout=W.Layout(width="330px", padding="0 0 0 10px"))
        self.toolbar = W.HBox([self.tools])
        self.bar2 = W.HBox([self.level_picker, self.add_level_button, self.remove_level_button,
                            self.undo_button, self.redo_button, self.delete_button])
        self.main_row = W.HBox([self.view.widget, self.side_panel])
        self.widget = W.VBox([self.toolbar, self.bar2, self.main_row])
        self.build_panels()
        s = self.state
        self.commit(replace(s, result=self.analyze(s.building), view=replace(s.view, transform=self.fitted(s.building))),
                    undoable=False, changed=False)

    # ---- what a subclass adds ---------------------------------------------------------------
    def build_panels(self) -> None:
        """Build the subclass's own widgets (called once, before the first render)."""

    def analyze(self, building: Building) -> PlanResult:
        """The analyses of ``building``, after every edit (the plain editor has none)."""
        return PlanResult()

    def adjust(self, building: Building, result: PlanResult) -> Optional[tuple]:
        """What the consistency check changes in ``building``, as ``(new plan, undo label, words,
        ids, its analysis or None)``, or None when it changes nothing."""
        return None

    def drag_marks(self, building: Building, element_id: str) -> set:
        """The ids to draw red while ``element_id`` is dragged to where ``building`` has it."""
        return set()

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

    def fitted(self, building: Building) -> ViewTransform:
        """The view transform that shows the whole of ``building`` on the canvas."""
        return ViewTransform.fit(V.scene_bounds(building), self.view.width_px, self.view.height_px)

    def reanalyze(self) -> None:
        """Run the analyses of the document again (not an undo step)."""
        self.commit(replace(self.state, result=self.analyze(self.state.building)), undoable=False, changed=False)

    # ---- the base's hooks: what is an undo step, what is saved, what Undo keeps ----------------
    def is_undo_step(self, old: PlanState, new: PlanState) -> bool:
        """A change of the document (not of the view, a result or a drag's preview)."""
        return new.building is not old.building

    def is_document_change(self, old: PlanState, new: PlanState) -> bool:
        """The document changed: the shell autosaves."""
        return new.building is not old.building

    def noted(self, state: PlanState, level: str, message: str) -> PlanState:
        return replace(state, message=(level, message))

    def restored(self, past: PlanState, current: PlanState) -> PlanState:
        """Undo and Redo bring back the document (and the analyses made for it); the view stays as
        it is (the level and selection as far as the plan has them), and an Undo or Redo across
        an opening fits the view to the plan it brings back."""
        view = self._view_for(past.building, current.view, flash=frozenset(), note="")
        if past.opened != current.opened:
            view = replace(view, transform=self.fitted(past.building))
        return replace(past, view=view, preview=None, sketch=None)

    def undo(self) -> None:
        """Go back one step of ``history`` ("Undid: <what>"); nothing happens when there is none."""
        if not self.history:
            return
        past = self.history.pop()
        self.future.append(self.state)
        self._step_to(past, f"Undid: {self.state.label}")

    def redo(self) -> None:
        """Go forward one step undone ("Redid: <what>")."""
        if not self.future:
            return
        nxt = self.future.pop()
        self.history.append(self.state)
        self._step_to(nxt, f"Redid: {nxt.label}")

    def refuse_edit(self, previous) -> None:
        """Put back ``previous`` after an edit that must not stand (an exercise's locked part).

        The base undoes the edit, which leaves it on the Redo list: Redo would offer the refused
        edit again and say "Redid: …". What those Undos put on the Redo list goes (the edit had
        cleared the list before it), so Redo stays as it was before the refused edit."""
        kept = len(self.future)
        super().refuse_edit(previous)
        if len(self.future) > kept:
            del self.future[kept:]
            self.show()         # the Redo button follows the list

    def _step_to(self, state: PlanState, text: str) -> None:
        """Show ``state`` of the history, then say ``text``: the shell hears of the change first,
        so what it notes about it (an exercise closed by the Undo) is added to ``text``."""
        self._press = None
        self.commit(self.noted(self.restored(state, self.state), "info", text), undoable=False)
        self.status(text)

    # ---- state changes --------------------------------------------------------------------
    def with_view(self, **changes) -> PlanState:
        """The state with ``changes`` to its view."""
        return replace(self.state, view=replace(self.state.view, **changes))

    def update_view(self, **changes) -> None:
        """A change of what is shown (not an undo step); a setting a reload keeps is kept then."""
        self.commit(self.with_view(**changes), undoable=False, changed=False)

    def say(self, text: str, level: str = "info") -> None:
        """A message about the state as it is (an error clears the last adjustment's note)."""
        state = self.state
        if level == "error":        # a refusal: the last adjustment's note is not news any more
            state = self.with_view(note="", flash=frozenset())
        self.commit(state, text, level, undoable=False, changed=False)

    def _drop_gesture(self) -> None:
        """After a failed gesture: no press, no preview, no sketch, nothing marked."""
        self._press = None
        self.view.machine.state = "idle"
        if self.state.preview is not None or self.state.sketch is not None or self.state.view.red:
            self.commit(replace(self.with_view(red=frozenset()), preview=None, sketch=None),
                        undoable=False, changed=False)

    def _zoomed(self, transform: ViewTransform) -> None:
        """A zoom, pan or fit of the canvas: kept in the state (and with the work in the browser)."""
        self.update_view(transform=transform)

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

    def _analyzed(self, building: Building, label: str):
        """``building`` analysed and, when the consistency check adjusts it, adjusted: ``(steps,
        words, flash ids, note)`` where ``steps`` are the states' ``(building, result, label)``,
        one, or two with the adjustment's own step last."""
        result = self.analyze(building)
        fix = self.adjust(building, result)
        if fix is None:
            return [(building, result, label)], "", frozenset(), ""
        fixed, fix_label, fix_text, ids = fix[:4]
        known = fix[4] if len(fix) > 4 else None
        return ([(building, result, label), (fixed, known if known is not None else self.analyze(fixed), fix_label)],
                fix_text, frozenset(ids), fix_text)

    def set_building(self, building: Building, label: str = "Open") -> None:
        """Replace the document (Open, New, Examples, Restore, a plan sent from another tab) as
        one undoable step: Undo brings back the plan shown before, Redo the new one again. The
        view is fitted to the new plan (and again when Undo or Redo crosses the replacement).
        What the consistency check adjusts on opening is part of that step (the plan opened is
        never shown unadjusted), and the message says what it changed and why."""
        building = building.validated()
        self._press = None
        old = self.state
        steps, fix_text, flash, note = self._analyzed(building, label)
        building, result, _ = steps[-1]
        # how the user looks at plans (tool, colouring, panel, 3D, the options) stays; what is
        # selected, the level and the zoom go with the old plan
        view = replace(old.view, level=0, selected=None, hover=None, hover_side=None, target=None, red=frozenset(),
                       explained=None, stage="laid out", flash=flash, note=note, transform=self.fitted(building))
        text = f"{label}; {fix_text}" if fix_text else label
        # one step, the adjustment included: one Undo brings back the plan shown before
        self.commit(PlanState(building, result, view, label=label, opened=old.opened + 1), text,
                    undoable=building != old.building)

    def _dropped(self, accepted: bool = False) -> str:
        """Words for the results of the previous plan that an edit drops (never shown for the new
        one); ``accepted``: the stabilization becomes the edit, it is not dropped."""
        r = self.state.result
        gone = [what for what, value in (("the stabilization waiting for Accept", None if accepted else r.optimized),
                                         ("the FE check", r.fe),
                                         ("the tilting table", r.lateral)) if value is not None]
        return f"; {' and '.join(gone)} of the plan before this change {'were' if len(gone) > 1 else 'was'} " \
               "discarded" if gone else ""

    def apply(self, new: Building, label: str, element_id: Optional[str] = None, accepted: bool = False,
              hint: str = "", **view_changes) -> bool:
        """Validate and commit ``new`` as one undoable step; False (and a message) if refused.

        ``view_changes`` (``selected=…``, ``level=…``) apply with the edit; what the consistency
        check then adjusts is its own undo step, and the message says what it changed.
        ``accepted``: the edit is the stabilization waiting for Accept (which is not "dropped").
        ``hint`` ends the message of the edit only: the step keeps ``label``, which Undo and Redo
        say again ("Undid: <label>"), where advice such as "Undo takes them out" is no longer true.
        """
        s = self.state
        old = s.building
        try:
            new = new.validated()
        except (DocumentError, ValueError) as exc:
            # what the consistency check changed last is not news after a refusal: it goes
            self.commit(replace(s, preview=None, sketch=None,
                                view=replace(s.view, red=frozenset(), flash=frozenset(), note="")),
                        E.refusal_message(label, element_id, exc, old), "error", undoable=False, changed=False)
            return False
        if new == old:
            self.commit(replace(s, preview=None, sketch=None, view=replace(s.view, red=frozenset())),
                        undoable=False, changed=False)
            return False
        steps, fix_text, flash, note = self._analyzed(new, label)
        text = label + self._dropped(accepted) + (f"; {fix_text}" if fix_text else "") + (f" {hint}" if hint else "")
        states = [PlanState(b, r, self._view_for(b, s.view, flash=flash, note=note, **view_changes), label=lab,
                            opened=s.opened) for b, r, lab in steps]
        undo_to = None
        if len(states) == 2:
            # two undo steps: the plan as edited comes back first, then the plan before the edit
            self.history.append(s)
            undo_to = states[0]
        self.commit(states[-1], text, undo_to=undo_to)
        return True

    def flash(self, ids) -> None:
        self.update_view(flash=frozenset(ids))

    # ---- render: every widget from the state ----------------------------------------------
    def render(self, s: PlanState) -> None:
        """The canvas (only the layers whose inputs changed), the toolbars and the properties."""
        t0 = time.perf_counter()
        self._render_canvas(s)
        self.tools.value = s.view.tool
        opts = tuple((f"{i}: {lv.id} ({'ground floor' if i == 0 else f'floor {i}'})", i)
                     for i, lv in enumerate(s.building.levels))
        if tuple(self.level_picker.options) != opts:
            self.level_picker.options = opts
        self.level_picker.value = s.view.level
        self.remove_level_button.disabled = len(s.building.levels) <= 1
        self.undo_button.disabled = not self.history
        self.redo_button.disabled = not self.future
        self.delete_button.disabled = s.view.selected in (None, "boundary")
        self._render_properties(s)
        self.last_redraw_s = time.perf_counter() - t0

    def _render_canvas(self, s: PlanState) -> None:
        v = s.view
        transform = v.transform if v.transform is not None else self.fitted(s.building)
        self.view.home_box = V.scene_bounds(s.building)    # what Fit and the 0 key show
        keys = {"grid": (transform,),
                "plan": (s.shown, v.level, transform),
                "overlay": (s.building, s.result, v.level, v.colour, v.show_grid, v.stage, v.target, v.explained,
                            transform),
                "interaction": (s.shown, v.level, v.selected, v.hover, v.red, v.flash, s.sketch, transform)}
        self.view.transform = transform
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
        draw_on_canvas(view.layer("plan"), view.transform, S.plan_prims(b, self.state.view, wall_px))

    def _draw_overlay(self, view: CanvasView) -> None:
        s = self.state
        draw_on_canvas(view.layer("overlay"), view.transform, S.overlay_prims(s.building, s.result, s.view))

    def _draw_interaction(self, view: CanvasView) -> None:
        s = self.state
        kind, shape = s.sketch if s.sketch is not None else (None, None)
        draw_on_canvas(view.layer("interaction"), view.transform,
                       S.interaction_prims(s.shown, s.view, shape if kind == "line" else None,
                                           shape if kind == "rubber" else None))

    # ---- mouse ----------------------------------------------------------------------------
    def _tol(self, px: float = 7.0) -> float:
        return self.view.tolerance_m(px)

    def _on_mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        s = self.state
        v = s.view
        if kind == "hover":
            hit = H.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected, "pick")
            target = H.grid_target(s.result, v, x, y, self._tol())
            ident = hit.element_id if hit else None
            side = hit.side if hit else None
            if ident != v.hover or target != v.target or side != v.hover_side:
                self.update_view(hover=ident, target=target, hover_side=side)
            return
        if kind == "down":
            self._press = {"x": x, "y": y}
            if v.tool == "select":
                self._press["hit"] = H.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected, "grab")
            return
        if self._press is None:
            return
        if kind == "drag":
            self._drag_to(x, y)
        elif kind == "drag_end":
            self._finish_drag(x, y)
        elif kind == "click":
            self._press = None
            self._click(x, y)
        elif kind == "up":
            self._press = None

    def _drag_to(self, x: float, y: float) -> None:
        d = self._press
        s = self.state
        v = s.view
        g = self.view.grid_m
        snap = self.view.snap
        if v.tool == "select":
            hit = d.get("hit")
            if hit is None or (hit.element_id == "boundary" and hit.side is None):
                return
            try:
                if hit.side is not None:
                    value = x if hit.side in ("east", "west") else y
                    preview = E.resize_element(s.building, v.level, hit.element_id, hit.side, value, g)
                else:
                    preview = E.move_element(s.building, v.level, hit.element_id, x - d["x"], y - d["y"], g)
            except (KeyError, ValueError):
                return
            red = frozenset(self.drag_marks(preview, hit.element_id) or ())
            self.commit(replace(s, preview=preview, view=replace(v, selected=hit.element_id, red=red)),
                        undoable=False, changed=False)
        elif v.tool == "beam":
            line = ((snap(d["x"]), snap(d["y"])), (snap(x), snap(y)))
            self.commit(replace(s, sketch=("line", line)), undoable=False, changed=False)
        elif v.tool in ("boundary", *E.RECT_KINDS):
            rubber = (min(snap(d["x"]), snap(x)), min(snap(d["y"]), snap(y)),
                      max(snap(d["x"]), snap(x)), max(snap(d["y"]), snap(y)))
            self.commit(replace(s, sketch=("rubber", rubber)), undoable=False, changed=False)

    def _finish_drag(self, x: float, y: float) -> None:
        d, self._press = self._press, None
        s = self.state
        v = s.view
        g = self.view.grid_m
        sketch = s.sketch
        if v.tool == "select":
            hit = d.get("hit")
            if s.preview is None or hit is None:
                self.commit(replace(s, preview=None, view=replace(v, red=frozenset())), undoable=False, changed=False)
                return
            what = "Resize" if hit.side else "Move"
            self.apply(s.preview, f"{what} {hit.element_id}", hit.element_id, selected=hit.element_id)
            return
        if sketch is None:
            return
        if v.tool == "beam":
            try:
                new, ident = E.add_beam(s.building, v.level, (d["x"], d["y"]), (x, y), g)
            except ValueError as exc:
                self.commit(replace(s, sketch=None), f"Add beam: {exc}", "error", undoable=False, changed=False)
                return
            self.apply(new, f"Add beam {ident}", selected=ident)
            return
        if v.tool in ("boundary", *E.RECT_KINDS):
            try:
                new, ident = E.add_rect_element(s.building, v.level, v.tool, sketch[1])
            except ValueError as exc:
                self.commit(replace(s, sketch=None), f"Add {v.tool}: {exc}", "error", undoable=False, changed=False)
                return
            label = "Set the boundary" if v.tool == "boundary" else f"Add {v.tool} {ident}"
            self.apply(new, label, selected=ident)

    def _click(self, x: float, y: float) -> None:
        s = self.state
        v = s.view
        g = self.view.grid_m
        if v.tool == "select":
            hit = H.hit_element(s.building, v.level, x, y, self._tol(), v.tool, v.selected, "pick")
            changes = {"selected": hit.element_id if hit else None, "explained": self._grid_id_at(x, y)}
            if changes["explained"] is not None:
                # a click on the grid's column or beam explains it; the room or boundary whose side
                # lies under it is not selected too (its outline would hide what is explained), but
                # a stored column or beam, or an opening, is (it is what was aimed at)
                found = self.building.find(hit.element_id) if hit and hit.element_id != "boundary" else None
                if found is None or found[1] not in ("columns", "beams", "openings"):
                    changes["selected"] = None
                    if self.explain_panel is not None:      # what was clicked is the load's member
                        changes["panel"] = self.explain_panel
            self.update_view(**changes)
        elif v.tool == "column":
            new, ident = E.add_column_at(s.building, v.level, x, y, g)
            self.apply(new, f"Add column {ident}", selected=ident)
        elif v.tool in ("door", "window"):
            try:
                new, ident = E.add_opening_at(s.building, v.level, v.tool, x, y, self._tol(10), g)
            except ValueError as exc:
                self.say(f"Add {v.tool}: {exc}", "error")
                return
            self.apply(new, f"Add {v.tool} {ident}", selected=ident)
        else:
            self.say(f"Drag on the canvas to draw a {v.tool}")

    def _grid_id_at(self, x: float, y: float) -> Optional[str]:
        """The id of the grid column or beam drawn under a click (its load is then explained)."""
        s = self.state
        target = H.grid_target(s.result, s.view, x, y, self._tol())
        if target is None:
            return None
        grid, _ = V.shown_grid(s.result, s.view)
        kind, i = target
        items = grid.columns if kind == "column" else grid.beams
        return items[i].id if i < len(items) else None

    # ---- keys -------------------------------------------------------------------------------
    def cancel_gesture(self) -> bool:
        """Escape: drop the drag in progress (a half-drawn room, a move); True if there was one."""
        s = self.state
        if self._press is None and s.preview is None and s.sketch is None:
            return False
        self._press = None
        self.view.machine.state = "idle"          # the coming mouse-up is then no gesture at all
        what = "the move" if s.preview is not None else (
            f"the {s.view.tool} being drawn" if s.sketch is not None else "the press")
        self.commit(replace(s, preview=None, sketch=None, view=replace(s.view, red=frozenset())),
                    f"Cancelled {what}; the plan is as it was", undoable=False, changed=False)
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

    def nudge(self, dx_m: float, dy_m: float) -> None:
        ident = self.selected
        if ident is None:
            return
        if ident == "boundary":
            self.say("The boundary moves side by side: drag one of its sides", "error")
            return
        new = E.nudge_element(self.building, self.level_index, ident, dx_m, dy_m, self.view.grid_m)
        self.apply(new, f"Nudge {ident}", ident)

    # ---- commands -------------------------------------------------------------------------
    def select(self, ident: Optional[str], **view_changes) -> None:
        """Select an element by id (switching to its level), with ``view_changes`` in the same step."""
        level = self.level_index
        if ident and ident != "boundary":
            found = self.building.find(ident)
            if found is not None:
                level = found[0]
        self.update_view(selected=ident, level=level, target=None, **view_changes)

    def set_tool(self, tool: str) -> None:
        if tool not in V.TOOLS:
            raise ValueError(f"no tool {tool!r}")
        self._press = None
        self.commit(replace(self.with_view(tool=tool), preview=None, sketch=None),
                    HINTS.get(tool, f"Drag on the canvas to draw a {tool}"), undoable=False, changed=False)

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
        self.apply(E.delete_element(self.building, ident), f"Delete {ident}", ident, selected=None)

    def add_level(self) -> None:
        new, index = E.add_level(self.building, self.level_index)
        self.apply(new, f"Add level {new.levels[index].id}", level=index, selected=None)

    def remove_level(self) -> None:
        lv = self.building.levels[self.level_index]
        self.apply(E.remove_level(self.building, self.level_index), f"Remove level {lv.id}",
                   level=max(self.level_index - 1, 0), selected=None)

    # ---- settings a reload shows again -----------------------------------------------------------
    def view_settings(self) -> dict:
        """The level, colouring, grid, 3D, panel, optimization options and the canvas's zoom and
        pan, as plain JSON data (kept with the work in the browser)."""
        v = self.state.view
        out = {k: getattr(v, k) for k in SETTINGS}
        if v.transform is not None:
            t = v.transform
            out["zoom"] = {"scale_px_per_m": t.scale_px_per_m, "tx_px": t.tx_px, "ty_px": t.ty_px}
        return out

    def set_view_settings(self, settings: dict) -> None:
        """Show again what ``view_settings`` gave (from the browser: untrusted, each value checked;
        one that does not fit is skipped)."""
        v = self.state.view
        changes: dict = {}
        level = settings.get("level")
        if isinstance(level, int) and not isinstance(level, bool) and 0 <= level < len(self.building.levels):
            changes["level"] = level
        if settings.get("colour") in V.COLOURINGS:
            changes["colour"] = settings["colour"]
        for key in ("show_grid", "three_d", "all_floors"):
            if isinstance(settings.get(key), bool):
                changes[key] = settings[key]
        if isinstance(settings.get("panel"), str) and settings["panel"] in self.panel_names():
            changes["panel"] = settings["panel"]
        limit = settings.get("time_limit_s")
        lo, hi = TIME_LIMIT_RANGE_S
        if isinstance(limit, (int, float)) and not isinstance(limit, bool) and lo <= limit <= hi:
            changes["time_limit_s"] = float(limit)
        z = settings.get("zoom")
        if isinstance(z, dict):
            try:
                t = ViewTransform(float(z["scale_px_per_m"]), float(z["tx_px"]), float(z["ty_px"]))
                if not (math.isfinite(t.tx_px) and math.isfinite(t.ty_px) and 0.5 <= t.scale_px_per_m <= 5000.0):
                    raise ValueError("not a view")
                changes["transform"] = t
            except (KeyError, TypeError, ValueError):
                log.warning("a saved view of the %s tab was not used: %r", self.title, z)
        if "level" in changes and changes["level"] != v.level:
            changes.update(selected=None, hover=None, target=None, explained=None)
        self.commit(self.with_view(**changes), undoable=False, changed=False)

    def panel_names(self) -> tuple:
        """The side panels the view may name (a subclass with panels lists them)."""
        return ("element",)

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
            self.bind(wdg, lambda _v: self._apply_properties(), "Edit property")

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
        new = E.edit_properties(b, self.level_index, ident, values)
        if new != b:
            self.apply(new, f"Edit {ident}", ident)
