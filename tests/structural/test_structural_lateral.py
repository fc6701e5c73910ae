"""A Structure plan as masonry in the Structure tab (issue 17 §1–2): what Send to Masonry makes,
the tilting table four ways, and the walls named by the side they face."""
import json
import math
import pathlib
import subprocess
import sys
import threading
import time

import pytest

from lib.model import Building, Level, Opening, Projection, Room
from lib.solvers.masonry import analyze
from lib.views import plan_lateral as L
from lib.widgets.page import FakeApp
from lib.widgets.plan_editor import PlanEditor
from lib.widgets.structural_page import StructurePage

ROOT = pathlib.Path(__file__).resolve().parents[2]
T, H = 0.25, 3.0


def example(stem):
    return Building.from_json((ROOT / "examples" / "buildings" / f"{stem}.json").read_text())


def box(levels=1, openings=()):
    return Building(name="Box", levels=tuple(Level(f"L{k}", H, (0.0, 0.0, 8.0, 5.0),
                                                   openings=tuple(openings) if k == 0 else ())
                                             for k in range(levels)))


def test_made_blocks_count_the_walls_volume_less_the_openings():
    door = Opening("d1", "door", "boundary", "south", 2.0, 1.0, 2.1)
    window = Opening("w1", "window", "boundary", "north", 3.0, 1.5, 1.2, sill_m=0.9)
    made = L.make_assembly(box(openings=(door, window)), "L0")
    # 2 × (8 + 5) m of centre line, 0.25 m thick, 3 m high, less the door and the window
    expected = 2 * (8 + 5) * T * H - (1.0 * 2.1 + 1.5 * 1.2) * T
    assert made.volume_m3 == pytest.approx(expected, abs=1e-9)
    assert made.n_openings == 2
    assert made.n_blocks == sum(not b.support for b in made.assembly.blocks)
    assert made.sentence() == f"L0: {made.n_blocks} blocks, 2 openings, {expected:.1f} m³"
    assert made.assembly.name == f"Box, L0 ({made.n_blocks} blocks, 2 openings, {expected:.1f} m³)"
    r = analyze(made.assembly)               # the Masonry tool's own volumes agree, and it stands
    assert sum(x.volume_m3 for x in r.blocks if not x.support) == pytest.approx(expected, abs=1e-9)
    assert r.feasible


def test_the_whole_building_stands_on_its_slabs():
    b = example("02_house_two_storey")
    made = L.make_assembly(b, L.WHOLE)
    slabs = [x for x in made.assembly.blocks if "_slab" in x.id]
    assert len(slabs) == len(b.levels)
    assert made.n_openings == sum(len(lv.openings) for lv in b.levels)
    one = [L.make_assembly(b, lv.id) for lv in b.levels]
    slab_m3 = sum(L.block_volume_m3(x) for x in slabs)
    # every storey's walls and the slabs between them, nothing counted twice
    assert made.volume_m3 == pytest.approx(sum(m.volume_m3 for m in one) + slab_m3, rel=1e-9)
    assert analyze(made.assembly).feasible


def test_a_level_that_is_not_there_is_a_plain_error():
    with pytest.raises(ValueError, match="no level 'L7'"):
        L.make_assembly(box(), "L7")


