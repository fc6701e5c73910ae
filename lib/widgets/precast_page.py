"""The Precast tab (Liu et al. 2013): room program, connection graph, layout canvas, casting, 3D, steps.

Wiring only. The page holds one immutable :class:`lib.views.precast.PrecastState` — the documents (the
``Program`` and, through the latest result, its ``Layout``), the latest ``LayoutResult``, the
layout moved by a drag while it is being optimized, and the view state (storey, selection,
Layout / Casting / 3D / Steps, the wall being dragged, the graph's node positions) — and one
:meth:`PrecastPage.render` that sets every widget from it after every change. Edits go through
the pure functions of :mod:`lib.views.precast`; the canvas, SVG and PNG draw its ``scene`` with
the one backend :mod:`lib.views.draw`; the solver runs in the background through
``lib.solvers.precast``'s public functions.
"""
from __future__ import annotations

import html
import logging
import pathlib
import re
from dataclasses import replace
from typing import Callable, Optional

import ipywidgets as W

from lib.views.interaction import ViewTransform
from lib.model import DocumentError, Program, ProgramRoom
from lib.model.program import ROOM_KINDS
from lib.solvers.precast import (Layout, LayoutResult, apply_swap, apply_wall_move, find_segment, generate_layout,
                                 layout_variations, recast, run_pipeline)
from lib.solvers.precast.handover import RuleIssue, issues_summary, structure_issues
from lib.solvers.precast.layout import area_error_mean_and_worst
from lib.solvers.precast.partition import check_program
from lib.views import precast as V
from lib.views.precast import PrecastState
from lib.views.draw import draw_on_canvas, to_png, to_svg
from lib.widgets.canvas import CanvasView, canvas_input, undo_or_redo
from lib.widgets.page import Page

log = logging.getLogger("archistat")

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "programs"
DEFAULT_EXAMPLE = EXAMPLES_DIR / "02_two_bedroom_flat.json"
MODES = V.MODES
TIME_LIMIT_S = 8.0
FIRST_VIEW_TIME_LIMIT_S = 2.0
STATUS_WORDS = {"time_limit": "it stopped at its time limit", "cancelled": "it was cancelled",
                "direct_kept": "the optimized casting needed more cuts, so the direct one is kept"}


def blank_program() -> Program:
    return Program(rooms=(ProgramRoom("living", 24.0, "living"), ProgramRoom("kitchen", 10.0, "kitchen"),
                          ProgramRoom("bedroom", 14.0, "bedroom"), ProgramRoom("bath", 5.0, "bath")),
                   adjacency=(("living", "kitchen"), ("living", "bedroom"), ("bedroom", "bath")),
                   outline_m=(9.0, 6.0), name="New program")


def _slug(text: str, default: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text or "").strip("_").lower() or default


def _percent(fraction: float) -> str:
    """``+7%``, ``-13%``, and ``0%`` (not ``-0%``) for what rounds to nothing."""
    p = round(100 * fraction)
    return f"{p:+d}%" if p else "0%"


def _cost_words(extra: int) -> str:
    """``2 more cut panels``, ``1 fewer cut panel``, ``no more cut panels``."""
    if extra == 0:
        return "no more cut panels"
    n = abs(extra)
    return f"{n} {'more' if extra > 0 else 'fewer'} cut panel{'s' * (n != 1)}"


def _same_outline(a, b, tol_m: float = 1e-6) -> bool:
    return abs(a[0] - b[0]) <= tol_m and abs(a[1] - b[1]) <= tol_m


