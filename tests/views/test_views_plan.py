"""lib.views.plan, plan_edits, plan_hit and plan_scene as plain data: the scene, the hit-test priority, the edits and their words."""
import pathlib
from dataclasses import replace

import pytest

from lib.model import Beam, Building, Column, Level, Materials, Room, Stair
from lib.model.building import MATERIAL_PRESETS
from lib.solvers.structural import check_building
from lib.views import draw, interaction, plan as V, plan_edits as E, plan_hit as H, plan_scene as S
from lib.views.draw import Circle, Poly

ROOT = pathlib.Path(__file__).resolve().parents[2]


def example(stem: str) -> Building:
    return Building.from_json((ROOT / "examples/buildings" / f"{stem}.json").read_text())


def one_room() -> Building:
    return Building(levels=(Level("L0", 3.0, (0, 0, 10, 8), rooms=(Room("R1", (0, 0, 4, 5), "Kitchen"),)),))


# ---- scene --------------------------------------------------------------------------------------
def test_a_room_is_one_closed_poly_with_its_rect():
    prims = S.scene(one_room(), None, V.PlanView())
    corners = ((0, 0), (4, 0), (4, 5), (0, 5))
    rooms = [p for p in prims if isinstance(p, Poly) and p.closed and p.fill in S.ROOM_FILLS]
    assert [p.points for p in rooms] == [corners]
    assert any(getattr(p, "text", None) == "20.0 m²" for p in prims)        # 4 m × 5 m


def test_without_a_result_the_scene_is_the_plan_alone():
    b = one_room()
    assert S.scene(b, None, V.PlanView()) == S.plan_scene(b, 0)


def _grid_colours(prims):
    return [p.fill for p in prims if isinstance(p, Circle)]


def test_utilisation_colours_each_column_by_its_load_over_capacity():
    b = example("12_building_B")
    result = V.PlanResult(check=check_building(b))
    view = V.PlanView(colour="utilisation")
    grid, a = V.shown_grid(result, view)
    expected = [S.FAIL if not ok else S.utilisation_colour(w / cap)
                for w, cap, ok in zip(a.column_load_kN, a.column_capacity_kN, a.column_feasible)]
    assert _grid_colours(S.overlay_prims(b, result, view)) == expected
    assert S.FAIL in expected and len(set(expected)) > 2                      # red and a range of ratios
    kinds = _grid_colours(S.overlay_prims(b, result, V.PlanView()))
    assert kinds != expected and set(kinds) <= {S.GRID_WALL, S.REAL_COL, S.FAIL}


def test_utilisation_scale_end_points():
    assert S.utilisation_colour(0.0) == "#3caa3c"       # r 60, g 170
    assert S.utilisation_colour(1.0) == "#ff783c"       # orange: r 255, g 200 - 80
    assert S.utilisation_colour(1.01) == S.FAIL


class FakeFE:
    """The shape of lib.solvers.structural.fe's result that the view reads (CONTRACT.md)."""

    def __init__(self, level_ratios):
        self.level_ratios = level_ratios
        self.ratio_by_id = {cid: r for lv in level_ratios.values() for cid, r in lv.items()}

    def to_dict(self):
        return {"levels": [{"index": k, "columns": [{"id": i, "ratio": r} for i, r in lv.items()], "beams": []}
                           for k, lv in self.level_ratios.items()]}


def test_fe_colouring_follows_the_ratio_of_each_level():
    b = example("12_building_B")
    check = check_building(b)
    grid = check.levels[0].grid
    ratios = {c.id: 0.5 + 0.1 * k for k, c in enumerate(grid.columns)}
    result = V.PlanResult(check=check, fe=FakeFE({0: ratios}))
    colours = _grid_colours(S.overlay_prims(b, result, V.PlanView(colour="fe")))
    assert colours == [S.fe_colour(ratios[c.id]) for c in grid.columns]
    assert S.fe_colour(1.0) == "#78b45a" and S.fe_colour(0.1) == S.fe_colour(0.5) and S.fe_colour(3) == "#d73232"
    assert S.fe_ratios(result.fe, 1) == {}                 # ids repeat per level: never borrowed from level 0
    assert "FE/tributary" in S.legend(V.PlanView(colour="fe"), result)[0][2]


