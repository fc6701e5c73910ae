"""The Structure tab: the plan editor with the rules, the structural grid and its optimization.

A page on the page base (through :class:`lib.widgets.plan_page.PlanPage`): one state, a
:class:`lib.views.plan.PlanState` (the plan, its check, a stabilization waiting for Accept, an FE
check, the tilting table, the view with every option a person sets: colouring, 3D, zoom and pan,
"All floors together", the time limit), changed by ``commit``, and one render:
:meth:`StructurePage.render` sets the editor's canvas and properties, then every panel of this
page from the same state — summary, colouring and legend, hover info, rule list, materials
(always the document's values; the preset shows the matching Table 2 building or "Custom"), the
stabilization's options, stages and table, the FE check. Widgets are bound (``bind``): their
callbacks only turn their value into an edit (``lib.views.plan_edits``) or a view change. Background
runs go through ``start_job``; a run whose plan is no longer the one shown stops at its next
check and its result is discarded, with that said.

After every edit the consistency check (§3.3) runs: what it adjusts is committed as its own
undo step, flashes, and the message says what changed and by which rule; what it cannot fix is
drawn red and listed (click a rule to select its element). The structural grid of the level
shown (§4.1) is drawn over the plan by kind, by utilisation ω/Ω (§4.5), or by the FE check's
load over the tributary load. "Stabilize and optimize" runs §5 in the background and steps
through the stages of Fig. 2; Accept writes the added columns and beams into the plan as one
undo step; Discard drops them. An edit drops a result computed for the plan before it, and says
so: a result is never shown for a plan it was not computed for.
"""
from __future__ import annotations

import base64
import html
import importlib
import re
import time
from dataclasses import replace
from typing import Callable, Optional

import ipywidgets as W

from lib.model import Building
from lib.model.building import MATERIAL_PRESETS, PRESET_LEVEL_C_COL_KN
from lib.solvers.structural import check_building, optimize_building
from lib.solvers.structural.rules import RuleParams
from lib.views import plan as V
from lib.views import plan_edits as E
from lib.views import plan_lateral as L
from lib.views import plan_scene as S
from lib.views.plan import PlanResult, PlanState
from lib.views.plan_scene import FAIL
from lib.widgets.page import plain_message
from lib.widgets.plan_editor import TIME_LIMIT_RANGE_S, NumberText
from lib.widgets.plan_page import PlanPage

STAGES = V.STAGES
COLOURINGS = (("Kinds", "kinds"), ("Utilisation ω/Ω", "utilisation"), ("FE / tributary", "fe"))
COLOUR_TIPS = ["Wall beams and columns orange, real beams grey, real columns purple, unstable red",
               "Load ω over capacity Ω of each column and beam (§4.5)",
               "Load of a finite-element model of each level over the tributary load of §4.4 (run the FE check)"]
MATERIAL_FIELDS = (("C_col_kN", "C_col kN", "Capacity of a real column (kN), Table 2", 1.0, 1e6),
                   ("C_wall_kN_m2", "C_wall kN/m²", "Compressive strength of the walls (kN/m²), Table 2", 1.0, 1e6),
                   ("C_concentrate_kN_m2", "C_conc kN/m²",
                    "Strength under a concentrated load on a wall (kN/m²), Table 2", 1.0, 1e6),
                   ("C_ceil_kN_m2", "C_ceil kN/m²", "Load of a ceiling slab (kN/m²), Table 2", 0.1, 1000.0),
                   ("wall_thickness_m", "T_wall m", "Wall thickness (m)", 0.05, 2.0))
PANELS = (("Element", "element"), ("Load", "load"), ("Rules", "rules"), ("Materials", "materials"),
          ("Stabilize", "stabilize"), ("FE", "fe"), ("Masonry", "masonry"))
ABBREVIATIONS = ("RC real columns, WC wall columns, RB real beams (Table 1); ω load, Ω capacity (kN); "
                 "β how much more than its plain strength a wall takes under a concentrated load (eqs. 7–8)")
LOAD_HINT = ("Click a column or beam of the structural grid: its load is split here into the slab areas it "
             "carries (shaded on the plan with m² and kN), what the level above puts on it and what beams bring "
             "it, beside its capacity and the equation that gives it, and its path to the ground.")


def _small(text: str, colour: str = "") -> str:
    """HTML for a panel's small text (ipywidgets' HTML has a 28 px line height of its own)."""
    c = f";color:{colour}" if colour else ""
    return f"<div style='font-size:12px;line-height:1.35{c}'>{text}</div>"


def _swatches(items) -> str:
    out = []
    for colour, shape, words in items:
        radius = "6px" if shape == "dot" else "0"
        height = "4px" if shape == "line" else "12px"
        out.append(f"<span style='display:inline-block;width:14px;height:{height};margin:0 3px 1px 8px;"
                   f"border-radius:{radius};background:{colour};vertical-align:middle'></span>{html.escape(words)}")
    return "<small>" + "".join(out) + "</small>"