class PrecastPage(Page):
    """Precast tab for ``Program`` and ``Layout`` documents (Liu et al. 2013)."""

    title = "Precast"
    document_types = ("program", "layout")
    project_keys = ("program", "layout")

    def __init__(self, app):
        super().__init__(app, PrecastState(Program.from_json(DEFAULT_EXAMPLE.read_text())))
        self.rendered: Optional[PrecastState] = None   # the state the widgets show (render compares)

        # ---- program editor -------------------------------------------------------------
        self.rooms_box = W.VBox(layout=W.Layout(max_height="260px", overflow="auto"))
        self.add_room_button = W.Button(description="Add room", layout=W.Layout(width="auto"))
        self.add_room_button.on_click(self.guard("Add room")(lambda _b: self._edit(V.add_room, self.state.view.storey)))
        small = {"description_width": "62px"}
        self.outline_w = W.BoundedFloatText(description="Width m", min=1, max=200, step=0.1,
                                            layout=W.Layout(width="150px"), style=small)
        self.outline_h = W.BoundedFloatText(description="Depth m", min=1, max=200, step=0.1,
                                            layout=W.Layout(width="150px"), style=small)
        self.storeys = W.BoundedIntText(description="Storeys", min=1, max=10, layout=W.Layout(width="120px"),
                                        style=small)
        self.panels = W.Text(description="Panels m", continuous_update=False, layout=W.Layout(width="230px"),
                             style=small, tooltip="Widths of the precast panels in the library, m")
        self.thickness = W.BoundedFloatText(description="Wall m", min=0.05, max=1.0, step=0.01,
                                            layout=W.Layout(width="150px"), style=small)
        self.lambdas = {k: W.FloatSlider(value=1.0, min=0.0, max=5.0, step=0.1, description=f"λ {k}",
                                         continuous_update=False, layout=W.Layout(width="300px"),
                                         style={"description_width": "80px"})
                        for k in ("area", "aspect", "boundary", "precast")}
        self.keep_outline = W.Checkbox(value=False, description="Keep the outline",
                                       tooltip="Outer walls stay where they are drawn; their panels are cut instead",
                                       indent=False, layout=W.Layout(width="auto", margin="0 0 0 8px"))
        self.bind(self.outline_w, lambda v: self._edit(V.edit_settings, outline_m=(v, self.state.program.outline_m[1])),
                  "Edit program")
        self.bind(self.outline_h, lambda v: self._edit(V.edit_settings, outline_m=(self.state.program.outline_m[0], v)),
                  "Edit program")
        self.bind(self.storeys, lambda v: self._edit(V.edit_settings, storeys=v), "Edit program")
        self.bind(self.panels, lambda v: self._edit(V.edit_settings, panels_m=V.parse_panels(v)), "Edit program")
        self.bind(self.thickness, lambda v: self._edit(V.edit_settings, wall_thickness_m=v), "Edit program")
        for k, s in self.lambdas.items():
            self.bind(s, lambda v, k=k: self._edit(V.edit_settings, weights={k: v}), "Edit program")
        self.bind(self.keep_outline, self._keep_outline_changed, "Keep the outline")

        # 350 px wide, with its zoom buttons in a column at its side: at 1280 × 800 the graph and its
        # buttons are in view under a room table of eight rows (the buttons sat below the fold)
        self.graph = CanvasView(width_px=350, height_px=270, on_error=lambda a, e: self.error(f"{a} failed: {e}"))
        self.graph.draw_grid = False
        self.graph.fit(V.GRAPH_BOX)
        self.graph.on_draw(self._draw_graph, layer="plan")
        self.graph.on_mouse(self.guard("Editing the connections")(self._graph_mouse))
        canvas_input(self.graph, self._graph_key, self.error)

        # ---- layout view ------------------------------------------------------------------
        self.view = CanvasView(width_px=760, height_px=480, on_error=lambda a, e: self.error(f"{a} failed: {e}"))
        self.view.draw_grid = False
        self.view.on_draw(self._draw_view, layer="plan")
        self.view.on_draw(self._draw_overlay, layer="overlay")
        self.view.on_mouse(self.guard("Editing the layout")(self._view_mouse))
        self.view.on_transform(self.guard("Zoom")(self._zoomed))
        canvas_input(self.view, self._view_key, self.error)
        self.generate_button = W.Button(description="Generate", button_style="primary", layout=W.Layout(width="auto"),
                                        tooltip="Partition, optimize, regenerate and cast the program")
        self.generate_button.on_click(self.guard("Generate layout")(lambda _b: self.generate()))
        self.variations_button = W.Button(description="Variations", tooltip="Three variations side by side (Fig. 6)",
                                          layout=W.Layout(width="auto"))
        self.variations_button.on_click(self.guard("Variations")(lambda _b: self.make_variations()))
        # Redo in view, beside Undo (Ctrl+Y alone was a key a person had to know of)
        self.make_undo_buttons()
        self.send_button = W.Button(description="Send to Structure", disabled=True, layout=W.Layout(width="auto"),
                                    tooltip="Open this layout as a building in the Structure tab")
        self.send_button.on_click(self.guard("Send to Structure")(lambda _b: self.send_to_structure()))
        self.storey_buttons = W.ToggleButtons(options=[("Storey 0", 0)], value=0, style={"button_width": "76px"})
        self.bind(self.storey_buttons, lambda v: self._set_view(storey=int(v), selected=None), "Show storey")
        self.mode = W.ToggleButtons(options=MODES, value="Layout", style={"button_width": "76px"},
                                    tooltips=["Rooms and walls; drag walls, swap rooms",
                                              "Precast panels on every wall face; cut panels red (§6)",
                                              "The storey's walls and panels in an isometric view",
                                              "The stages of the regeneration (Fig. 4)"])
        self.bind(self.mode, lambda v: self._set_view(mode=v), "Change view")
        self.step = W.IntSlider(value=0, min=0, max=0, description="Step", continuous_update=True,
                                layout=W.Layout(width="300px"))
        self.bind(self.step, lambda v: self._set_view(step=int(v)), "Show step")
        self.step_label = W.HTML("")
        self.play = W.Play(value=0, min=0, max=0, interval=800, description="Watch the steps of Fig. 4",
                           layout=W.Layout(width="auto"))
        W.jslink((self.play, "value"), (self.step, "value"))   # the slider's observer makes it an edit
        self.which = W.ToggleButtons(options=["Optimized", "Direct"], value="Optimized",
                                     style={"button_width": "80px"},
                                     tooltips=["After the wall traverse (§6 (iii))", "The walls as drawn"])
        self.bind(self.which, lambda v: self._set_view(casting=v), "Show casting")
        self.steps_box = W.HBox([self.play, self.step, self.step_label], layout=W.Layout(display="none"))
        self.which_box = W.HBox([self.which], layout=W.Layout(display="none"))
        self.info = W.HTML("")
        self.legend = W.HTML("")
        self.variations_box = W.HBox(layout=W.Layout(flex_flow="row wrap"))

        settings = W.VBox([W.HBox([self.outline_w, self.outline_h, self.storeys]),
                           W.HBox([self.panels, self.thickness]),
                           W.HTML("<small>Weights λ of the layout cost (§5.2): area, aspect ratio, "
                                  "boundary, precast fit</small>"),
                           *self.lambdas.values()])
        head = W.HTML("<div style='font:12px sans-serif;display:flex;gap:0'>"
                      "<span style='width:102px'><b>Room</b></span><span style='width:92px'><b>Kind</b></span>"
                      "<span style='width:68px'><b>Target m²</b></span><span style='width:50px'><b>Storey</b></span>"
                      "<span><b>In plan</b></span></div>")
        self.graph.toolbar.layout = W.Layout(flex_flow="column", align_items="stretch", margin="0 0 0 4px")
        self.graph.toolbar.add_class("archistat-graph-toolbar")
        self.graph_box = W.HBox([self.graph.canvas, self.graph.toolbar], layout=W.Layout(align_items="flex-start"))
        editor = W.VBox([head, self.rooms_box, self.add_room_button,
                         W.HTML("<div style='font:12px sans-serif;line-height:16px'><b>Connections</b>: click two "
                                "rooms to link or unlink them; drag to arrange</div>"),
                         self.graph_box, settings], layout=W.Layout(width="440px", min_width="440px"))
        main = W.VBox([W.HBox([self.generate_button, self.variations_button, self.undo_button, self.redo_button,
                               self.send_button,
                               self.keep_outline], layout=W.Layout(align_items="center", flex_flow="row wrap")),
                       W.HBox([self.storey_buttons, self.mode, self.which_box, self.steps_box],
                              layout=W.Layout(flex_flow="row wrap", align_items="center")),
                       self.view.widget, self.legend, self.info, self.variations_box])
        self.widget = W.HBox([editor, main])
        # the default example's layout, casting and 3D are there on first view (a few tens of ms)
        try:
            first = replace(self.state, result=self._solve(
                lambda **kw: generate_layout(self.state.program, time_limit_s=FIRST_VIEW_TIME_LIMIT_S, **kw)))
        except Exception as exc:
            log.exception("first layout failed")
            first = replace(self.state, message=("error", f"The first layout failed: {exc}"))
        self.commit(first, undoable=False, changed=False)

    # ---- Page contract ------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        if isinstance(doc, Layout):
            self.open_layout(doc)
            return
        if not isinstance(doc, Program):
            raise ValueError(f"the Precast tab opens room programs and layouts, not {type(doc).__name__} documents")
        check_program(doc)   # refuses, in plain words, before anything changes
        notes = " ".join(doc.kind_notes()) if hasattr(doc, "kind_notes") else ""
        self._run(lambda **kw: generate_layout(doc, **kw), "Generate layout", on_done=self._accept_replacing,
                  start=self._replaced(doc),
                  message=f"Opened {doc.name or 'the program'}; generating its layout…" + (f" {notes}" if notes else ""))

    def document(self):
        return self.state.program

    def new_document(self):
        return blank_program()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def project_parts(self) -> dict:
        r = self.state.result
        return {"program": self.state.program, "layout": r.layout if r is not None else None}

    def set_project_parts(self, parts: dict) -> None:
        program, layout = parts.get("program"), parts.get("layout")
        if layout is not None:
            self.open_layout(layout)
            if program is not None and program != layout.program:
                # The program as edited after its last layout is the user's work: it comes back
                # even when it cannot be laid out yet (a room added past what the outline holds is
                # accepted while editing), with that said, beside the last layout it had.
                self.commit(self._noted_if_unfit(replace(self.state, program=program)), undoable=False)
        elif program is not None:
            try:
                check_program(program)
            except DocumentError:
                self.commit(self._noted_if_unfit(replace(self.state, program=program, result=None)), undoable=False)
                return
            self.set_document(program)

    def _noted_if_unfit(self, state: PrecastState) -> PrecastState:
        """``state``, with an error saying why its program cannot be laid out yet, if it cannot."""
        try:
            check_program(state.program)
        except DocumentError as exc:
            return self.noted(state, "error", f"The program as it was edited cannot be laid out yet ({exc}): "
                                              "remove a room, shrink one or widen the outline, then Generate")
        return state

    def exports(self) -> list:
        """The panel schedule (CSV) and the plan with its panels (DXF) of the layout shown."""
        r = self.state.result
        if r is None or self.state.pending is not None:
            return []
        layout, casting = r.layout, r.casting

        def make(fmt):
            def run() -> bytes:
                from lib.exchange import export   # lazy: the exchange writers load only on request
                return export(layout, fmt, casting=casting)
            return run

        def name(fmt):
            try:
                from lib.exchange import filename_for
                return filename_for(layout, fmt)
            except ImportError:
                return f"{_slug(self.state.program.name, 'layout')}.{fmt}"
        return [("Panel schedule (CSV)", name("csv"), "text/csv", make("csv")),
                ("Plan with panels (DXF)", name("dxf"), "image/vnd.dxf", make("dxf"))]

    def scene(self) -> list:
        s = self.state
        return V.scene(s.layout, s.result, s.view, self.view.transform.scale_px_per_m)

    def svg(self) -> Optional[str]:
        if self.state.layout is None:
            return None
        return to_svg(self.scene(), self.view.transform, self.view.width_px, self.view.height_px)

    def png(self) -> Optional[bytes]:
        if self.state.layout is None:
            return None
        return to_png(self.scene(), self.view.transform, self.view.width_px, self.view.height_px)

    # ---- compatibility views of the state (tests, notebooks, benchmarks) -----------------------
    @property
    def program(self) -> Program:
        return self.state.program

    @property
    def result(self) -> Optional[LayoutResult]:
        return self.state.result

    @property
    def variations(self) -> list:
        return list(self.state.variations)

    @property
    def storey(self) -> int:
        return self.state.view.storey

    @property
    def selected(self) -> Optional[str]:
        return self.state.view.selected

    def graph_positions(self) -> dict[str, tuple[float, float]]:
        return V.graph_positions(self.state.program, self.state.view.graph_pos)

    # ---- state changes: the base's commit, with what Precast counts as an undo step ------------
    def is_undo_step(self, old: PrecastState, new: PrecastState) -> bool:
        """A change of the program, the result or the moved layout (not of the view)."""
        return new.program is not old.program or new.result is not old.result or new.pending is not old.pending

    def is_document_change(self, old: PrecastState, new: PrecastState) -> bool:
        """The program or the layout changed: the shell autosaves."""
        return new.program is not old.program or new.result is not old.result

    def noted(self, state: PrecastState, level: str, message: str) -> PrecastState:
        return replace(state, message=(level, message))

    def restored(self, past: PrecastState, current: PrecastState) -> PrecastState:
        """Undo and Redo bring back the documents; the storey, mode and zoom stay as they are."""
        view = replace(current.view, drag=None, selected=None, storey=min(current.view.storey,
                                                                          past.program.storeys - 1))
        return replace(past, view=view, zoom=current.zoom, busy="",
                       pending=None if past.result is not None else past.pending)

    def _replaced(self, program: Program) -> PrecastState:
        """The state of a new document (Open, Examples, New, Send): its view mode, casting shown,
        Keep the outline and zoom stay; whatever still runs for the old one is dropped."""
        self.drop_jobs()
        v = self.state.view
        return PrecastState(program, None, None, V.PrecastView(mode=v.mode, casting=v.casting),
                            self.state.keep_outline, zoom=self.state.zoom)

    def _edit(self, fn, *args, view: Optional[V.PrecastView] = None, **kwargs) -> None:
        """Apply a pure program edit (with ``view``, the view shown after it, in the same step); a
        refusal leaves everything as it was and says why (a bound widget then shows the
        document's value again)."""
        program, what = fn(self.state.program, *args, **kwargs)
        view = self.state.view if view is None else view
        if view.storey >= program.storeys:
            view = replace(view, storey=program.storeys - 1, selected=None)
        self.commit(replace(self.state, program=program, view=view),
                    f"{what}. Press Generate for a new layout." if self.state.result is not None else what)

    def _set_view(self, **changes) -> None:
        view = replace(self.state.view, **changes)
        if "mode" in changes and changes["mode"] != "Layout":
            view = replace(view, selected=None, drag=None)
        self.commit(replace(self.state, view=view), undoable=False, changed=False)

    def _zoomed(self, transform: ViewTransform) -> None:
        """A zoom, pan or fit of the layout canvas: kept in the state for what it shows (and saved
        with the work in the browser, so a reload shows the same view)."""
        self.commit(replace(self.state, zoom=(self.state.fitted_to, transform)), undoable=False, changed=False)

    def view_settings(self) -> dict:
        """The zoom and pan of the layout canvas, the storey and the mode, as plain JSON data."""
        s = self.state
        out = {"mode": s.view.mode, "storey": s.view.storey}
        if s.zoom is not None:
            (box, mode), t = s.zoom
            out["zoom"] = {"box_m": list(box), "mode": mode, "scale_px_per_m": t.scale_px_per_m,
                           "tx_px": t.tx_px, "ty_px": t.ty_px}
        return out

    def set_view_settings(self, settings: dict) -> None:
        """Show again what ``view_settings`` gave (from the browser: untrusted, checked here)."""
        s = self.state
        view = s.view
        if settings.get("mode") in MODES:
            view = replace(view, mode=settings["mode"])
        storey = settings.get("storey")
        if isinstance(storey, int) and 0 <= storey < s.program.storeys:
            view = replace(view, storey=storey)
        zoom = s.zoom
        z = settings.get("zoom")
        if isinstance(z, dict):
            try:
                box = tuple(float(v) for v in z["box_m"])
                t = ViewTransform(float(z["scale_px_per_m"]), float(z["tx_px"]), float(z["ty_px"]))
                if len(box) != 4 or z["mode"] not in MODES or not t.scale_px_per_m > 0:
                    raise ValueError("not a view")
                zoom = ((box, z["mode"]), t)
            except (KeyError, TypeError, ValueError):
                log.warning("a saved view of the Precast tab was not used: %r", z)
        self.commit(replace(s, view=view, zoom=zoom), undoable=False, changed=False)

    def _keep_outline_changed(self, value) -> None:
        """Keep the outline: the rooms keep their arrangement (a moved wall, a swap, the room
        placement) and only the casting runs again, with the outer walls back on the drawn
        outline. Unticking brings back the layout shown before ticking (or, after later edits,
        casts the arrangement shown with the outer walls free to move)."""
        value = bool(value)
        s = self.state
        r = s.result
        before = s.outline_before
        if r is not None and s.pending is None and not value and before is not None and before[1] is r:
            shown = before[0]
            self.drop_jobs()   # a recast still running is dropped
            # one undo step: back to the ticked box and its layout
            self.commit(replace(s, keep_outline=False, result=shown, outline_before=None, busy=""),
                        "Keep the outline off: the layout shown before it is back "
                        f"({shown.casting.cuts_optimized if shown.casting else '?'} cut panels)")
            return
        if r is None or s.pending is not None:
            self.commit(replace(s, keep_outline=value), undoable=False, changed=False)
            return   # the next run uses the setting
        drawn = tuple(s.program.outline_m)
        label = "Keep the outline" if value else "Let the outer walls move"

        def done(result: LayoutResult, _label: str) -> None:
            c, c0 = result.casting, r.casting
            if value:
                words = (f"Keep the outline: the rooms keep their arrangement and the outer walls are back on the "
                         f"drawn {drawn[0]:g} × {drawn[1]:g} m")
                if c is not None and c0 is not None:
                    words += (f"; {c.cuts_optimized} cut panels, {_cost_words(c.cuts_optimized - c0.cuts_optimized)} "
                              f"than the layout shown before ({c0.cuts_optimized})")
            else:
                words = "The outer walls may move again to fit the panels"
                if c is not None:
                    words += f": {c.cuts_optimized} cut panels"
            # Undo goes back to the layout and the box as they were before the tick
            self.commit(replace(self.state, result=result, pending=None, busy="",
                                outline_before=(r, result) if value else None), words,
                        undo_to=replace(self.state, keep_outline=not value))

        self._run(lambda **kw: recast(r, outline_m=drawn, **kw), label, on_done=done, start=replace(s, keep_outline=value))

    # ---- render: every widget from the state -------------------------------------------------------
    def render(self, s: PrecastState) -> None:
        """Every widget and both canvases from ``s``; what did not change since the state last
        drawn (``rendered``) is not sent again (a wall drag redraws the overlay alone)."""
        was, self.rendered = self.rendered, s
        self._render_program(s)
        self._render_controls(s)
        self._render_info(s)
        if was is None or s.variations != was.variations:
            self._render_variations(s)
        self._render_canvas(s, was)
        if (was is None or s.program is not was.program or s.view.graph_pos != was.view.graph_pos
                or s.view.graph_pick != was.view.graph_pick or s.result is not was.result
                or s.pending is not was.pending):
            self.graph.redraw()

    def _render_program(self, s: PrecastState) -> None:
        p = s.program
        W_, H_ = p.outline_m or (10.0, 8.0)
        self.outline_w.value, self.outline_h.value = float(W_), float(H_)
        self.storeys.value = p.storeys
        self.panels.value = ", ".join(f"{w:g}" for w in p.panels_m)
        self.thickness.value = p.wall_thickness_m
        for k, sl in self.lambdas.items():
            sl.value = getattr(p.weights, k)
        self.keep_outline.value = s.keep_outline
        rows = list(self.rooms_box.children)
        if len(rows) != len(p.rooms):   # a row per room; each row edits the room of its index
            rows = rows[:len(p.rooms)] + [self._room_row(i) for i in range(len(rows), len(p.rooms))]
            self.rooms_box.children = rows
        shown = s.layout
        # against the targets the table shows now (an edited target before Generate included)
        offsets = V.area_offsets(p, shown) if shown is not None else {}
        for row, r in zip(self.rooms_box.children, p.rooms):
            name, kind, area, storey, plan, delete = row.children
            kinds = ROOM_KINDS if r.kind in ROOM_KINDS else (*ROOM_KINDS, r.kind)
            if tuple(kind.options) != tuple(kinds):
                kind.options = kinds
            kind.value = r.kind
            delete.tooltip = f"Remove {r.name}"
            name.value, area.value = r.name, float(r.area_m2)
            storey.max = max(p.storeys - 1, 0)
            storey.value = r.storey
            placed = None
            if shown is not None:
                try:
                    placed = shown.room(r.name)
                except KeyError:
                    placed = None
            scaled, err = offsets.get(r.name, (None, None))
            off = (f" <span style='color:{'#a4161a' if abs(err) > 0.25 else '#667'}' title='against "
                   f"{scaled:.1f} m², the target scaled to the outline'>{_percent(err)}</span>"
                   if err is not None and placed is not None and placed.storey == r.storey else "")
            plan.value = (f"<span style='font:12px sans-serif'>{placed.area_m2:.1f} m²{off}</span>" if placed else
                          "<span style='font:12px sans-serif;color:#889'>—</span>")

    def _room_row(self, i: int) -> W.HBox:
        """The table's row for room ``i`` (render sets its values)."""
        r = self.state.program.rooms[i]
        name = W.Text(value=r.name, continuous_update=False, layout=W.Layout(width="98px"))
        kinds = ROOM_KINDS if r.kind in ROOM_KINDS else (*ROOM_KINDS, r.kind)
        kind = W.Dropdown(options=kinds, value=r.kind, layout=W.Layout(width="88px"))
        area = W.BoundedFloatText(value=r.area_m2, min=0.5, max=10000, step=0.5, layout=W.Layout(width="64px"))
        storey = W.BoundedIntText(value=r.storey, min=0, max=9, layout=W.Layout(width="46px"))
        plan = W.HTML("", layout=W.Layout(width="84px"))
        delete = W.Button(description="✕", tooltip=f"Remove {r.name}", layout=W.Layout(width="34px", padding="0"))
        for fld, wdg in (("name", name), ("kind", kind), ("area_m2", area), ("storey", storey)):
            self.bind(wdg, lambda v, i=i, fld=fld: self._edit(V.edit_room, i, fld, v), "Edit room")
        delete.on_click(self.guard("Remove room")(
            lambda _b, i=i: self._edit(V.remove_room, self.state.program.rooms[i].name)))
        # rows keep their height (flex 0 0 auto): in the scrolled table of a long program they were squashed
        return W.HBox([name, kind, area, storey, plan, delete], layout=W.Layout(align_items="center", flex="0 0 auto"))

    def _render_controls(self, s: PrecastState) -> None:
        opts = [(f"Storey {k}", k) for k in range(s.program.storeys)]
        if list(self.storey_buttons.options) != opts:
            self.storey_buttons.options = opts
        self.storey_buttons.value = min(s.view.storey, s.program.storeys - 1)
        self.mode.value = s.view.mode
        n = V.step_count(s.result)
        self.step.max = self.play.max = n
        self.step.value = self.play.value = n if s.view.step is None else min(s.view.step, n)
        self.steps_box.layout.display = "flex" if s.view.mode == "Steps" else "none"
        self.step_label.value = html.escape(V.shown_layout(s.result, s.view)[1]) if s.view.mode == "Steps" else ""
        self.which.value = s.view.casting
        self.which_box.layout.display = "flex" if s.view.mode == "Casting" else "none"
        self.undo_button.disabled = not self.history
        self.redo_button.disabled = not self.future
        self.send_button.disabled = s.result is None or s.pending is not None
        issues = self.structure_issues(s.result) if s.result is not None and s.pending is None else ()
        # in view next to the button, before sending: which rooms break which Structure rules
        self.send_button.button_style = "warning" if issues else ""
        self.send_button.tooltip = (f"Open this layout as a building in the Structure tab. It breaks {len(issues)} "
                                    "Structure rule(s): " + "; ".join(i.message for i in issues) if issues else
                                    "Open this layout as a building in the Structure tab")

    def _render_info(self, s: PrecastState) -> None:
        mode = s.view.mode
        if mode == "Layout":
            self.legend.value = ("<small>Drag an inner wall to move it; click two rooms to swap them. "
                                 "Wheel: zoom · Esc: cancel · Ctrl+Z: undo.</small>")
        elif mode == "Casting":
            self.legend.value = (f"<small><span style='color:{V.PANEL}'>■</span> precast panel · "
                                 f"<span style='color:{V.PANEL_CUT}'>■</span> cut panel (cut to length on site) · "
                                 "drawn on each wall face</small>")
        elif mode == "3D":
            self.legend.value = (f"<small>Seen from the south-west; <span style='color:{V.PANEL_CUT}'>■</span> "
                                 "cut panels on the faces in view</small>")
        else:
            self.legend.value = "<small>The stages of the regeneration after the optimization (Fig. 4)</small>"
        r = s.result
        if s.pending is not None:
            self.info.value = "<i>Optimizing the moved layout…</i>"
            return
        if r is None:
            self.info.value = ("<i>Laying out the program…</i>" if s.busy else
                               "Press <b>Generate</b> to lay out the program.")
            return
        c = r.casting
        parts = []
        if c is not None:
            W0, H0 = s.program.outline_m   # the outline as drawn
            W1, H1 = r.layout.outline_m
            if _same_outline((W0, H0), (W1, H1)):
                outline = f"outline kept at {W0:g} × {H0:g} m"
                before = s.outline_before
                shown = before[0].casting if before is not None and before[1] is r else None
                cost = getattr(c, "outline_cuts", None)
                if shown is not None:   # against the layout on screen before Keep the outline was ticked
                    extra = c.cuts_optimized - shown.cuts_optimized
                    outline += (f", which costs {_cost_words(extra)} than the layout shown before "
                                f"({shown.cuts_optimized})" if extra > 0 else
                                f", with {_cost_words(extra)} than the layout shown before ({shown.cuts_optimized})")
                elif cost is not None:
                    outline += (f", which costs {cost} more cut panel{'s' * (cost != 1)} than letting the outer "
                                "walls move" if cost > 0 else ", at no extra cut panel")
            else:
                outline = f"outer walls moved to fit the panels: outline {W1:.2f} × {H1:.2f} m (drawn {W0:g} × {H0:g} m)"
            parts.append(f"<b>Cut panels</b>: {c.cuts_direct} with the walls as drawn → <b>{c.cuts_optimized}</b> "
                         f"after moving walls by up to {c.max_shift_m:.2f} m; "
                         # the panel schedule's stock count: full panels and the cut ones ("107 panels"
                         # beside a schedule of 119 counted the full ones alone)
                         f"{sum(c.panels) + c.cuts_optimized} panels ({sum(c.panels)} full, {c.cuts_optimized} cut), "
                         f"{c.special_panels} above or below openings; {outline}")
        miss = ", ".join(f"{a}–{b}" for a, b in r.missing_adjacencies)
        parts.append(f"<b>Missing connections</b>: {html.escape(miss) if miss else 'none'}")
        routes = "; ".join(" → ".join(route) for route in r.routes if len(route) > 2)
        if routes:
            parts.append(f"restored through {html.escape(routes)}")
        if r.proxy:
            parts.append(f"layout cost (§5.2) {r.proxy.cost_before:.2f} → {r.proxy.cost_after:.2f}")
        if r.status != "ok":
            parts.append(f"<b>stopped early</b>: {STATUS_WORDS.get(r.status, r.status.replace('_', ' '))}")
        mean, worst = area_error_mean_and_worst(getattr(r, "area_errors", ()))
        if worst is not None:
            parts.append(f"areas off their targets (scaled to the outline) by {100 * mean:.0f} % on average, "
                         f"at most {100 * abs(worst.error):.0f} % ({html.escape(worst.name)})")
        notes = tuple(r.impossible) + tuple(getattr(r, "notes", ()))
        issues = self.structure_issues(r)
        if issues:   # said before sending: what the Structure tab's rules will find, room by room
            handover = ("<br><b style='color:#a4161a'>Before sending to Structure</b>: "
                        + "; ".join(html.escape(i.message) for i in issues))
        else:
            handover = "<br><b>Structure rules</b>: the layout passes every one (Send to Structure keeps it as it is)"
        self.info.value = ("<div style='font:12px sans-serif'>" + " · ".join(parts)
                           + "".join(f"<br>{html.escape(t)}" for t in notes) + handover + "</div>")

    def _render_variations(self, s: PrecastState) -> None:
        boxes = []
        for k, res in enumerate(s.variations):
            view = CanvasView(width_px=230, height_px=170)
            view.draw_grid = False
            W_, H_ = res.layout.outline_m
            view.transform = ViewTransform.fit((-0.3, -0.3, W_ + 0.3, H_ + 0.3), 230, 170)
            view.on_draw(lambda v, res=res: draw_on_canvas(v.layer("plan"), v.transform,
                                                           V.room_prims(res.layout, 0, labels=False)), layer="plan")
            view.redraw()
            use = W.Button(description=f"Use variation {k + 1}", layout=W.Layout(width="auto"))
            use.on_click(self.guard("Use variation")(lambda _b, res=res, k=k: self._use_variation(res, k)))
            c = res.casting
            boxes.append(W.VBox([view.canvas, W.HTML(f"<small>{c.cuts_optimized if c else '?'} cut panels, "
                                                     f"{len(res.missing_adjacencies)} missing connections</small>"),
                                 use]))
        self.variations_box.children = boxes

    def _render_canvas(self, s: PrecastState, was: Optional[PrecastState]) -> None:
        self.view.home_box = s.fitted_to[0]
        transform = s.transform(self.view.width_px, self.view.height_px)
        if (was is not None and transform == self.view.transform and s.result is was.result
                and s.pending is was.pending and replace(s.view, drag=None) == replace(was.view, drag=None)):
            if s.view.drag != was.view.drag:
                self.view.redraw("overlay")   # a wall being dragged: the plan under it stays
            return
        self.view.transform = transform
        self.view.redraw()

    def _draw_view(self, view: CanvasView) -> None:
        draw_on_canvas(view.layer("plan"), view.transform, self.scene())

    def _draw_overlay(self, view: CanvasView) -> None:
        draw_on_canvas(view.layer("overlay"), view.transform, V.overlay(self.state.layout, self.state.view))

    def _draw_graph(self, view: CanvasView) -> None:
        s = self.state
        missing = s.result.missing_adjacencies if s.result is not None and s.pending is None else ()
        draw_on_canvas(view.layer("plan"), view.transform,
                       V.graph_scene(s.program, self.graph_positions(), missing, s.view.graph_pick,
                                     view.transform.scale_px_per_m))

    # ---- the connection graph ----------------------------------------------------------------------
    def toggle_connection(self, a: str, b: str) -> None:
        self._edit(V.toggle_connection, a, b)

    def _graph_mouse(self, kind, x, y, event) -> None:
        s = self.state
        pos = self.graph_positions()
        tol = self.graph.tolerance_m(16)
        if kind == "click":
            hit = V.graph_hit(s.program, pos, x, y, tol)
            pick = s.view.graph_pick
            if hit is None or hit == pick:
                self._set_view(graph_pick=None)
            elif pick is None:
                self._set_view(graph_pick=hit)
                self.status(f"{hit} picked; click another room to link or unlink it (Delete removes it)")
            else:
                try:   # one change: the link and the pick dropped
                    self._edit(V.toggle_connection, pick, hit, view=replace(s.view, graph_pick=None))
                except ValueError:
                    self._set_view(graph_pick=None)
                    raise
        elif kind == "drag_start":
            sx, sy = self.graph.transform.to_world(*event["start_px"])
            self._graph_drag = V.graph_hit(s.program, pos, sx, sy, tol)
        elif kind == "drag" and getattr(self, "_graph_drag", None):
            x = min(max(x, 0.3), 9.7)
            y = min(max(y, 0.3), 7.7)
            moved = dict(pos)
            moved[self._graph_drag] = (x, y)
            self.commit(replace(s, view=replace(s.view, graph_pos=tuple(moved.items()))), undoable=False, changed=False)
        elif kind == "drag_end":
            self._graph_drag = None

    def _graph_key(self, key, shift, ctrl, meta) -> bool:
        pick = self.state.view.graph_pick
        if key in ("Delete", "Backspace") and pick:
            try:
                self._edit(V.remove_room, pick, view=replace(self.state.view, graph_pick=None))
            except ValueError:
                self._set_view(graph_pick=None)
                raise
            return True
        if key == "Escape":
            self._graph_drag = None
            self.graph.machine.state = "idle"
            self._set_view(graph_pick=None)
            return True
        return self._undo_keys(key, shift, ctrl, meta)

    def _undo_keys(self, key, shift, ctrl, meta) -> bool:
        return undo_or_redo(self, key, shift, ctrl, meta)

    # ---- the layout canvas ---------------------------------------------------------------------------
    def _view_key(self, key, shift, ctrl, meta) -> bool:
        if key == "Escape":
            self.view.machine.state = "idle"   # the drag in progress ends here, the release does nothing
            had = self.state.view.drag is not None
            self._set_view(drag=None, selected=None)
            self.status("Drag cancelled; the wall stays where it was" if had else "Selection cleared")
            return True
        return self._undo_keys(key, shift, ctrl, meta)

    def room_at(self, x_m: float, y_m: float) -> Optional[str]:
        lay = self.state.layout
        return V.hit_room(lay, self.state.view.storey, x_m, y_m) if lay is not None else None

    def _view_mouse(self, kind, x, y, event) -> None:
        s = self.state
        layout = s.layout
        if layout is None or s.view.mode != "Layout":
            return
        tol = max(0.15, self.view.tolerance_m(8))
        if kind == "drag_start":
            sx, sy = self.view.transform.to_world(*event["start_px"])
            h = V.hit(layout, s.view.storey, sx, sy, tol, "drag")
            if h is not None and h[0] == "wall":
                self.commit(replace(s, view=replace(s.view, drag=(h[1], 0.0), selected=None)),
                            undoable=False, changed=False)
        elif kind == "drag" and s.view.drag is not None:
            seg, _ = s.view.drag
            sx, sy = self.view.transform.to_world(*event["start_px"])
            offset = (y - sy) if seg.is_horizontal else (x - sx)
            self.commit(replace(s, view=replace(s.view, drag=(seg, round(offset / 0.05) * 0.05))),
                        undoable=False, changed=False)
        elif kind == "drag_end" and s.view.drag is not None:
            seg, offset = s.view.drag
            if abs(offset) < 0.05 - 1e-9:
                self.commit(replace(s, view=replace(s.view, drag=None)), undoable=False, changed=False)
                return
            self.move_wall(layout, seg, offset)
        elif kind == "click":
            h = V.hit(layout, s.view.storey, x, y, tol, "pick")
            name = h[1] if h else None
            if name is None or name == s.view.selected:
                self._set_view(selected=None)
            elif s.view.selected is None:
                self._set_view(selected=name)
                self.status(f"{name} selected; click another room to swap them")
            else:
                try:
                    self.swap(s.view.selected, name)
                except ValueError:   # refused: said in the message, and the pick is dropped
                    self._set_view(selected=None)
                    raise

    def move_wall(self, layout: Layout, seg, offset_m: float) -> None:
        """Move a wall at once (the canvas shows it on mouse-up), then optimize in the background."""
        try:
            moved = apply_wall_move(layout, seg, offset_m)
        except ValueError as exc:
            self.commit(replace(self.state, view=replace(self.state.view, drag=None)), undoable=False, changed=False)
            raise ValueError(f"{exc}; the wall stays at {V.wall_position_text(seg)}") from None
        program, notes = V.program_following_layout(self.state.program, moved)
        what = (f"Moved the wall at {V.wall_position_text(seg)} by {offset_m:+.2f} m"
                + (f": {', '.join(notes)}" if notes else "") + "; optimizing…")
        self._run(lambda **kw: run_pipeline(moved, **kw), "Move wall", message=what,
                  keep_said=("targets " + ", ".join(notes)) if notes else "", start=replace(self.state, program=program, pending=moved,
                                view=replace(self.state.view, drag=None, selected=None)))

    def move_wall_at(self, storey: int, x_m: float, y_m: float, offset_m: float) -> None:
        """Move the inner wall nearest (x, y) on ``storey`` by ``offset_m`` (m; + is north/east)."""
        layout = self._current_layout()
        seg = find_segment(layout, storey, x_m, y_m, tolerance_m=max(0.3, self.view.tolerance_m(8)))
        self.move_wall(layout, seg, offset_m)

    def swap(self, a: str, b: str) -> None:
        layout = self._current_layout()
        moved = apply_swap(layout, a, b)   # refuses at once, in plain words
        self._run(lambda **kw: run_pipeline(moved, **kw), f"Swap {a} and {b}", message=f"Swapped {a} and {b}; optimizing…",
                  start=replace(self.state, pending=moved, view=replace(self.state.view, selected=None)))

    def _current_layout(self) -> Layout:
        if self.state.layout is None:
            raise ValueError("generate a layout first")
        return self.state.pending or self.state.result.layout

    # ---- solver runs ------------------------------------------------------------------------------------
    def _solve(self, call, **kw):
        """Run a pipeline call with the tab's ``keep_outline``."""
        return call(keep_outline=self.state.keep_outline, **kw)

    def _run(self, call, label: str, on_done: Optional[Callable] = None, start: Optional[PrecastState] = None,
             message: Optional[str] = None, keep_said: str = "") -> None:
        """Run ``call(time_limit_s, cancel, progress)`` in the background; a newer run replaces it.

        ``start`` is the change that asks for the run (a moved wall, an opened document), committed
        with it in one step (and ``message``); its result joins that step (one Undo takes back the
        edit and its optimization together, never to the edit half-optimized). Without it only the
        busy state changes. ``keep_said`` is said again with the result (what the edit changed
        besides what was asked: the targets a wall drag moved), so the last message still says it."""
        if start is None:
            self.commit(replace(self.state, busy=label), undoable=False, changed=False)
        else:
            self.commit(replace(start, busy=label), message)
            if on_done is None:
                on_done = lambda result, label: self.accept(result, label, undoable=False, also=keep_said)  # noqa: E731

        def work(progress, cancel):
            return self._solve(call, time_limit_s=TIME_LIMIT_S, cancel=cancel, progress=progress)

        def done(result):
            (on_done or self.accept)(result, label)

        # a newer request, an undo or another document makes this job's result stale: dropped
        self.start_job(work, done, label, on_failure=lambda: self.commit(replace(self.state, busy="", pending=None),
                                                                         undoable=False, changed=False))

    def generate(self, replacing: bool = False) -> None:
        """Lay out the program in the background. ``replacing``: the run completes a document
        replacement (Open, Examples, Send), whose one undo step is already taken."""
        program = self.state.program
        check_program(program)
        self._run(lambda **kw: generate_layout(program, **kw), "Generate layout",
                  on_done=self._accept_replacing if replacing else None)

    def _accept_replacing(self, result: LayoutResult, label: str) -> None:
        """The layout of a document that just replaced another: part of that one undo step, so
        one Undo brings back the document, layout and casting shown before."""
        self.accept(result, label, undoable=False)

    def accept(self, result: LayoutResult, label: str = "Layout", undoable: bool = True, also: str = "") -> None:
        """Show a solver's result (what the end of a run does), saying how it went (and ``also``)."""
        s = self.state
        n = V.step_count(result)
        view = replace(s.view, step=None if s.view.step is None else min(s.view.step, n))
        words = [f"{label}: done in {result.seconds:.1f} s"] + ([also] if also else [])
        if result.casting is not None:
            words.append(f"{result.casting.cuts_optimized} cut panels")
        if result.missing_adjacencies:
            words.append(f"{len(result.missing_adjacencies)} connection(s) missing")
        if result.status != "ok":
            words.append(f"{STATUS_WORDS.get(result.status, result.status)}; the best layout so far is shown")
        W0, H0 = s.program.outline_m
        W1, H1 = result.layout.outline_m
        if not _same_outline((W0, H0), (W1, H1)):
            words.append(f"outer walls moved to fit the panels ({W0:g} × {H0:g} → {W1:.2f} × {H1:.2f} m)")
        self.commit(replace(s, result=result, pending=None, busy="", view=view), ", ".join(words),
                    undoable=undoable)
        unfit = self._noted_if_unfit(self.state)
        if unfit is not self.state:     # a restored program edited past its outline: said, not hidden
            self.commit(unfit, undoable=False, changed=False)

    def make_variations(self) -> None:
        program = self.state.program
        check_program(program)
        seed = len(self.state.variations)

        def call(time_limit_s, cancel, progress, **kw):
            return layout_variations(program, 3, seed=seed, time_limit_s=3 * time_limit_s, cancel=cancel,
                                     progress=progress, **kw)

        def done(results, label):
            self.commit(replace(self.state, variations=tuple(results), busy=""),
                        f"{len(results)} variations; pick one with its Use button", undoable=False, changed=False)
        self._run(call, "Variations", on_done=done)

    def _use_variation(self, res: LayoutResult, k: int) -> None:
        self.drop_jobs()
        self.commit(replace(self.state, result=res, pending=None, program=self.state.program),
                    f"Using variation {k + 1}")

    def structure_issues(self, result: Optional[LayoutResult] = None) -> tuple:
        """The Structure rules the shown layout breaks, room by room (computed once per result)."""
        r = self.state.result if result is None else result
        if r is None:
            return ()
        cached = getattr(self, "_issues", None)
        if cached is None or cached[0] is not r:
            try:
                issues = structure_issues(r.building())
            except Exception as exc:   # a layout the Building model refuses: say so, never raise here
                log.exception("structure check of the layout failed")
                issues = (RuleIssue("layout", "building", f"the layout is not a valid building ({exc})"),)
            self._issues = cached = (r, issues)
        return cached[1]

    def send_to_structure(self) -> None:
        if self.state.result is None or self.state.pending is not None:
            raise ValueError("generate a layout first (and wait for the optimization)")
        issues = self.structure_issues()
        self.app.send(self.state.result.building())
        if issues:
            self.status(f"Layout sent to the Structure tab as a building, which breaks {len(issues)} of its rules: "
                        f"{issues_summary(issues)} (the Precast tab lists why)")
        else:
            self.status("Layout sent to the Structure tab as a building; it passes every Structure rule")

    # ---- layouts as documents ---------------------------------------------------------------------------
    def layout_json(self) -> Optional[str]:
        """The current layout as JSON with its program (what Open reads back)."""
        import json
        r = self.state.result
        return None if r is None else json.dumps(r.layout.to_dict(), indent=1)

    def open_layout(self, layout) -> None:
        """Show a saved layout again: its program goes to the editor, the layout is cast as it is."""
        if isinstance(layout, (str, bytes)):
            from lib.model import parse_json
            layout = Layout.from_dict(parse_json(layout))
        check_program(layout.program)
        self._run(lambda **kw: run_pipeline(layout, optimize=False, **kw), "Open layout",
                  on_done=self._accept_replacing, start=replace(self._replaced(layout.program), pending=layout),
                  message=f"Opened the layout of {layout.program.name or 'a program'}; casting it…")