def test_a_wall_beam_within_its_capacity_says_why_it_is_unstable():
    """§4.5: the wall beams at a failing wall column fail with it; the hover text names that column
    instead of reading "4 % ... — unstable" alone."""
    b = example("12_building_B")
    result = V.PlanResult(check=check_building(b))
    grid, a = V.shown_grid(result, V.PlanView())
    k = next(k for k, bm in enumerate(grid.beams)
             if not a.beam_feasible[k] and a.beam_capacity_kN[k] and a.beam_load_kN[k] <= a.beam_capacity_kN[k])
    bm = grid.beams[k]
    failing = [grid.columns[c].id for c in (bm.i, bm.j) if not a.column_feasible[c]]
    assert failing
    text = S.describe_target(result, V.PlanView(target=("beam", k)))
    assert text.endswith("more than its capacity") and all(f in text for f in failing) and "— unstable: " in text
    ok = next(k for k, f in enumerate(a.beam_feasible) if f)
    assert "unstable" not in S.describe_target(result, V.PlanView(target=("beam", ok)))


def test_violations_are_drawn_red_over_their_element():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 8, 10), rooms=(Room("R", (0, 0, 8, 5)),)),))
    result = V.PlanResult(check=check_building(b))
    red = [p for p in S.overlay_prims(b, result, V.PlanView(show_grid=False))]
    assert red == [draw.rect_poly((0, 0, 8, 5), fill=S.FAIL, alpha=0.3)]


# ---- hit tests ----------------------------------------------------------------------------------
def room_with_stair() -> Building:
    """A stair flush against the east wall of room R (their east sides coincide at x = 6)."""
    return Building(levels=(Level("L0", 3.0, (0, 0, 12, 9), rooms=(Room("R", (0, 0, 6, 7)),),
                                  stairs=(Stair("S", (4.8, 0.5, 6.0, 6.5), "+y"),)),))


def test_a_room_side_next_to_a_stair_is_the_room_s():
    b = room_with_stair()
    assert H.hit_element(b, 0, 6.0, 3.0, 0.15, purpose="grab") == interaction.Hit("R", "east")
    assert H.hit_element(b, 0, 5.97, 3.0, 0.15, purpose="grab") == interaction.Hit("R", "east")   # nearer the stair's? one side
    # the selection is what the user targets: a selected stair's side wins
    assert H.hit_element(b, 0, 6.0, 3.0, 0.15, selected="S", purpose="grab") == interaction.Hit("S", "east")
    assert H.hit_element(b, 0, 5.4, 3.0, 0.15) == interaction.Hit("S")              # inside: the smallest element


def test_a_beam_never_steals_a_grab_meant_for_the_room():
    b = one_room()
    b = b.with_element(0, "beams", Beam("B1", 0.0, 2.5, 4.0, 2.5))
    assert H.hit_element(b, 0, 2.0, 2.5, 0.15, purpose="grab") == interaction.Hit("R1")
    assert H.hit_element(b, 0, 2.0, 2.5, 0.15, purpose="pick") == interaction.Hit("B1")
    assert H.hit_element(b, 0, 2.0, 2.5, 0.15, selected="B1", purpose="grab") == interaction.Hit("B1")
    assert H.hit_element(b, 0, 2.0, 2.5, 0.15, tool="beam", purpose="grab") == interaction.Hit("B1")


def test_a_column_wins_over_the_selected_beam_it_stands_on():
    b = one_room().with_element(0, "beams", Beam("B1", 0.0, 2.5, 4.0, 2.5))
    b = b.with_element(0, "columns", Column("C1", 2.0, 2.5))
    assert H.hit_element(b, 0, 2.02, 2.5, 0.15, selected="B1", purpose="grab") == interaction.Hit("C1")


# ---- edits --------------------------------------------------------------------------------------
def test_edits_return_new_documents():
    b = one_room()
    moved = E.nudge_element(b, 0, "R1", 0.05, 0.0, 0.05)
    assert moved.find("R1")[2].rect == (0.05, 0, 4.05, 5) and b.find("R1")[2].rect == (0, 0, 4, 5)
    assert E.delete_element(b, "R1").levels[0].rooms == () and b.levels[0].rooms
    with pytest.raises(ValueError):
        E.delete_element(b, "boundary")
    named = E.edit_properties(b, 0, "R1", {"rect": (0, 0, 3, 5), "name": "Bath"})
    assert named.find("R1")[2] == Room("R1", (0, 0, 3, 5), "Bath")