def test_walls_are_named_by_the_side_they_face():
    rooms = (Room("a", (0.0, 0.0, 3.0, 5.0)), Room("b", (3.0, 0.0, 8.0, 5.0)))
    b = Building(levels=(Level("L0", H, (0.0, 0.0, 8.0, 5.0), rooms=rooms),))
    made = L.make_assembly(b, "L0")
    walls = L.block_walls(b, made.assembly)
    by_side = {}
    for bid, (lid, side) in walls.items():
        assert lid == "L0"
        blk = made.assembly.block(bid)
        xs, ys, _ = zip(*blk.vertices)
        by_side.setdefault(side, []).append(((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2))
    assert set(by_side) == {"south", "north", "west", "east", "inner"}
    assert all(abs(y - 0.0) < 1e-9 for _, y in by_side["south"])
    assert all(abs(y - 5.0) < 1e-9 for _, y in by_side["north"])
    assert all(abs(x - 0.0) < 1e-9 for x, _ in by_side["west"])
    assert all(abs(x - 8.0) < 1e-9 for x, _ in by_side["east"])
    assert all(abs(x - 3.0) < 1e-9 for x, _ in by_side["inner"])     # the wall between a and b


def test_a_lean_names_the_wall_of_the_first_blocks_listed():
    b = box(levels=2)
    made = L.make_assembly(b, L.WHOLE)
    south = next(bid for bid, (lid, s) in L.block_walls(b, made.assembly).items() if lid == "L1" and s == "south")
    west = next(bid for bid, (lid, s) in L.block_walls(b, made.assembly).items() if lid == "L0" and s == "west")
    r = {"critical_tilt_deg": 8.1, "critical_acceleration_g": math.tan(math.radians(8.1)), "mode": "toppling",
         "blocks": [south, "L1_slab"]}
    assert L.lean_sentence(b, made.assembly, "−y", r) == \
        "leans 8.1° toward −y (south; 0.14 g) before the L1 south wall and the L1 slab topple"
    r = dict(r, blocks=[west], mode="sliding")
    assert L.lean_sentence(b, made.assembly, "−x", r) == \
        "leans 8.1° toward −x (west; 0.14 g) before the L0 west wall slides"
    one = L.make_assembly(b, "L1")         # one storey: no level in the words
    r = dict(r, blocks=[x.id for x in one.assembly.blocks if x.id.endswith("pier1")], mode="toppling")
    assert L.lean_sentence(b, one.assembly, "−y", r) == "leans 8.1° toward −y (south; 0.14 g) before the south wall topples"


def test_a_symmetric_box_leans_alike_toward_opposite_sides():
    lat = L.lateral_tilts(box(), "L0", 0.05)
    assert lat.status == "done" and [x[0] for x in lat.leans] == ["+x", "+y", "−x", "−y"]
    deg = {label: r["critical_tilt_deg"] for label, r, _ in lat.leans}
    assert deg["+x"] == pytest.approx(deg["−x"], abs=0.05) and deg["+y"] == pytest.approx(deg["−y"], abs=0.05)
    # no unbonded block on a friction joint stands past atan(μ), whatever it leans on
    for d in deg.values():
        assert 0 < d <= math.degrees(math.atan(0.7)) + 0.05


def test_the_one_storey_house_leans_as_the_tilt_command_says(tmp_path):
    """The four angles of the Structure tab's tilting table are those of ``python -m
    lib.solvers.masonry tilt`` run on the assembly Send to Masonry makes (its JSON)."""
    b = example("01_house_one_storey")
    tol = 0.25          # the bisection's tolerance: the same for both, so both take the same steps
    lat = L.lateral_tilts(b, "L0", tol)
    assert lat.status == "done"
    path = tmp_path / "house.json"
    path.write_text(L.make_assembly(b, "L0").assembly.to_json())
    for label, r, sentence in lat.leans:
        azimuth = dict(L.DIRECTIONS)[label]
        out = subprocess.run([sys.executable, "-m", "lib.solvers.masonry", "tilt", str(path), "--azimuth",
                              str(azimuth), "--tolerance", str(tol)], capture_output=True, text=True, check=True,
                             cwd=ROOT)
        direct = json.loads(out.stdout)
        deg = r["critical_tilt_deg"]
        assert math.isfinite(deg) and 0 < deg <= math.degrees(math.atan(0.7)) + tol
        assert deg == pytest.approx(direct["critical_tilt_deg"], abs=tol)
        assert r["mode"] == direct["mode"]
        assert sentence.startswith(f"leans {deg:.1f}° toward {label}")


def test_cancel_keeps_the_directions_done():
    ev = threading.Event()
    seen = []

    def progress(fraction, message):
        seen.append(message)
        if "toward +y" in message:
            ev.set()           # Cancel pressed while the second direction runs

    lat = L.lateral_tilts(box(), "L0", 0.05, progress=progress, cancel=ev)
    assert lat.status == "cancelled" and [x[0] for x in lat.leans] == ["+x"]


# ---- in the Structure tab -----------------------------------------------------------------------
def make_page(building):
    app = FakeApp()
    page = StructurePage(app, building)
    return app, page, page


def test_send_to_masonry_sends_the_chosen_blocks_and_says_what_was_made():
    b = example("02_house_two_storey")
    app, editor, page = make_page(b)
    assert not page.built("send_button")           # the panel is built when first shown
    page.panel_picker.value = "masonry"
    assert [v for _, v in page.send_choice.options] == ["all", "L0", "L1"]
    page.send_choice.value = "L0"
    assert editor.state.view.send_choice == "L0"
    page.send_button.click()
    made = L.make_assembly(b, "L0")
    assert len(app.sent) == 1 and app.sent[0] == made.assembly
    assert app.page_messages(page)[-1] == ("info", f"Sent to Masonry: {made.sentence()}; the Masonry tab analyses them")
    page.send_choice.value = "all"
    page.send_button.click()
    assert len(app.sent[-1].blocks) == len(L.make_assembly(b, L.WHOLE).assembly.blocks)
    assert editor.building is b or editor.building == b           # nothing in the plan changed


def test_a_plan_the_conversion_cannot_take_is_refused_in_plain_words():
    """A projection over the boundary's corner leaves an L of slab outside it, which is not one block:
    the whole building cannot be sent (its ground floor alone can)."""
    b = Building(levels=(Level("L0", H, (0.0, 0.0, 10.0, 8.0), projections=(Projection("P1", (8.0, 6.0, 12.0, 10.0)),)),))
    app, editor, page = make_page(b)
    before = editor.building
    page.panel_picker.value = "masonry"
    assert page.send_choice.value == "all"
    page.send_button.click()
    level, text = app.page_messages(page)[-1]
    assert level == "error" and "projection 'P1' overlaps the boundary in an L" in text
    assert "Traceback" not in text and "unchanged" in text
    assert app.sent == [] and editor.building is before
    page.send_choice.value = "L0"
    page.send_button.click()
    assert len(app.sent) == 1 and app.page_messages(page)[-1][0] == "info"


def test_the_tilting_table_runs_in_the_background_and_an_edit_drops_it():
    b = box()
    app, editor, page = make_page(b)
    page.panel_picker.value = "masonry"
    page.tilt_button.click()
    app.wait(180)
    lat = editor.state.result.lateral
    assert lat is not None and lat.status == "done" and len(lat.leans) == 4
    direct = L.lateral_tilts(b, "all", 0.05)
    assert [x[1]["critical_tilt_deg"] for x in lat.leans] == [x[1]["critical_tilt_deg"] for x in direct.leans]
    html = page.lateral_html.value
    assert html.count("archistat-lean-deg") == 4 and "(south)" in html
    least = lat.least()
    assert app.page_messages(page)[-1][1].startswith(f"Tilting table of {lat.made.what}: it {least[2]}")
    editor.apply(b.with_element(0, "rooms", Room("R", (0.0, 0.0, 4.0, 5.0))), "Add room R")
    assert editor.state.result.lateral is None
    assert app.page_messages(page)[-2:] == [("info", "Add room R; the tilting table of the plan before this change was discarded"), ("changed", "Structure")]


def test_cancel_in_the_tab_shows_the_directions_done():
    b = box()
    app, editor, page = make_page(b)
    page.panel_picker.value = "masonry"
    runner = app.runner_for(page)
    page.tilt_button.click()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and "toward +y" not in runner.label.value:
        time.sleep(0.02)
    runner.cancel()                                # Cancel pressed during the second direction
    app.wait(60)
    lat = editor.state.result.lateral
    assert lat.status == "cancelled" and [x[0] for x in lat.leans] == ["+x"]
    assert "Cancelled: 1 of 4 directions done" in page.lateral_html.value
    assert "Cancel was pressed" in app.page_messages(page)[-1][1] and \
        "cancelled after 1 of 4 directions" in app.page_messages(page)[-1][1]
