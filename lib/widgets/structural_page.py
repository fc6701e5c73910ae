"""The Structure tab: the plan editor with the rules, the structural grid and its optimization.

After every edit the consistency check (§3.3) runs: what it adjusts is committed as its own
undo step and flashes; what it cannot fix is drawn red and listed (click a rule to select
its element). The structural grid of the level shown is drawn over the plan (wall beams
orange, real beams grey, columns as circles, purple real and orange wall, slabs faintly
tinted), or coloured by utilisation ω/Ω with failing elements red. Hovering or clicking a
column or beam shows its load and capacity. "Stabilize and optimize" runs §5 in the
background and steps through the stages of Fig. 2; Accept writes the added real columns
and beams into the plan (``Level.columns``, ``Level.beams``), together with the consistency
check's adjustments, as one undo step, so that Save keeps them and the check after the edit
builds the accepted grid from them; Discard drops the result and leaves the plan as it was.
"""
from __future__ import annotations

import html
import math
import time
from dataclasses import replace
from typing import Optional

import ipywidgets as W

from lib.model import Building, Materials, apply_preset
from lib.model.building import MATERIAL_PRESETS
from lib.solvers.structural import check_building, optimize_building
from lib.solvers.structural.analysis import CheckResult, LevelResult
from lib.solvers.structural.loads import analyze_grid
from lib.solvers.structural.rules import RuleParams
from lib.widgets.plan_page import PlanPage

WALL = "#e8821e"
REAL_BEAM = "#8a8f98"
REAL_COL = "#8e44ad"
FAIL = "#e5484d"
SLAB = "#5b8def"
STAGES = ("initial", "stabilized", "merged", "laid out")


def utilisation_colour(u: float) -> str:
    """Green (0) → yellow (0.5) → orange (1); over 1 is red."""
    if u > 1.0 + 1e-9:
        return FAIL
    u = max(0.0, min(1.0, u))
    if u < 0.5:
        r, g = int(60 + 390 * u), 170
    else:
        r, g = 255, int(200 - 140 * (u - 0.5) * 2)
    return f"#{min(r, 255):02x}{max(g, 0):02x}3c"