class StructurePage(PlanPage):
    """Structure tab for ``Building`` documents: the plan page with the Structure checks."""

    title = "Structure"
    explain_panel = "load"          # a click on a column or beam explains its load there

    def __init__(self, app, building: Optional[Building] = None):
        self.last_check_s = 0.0
        self._shown_3d = None           # what the 3D view was last given: (building, result, colour, stage)
        super().__init__(app, building)

    def build_panels(self) -> None:
        """The head of the side column (summary, colouring, legend, hover readout) and the panel
        picker; the panels themselves are built when first shown."""
        self.colour_mode = W.ToggleButtons(options=COLOURINGS, value="kinds", tooltips=COLOUR_TIPS,
                                           style={"button_width": "118px"})
        self.bind(self.colour_mode, lambda v: self.update_view(colour=v), "Colouring")
        self.show_grid = W.Checkbox(value=True, description="Show the structural grid", indent=False,
                                    layout=W.Layout(width="auto"))
        self.bind(self.show_grid, lambda v: self.update_view(show_grid=bool(v)), "Show grid")
        self.legend = W.HTML("")
        self.summary = W.HTML("")
        # the hover readout has a fixed height (four lines; the full text on hover), so the panels
        # below it do not move while the pointer travels over the plan
        self.info = W.HTML("", layout=W.Layout(height="68px", overflow="hidden"))

        # the side panels: one shown at a time, chosen by buttons (the view's ``panel``); all but the
        # element's are built when first shown (or read), each drawn from the state at once
        self.panels = {"element": W.VBox([self.props_box])}
        self.panel_picker = W.ToggleButtons(options=PANELS, value="element", style={"button_width": "auto"},
                                            tooltips=["The selected element's properties",
                                                      "Where the clicked column's or beam's load comes from (§4.4–4.5)",
                                                      "The rules the plan breaks",
                                                      "Material constants (Table 2)", "Stabilize and optimize (§5)",
                                                      "Finite-element check of the loads",
                                                      "The walls as masonry blocks: send them to the Masonry tab, "
                                                      "lean the building four ways (tilting table)"])
        self.bind(self.panel_picker, lambda v: self.update_view(panel=v), "Show panel")
        self.panel_box = W.VBox([self.panels["element"]], layout=W.Layout(width="420px", border="1px solid #dde2ea",
                                                                          padding="6px"))
        # seven panel buttons fit the side column's 430 px with a little less padding than ipywidgets' own
        self.panel_picker.add_class("archistat-panel-picker")
        picker_css = W.HTML("<style>.archistat-panel-picker .widget-toggle-button {padding: 0 6px}</style>",
                            layout=W.Layout(display="none"))
        self.panel_tabs = W.VBox([picker_css, self.panel_picker, self.panel_box])
        # the 3D view of the whole building, in the canvas's place; k3d and the view are built on
        # first use, so a first page that never shows 3D pays one toggle button for it
        self.three_d_button = W.ToggleButton(value=False, description="3D", layout=W.Layout(width="auto"),
                                             tooltip="The whole building in 3D (storeys stacked, openings, slabs, "
                                                     "columns, beams) in the colouring of the plan; drag to orbit")
        self.bind(self.three_d_button, lambda v: self.update_view(three_d=bool(v)), "3D view")
        self.bar2.children = tuple(self.bar2.children) + (self.three_d_button,)
        head = W.VBox([self.summary, W.HBox([self.colour_mode]), self.show_grid, self.legend, self.info])
        self.side_panel.children = (head, self.panel_tabs)
        self.side_panel.layout.width = "430px"

    def panel_names(self) -> tuple:
        return tuple(k for _, k in PANELS)

    # ---- the side panels, built when first shown -------------------------------------------
    _BUILT_ON_USE = {
        **dict.fromkeys(("load_html",), "_build_load"),
        **dict.fromkeys(("rules_list",), "_build_rules"),
        **dict.fromkeys(("preset", "mat_fields", "per_floor"), "_build_materials"),
        **dict.fromkeys(("global_mode", "time_limit", "optimize_button", "stage", "accept_button",
                         "discard_button", "metrics_table"), "_build_stabilize"),
        **dict.fromkeys(("fe_button", "fe_summary"), "_build_fe"),
        **dict.fromkeys(("send_choice", "send_button", "tilt_button", "lateral_html"), "_build_masonry"),
        **dict.fromkeys(("view3d", "view3d_box"), "_build_view3d"),
    }

    def _panel(self, name: str):
        if name not in self.panels:
            getattr(self, f"_build_{name}")()      # each builder adds its panel to self.panels
        return self.panels[name]

    def _build_load(self) -> None:
        """Where the clicked element's load comes from (lib.solvers.structural.explain)."""
        self.load_html = W.HTML("")
        self.panels["load"] = W.VBox([self.load_html])
        self._render_load(self.state)

    def _build_rules(self) -> None:
        self.rules_list = W.Select(options=[], rows=7, layout=W.Layout(width="400px"))
        self.panels["rules"] = W.VBox([W.HTML(_small("Click a rule to select its element.")), self.rules_list])
        self._render_rules(self.state)
        self.bind(self.rules_list, self._rule_chosen, "Select rule")

    def _build_materials(self) -> None:
        """Materials (Table 2): every field is an edit of the document, shown from it."""
        self.preset = W.Dropdown(options=[("Custom", "custom")] + [(f"Building {k} (Table 2)", k)
                                                                   for k in MATERIAL_PRESETS],
                                 value="custom", description="Preset", layout=W.Layout(width="280px"),
                                 style={"description_width": "110px"})
        self.mat_fields = {}
        for key, label, tip, lo, hi in MATERIAL_FIELDS:
            # text fields: a number input would step under the wheel (see plan_editor.NumberText)
            self.mat_fields[key] = NumberText(description=label, lo=lo, hi=hi, tooltip=tip,
                                              layout=W.Layout(width="260px"), style={"description_width": "110px"})
        self.per_floor = W.HTML("")
        self.panels["materials"] = W.VBox([self.preset, *self.mat_fields.values(), self.per_floor])
        self._render_materials(self.state)
        self.bind(self.preset, self._preset_chosen, "Choose preset")
        for key, w in self.mat_fields.items():
            self.bind(w, lambda _v, key=key, w=w: self._material_set(key, w.number), "Set materials")

    def _build_stabilize(self) -> None:
        """Optimization (§5): stabilize, the stages of its result, Accept or Discard."""
        self.global_mode = W.Checkbox(value=False, description="All floors together", indent=False,
                                      layout=W.Layout(width="auto"),
                                      tooltip="Search the floors jointly for the fewest added elements")
        lo, hi = TIME_LIMIT_RANGE_S
        self.time_limit = NumberText(value=60.0, lo=lo, hi=hi, description="Time limit (s)",
                                     layout=W.Layout(width="190px"), style={"description_width": "90px"})
        self.optimize_button = W.Button(description="Stabilize and optimize", button_style="primary",
                                        layout=W.Layout(width="auto"),
                                        tooltip="Add and move columns and beams until every element carries its load")
        self.optimize_button.on_click(self.guard("Stabilize and optimize")(lambda _b: self.start_optimize()))
        self.stage = W.ToggleButtons(options=STAGES, value="laid out", style={"button_width": "84px"},
                                     tooltips=["The grid of the plan as drawn", "After stabilization (§5)",
                                               "After merging columns", "After the layout optimization"],
                                     layout=W.Layout(display="none"))
        self.accept_button = W.Button(description="Accept", button_style="success", disabled=True,
                                      layout=W.Layout(width="auto"), tooltip="Write the added columns and beams into the plan")
        self.discard_button = W.Button(description="Discard", disabled=True, layout=W.Layout(width="auto"),
                                       tooltip="Drop the result; the plan stays as it is")
        self.accept_button.on_click(self.guard("Accept")(lambda _b: self.accept()))
        self.discard_button.on_click(self.guard("Discard")(lambda _b: self.discard()))
        self.metrics_table = W.HTML("")
        self.panels["stabilize"] = W.VBox([W.HBox([self.global_mode, self.time_limit]), self.optimize_button,
                                           self.stage, W.HBox([self.accept_button, self.discard_button]),
                                           self.metrics_table])
        self._render_stabilize(self.state)
        self.bind(self.stage, lambda v: self.update_view(stage=v, explained=None), "Show stage")
        self.bind(self.global_mode, lambda v: self.update_view(all_floors=bool(v)), "All floors together")
        self.bind(self.time_limit, lambda _v: self.update_view(time_limit_s=self.time_limit.number), "Time limit")

    def _build_fe(self) -> None:
        """The FE check (lib.solvers.structural.fe, PyNite)."""
        self.fe_button = W.Button(description="Run the FE check", layout=W.Layout(width="auto"),
                                  tooltip="A plate-and-member model of each level (PyNite): its load on each column "
                                          "and wall beam over the tributary load")
        self.fe_button.on_click(self.guard("FE check")(lambda _b: self.start_fe_check()))
        self.fe_summary = W.HTML("")
        self.panels["fe"] = W.VBox([W.HTML(_small("The tributary split of §4.4 treats each slab as simply "
                                                  "supported; a finite-element model of each level shows where "
                                                  "continuity loads a column or wall beam more.")),
                                    self.fe_button, self.fe_summary])
        self._render_fe(self.state)

    def _build_masonry(self) -> None:
        """The walls as masonry blocks (issue 17): Send to Masonry and the tilting table."""
        self.send_choice = W.Dropdown(description="Blocks of", layout=W.Layout(width="400px"),
                                      style={"description_width": "70px"})
        self.send_button = W.Button(description="Send to Masonry", button_style="primary",
                                    layout=W.Layout(width="auto"),
                                    tooltip="Make the walls blocks (piers, jambs, lintels, sills; slabs between "
                                            "storeys) and analyse them in the Masonry tab")
        self.send_button.on_click(self.guard("Send to Masonry")(lambda _b: self.send_to_masonry()))
        self.tilt_button = W.Button(description="Lean it four ways", layout=W.Layout(width="auto"),
                                    tooltip="Tilting table: lean gravity toward +x, +y, −x and −y until the "
                                            "blocks slide or topple, and say which wall goes first")
        self.tilt_button.on_click(self.guard("Tilting table")(lambda _b: self.start_lateral()))
        self.lateral_html = W.HTML("")
        self.panels["masonry"] = W.VBox([
            W.HTML(_small("The walls as unbonded masonry blocks of the wall's thickness and the storey's height, "
                          "on the ground (Whiting 2012's equilibrium): the Masonry tab shows them standing; the "
                          "tilting table leans gravity until they fall, a lean of θ standing for a lateral "
                          "acceleration of tan θ g.")),
            self.send_choice, W.HBox([self.send_button, self.tilt_button]), self.lateral_html])
        self._render_masonry(self.state)
        self.bind(self.send_choice, lambda v: self.update_view(send_choice=v), "Choose what to send")

    def _build_view3d(self) -> None:
        """The WebGL view (lib.widgets.view3d, k3d), the size of the plan's canvas."""
        from lib.widgets.view3d import View3D
        self.view3d = View3D(self.view.width_px, self.view.height_px)
        self.view3d.on_pick(self.guard("Select in 3D")(self._picked_3d))
        fit = W.Button(description="Fit", layout=W.Layout(width="auto"), tooltip="Show the whole building")
        fit.on_click(self.guard("Fit")(lambda _b: self.view3d.reset_camera()))
        png = W.Button(description="PNG", layout=W.Layout(width="auto"),
                       tooltip="A picture of the 3D view as it is drawn now (the browser makes it)")
        png.on_click(self.guard("PNG of the 3D view")(lambda _b: self.request_3d_png()))
        self.png_3d_link = W.HTML("")
        hint = W.HTML(_small("drag: orbit · right drag: pan · wheel: zoom · click: select (in the plan too)", "#555"))
        self.view3d_box = W.VBox([self.view3d.widget, W.HBox([fit, png, self.png_3d_link, hint],
                                                             layout=W.Layout(align_items="center"))])
        self.view3d_box.add_class("archistat-structure-3d")

    def request_3d_png(self) -> None:
        """Ask the browser for the 3D view's canvas as a PNG; a download link follows when it comes
        (the kernel cannot wait for it inside this click: the answer arrives on the same loop)."""
        self.png_3d_link.value = ""
        self.view3d.request_png(self.guard("PNG of the 3D view")(self._png_3d_ready))
        self.say("Asking the browser for a PNG of the 3D view…")

    def _png_3d_ready(self, data: bytes) -> None:
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ValueError("the browser sent no PNG of the 3D view (is the view shown?)")
        name = re.sub(r"[^A-Za-z0-9]+", "_", self.building.name or "building").strip("_").lower() or "building"
        href = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        self.png_3d_link.value = (f"<a class='archistat-3d-png' download='{name}_3d.png' href='{href}' "
                                  f"style='font-size:12px;margin:0 6px'>{name}_3d.png</a>")
        self.say(f"PNG of the 3D view ready ({len(data) / 1e3:.0f} kB): click {name}_3d.png to download it")

    def _picked_3d(self, part) -> None:
        """A click in the 3D view selects what it hit, as a click on the plan does: a wall its room
        or the boundary, a column or beam of the grid has its load explained."""
        level = part.level if part.level is not None else self.level_index
        if part.kind in ("column", "beam") and part.grid is not None:
            found = self.building.find(part.id)
            changes = dict(level=level, explained=part.id, target=None, panel=self.explain_panel,
                           selected=part.id if found is not None else None)
        elif part.id == "boundary":
            changes = dict(level=level, selected="boundary", explained=None, target=None, panel="element")
        elif (found := self.building.find(part.id)) is not None:
            changes = dict(level=found[0], selected=part.id, explained=None, target=None, panel="element")
        else:
            return
        self.commit(self.with_view(**changes), f"Selected {part.kind} {part.id} on level {level} in 3D",
                    undoable=False, changed=False)

    def _render_3d(self, s: PlanState) -> None:
        v = s.view
        if not v.three_d:
            self.show_in_canvas_place(None)
            return
        self.show_in_canvas_place(self.view3d_box)
        view = self.view3d
        # the element selected, or the grid member whose load is explained, on the level shown
        # (grid ids repeat from storey to storey, and the boundary is on every one)
        ident = v.selected if v.selected is not None else v.explained
        selection = (ident, v.level, None) if ident is not None else None
        key = (s.building, s.result, v.colour, v.stage)
        shown = self._shown_3d
        if shown is None or any(a is not b for a, b in zip(key[:2], shown[:2])) or key[2:] != shown[2:]:
            view.show_building(s.building, s.result, v.colour, v.stage, selection=ident, level=v.level)
            self._shown_3d = key
        elif view.selected != selection:
            view.select(ident, v.level)

    # ---- analysis after every change ------------------------------------------------------
    def _reference_level(self, building: Building) -> int:
        return min(self.state.view.level, len(building.levels) - 1)

    def analyze(self, building: Building) -> PlanResult:
        t0 = time.perf_counter()
        result = check_building(building, reference_level=self._reference_level(building))
        self.last_check_s = time.perf_counter() - t0
        pending = tuple(result.adjusted) if result.building != building else ()
        return PlanResult(check=result, pending=pending)

    def adjust(self, building: Building, result: PlanResult):
        """What the consistency check changes, as (new plan, undo label, words, ids, its analysis) or None."""
        r = result.check
        if r is None or not r.adjusted or r.building == building:
            return None
        ids = list(r.adjusted)
        reasons = E.adjustment_reasons(building, self._reference_level(building))
        words = E.describe_adjustments(building, r.building, ids, reasons)
        # the check already built the grids of the adjusted plan: that is its analysis
        known = PlanResult(check=replace(r, adjusted=()))
        return (r.building, "Consistency check: adjusted " + ", ".join(ids[:6]),
                f"consistency check (§3.3): {words or 'adjusted ' + ', '.join(ids)}", set(ids), known)

    def drag_marks(self, building: Building, element_id: str) -> set:
        """During a drag, a stair wider than 1.5 m turns red at once (§3.3)."""
        found = building.find(element_id)
        if found and found[1] == "stairs" and found[2].width_m > RuleParams().max_stair_width_m + 1e-9:
            return {element_id}
        return set()

    # ---- Page contract --------------------------------------------------------------------
    @property
    def check(self):
        return self.state.result.check

    @property
    def optimized(self):
        return self.state.result.optimized

    @property
    def info_target(self):
        return self.state.view.target

    def shown_grid(self):
        """(grid, analysis) drawn for the current level and stage."""
        return V.shown_grid(self.state.result, self.state.view)

    # ---- render: every widget from the state -----------------------------------------------
    def render(self, s: PlanState) -> None:
        """The editor's canvas and properties, then every panel of this page."""
        super().render(s)
        r, v = s.result, s.view
        self.colour_mode.value = v.colour
        self.show_grid.value = v.show_grid
        self.three_d_button.value = v.three_d
        if v.three_d or self.built("view3d"):
            self._render_3d(s)
        self.legend.value = _swatches(S.legend(v, r))
        self.summary.value = self._summary_html(s)
        text = S.describe_target(r, v) if v.target is not None else S.describe_wall(s.building, r, v)
        self.info.value = (f"<div title='{html.escape(text, quote=True)}'>{_small(html.escape(text))}</div>" if text else
                           _small("Hover a column, beam or wall for its load ω and capacity Ω; click one for "
                                  "where its load comes from.", "#666"))
        # the panel picker counts the rules broken; the panel shown is built if it was not
        options = self._rule_options(r)
        picker = tuple((f"Rules ({len(options)})" if k == "rules" and options[0][1] is not None else label, k)
                       for label, k in PANELS)
        if tuple(self.panel_picker.options) != picker:
            self.panel_picker.options = picker
        self.panel_picker.value = v.panel
        shown = self._panel(v.panel)
        if tuple(self.panel_box.children) != (shown,):
            self.panel_box.children = (shown,)
        for name, fn in (("load", self._render_load), ("rules", self._render_rules),
                         ("materials", self._render_materials),
                         ("stabilize", self._render_stabilize), ("fe", self._render_fe),
                         ("masonry", self._render_masonry)):
            if name in self.panels:
                fn(s)

    def _render_load(self, s: PlanState) -> None:
        self.load_html.value = self._load_html(S.explanation(s.result, s.view))

    @staticmethod
    def _load_html(exp) -> str:
        """The parts of the explained element's load, adding up to it, beside its capacity and the
        equations (§4.4–4.5), and its path to the ground."""
        if exp is None:
            return _small(html.escape(LOAD_HINT), "#555")
        from lib.solvers.structural.explain import KIND_WORDS
        e = html.escape
        load, cap = exp["load_kN"], exp["capacity_kN"]
        kind = KIND_WORDS[exp["kind"]]
        verdict = ("<span style='color:#1a7f37'>stable</span>" if exp["feasible"] else
                   f"<span style='color:{FAIL}'>unstable</span>")
        share = f" ({100 * load / cap:.0f} %)" if cap else ""
        cap_text = f"capacity Ω = {cap:.1f} kN{share}" if cap is not None else "no capacity of its own (Ω = 0)"
        head = (f"<b>{e(kind.capitalize())} {e(exp['element'])}</b> on {e(exp['level'])}: load ω = "
                f"<b class='archistat-load-kN'>{exp['load_shown']}</b> kN, {cap_text} — {verdict}")
        rows = ""
        for p in exp["parts"]:
            what = {"slab": "slab area", "above": "from above", "beam": "through a beam"}[p["kind"]]
            rows += (f"<tr><td>{e(S.part_source(p))}</td><td>{what}</td><td style='text-align:right'>{p['area_m2']:.2f}</td>"
                     f"<td class='archistat-part-kN' style='text-align:right'>{p['kN_shown']}</td></tr>")
        rows += (f"<tr style='border-top:1px solid #99a'><td colspan='3'><b>sum = load ω</b></td>"
                 f"<td style='text-align:right'><b>{exp['load_shown']}</b></td></tr>")
        table = (f"<table style='font-size:12px;line-height:1.3;width:100%'><tr><th style='text-align:left'>part"
                 f"</th><th style='text-align:left'></th><th>m²</th><th>kN</th></tr>{rows}</table>")
        ld, c = exp["load"], exp["capacity"]
        eq_load = f"eq. ({ld['equation']})" if ld["equation"][0].isdigit() else ld["equation"]
        eq_cap = f"eq. ({c['equation']})" if c["equation"][0].isdigit() else c["equation"]
        none = ""
        if not exp["parts"] and exp["kind"] == "wall_column":
            none = "No real beam ends on it, so it takes no concentrated load (its walls carry their slabs).<br>"
        elif not exp["parts"]:
            none = "Nothing rests on it.<br>"
        equations = (f"{none}<b>Load</b>, {e(eq_load)}: {e(ld['symbols'])}: {e(ld['words'])}.<br>"
                     f"<b>Capacity</b>, {e(eq_cap)}: {e(c['symbols'])}<br>{e(c['values'])}<br>"
                     f"<span style='color:#555'>{e(c['words'][:1].upper() + c['words'][1:])}.</span>")
        path = " → ".join(e(p) for p in exp["path"])
        return _small(f"{head}{table}{equations}<br><b>Path to the ground</b>: {path}")

    @staticmethod
    def _rule_options(r: PlanResult) -> tuple:
        options = []
        if r.check is not None:
            options = [(f"{vi.rule.replace('_', ' ')}: {vi.message}", vi.element) for vi in r.check.violations]
        options += [(f"not adjusted yet: {eid} (edit it, or Undo to keep it)", eid) for eid in r.pending]
        return tuple(options) or (("All rules hold", None),)

    def _render_rules(self, s: PlanState) -> None:
        options = self._rule_options(s.result)
        if tuple(self.rules_list.options) != options:
            self.rules_list.options = options
        self.rules_list.value = None

    def _render_materials(self, s: PlanState) -> None:
        """The document's values, the preset that matches them or "Custom"."""
        m = s.building.materials
        self.preset.value = E.shown_preset(m) or "custom"
        for key, w in self.mat_fields.items():
            w.number = getattr(m, key)
        per = [lv.C_col_kN for lv in s.building.levels]
        self.per_floor.value = ("" if all(c is None for c in per) else
                                _small("C_col per floor (ground first): " +
                                       ", ".join(f"{c if c is not None else m.C_col_kN:g}" for c in per) + " kN"))

    def _render_stabilize(self, s: PlanState) -> None:
        r, v = s.result, s.view
        has = r.optimized is not None
        self.global_mode.value = v.all_floors
        self.time_limit.number = v.time_limit_s
        self.stage.layout.display = "flex" if has else "none"
        self.stage.value = v.stage
        self.accept_button.disabled = not has or not self._changes_plan(r.optimized, s.building)
        self.discard_button.disabled = not has
        self.metrics_table.value = self._metrics_html(r, v.stage) if has else ""

    def _render_fe(self, s: PlanState) -> None:
        self.fe_summary.value = self._fe_html(s.result, s.view)

    @staticmethod
    def _send_options(b: Building) -> tuple:
        n = len(b.levels)
        whole = (f"Whole building ({n} storeys on {L.SLAB_M:g} m slabs)" if n > 1 else
                 f"Whole building (on a {L.SLAB_M:g} m slab)")
        return ((whole, L.WHOLE),) + tuple((f"{lv.id} ({'ground floor' if i == 0 else f'floor {i}'}) on the ground",
                                            lv.id) for i, lv in enumerate(b.levels))

    def _send_choice(self, s: PlanState) -> str:
        """The view's choice, or the whole building when it names a level the plan no longer has."""
        ids = {lv.id for lv in s.building.levels}
        return s.view.send_choice if s.view.send_choice in ids else L.WHOLE

    def _render_masonry(self, s: PlanState) -> None:
        options = self._send_options(s.building)
        if tuple(self.send_choice.options) != options:
            self.send_choice.options = options
        self.send_choice.value = self._send_choice(s)
        self.lateral_html.value = self._lateral_html(s.result.lateral)

    @staticmethod
    def _lateral_html(lat) -> str:
        if lat is None:
            return _small("“Lean it four ways” finds, for the blocks chosen above, the largest lean toward each "
                          "side at which they still stand (bisection on the equilibrium's feasibility to "
                          "0.05°), and the wall whose blocks move first. South is the −y side, north +y, "
                          "west −x, east +x.", "#555")
        e = html.escape
        rows = ""
        for label, r, sentence in lat.leans:
            what = sentence.split(" before ", 1)[1] if " before " in sentence else e(r["mode"])
            rows += (f"<tr><td>{e(label)} ({e(L.COMPASS[label])})</td>"
                     f"<td class='archistat-lean-deg' style='text-align:right'>{r['critical_tilt_deg']:.1f}°</td>"
                     f"<td style='text-align:right'>{r['critical_acceleration_g']:.2f} g</td><td>{e(what)}</td></tr>")
        table = (f"<table style='font-size:12px;line-height:1.3;width:100%'><tr><th style='text-align:left'>toward"
                 f"</th><th>lean</th><th>as</th><th style='text-align:left'>before</th></tr>{rows}</table>"
                 if rows else "")
        head = f"<b>Tilting table</b> of {e(lat.made.sentence())}"
        least = lat.least()
        verdict = f"It {e(least[2])}." if least is not None and least[1]["mode"] != "none" else ""
        state = ""
        if lat.status == "cancelled":
            state = f"<br><span style='color:#8a5a00'>Cancelled: {len(lat.leans)} of 4 directions done.</span>"
        elif lat.status == "failed":
            state = f"<br><span style='color:{FAIL}'>{e(lat.message[:1].upper() + lat.message[1:])}.</span>"
        return _small(f"{head}, {lat.seconds:.0f} s:{table}{verdict}{state}")

    def _summary_html(self, s: PlanState) -> str:
        r, v = s.result, s.view
        lv = V.level_result(r, v.level)
        if lv is None:
            return ""
        grid, a = V.shown_grid(r, v)
        bad = a.n_infeasible()
        n_slabs = sum(not sl.is_void for sl in grid.slabs)
        head = "stabilization to Accept or Discard" if r.optimized is not None else "the plan"
        state = ("<span style='color:#1a7f37'>stable</span>" if a.feasible else
                 f"<span style='color:{FAIL}'>{bad} element{'s' if bad != 1 else ''} unstable</span>")
        c = S.member_counts(grid)     # the counts of the stage table (Table 1), of the grid drawn
        out = (f"<b>Level {lv.index}</b>, {head}: {c['real_columns']} real and {c['wall_columns']} wall columns, "
               f"{c['real_beams']} real beam{'s' if c['real_beams'] != 1 else ''}, "
               f"{n_slabs} slab{'s' if n_slabs != 1 else ''}; {state}")
        if r.optimized is None:
            out += f"; checked in {1000 * self.last_check_s:.0f} ms"
        reasons = S.unstable_reasons(grid, a)
        if reasons:
            more = f" (and {bad - len(reasons)} more)" if bad > len(reasons) else ""
            out += "<br>" + html.escape("; ".join(reasons)) + more
        n = len(r.check.violations) if r.check is not None else 0
        if n:
            out += f"<br><span style='color:{FAIL}'>{n} rule{'s' if n != 1 else ''} broken</span> (see Rules)"
        if v.note:
            out += f"<br><span style='color:#8a5a00'>{html.escape(v.note[:1].upper() + v.note[1:])}</span>"
        return f"<div style='font-size:12px;line-height:1.35'>{out}</div>"

    @staticmethod
    def _metrics_html(r: PlanResult, stage: str) -> str:
        rows = S.stage_rows(r, stage)
        tip = {"RC": "real columns", "WC": "wall columns", "RB": "real beams"}
        head = "".join(f"<th title='{tip[k]} drawn at this stage'>{k}</th>" for k in ("RC", "WC", "RB"))
        head += "".join(f"<th title='{tip[k]} added to the initial grid'>+{k}</th>" for k in ("RC", "WC", "RB"))
        body = ""
        for row in rows:
            d, a = row["drawn"], row["added"]
            body += (f"<tr><td>{row['level']}</td>"
                     + "".join(f"<td>{d[k]}</td>" for k in ("real_columns", "wall_columns", "real_beams"))
                     + "".join(f"<td>{a[k]:+d}</td>" for k in ("real_columns", "wall_columns", "real_beams"))
                     + f"<td>{'stable' if row['feasible'] else str(row['unstable']) + ' unstable'}</td></tr>")
        opt = r.optimized
        state = "stable: every element carries its load" if opt.feasible else "still unstable"
        reason = getattr(opt, "reason", "")
        msg = (f"<br><b>{html.escape(opt.mode)}, stopped: {html.escape(opt.status)}</b> — {state}"
               f"{'. ' + html.escape(opt.message) if opt.message else ''}"
               f"{'<br>' + html.escape(reason) if reason else ''}")
        return _small(f"Stage “{html.escape(stage)}”, counted on the grids drawn:"
                      f"<table style='font-size:12px;line-height:1.3'><tr><th>level</th>{head}<th></th></tr>{body}"
                      f"</table>{html.escape(ABBREVIATIONS)}{msg}")

    @staticmethod
    def _fe_html(r: PlanResult, v) -> str:
        if r.fe is None:
            return ""
        ratios = S.fe_ratios(r.fe, v.level)
        if not ratios:
            return _small("The FE check gave no ratios for this level.")
        worst = max(ratios, key=ratios.get)
        return _small(f"Level {v.level}: FE load / tributary load from {min(ratios.values()):.2f} to "
                      f"{ratios[worst]:.2f} ({html.escape(worst)}); shown with “FE / tributary”."
                      + html.escape(StructurePage._lifted_sentence(r.fe, v.level)))

    @staticmethod
    def _lifted_sentence(fe, level: int) -> str:
        """" N supports lifted off on level k (c20, …)": walls and columns cannot pull."""
        whole = [i for i, share in S.fe_lifted(fe, level).items() if share >= 1.0 - 1e-9]
        if not whole:
            return ""
        names = ", ".join(whole[:6]) + (", …" if len(whole) > 6 else "")
        return (f" {len(whole)} support{'s' if len(whole) > 1 else ''} lifted off on level {level} ({names}): "
                "it would have to pull the slab down, so the FE model releases it and it carries 0 kN.")

    # ---- widget callbacks: edits and view changes -------------------------------------------
    def _rule_chosen(self, ident) -> None:
        if ident and (ident == "boundary" or self.building.find(ident) is not None):
            self.select(ident, panel="element")

    def _material_set(self, key: str, value) -> None:
        b = self.building
        new = E.set_material(b, key, value)
        if new is b:
            return
        label = next(lab for k, lab, *_ in MATERIAL_FIELDS if k == key)
        self.apply(new, f"Set {label.split()[0]} to {float(value):g} {' '.join(label.split()[1:])}".strip())

    def _preset_chosen(self, name) -> None:
        b = self.building
        if name == "custom":
            if b.materials.preset is not None:
                self.apply(E.set_preset(b, None), "Materials marked custom")
            return
        floors = PRESET_LEVEL_C_COL_KN.get(name, ())
        extra = f", C_col per floor {'/'.join(f'{c:g}' for c in floors)} kN" if floors else ""
        self.apply(E.set_preset(b, name), f"Materials of building {name} (Table 2){extra}")

    # ---- stabilize and optimize (§5) --------------------------------------------------------
    def _run(self, label: str, work: Callable, done: Callable) -> None:
        """``work(building, progress, cancel)`` for the plan shown, in the background (``start_job``:
        progress and Cancel in the header, a newer run replaces this one). The run is for this
        plan only: once another plan is shown (an edit, Undo, Open) its ``cancel`` reads as set,
        so the solver stops at its next check, and its result is discarded, with that said."""
        building = self.building

        def job(progress, cancel):
            return work(building, progress, _StopWhen(cancel, lambda: self.state.building is not building))

        def finished(result):
            if self.state.building is not building:
                self.say(f"{label}: the plan changed while it ran; its result was for the plan before and was "
                         "discarded — run it again", "error")
                return
            done(result)

        self.start_job(job, finished, label)

    def start_optimize(self) -> None:
        v = self.state.view
        all_floors, limit = v.all_floors, v.time_limit_s
        ref = self._reference_level(self.building)

        def work(building, progress, cancel):
            return optimize_building(building, global_mode=all_floors, time_limit_s=limit,
                                     progress=progress, cancel=cancel, reference_level=ref)

        self._run("Stabilize and optimize", work, self._optimized)

    def _optimized(self, result) -> None:
        s = self.state
        r = replace(s.result, optimized=result)
        added = {k: sum(row["added"][k] for row in S.stage_rows(r, "laid out"))
                 for k in ("real_columns", "wall_columns", "real_beams")}
        state = "stable" if result.feasible else "still unstable"
        # the solver's verdict: what stopped it and, when nothing could be added, which elements
        # cannot carry their load and what material would (lib.solvers.structural.optimize)
        why = "".join(f" {m}" for m in (result.message, getattr(result, "reason", "")) if m)
        offer = (" Accept writes them into the plan; Discard drops them." if self._changes_plan(result, s.building)
                 else " It leaves the plan as it is: Discard goes back to it.")
        text = (f"Stabilize and optimize ({result.mode}, stopped: {result.status}) — {state}: "
                f"{S.count_words(added)} added, as drawn.{why}{offer}")
        self.commit(replace(s, result=r, view=replace(s.view, stage="laid out", target=None, explained=None,
                                                      panel="stabilize")),
                    text, "info" if result.feasible else "error", undoable=False, changed=False)

    @staticmethod
    def _changes_plan(result, building: Building) -> bool:
        """Whether accepting the stabilization would change the plan (it may add or move nothing)."""
        return (result.optimized if result.optimized is not None else result.building) != building

    def accept(self) -> None:
        r = self.state.result
        result = r.optimized
        if result is None:
            self.say("There is no stabilization to accept: run Stabilize and optimize first", "error")
            return
        added = {k: sum(row["added"][k] for row in S.stage_rows(r, "laid out"))
                 for k in ("real_columns", "wall_columns", "real_beams")}
        new = result.optimized if result.optimized is not None else result.building
        still = "" if result.feasible else "; the plan is still unstable with them"
        label = f"Optimized structure accepted: {S.count_words(added)} added to the plan{still}"
        # the result leaves the state with the edit it becomes (so the edit does not call it dropped)
        if not self.apply(new, label, accepted=True, hint="(Undo takes them out)"):
            self.commit(replace(self.state, result=replace(r, optimized=None)),
                        "Optimized structure accepted: the plan already held these columns and beams",
                        undoable=False, changed=False)

    def discard(self) -> None:
        s = self.state
        self.commit(replace(s, result=replace(s.result, optimized=None), view=replace(s.view, explained=None)),
                    "Optimized structure discarded; the plan is as it was", undoable=False, changed=False)

    # ---- the walls as masonry (issue 17) -----------------------------------------------------
    def send_to_masonry(self) -> None:
        """Make the chosen blocks and open them in the Masonry tab, which analyses them; a plan the
        conversion cannot take is refused in plain words and nothing changes."""
        from lib.solvers.masonry.analysis import AssemblyError
        choice = self._send_choice(self.state)
        try:
            made = L.make_assembly(self.building, choice)
        except (ValueError, AssemblyError) as exc:
            self.say(f"Send to Masonry: these walls cannot be made into blocks ({plain_message(exc)}); the plan and "
                   "the Masonry tab are unchanged", "error")
            return
        text = made.sentence()
        note = getattr(self.app, "note", None)
        index_for = getattr(self.app, "index_for", None)
        try:
            if note is not None and index_for is not None:
                note(f"made {text}", index_for("assembly"))    # said with the Masonry tab's opening
            self.app.send(made.assembly)
        except ValueError as exc:
            self.say(f"Send to Masonry: the Masonry tab refused the blocks ({plain_message(exc)}); the plan and "
                   "the Masonry tab are unchanged", "error")
            return
        self.say(f"Sent to Masonry: {text}; the Masonry tab analyses them")

    def start_lateral(self) -> None:
        """The tilting table four ways, in the background (progress and Cancel in the header)."""
        choice = self._send_choice(self.state)

        def work(building, progress, cancel):
            return L.lateral_tilts(building, choice, 0.05, progress=progress, cancel=cancel)

        self._run("Tilting table", work, self._lateral_done)

    def _lateral_done(self, result) -> None:
        s = self.state
        least = result.least()
        if result.status == "failed":
            level, text = "error", f"Tilting table of {result.made.what}: {result.message}"
        elif least is None:
            level, text = "info", f"Tilting table of {result.made.what} cancelled before the first direction ended"
        else:
            done = "" if result.status == "done" else f" ({len(result.leans)} of 4 directions, then cancelled)"
            level, text = "info", (f"Tilting table of {result.made.what}{done}: it {least[2]}; every direction in "
                                   "the Masonry panel")
        self.commit(replace(s, result=replace(s.result, lateral=result), view=replace(s.view, panel="masonry")),
                    text, level, undoable=False, changed=False)

    # ---- FE check ---------------------------------------------------------------------------
    def start_fe_check(self) -> None:
        try:
            fe = importlib.import_module("lib.solvers.structural.fe")
            fe_check = fe.fe_check
        except (ImportError, AttributeError):
            self.say("The FE check is not part of this installation (lib.solvers.structural.fe is missing); "
                            "the plan and its check are unchanged", "error")
            return

        def work(building, progress, cancel):
            return fe_check(building, progress, cancel)

        self._run("FE check", work, self._fe_done)

    def _fe_done(self, result) -> None:
        s = self.state
        r = replace(s.result, fe=result)
        ratios = S.fe_ratios(result, s.view.level)
        status = getattr(result, "status", "")
        if ratios:
            worst = max(ratios, key=ratios.get)
            text = (f"FE check{f' ({status})' if status else ''}: on level {s.view.level} the FE load is "
                    f"{min(ratios.values()):.2f}–{ratios[worst]:.2f} × the tributary load (most on {worst}); "
                    "columns and wall beams are coloured by that ratio" + self._lifted_sentence(result, s.view.level))
        else:
            text = f"FE check{f' ({status})' if status else ''}: no ratios for level {s.view.level}"
        self.commit(replace(s, result=r, view=replace(s.view, colour="fe")), text, undoable=False, changed=False)


class _StopWhen:
    """A job's cancel event that also reads as set once ``stop()`` is true (the solvers poll
    ``cancel.is_set()``): a run for a plan no longer shown stops instead of running to its limit."""

    def __init__(self, event, stop: Callable[[], bool]):
        self.event = event
        self.stop = stop

    def is_set(self) -> bool:
        return self.event.is_set() or self.stop()

    def set(self) -> None:
        self.event.set()
