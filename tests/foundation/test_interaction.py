"""Pure interaction geometry: transform, snap, hit testing, the drag state machine, plan edits."""
import json
import pathlib

import pytest
from hypothesis import given, strategies as st

from lib.views import plan_edits as E
from lib.views.interaction import DragMachine, Hit, ViewTransform, hit_test, resize_rect, snap
from lib.model import Building

ROOT = pathlib.Path(__file__).resolve().parents[2]


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(1, 500), st.floats(-500, 500), st.floats(-500, 500))
def test_transform_round_trip(x, y, s, tx, ty):
    t = ViewTransform(s, tx, ty)
    wx, wy = t.to_world(*t.to_screen(x, y))
    assert wx == pytest.approx(x, abs=1e-6) and wy == pytest.approx(y, abs=1e-6)


def test_y_points_north():
    t = ViewTransform(10, 0, 100)
    assert t.to_screen(0, 1)[1] < t.to_screen(0, 0)[1]


def test_fit_centres_the_box_with_margin():
    t = ViewTransform.fit((0, 0, 10, 5), 800, 600, margin_px=50)
    assert t.scale_px_per_m == pytest.approx(70.0)  # (800 - 100) / 10 limits
    assert t.to_screen(5, 2.5) == pytest.approx((400, 300))


def test_zoom_keeps_the_point_under_the_cursor():
    t = ViewTransform(20, 5, 400)
    z = t.zoomed(2.0, (123, 77))
    assert z.to_world(123, 77) == pytest.approx(t.to_world(123, 77))
    assert z.scale_px_per_m == pytest.approx(40)


def test_snap():
    assert snap(1.337) == 1.35
    assert snap(-0.024) == 0.0
    assert snap(2.26, 0.5) == 2.5
    assert snap(1.337, 0) == 1.337


def test_hit_test_prefers_sides_then_smallest_interior():
    items = [("boundary", (0, 0, 10, 8)), ("room", (0, 0, 5, 4)), ("stair", (1, 1, 2, 3))]
    assert hit_test(1.5, 2, items, 0.1) == Hit("stair")
    assert hit_test(3, 3, items, 0.1) == Hit("room")
    assert hit_test(5.05, 2, items, 0.1) == Hit("room", "east")
    assert hit_test(8, 7.96, items, 0.1) == Hit("boundary", "north")
    assert hit_test(20, 20, items, 0.1) is None


def test_resize_never_inverts():
    assert resize_rect((0, 0, 4, 4), "east", -3, 0.2) == (0, 0, 0.2, 4)
    assert resize_rect((0, 0, 4, 4), "north", 6) == (0, 0, 4, 6)


def test_drag_machine_click_and_drag():
    m = DragMachine(threshold_px=4)
    assert m.feed("down", 10, 10) == ["down"]
    assert m.feed("move", 12, 11) == []          # below the threshold: still a click
    assert m.feed("up", 12, 11) == ["click", "up"]
    m.feed("down", 10, 10)
    assert m.feed("move", 20, 10) == ["drag_start", "drag"]
    assert m.feed("move", 30, 10) == ["drag"]
    assert m.feed("up", 30, 10) == ["drag_end", "up"]
    assert m.feed("move", 31, 10) == ["hover"]
    m.feed("down", 0, 0)
    m.feed("move", 50, 0)
    assert m.feed("out", 50, 0) == ["drag_end", "up"]  # leaving the canvas ends the drag


def house() -> Building:
    return Building.from_json((ROOT / "examples/buildings/01_house_one_storey.json").read_text())


def test_move_and_resize_edits():
    b = house()
    moved = E.move_element(b, 0, "R3", 1.02, -0.01, 0.05)
    assert moved.find("R3")[2].rect == (1.0, 5.0, 5.0, 9.0)
    assert b.find("R3")[2].rect == (0.0, 5.0, 4.0, 9.0)  # input untouched
    resized = E.resize_element(b, 0, "R3", "east", 4.62, 0.05)
    assert resized.find("R3")[2].rect == (0.0, 5.0, 4.6, 9.0)


def test_opening_slides_along_its_wall_and_stays_on_it():
    b = house()
    d = E.move_element(b, 0, "D1", 100.0, 3.0, 0.05).find("D1")[2]
    assert d.offset_m == pytest.approx(12.0 - d.width_m)  # clamped at the wall's end


def test_add_opening_on_nearest_envelope_wall():
    b = house()
    b2, ident = E.add_opening_at(b, 0, "door", 6.0, 0.05, 0.2, 0.05)
    op = b2.find(ident)[2]
    assert (op.host, op.side, op.kind) == ("boundary", "south", "door")
    assert op.offset_m == pytest.approx(6.0 - 0.45, abs=0.05)
    b2.validated()
    with pytest.raises(ValueError, match="wall"):
        E.add_opening_at(b, 0, "window", 6.0, 4.0, 0.2, 0.05)


def test_add_and_remove_level_keeps_the_envelope():
    b = house()
    b2, i = E.add_level(b, 0)
    assert i == 1 and b2.levels[1].boundary == b.levels[0].boundary
    assert [p.rect for p in b2.levels[1].projections] == [p.rect for p in b.levels[0].projections]
    b2.validated()  # fresh ids
    assert len(E.remove_level(b2, 1).levels) == 1
    with pytest.raises(ValueError):
        E.remove_level(b, 0)