def test_materials_edits_and_the_preset_shown():
    d = example("14_building_D")
    assert E.shown_preset(d.materials) == "D" and d.levels[0].C_col_kN == 5800.0
    one = E.set_material(d, "C_wall_kN_m2", 300.0)
    assert one.materials.C_wall_kN_m2 == 300.0 and one.materials.preset is None
    assert one.materials.C_col_kN == d.materials.C_col_kN            # the other values are the document's
    assert all(lv.C_col_kN is None for lv in one.levels)             # one value for every floor, as shown
    assert E.shown_preset(one.materials) is None
    assert E.set_material(one, "C_wall_kN_m2", 300.0) is one          # no change, no new document
    with pytest.raises(ValueError):
        E.set_material(d, "C_col_kN", -1.0)
    back = E.set_preset(one, "D")
    assert back.materials == MATERIAL_PRESETS["D"] and back.levels[0].C_col_kN == 5800.0
    edited = replace(MATERIAL_PRESETS["A"], C_ceil_kN_m2=1.0)         # says A, but is not A any more
    assert E.shown_preset(edited) is None and E.shown_preset(Materials()) is None


# ---- words ----------------------------------------------------------------------------------------
def test_a_refused_move_is_said_in_plain_words():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 9),
                               rooms=(Room("R1", (0, 0, 2, 2)), Room("R2", (2, 0, 4, 2)), Room("R3", (4, 0, 4.5, 2)),
                                      Room("R4", (4.55, 0, 9.65, 5)))),))
    moved = E.move_element(b, 0, "R4", 5.0, 0.0, 0.05)
    with pytest.raises(Exception) as err:
        moved.validated()
    assert "levels[0].rooms[3].rect" in str(err.value)             # the document's path …
    text = E.refusal_message("Move R4", "R4", err.value, b)
    assert text == "Move R4: R4 would leave the boundary; it stays at x 4.55–9.65 m, y 0–5 m"   # … never shown


def test_every_automatic_change_says_what_and_why():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 9), stairs=(Stair("S1", (2.0, 1.0, 3.9, 5.4), "+y"),)),
                         Level("L1", 3.0, (0, 0, 12, 9))))
    r = check_building(b)
    words = E.describe_adjustments(b, r.building, r.adjusted, E.adjustment_reasons(b))
    assert "S1 resized from 1.90 × 4.40 m to 1.50 × 6.30 m" in words
    assert "a stair is at most 1.5 m wide" in words and "landing" in words
    assert "added void S1_void" in words and "head-room" in words


def test_a_new_plan_is_stable_and_an_unstable_slab_is_named_with_its_span():
    from lib.widgets.plan_page import blank_building
    new = check_building(blank_building())
    assert new.feasible
    old_new = Building(levels=(Level("L0", 3.0, (0.0, 0.0, 12.0, 9.0)),))        # what New used to give
    lv = check_building(old_new).levels[0]
    assert lv.analysis.n_infeasible() == 1
    assert S.unstable_reasons(lv.grid, lv.analysis) == [
        "slab s0 (12.00 × 9.00 m) spans 9.00 m, over the 8 m a slab spans (§4.2): add a wall, a room or a beam"]


def test_stage_counts_are_the_counts_of_the_grids_drawn():
    from lib.solvers.structural import optimize_building
    b = example("12_building_B")
    opt = optimize_building(b, time_limit_s=60)
    result = V.PlanResult(check=check_building(b), optimized=opt)
    for stage in V.STAGES:
        view = V.PlanView(stage=stage)
        grid, _ = V.shown_grid(result, view)
        (row,) = S.stage_rows(result, stage)
        drawn = [p for p in S.overlay_prims(b, result, view) if isinstance(p, Circle)]
        assert row["drawn"]["real_columns"] + row["drawn"]["wall_columns"] == len(drawn) == len(grid.columns)
        assert row["drawn"]["real_columns"] == sum(p.radius_px == 6.0 for p in drawn)
        # stable or not as the grid drawn is (the header counts the same analysis)
        _, a = V.shown_grid(result, view)
        assert (row["feasible"], row["unstable"]) == (a.feasible, a.n_infeasible())
    (initial,) = S.stage_rows(result, "initial")
    assert initial["added"] == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
    # building B's initial grid is unstable (Fig. 7 col. 2), its laid-out one stable
    assert not initial["feasible"] and initial["unstable"] == result.check.levels[0].analysis.n_infeasible() > 0
    assert S.stage_rows(result, "laid out")[0]["feasible"] == opt.feasible