class StructurePage(PlanPage):
    """Structure tab for ``Building`` documents: the plan page with the Structure checks."""

    title = "Structure"

    def __init__(self, app, editor):
        super().__init__(app, editor)
        self.check: Optional[CheckResult] = None
        self.optimized = None            # OptimizeResult waiting for Accept / Discard
        self.info_target: Optional[tuple[str, int]] = None
        self._adjusting = False
        self._adjusted_from: Optional[Building] = None
        self._optimized_from: Optional[Building] = None
        self._shown_level = editor.level_index
        self.last_check_s = 0.0

        self.colour_mode = W.ToggleButtons(options=[("Kinds", "kinds"), ("Utilisation", "utilisation")],
                                           value="kinds", style={"button_width": "90px"})
        self.colour_mode.observe(self.guarded("Colour mode")(lambda _c: self.editor.redraw()), names="value")
        self.show_grid = W.Checkbox(value=True, description="Structural grid", indent=False)
        self.show_grid.observe(self.guarded("Show grid")(lambda _c: self.editor.redraw()), names="value")
        self.legend = W.HTML(self._legend_html())
        self.summary = W.HTML("")
        self.info = W.HTML("<small>Hover a column or beam for its load and capacity.</small>")
        self.rules_list = W.Select(options=[], rows=5, layout=W.Layout(width="310px"))
        self.rules_list.observe(self.guarded("Select rule")(self._rule_chosen), names="value")

        # materials (Table 2)
        self.preset = W.Dropdown(options=[("custom", None)] + [(f"Building {k}", k) for k in MATERIAL_PRESETS],
                                 value=None, description="Preset", layout=W.Layout(width="220px"),
                                 style={"description_width": "60px"})
        self.mat_fields = {
            "C_col_kN": W.BoundedFloatText(description="C_col kN", min=1, max=1e6, layout=W.Layout(width="200px")),
            "C_wall_kN_m2": W.BoundedFloatText(description="C_wall kN/m²", min=1, max=1e6, layout=W.Layout(width="200px")),
            "C_concentrate_kN_m2": W.BoundedFloatText(description="C_conc kN/m²", min=1, max=1e6,
                                                      layout=W.Layout(width="200px")),
            "C_ceil_kN_m2": W.BoundedFloatText(description="C_ceil kN/m²", min=0.1, max=1000,
                                               layout=W.Layout(width="200px")),
            "wall_thickness_m": W.BoundedFloatText(description="T_wall m", min=0.05, max=2.0, step=0.05,
                                                   layout=W.Layout(width="200px")),
        }
        for w in self.mat_fields.values():
            w.style = {"description_width": "100px"}
        self.apply_materials = W.Button(description="Apply materials", layout=W.Layout(width="auto"))
        self.apply_materials.on_click(self.guarded("Apply materials")(lambda _b: self._apply_materials()))
        self.preset.observe(self.guarded("Choose preset")(self._preset_chosen), names="value")

        # optimization
        self.global_mode = W.Checkbox(value=False, description="All floors together", indent=False)
        self.time_limit = W.BoundedFloatText(value=60.0, min=1.0, max=600.0, description="Limit s",
                                             layout=W.Layout(width="150px"), style={"description_width": "50px"})
        self.optimize_button = W.Button(description="Stabilize and optimize", button_style="primary",
                                        layout=W.Layout(width="auto"))
        self.optimize_button.on_click(self.guarded("Stabilize and optimize")(lambda _b: self.start_optimize()))
        self.stage = W.ToggleButtons(options=STAGES, value="laid out", style={"button_width": "72px"},
                                     layout=W.Layout(display="none"))
        self.stage.observe(self.guarded("Show stage")(lambda _c: self.editor.redraw()), names="value")
        self.accept_button = W.Button(description="Accept", button_style="success", disabled=True,
                                      layout=W.Layout(width="auto"))
        self.discard_button = W.Button(description="Discard", disabled=True, layout=W.Layout(width="auto"))
        self.accept_button.on_click(self.guarded("Accept")(lambda _b: self.accept()))
        self.discard_button.on_click(self.guarded("Discard")(lambda _b: self.discard()))
        self.metrics_table = W.HTML("")

        panel = W.VBox([
            W.HTML("<b>Structure</b>"), self.show_grid, self.colour_mode, self.legend, self.summary, self.info,
            W.HTML("<b>Rules</b> <small>(click one to select its element)</small>"), self.rules_list,
            W.HTML("<b>Materials</b> <small>(Table 2)</small>"), self.preset, *self.mat_fields.values(),
            self.apply_materials,
            W.HTML("<b>Stabilize and optimize</b>"), W.HBox([self.global_mode, self.time_limit]),
            self.optimize_button, self.stage, W.HBox([self.accept_button, self.discard_button]), self.metrics_table,
        ])
        editor.side_panel.children = tuple(editor.side_panel.children) + (panel,)
        editor.add_check("structure", self._run_check, self._draw)
        editor.set_drag_check(self._drag_check)
        editor.view.on_mouse(self._on_mouse)
        previous = editor.on_change

        def on_change(ed):
            if previous:
                previous(ed)
            self._after_change()
        editor.on_change = on_change
        self._sync_materials()
        # the shell is still being built: list what the rules would adjust, commit nothing yet
        self._adjusted_from = editor.building
        self._after_change()
        self.widget = editor.widget

    # ---- Page contract ---------------------------------------------------------------------
    def set_document(self, doc) -> None:
        self.optimized = None
        super().set_document(doc)

    def overlay_prims(self) -> list:
        """The shown structural grid as render primitives (for export)."""
        from lib.render import Circle, rect_poly, segment
        prims = []
        grid, a = self.shown_grid()
        if grid is not None and self.show_grid.value:
            for sl in grid.slabs:
                if not sl.is_void:
                    prims.append(rect_poly(sl.rect, fill=SLAB, alpha=0.08))
            for bm, ok in zip(grid.beams, a.beam_feasible):
                colour = FAIL if not ok else (WALL if bm.kind == "wall" else REAL_BEAM)
                prims.append(segment((bm.x0, bm.y0), (bm.x1, bm.y1), colour, 4 if bm.kind == "wall" else 2.5))
            for col, ok in zip(grid.columns, a.column_feasible):
                colour = FAIL if not ok else (WALL if col.is_wall else REAL_COL)
                prims.append(Circle((col.x, col.y), 4.0 if col.is_wall else 6.0, fill=colour))
        return prims

    # ---- the check after every edit --------------------------------------------------------
    def _run_check(self, building: Building) -> CheckResult:
        t0 = time.perf_counter()
        result = check_building(building, reference_level=min(self.editor.level_index, len(building.levels) - 1))
        self.last_check_s = time.perf_counter() - t0
        self.check = result
        return result

    def _after_change(self) -> None:
        """Commit the consistency check's adjustments (one undo step) and refresh the panels."""
        result = self.check
        if result is None:
            return
        pending = bool(result.adjusted) and result.building != self.editor.building
        # after Undo of an adjustment the user wants the plan as it was: do not adjust it again
        if pending and not self._adjusting and self.editor.building != self._adjusted_from:
            self._adjusting = True
            try:
                ids = list(result.adjusted)
                self._adjusted_from = self.editor.building
                if self.editor.apply(result.building, "Consistency check: adjusted " + ", ".join(ids[:6])):
                    self.editor.flash(ids)
            finally:
                self._adjusting = False
            return
        self._refresh_panels(pending)

    def _refresh_panels(self, pending: bool = False) -> None:
        r = self.check
        if r is None:
            return
        options = [(f"{v.rule}: {v.message}", v.element) for v in r.violations]
        if pending:
            options += [(f"not adjusted yet: {eid} (edit, or Undo to keep it)", eid) for eid in r.adjusted]
        self.rules_list.options = options or [("All rules hold", None)]
        lv = self._level_result()
        if lv is None:
            self.summary.value = ""
            return
        a = lv.analysis
        bad = a.n_infeasible()
        state = "<span style='color:#1a7f37'>stable</span>" if a.feasible else \
            f"<span style='color:{FAIL}'>{bad} element{'s' if bad != 1 else ''} unstable</span>"
        self.summary.value = (f"<small>Level {lv.index}: {len(lv.grid.columns)} columns, {len(lv.grid.beams)} beams, "
                              f"{sum(not s.is_void for s in lv.grid.slabs)} slabs; {state}; "
                              f"check {1000 * self.last_check_s:.0f} ms</small>")

    def _drag_check(self, building: Building, element_id: str) -> set:
        """During a drag, a stair wider than 1.5 m turns red at once (§3.3)."""
        found = building.find(element_id)
        if found and found[1] == "stairs" and found[2].width_m > RuleParams().max_stair_width_m + 1e-9:
            return {element_id}
        return set()

    def _rule_chosen(self, change) -> None:
        ident = change["new"]
        if ident and (ident == "boundary" or self.editor.building.find(ident) is not None):
            self.editor.select(ident)

    # ---- which grid is shown -----------------------------------------------------------------
    def _level_result(self) -> Optional[LevelResult]:
        k = self.editor.level_index
        source = self.optimized
        levels = source.levels if source is not None else (self.check.levels if self.check else ())
        return next((lv for lv in levels if lv.index == k), None)

    def shown_grid(self):
        """(grid, analysis) drawn for the current level and stage."""
        lv = self._level_result()
        if lv is None:
            return None, None
        if self.optimized is not None and self.stage.value != "laid out":
            stages = dict(lv.stages)
            grid = stages.get(self.stage.value)
            if grid is None:
                return lv.grid, lv.analysis
            b = self.optimized.building
            lvl = b.levels[lv.index]
            return grid, analyze_grid(grid, b.materials, lvl.C_col_kN)
        return lv.grid, lv.analysis

    # ---- drawing (batch calls on the overlay layer) -----------------------------------------
    def _draw(self, view, result) -> None:
        if self._shown_level != self.editor.level_index:      # the level picker moved
            self._shown_level = self.editor.level_index
            self.info_target = None
            self._refresh_panels()
        c = view.layer("overlay")
        t = view.transform
        b = self.editor.building
        k = self.editor.level_index
        # unfixable violations in red
        red = []
        if self.check is not None:
            from lib.plan_edit import element_rect
            for v in self.check.violations:
                r = element_rect(b, k, v.element) if b.find(v.element) or v.element == "boundary" else None
                if r:
                    red.append(r)
        if red:
            c.global_alpha = 0.3
            c.fill_style = FAIL
            xs, ys, ws, hs = [], [], [], []
            for x0, y0, x1, y1 in red:
                (ax, ay), (bx, by) = t.to_screen(x0, y1), t.to_screen(x1, y0)
                xs.append(ax), ys.append(ay), ws.append(bx - ax), hs.append(by - ay)
            c.fill_rects(xs, ys, ws, hs)
            c.global_alpha = 1.0
        if not self.show_grid.value:
            return
        grid, a = self.shown_grid()
        if grid is None:
            return
        util = self.colour_mode.value == "utilisation"
        # slabs, faintly
        xs, ys, ws, hs = [], [], [], []
        for s in grid.slabs:
            if s.is_void:
                continue
            (ax, ay), (bx, by) = t.to_screen(s.rect[0], s.rect[3]), t.to_screen(s.rect[2], s.rect[1])
            xs.append(ax + 2), ys.append(ay + 2), ws.append(max(bx - ax - 4, 0)), hs.append(max(by - ay - 4, 0))
        if xs:
            c.global_alpha = 0.08
            c.fill_style = SLAB
            c.fill_rects(xs, ys, ws, hs)
            c.global_alpha = 1.0
        bad_slabs = [s for s, ok in zip(grid.slabs, a.slab_feasible) if not ok]
        if bad_slabs:
            c.global_alpha = 0.15
            c.fill_style = FAIL
            for s in bad_slabs:
                (ax, ay), (bx, by) = t.to_screen(s.rect[0], s.rect[3]), t.to_screen(s.rect[2], s.rect[1])
                c.fill_rect(ax, ay, bx - ax, by - ay)
            c.global_alpha = 1.0
        # beams grouped by colour, one stroke_lines call per group
        groups: dict = {}
        for bm, w, cap, ok in zip(grid.beams, a.beam_load_kN, a.beam_capacity_kN, a.beam_feasible):
            if not ok:
                colour = FAIL
            elif util and cap:
                colour = utilisation_colour(w / cap)
            else:
                colour = WALL if bm.kind == "wall" else REAL_BEAM
            width = 4 if bm.kind == "wall" else 2.5
            groups.setdefault((colour, width), []).append(bm)
        for (colour, width), beams in groups.items():
            c.stroke_style = colour
            c.line_width = width
            for bm in beams:
                c.stroke_line(*t.to_screen(bm.x0, bm.y0), *t.to_screen(bm.x1, bm.y1))
        # columns grouped by colour, one fill_circles call per group
        cols: dict = {}
        for col, w, cap, ok in zip(grid.columns, a.column_load_kN, a.column_capacity_kN, a.column_feasible):
            if not ok:
                colour = FAIL
            elif util:
                colour = utilisation_colour(w / cap if cap else 0.0)
            else:
                colour = WALL if col.is_wall else REAL_COL
            r = 4.0 if col.is_wall else 6.0
            cols.setdefault((colour, r), []).append(t.to_screen(col.x, col.y))
        for (colour, r), pts in cols.items():
            c.fill_style = colour
            c.fill_circles([p[0] for p in pts], [p[1] for p in pts], r)
        if self.info_target is not None:
            kind, i = self.info_target
            c.stroke_style = "#1f6feb"
            c.line_width = 2
            if kind == "column" and i < len(grid.columns):
                x, y = t.to_screen(grid.columns[i].x, grid.columns[i].y)
                c.stroke_circle(x, y, 9)
            elif kind == "beam" and i < len(grid.beams):
                bm = grid.beams[i]
                c.line_width = 6
                c.global_alpha = 0.4
                c.stroke_line(*t.to_screen(bm.x0, bm.y0), *t.to_screen(bm.x1, bm.y1))
                c.global_alpha = 1.0

    def _legend_html(self) -> str:
        sw = "display:inline-block;width:12px;height:12px;margin:0 3px -2px 8px;border-radius:{r}"
        kinds = "".join(f"<span style='{sw.format(r=r)};background:{col}'></span>{name}"
                        for col, name, r in ((WALL, "wall", "0"), (REAL_BEAM, "real beam", "0"),
                                             (REAL_COL, "real column", "6px"), (FAIL, "unstable", "6px")))
        scale = "".join(f"<span style='display:inline-block;width:18px;height:10px;background:"
                        f"{utilisation_colour(u / 10)}'></span>" for u in range(11))
        return (f"<small>{kinds}<br>ω/Ω: 0 {scale} 1, "
                f"<span style='color:{FAIL}'>&gt; 1 red</span></small>")

    # ---- hover / click on grid elements ---------------------------------------------------
    def _on_mouse(self, kind: str, x: float, y: float, event: dict) -> None:
        if kind not in ("hover", "click") or not self.show_grid.value:
            return
        grid, a = self.shown_grid()
        if grid is None:
            return
        tol = self.editor.view.tolerance_m(7)
        best = None
        for i, col in enumerate(grid.columns):
            d = math.hypot(col.x - x, col.y - y)
            if d <= tol and (best is None or d < best[0]):
                best = (d, "column", i)
        if best is None:
            for i, bm in enumerate(grid.beams):
                if bm.is_horizontal:
                    d = abs(y - bm.y0) if bm.x0 - tol <= x <= bm.x1 + tol else math.inf
                else:
                    d = abs(x - bm.x0) if bm.y0 - tol <= y <= bm.y1 + tol else math.inf
                if d <= tol * 0.7 and (best is None or d < best[0]):
                    best = (d, "beam", i)
        target = None if best is None else (best[1], best[2])
        if target == self.info_target:
            return
        self.info_target = target
        self.info.value = self._describe(grid, a, target)
        self.editor.view.redraw("overlay")

    @staticmethod
    def _describe(grid, a, target) -> str:
        if target is None:
            return "<small>Hover a column or beam for its load and capacity.</small>"
        kind, i = target
        if kind == "column":
            col = grid.columns[i]
            w, cap = a.column_load_kN[i], a.column_capacity_kN[i]
            beta = a.column_beta[i]
            extra = f", β = {beta:.2f}" if beta is not None else ""
            return (f"<small><b>Column {col.id}</b> ({col.kind.replace('_', ' ')}) at ({col.x:g}, {col.y:g}) m: "
                    f"ω = {w:.0f} kN, Ω = {cap:.0f} kN ({100 * w / cap:.0f} %){extra}"
                    f"{'' if a.column_feasible[i] else ' — <b>unstable</b>'}</small>")
        bm = grid.beams[i]
        w, cap = a.beam_load_kN[i], a.beam_capacity_kN[i]
        if cap is None:
            body = f"carries {w:.0f} kN of slab to its columns; span {bm.length_m:.2f} m of 8 m"
        else:
            body = f"ω = {w:.0f} kN, Ω = {cap:.0f} kN ({100 * w / cap:.0f} %)"
        return (f"<small><b>{'Wall' if bm.kind == 'wall' else 'Real'} beam {bm.id}</b>, {bm.length_m:.2f} m: {body}"
                f"{'' if a.beam_feasible[i] else ' — <b>unstable</b>'}</small>")

    # ---- materials ----------------------------------------------------------------------------
    def _sync_materials(self) -> None:
        m = self.editor.building.materials
        for key, w in self.mat_fields.items():
            w.value = getattr(m, key)

    def _preset_chosen(self, change) -> None:
        name = change["new"]
        if name is None:
            return
        m = MATERIAL_PRESETS[name]
        for key, w in self.mat_fields.items():
            w.value = getattr(m, key)

    def _apply_materials(self) -> None:
        b = self.editor.building
        name = self.preset.value
        if name is not None and all(abs(getattr(MATERIAL_PRESETS[name], k) - w.value) < 1e-9
                                    for k, w in self.mat_fields.items()):
            new = apply_preset(b, name)
            label = f"Materials of building {name} (Table 2)"
        else:
            # free values hold on every floor: per-floor C_col of a preset is dropped
            new = replace(b, materials=Materials(**{k: float(w.value) for k, w in self.mat_fields.items()}),
                          levels=tuple(replace(lv, C_col_kN=None) for lv in b.levels))
            label = "Set materials"
        if self.editor.apply(new, label):
            self.status(f"{label} applied")

    # ---- stabilize and optimize --------------------------------------------------------------
    def start_optimize(self) -> None:
        building = self.editor.building
        global_mode = self.global_mode.value
        limit = float(self.time_limit.value)

        def work(progress, cancel):
            return optimize_building(building, global_mode=global_mode, time_limit_s=limit,
                                     progress=progress, cancel=cancel,
                                     reference_level=min(self.editor.level_index, len(building.levels) - 1))

        self.optimize_button.disabled = True
        self._optimized_from = building
        self.run_in_background(work, self._optimized, "Stabilize and optimize")

    def _optimized(self, result) -> None:
        self.optimize_button.disabled = False
        self.optimized = result
        self.stage.layout.display = "flex"
        self.stage.value = "laid out"
        self.accept_button.disabled = self.discard_button.disabled = False
        self.metrics_table.value = self._metrics_html(result)
        self.editor.redraw()
        self._refresh_panels()
        t = result.totals
        self.status(f"Optimized ({result.mode}, {result.status}): {t['real_columns']} real columns, "
                    f"{t['wall_columns']} wall columns, {t['real_beams']} real beams added; Accept or Discard")

    @staticmethod
    def _metrics_html(result) -> str:
        rows = "".join(f"<tr><td>{lv.index}</td><td>{lv.added['real_columns']}</td><td>{lv.added['wall_columns']}"
                       f"</td><td>{lv.added['real_beams']}</td><td>{'stable' if lv.feasible else 'unstable'}</td></tr>"
                       for lv in sorted(result.levels, key=lambda lv: -lv.index))
        extra = ""
        if result.per_floor_totals is not None:
            p = result.per_floor_totals
            extra = (f"<br><small>floor by floor: {p['real_columns']} RC, {p['wall_columns']} WC, "
                     f"{p['real_beams']} RB</small>")
        msg = f"<br><small>{html.escape(result.message)}</small>" if result.message else ""
        return ("<table style='font-size:12px'><tr><th>level</th><th>RC</th><th>WC</th><th>RB</th><th></th></tr>"
                f"{rows}</table>{extra}{msg}")

    def accept(self) -> None:
        if self.optimized is None:
            return
        if self.editor.building != self._optimized_from:
            self.discard()
            self.error("The plan changed while it was being optimized; run Stabilize and optimize again")
            return
        result, self.optimized = self.optimized, None
        # the added columns and beams (and the rules' fixes) go into the plan as one undo step;
        # the check after the edit then builds the same grid from them
        new = result.optimized if result.optimized is not None else result.building
        if new != self.editor.building:
            self.editor.apply(new, "Accept stabilization")
        self._close_result()
        t = result.totals
        self.status(f"Optimized structure accepted: {t['real_columns']} real columns and "
                    f"{t['real_beams']} real beams added to the plan (Undo takes them out)")

    def discard(self) -> None:
        self.optimized = None
        self._close_result()
        self.status("Optimized structure discarded")

    def _close_result(self) -> None:
        self.stage.layout.display = "none"
        self.accept_button.disabled = self.discard_button.disabled = True
        self.editor.redraw()
        self._refresh_panels()
