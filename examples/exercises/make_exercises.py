"""Writes the shipped exercises and their reference solutions:
``.venv/bin/python examples/exercises/make_exercises.py`` (from the repository root).

Each exercise starts from an example of ``examples/`` (or a generator of the tool) that fails
its goals; ``solutions/<id>.json`` is a document that passes them, checked by
``tests/teach/test_shipped.py`` with the real solvers.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from lib.model import Beam, Column, Component, ComponentSet, IrregularDocument, Program, ProgramRoom  # noqa: E402
from lib.model import load_document  # noqa: E402
from lib.teach import check, make_exercise  # noqa: E402

HERE = ROOT / "examples" / "exercises"
STRUCTURE_LOCKS = ["boundary", "projections", "rooms", "stairs", "voids", "openings", "materials"]


def example(path: str):
    return load_document((ROOT / "examples" / path).read_bytes())


def save(name: str, exercise, solution) -> None:
    # a shipped exercise must start failing and its solution pass, by the real check
    assert not check(exercise, exercise.start).passed, exercise.id
    result = check(exercise, solution)
    assert result.passed, (exercise.id, [c.text for c in result.criteria if not c.passed])
    (HERE / f"{name}.json").write_text(exercise.to_json() + "\n", encoding="utf-8")
    (HERE / "solutions" / f"{exercise.id}.json").write_text(solution.to_json() + "\n", encoding="utf-8")


def with_members(building, columns=(), beams=(), level=0):
    lv = building.levels[level]
    cols = tuple(Column(f"x{level}c{i + 1}", float(x), float(y)) for i, (x, y) in enumerate(columns))
    bms = tuple(Beam(f"x{level}b{i + 1}", *map(float, q)) for i, q in enumerate(beams))
    return building.with_level(level, replace(lv, columns=lv.columns + cols, beams=lv.beams + bms))


def structure():
    a = example("buildings/11_building_A.json")
    ex = make_exercise(
        a, id="S1", title="Hold up a wide slab",
        brief=("This hall is 18 m by 10 m with no inner walls, so its floor slab spans 10 m from wall to wall. "
               "A 25 cm masonry-building slab carries at most 8 m, so the plan fails. Add real columns "
               "(the Column tool) so that every slab, beam and column carries its load — with no more than two "
               "columns. Why it matters: a column in the right place halves a span, and a span is what "
               "decides a slab's thickness."),
        goals={"stable": True, "max_added_columns": 2}, locked=STRUCTURE_LOCKS,
        hints=["The slab fails because of its 10 m span: a line of support across the hall cuts it in two.",
               "A column brings its own beams to the nearest walls; a beam may span at most 8 m.",
               "Two columns on the line y = 5 m, 6 m apart, leave no span over 8 m."])
    save("S1_wide_slab", ex, with_members(a, columns=[(6, 5), (12, 5)]))


    c = example("buildings/13_building_C.json")
    ex = make_exercise(
        c, id="S2", title="Three columns for a house with wings",
        brief=("Building C is 24 m by 15 m with four rooms in its corners and a wide open middle. Its middle slab "
               "spans 9 m and the walls around the rooms take more concentrated load than masonry bears. Make "
               "the plan stand with at most three added columns, leaving the rooms, walls, doors and windows as "
               "they are. Why it matters: in a real plan the columns go where the rooms allow them, not where "
               "the structure would like them best."),
        goals={"stable": True, "max_added_columns": 3}, locked=STRUCTURE_LOCKS,
        hints=["Switch to Utilisation: the red elements are the ones to relieve.",
               "The open middle needs a line of support along its long side, about halfway up.",
               "A column at the corner of a room lets the room's walls share its load.",
               "Try two columns on y = 5 m and one where the north rooms end."])
    save("S2_wings", ex, with_members(c, columns=[(8, 5), (14, 5), (12, 9)]))

    b = example("buildings/12_building_B.json")
    ex = make_exercise(
        b, id="S3", title="Columns only, for a 32 m hall",
        brief=("Building B is 32 m by 18 m. Its slabs span 12 m, a beam of 16 m would be needed, and two wall "
               "columns carry twice what the wall under them bears. Make every element carry its load and break "
               "no rule, with at most four columns and no added beam: the columns' own beams to the walls must "
               "do. Why it matters: every extra beam is formwork and depth under the ceiling; a good grid of "
               "columns needs none."),
        goals={"stable": True, "rules": True, "max_added_columns": 4, "max_added_beams": 0}, locked=STRUCTURE_LOCKS,
        hints=["Four columns make a rectangle: look for the two lines across the hall that cut every span below 8 m.",
               "Lines at x = 13 m and x = 21 m divide the 32 m into 13, 8 and 11 m, and the walls take the rest.",
               "Put the columns where their beams meet the rooms' walls: y = 6 m and y = 12 m."])
    save("S3_columns_only", ex, with_members(b, columns=[(13, 6), (21, 6), (13, 12), (21, 12)]))


def masonry():
    from lib.solvers.masonry.generators import arch_on_columns, semicircular_arch, stack
    start = stack(n=8, offset_m=0.17)
    ex = make_exercise(
        start, id="M1", title="Make the leaning stack stand",
        brief=("Eight blocks are stacked, each 17 cm further right than the one below. Their common centre of "
               "mass ends up beyond the edge of the bottom block, so the stack topples. Make it stand with all "
               "eight blocks: change the step in the Make panel, or let Optimize reshape the blocks. Why it "
               "matters: a pile of blocks stands exactly when the weight above every joint passes through that "
               "joint."),
        goals={"stands": True}, locked=["blocks"],
        hints=["Look at the top joint first: the block above it must have its centre over the block below.",
               "The lower a joint, the more blocks it carries, and the further left their common centre must be.",
               "An equal step of 12 cm per block is enough; Optimize finds another answer by reshaping."])
    save("M1_leaning_stack", ex, stack(n=8, offset_m=0.12))

    thin = semicircular_arch(12, 5.0, 0.103 * 5.0)
    ex = make_exercise(
        thin, id="M2", title="The thinnest arch that stands",
        brief=("A semicircular arch of twelve voussoirs, radius 5 m, is 0.103 of its radius thick, and it falls: "
               "the thrust line leaves the masonry. Make it stand while its blocks weigh no more than 84 kN — "
               "about what the thinnest standing arch weighs. Why it matters: an arch stands by its shape, not "
               "by its strength; it needs just enough thickness to hold the line of thrust inside."),
        goals={"stands": True, "max_weight_kN": 84.0}, locked=["blocks"],
        hints=["Every block must stay: change the thickness, not the number of voussoirs.",
               "Thicker stands but weighs more; the weight grows in proportion to the thickness.",
               "The continuous semicircular arch needs t/R about 0.1075 (Milankovitch); twelve voussoirs need "
               "a little less."])
    save("M2_thinnest_arch", ex, semicircular_arch(12, 5.0, 0.107 * 5.0))

    start = arch_on_columns()
    ex = make_exercise(
        start, id="M3", title="An arch on two columns, light",
        brief=("An arch balanced on two slender columns pushes them outwards until they tip over. Make the whole "
               "thing stand without going over 50 kN of blocks: the ground and the number of blocks stay. Why it "
               "matters: the thrust of an arch must be taken somewhere — by heavy piers, by a thinner arch that "
               "pushes less, or both; the lightest answer balances the two."),
        goals={"stands": True, "max_weight_kN": 50.0}, locked=["supports", "blocks"],
        hints=["Wider columns resist the push; a thinner arch pushes less.",
               "In the Make panel: columns of 0.7 m stand, but with the arch 0.4 m thick they weigh too much.",
               "Try columns 0.7 m wide under an arch 0.3 m thick — or Optimize, with the ground fixed."])
    save("M3_arch_on_columns", ex, arch_on_columns(column_width_m=0.7, thickness_m=0.3))


def precast():
    from lib.solvers.precast import apply_swap, generate_layout, run_pipeline
    flat = load_document((ROOT / "examples/programs/02_two_bedroom_flat.json").read_bytes())
    good = run_pipeline(generate_layout(flat, time_limit_s=10.0).layout, optimize=False, keep_outline=True).layout
    swapped = apply_swap(good, "hall", "bath")
    ex = make_exercise(
        swapped, id="P1", title="Every door where it is needed",
        brief=("This two-bedroom flat is laid out in precast panels, but the bath and the hall have traded places: "
               "now the hall no longer reaches every room it must serve. Change the layout (drag walls or swap "
               "rooms) so that every required connection has a shared wall wide enough for a door. The outline "
               "and the rooms stay as they are. Why it matters: a room you cannot walk into is not a room."),
        goals={"connections": True}, locked=["outline", "rooms"],
        hints=["The program graph shows the missing connection in red.",
               "The hall is the flat's corridor: it must touch both bedrooms, the bath and the living room.",
               "Swap the bath and the hall back."])
    save("P1_doors", ex, good)

    wide = replace(flat, outline_m=(10.8, 7.2))
    start = generate_layout(wide, time_limit_s=10.0).layout
    better = generate_layout(replace(flat, outline_m=(10.2, 7.2)), time_limit_s=10.0).layout
    ex = make_exercise(
        start, id="P2", title="Fewer cut panels",
        brief=("The same flat drawn 10.8 m by 7.2 m needs many cut panels: the walls' lengths are not sums of "
               "the 0.6, 0.9 and 1.2 m panels. Change the outline (and lay the flat out again) so that at most "
               "13 panels are cut, with no room more than 15 % off its share of the floor. Why it matters: a cut "
               "panel is made to order, costs more and takes longer; a plan measured in panels is cheaper to build."),
        goals={"max_cut_panels": 13, "max_area_error": 0.15}, locked=["rooms"],
        hints=["The rooms need 73 m²: keep the outline at least that big.",
               "Dimensions that are multiples of 0.3 m suit the 0.6, 0.9 and 1.2 m panels.",
               "Try 10.2 m by 7.2 m and press Generate."])
    save("P2_fewer_cuts", ex, better)

    apt = load_document((ROOT / "examples/programs/01_apartment_14_rooms.json").read_bytes())
    good = run_pipeline(generate_layout(apt, time_limit_s=10.0).layout, optimize=False, keep_outline=True)
    target = good.casting.cuts_optimized
    bad = apply_swap(good.layout, "dining", "hall")
    ex = make_exercise(
        bad, id="P3", title="A fourteen-room apartment that works and casts",
        brief=("Two rooms of this apartment are in each other's place: connections are missing, rooms are off "
               f"their areas and the walls need many cut panels. Rearrange it so that every connection is there, "
               f"no room is more than 15 % off its share, and at most {target + 1} panels are cut, keeping the "
               "outline and the rooms. Why it matters: a layout is good only when it is good in every respect at "
               "once — that is what the designer trades off."),
        goals={"connections": True, "max_area_error": 0.15, "max_cut_panels": target + 1},
        locked=["outline", "rooms"],
        hints=["Start with the connections: find the two rooms that are in the wrong place.",
               "After a swap the areas follow the rooms: drag walls to give each room its share back.",
               "Generate lays the whole program out again within the outline."])
    save("P3_apartment", ex, good.layout)


def bar(ident, x0, y0, x1, y1):
    """A straight wall from (x0, y0) to (x1, y1), m (horizontal or vertical)."""
    horizontal = abs(y1 - y0) < 1e-9
    return Component(ident, "bar", (x0 + x1) / 2, (y0 + y1) / 2, 0.0 if horizontal else 90.0,
                     (abs(x1 - x0) if horizontal else abs(y1 - y0),))


def irregular():
    small = Program(rooms=(ProgramRoom("Living", 48.0, "living", width_m=6.0, depth_m=8.0),
                           ProgramRoom("Bedroom", 24.0, "bedroom", width_m=6.0, depth_m=4.0),
                           ProgramRoom("Hall", 12.0, "hall", width_m=3.0, depth_m=4.0),
                           ProgramRoom("Bath", 12.0, "bath", width_m=3.0, depth_m=4.0)),
                    adjacency=(("Hall", "Living"), ("Hall", "Bedroom"), ("Hall", "Bath")),
                    name="A four-room flat, 12 × 8 m")
    walls = (bar("w1", 6, 0, 6, 8), bar("w2", 6, 4, 12, 4))
    start = IrregularDocument(small, ComponentSet((0.0, 0.0, 12.0, 8.0), walls, name="three walls short"))
    solution = IrregularDocument(small, ComponentSet((0.0, 0.0, 12.0, 8.0), walls + (bar("w3", 9, 0, 9, 4),),
                                                     name="four rooms"))
    ex = make_exercise(
        start, id="I1", title="One wall short",
        brief=("The walls of this 12 × 8 m flat make three rooms, but the program has four: a living room, a "
               "bedroom, a hall and a bath, and the hall must open onto each of the others. Add or move walls "
               "until every room has a space of about its area and every connection has a wall long enough for "
               "a door. Why it matters: walls make the rooms, and the rooms must be where the program needs them."),
        goals={"max_topology_error": 0, "max_area_error": 0.1}, locked=["program"],
        hints=["The bath and the hall are 12 m² each: two halves of one 6 × 4 m space.",
               "A wall from the south wall up to the bedroom divides it.", "Put a bar at x = 9 m from y = 0 to 4 m."])
    save("I1_one_wall_short", ex, solution)

    prog2 = load_document((ROOT / "examples/irregular/02_program_II.json").read_bytes())
    crosses = load_document((ROOT / "examples/irregular/06_components_crosses.json").read_bytes())
    from lib.solvers.irregular import synthesize_vector
    walls2 = synthesize_vector(prog2, crosses, seed=0, time_limit_s=10.0).components
    ex = make_exercise(
        IrregularDocument(prog2, crosses), id="I2", title="Connect the corridor",
        brief=("Program II (Hua 2016, Table 2) has seven rooms around a corridor that must reach the foyer, the "
               "bath, the bedroom, the kitchen and the living room. The crossing walls drawn here make rooms, but "
               "not in that arrangement. Move, turn and stretch the walls until every required connection has a "
               "shared wall wide enough for a door. Why it matters: the connection graph is the plan's skeleton; "
               "areas can be tuned later, a missing door cannot."),
        goals={"max_topology_error": 0}, locked=["program"],
        hints=["Count the corridor's neighbours: it needs five, so it must be long.",
               "Synthesize from walls moves the walls for you: look at what it does, then try it yourself.",
               "A region touching a room only at a corner does not connect to it."])
    save("I2_connect_the_corridor", ex, IrregularDocument(prog2, walls2))

    outline = (0.0, 0.0, 12.0, 6.0)
    good = (bar("a", 4, 0, 4, 6), bar("b", 5.5, 0, 5.5, 6), bar("c", 0, 2.5, 4, 2.5), bar("d", 0, 4.8, 4, 4.8),
            bar("e", 5.5, 3.1, 12, 3.1), bar("f", 8.8, 0, 8.8, 3.1))
    rough = (bar("a", 4, 0, 4, 6), bar("c", 0, 2.5, 4, 2.5), bar("e", 4, 4.5, 12, 4.5),
             bar("f", 10.5, 0, 10.5, 4.5))
    ex = make_exercise(
        IrregularDocument(prog2, ComponentSet(outline, rough, name="a rough start")), id="I3",
        title="Program II in a 12 × 6 m plan, to the square metre",
        brief=("Lay out program II in a 12 × 6 m rectangle with straight walls: every connection of the program, "
               "and every room within 12 % of its area. The walls drawn are a rough start with too few rooms. Why "
               "it matters: a sketch that meets the program is the start of a plan; one that meets the areas too "
               "can be built."),
        goals={"max_topology_error": 0, "max_area_error": 0.12}, locked=["program"],
        hints=["72 m² of plan for 72.7 m² of rooms: each room gets almost exactly its area.",
               "A 1.5 m wide corridor across the whole depth (6 m) is its 9 m²; the rooms open off both sides.",
               "West of the corridor: foyer 4 × 2.5 m, bedroom 4 × 2.3 m, bath 4 × 1.2 m. East: the living room "
               "along the north, kitchen and dining below it."])
    save("I3_program_II", ex, IrregularDocument(prog2, ComponentSet(outline, good, name="program II")))


if __name__ == "__main__":
    which = sys.argv[1:] or ["structure", "masonry", "precast", "irregular"]
    for name in which:
        globals()[name]()
        print("wrote the", name, "exercises")