# ---- openings on any wall (issue: doors on inner walls were refused) ------------------------------
def test_a_door_on_an_inner_wall_is_hosted_by_the_room():
    """A click on the east side of R1 (x = 4, inside the boundary) puts a 0.9 m door there,
    centred at the click and snapped; the structural grid then cuts that wall if it bears."""
    b = one_room()
    new, ident = E.add_opening_at(b, 0, "door", 4.02, 2.5, 0.2, 0.05)
    op = new.find(ident)[2]
    assert (op.host, op.side, op.kind) == ("R1", "east", "door")
    assert op.offset_m == pytest.approx(2.05) and op.width_m == pytest.approx(0.9)
    assert new.validated() == new
    window, wid = E.add_opening_at(b, 0, "window", 2.0, 5.0, 0.2, 0.05)       # R1's north side
    assert window.find(wid)[2].host == "R1" and window.find(wid)[2].side == "north"


def test_an_opening_on_the_envelope_stays_the_envelope_s_and_off_any_wall_is_refused():
    b = one_room()
    new, ident = E.add_opening_at(b, 0, "door", 2.0, 0.0, 0.2, 0.05)     # R1's south side is the boundary's
    assert new.find(ident)[2].host == "boundary"
    with pytest.raises(ValueError, match="place a door on a wall"):
        E.add_opening_at(b, 0, "door", 7.0, 4.0, 0.2, 0.05)              # the middle of nowhere


def test_the_load_explained_adds_up_at_every_stage_of_a_stabilization():
    """Every column and beam drawn, at every stage of Fig. 2, on both floors: the parts shown add
    up to the load the analysis gives, every load from above is named, written parts add up to
    the written load."""
    from lib.solvers.structural import optimize_building
    b = example("02_house_two_storey")
    result = V.PlanResult(check=check_building(b), optimized=optimize_building(b, time_limit_s=60))
    for stage in V.STAGES:
        for k in range(len(b.levels)):
            grid, a = V.shown_grid(result, V.PlanView(level=k, stage=stage))
            for ident, load in [*((c.id, w) for c, w in zip(grid.columns, a.column_load_kN)),
                                *((bm.id, w) for bm, w in zip(grid.beams, a.beam_load_kN))]:
                exp = S.explanation(result, V.PlanView(level=k, stage=stage, explained=ident))
                assert sum(p["kN"] for p in exp["parts"]) == pytest.approx(load, abs=1e-6)
                assert not any(p["from"].endswith("(walls above)") for p in exp["parts"])
                written = sum(round(float(p["kN_shown"]) * 10) for p in exp["parts"])
                assert not exp["parts"] or written == round(float(exp["load_shown"]) * 10)


def test_a_support_that_lifted_off_in_the_fe_model_is_drawn_and_said_so():
    """Building D's column c20 on level 2 would pull −573 kN elastically; the compression-only FE
    model releases it (it carries 0 kN), and the plan says so in the FE colouring, its legend and
    the hover, instead of colouring it by a ratio of zero."""
    from lib.solvers.structural.fe import fe_check
    b = example("14_building_D")
    check = check_building(b)
    fe = fe_check(b)
    result = V.PlanResult(check=check, fe=fe)
    view = V.PlanView(colour="fe", level=2)
    assert S.fe_lifted(fe, 2).get("c20") == 1.0
    grid = check.levels[2].grid
    k = [c.id for c in grid.columns].index("c20")
    colours = _grid_colours(S.overlay_prims(b, result, view))
    assert colours[k] == S.FE_LIFTED
    others = [c for i, c in enumerate(colours) if grid.columns[i].id not in S.fe_lifted(fe, 2)]
    assert others and S.FE_LIFTED not in others
    assert any("lifted off" in words for _, _, words in S.legend(view, result))
    hover = S.describe_target(result, replace(view, target=("column", k)))
    assert "lifted off in the FE model" in hover and "carries 0 kN" in hover
