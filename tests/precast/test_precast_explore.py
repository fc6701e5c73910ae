"""Interactions (§5.1) and the command line."""
import json

import pytest

from lib.solvers.precast import apply_swap, apply_wall_move, find_segment, move_wall, swap_rooms, wall_segments
from lib.solvers.precast.layout import Grid
from lib.model.layout import NO_ROOM


def _admissible(layout, w, d):
    try:
        apply_wall_move(layout, w, d)
        return True
    except ValueError:
        return False


def _inner(layout, storey=0):
    return [w for w in wall_segments(layout, storey) if not w.is_exterior]


def test_wall_move_changes_the_two_areas_by_the_swept_area(generated):
    lay = generated["01_apartment_14_rooms"].layout
    moved_any = 0
    for w in _inner(lay):
        for d in (0.3, -0.3):
            try:
                new = apply_wall_move(lay, w, d)
            except ValueError:
                continue
            moved_any += 1
            swept = abs(d) * w.length_m
            gain, lose = (w.left, w.right) if d > 0 else (w.right, w.left)
            assert new.rooms[gain].area_m2 == pytest.approx(lay.rooms[gain].area_m2 + swept, abs=1e-9)
            assert new.rooms[lose].area_m2 == pytest.approx(lay.rooms[lose].area_m2 - swept, abs=1e-9)
            assert new.rooms[gain].target_m2 == pytest.approx(lay.rooms[gain].target_m2 + swept, abs=1e-9)
            others = [i for i in range(len(lay.rooms)) if i not in (gain, lose)]
            assert all(new.rooms[i].parts == lay.rooms[i].parts for i in others)
            g = Grid.of(new, 0)
            assert not g.overlap and (g.labels != NO_ROOM).all()
    assert moved_any >= 10


def test_wall_move_below_minimum_is_refused(generated):
    lay = generated["02_two_bedroom_flat"].layout
    w = _inner(lay)[0]
    with pytest.raises(ValueError, match="below the minimum|cross into other rooms"):
        apply_wall_move(lay, w, 50.0)
    # 1 m (the least extent of a 10 m outline) is the limit: the shrinking room keeps at least 1 m
    room = lay.rooms[w.right]
    depth = (room.rect[3] - w.y0) if w.is_horizontal else (room.rect[2] - w.x0)
    with pytest.raises(ValueError):
        apply_wall_move(lay, w, depth - 0.5)


def test_outer_wall_cannot_move(generated):
    lay = generated["02_two_bedroom_flat"].layout
    outer = [w for w in wall_segments(lay, 0) if w.is_exterior][0]
    with pytest.raises(ValueError, match="outline"):
        apply_wall_move(lay, outer, 0.2)


def test_move_wall_pipeline_keeps_the_move(generated):
    lay = generated["02_two_bedroom_flat"].layout

    def admissible(w):
        try:
            apply_wall_move(lay, w, 0.6)
            return True
        except ValueError:
            return False

    w = max((w for w in _inner(lay) if admissible(w)), key=lambda w: w.length_m)
    x, y = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
    res = move_wall(lay, 0, x, y, 0.6)
    assert res.status == "ok"
    g = Grid.of(res.layout, 0)
    assert not g.overlap and (g.labels != NO_ROOM).all()
    # the gaining room's target grew by the swept area, and the pipeline honoured most of it
    gain = lay.rooms[w.left]
    assert res.layout.room(gain.name).target_m2 == pytest.approx(gain.target_m2 + 0.6 * w.length_m)


def test_swap_keeps_target_areas(generated):
    lay = generated["01_apartment_14_rooms"].layout
    a, b = lay.room("bedroom2"), lay.room("bedroom3")
    new = apply_swap(lay, "bedroom2", "bedroom3")
    assert new.room("bedroom2").parts == b.parts and new.room("bedroom3").parts == a.parts
    assert new.room("bedroom2").target_m2 == a.target_m2 and new.room("bedroom3").target_m2 == b.target_m2
    res = swap_rooms(lay, "bedroom2", "bedroom3")
    assert res.layout.room("bedroom2").target_m2 == a.target_m2
    for pair, route in zip(res.missing_adjacencies, res.routes):
        assert route[0] == pair[0] and route[-1] == pair[1]


def test_swap_refusals(generated):
    house = generated["03_two_storey_house"].layout
    with pytest.raises(ValueError, match="different storeys"):
        apply_swap(house, "living", "master")
    with pytest.raises(ValueError, match="stair"):
        apply_swap(house, "stair0", "living")
    with pytest.raises(ValueError, match="no room named"):
        apply_swap(house, "living", "ghost")


def test_stair_walls_cannot_move_on_several_storeys(generated):
    house = generated["03_two_storey_house"].layout
    stair = house.index("stair0")
    w = next(w for w in wall_segments(house, 0) if not w.is_exterior and stair in (w.left, w.right))
    with pytest.raises(ValueError, match="stair"):
        apply_wall_move(house, w, 0.2)


def test_find_segment_refuses_far_points(generated):
    with pytest.raises(ValueError, match="no inner wall"):
        find_segment(generated["02_two_bedroom_flat"].layout, 0, -5.0, -5.0)


def test_cli_layout_contract(run_cli, tmp_path):
    out = run_cli("layout", "examples/programs/02_two_bedroom_flat.json")
    for key in ("rooms", "walls", "missing_adjacencies", "cuts_direct", "cuts_optimized", "panels", "seconds"):
        assert key in out
    assert {"name", "storey", "rect"} <= set(out["rooms"][0])
    assert {"x0", "y0", "x1", "y1", "storey"} == set(out["walls"][0])
    assert out["cuts_optimized"] <= out["cuts_direct"]
    path = tmp_path / "layout.json"
    path.write_text(json.dumps(out))
    swapped = run_cli("swap", path, "bedroom1", "bedroom2")
    assert {r["name"] for r in swapped["rooms"]} == {r["name"] for r in out["rooms"]}
    from lib.model.layout import Layout
    lay = Layout.from_dict(out)
    w = next(w for w in _inner(lay) if _admissible(lay, w, 0.3))
    moved = run_cli("move-wall", path, "--storey", "0", "--at", f"{(w.x0 + w.x1) / 2},{(w.y0 + w.y1) / 2}",
                    "--offset", "0.3")
    gain = lay.rooms[w.left].name
    target = next(r["target_m2"] for r in moved["rooms"] if r["name"] == gain)
    assert target == pytest.approx(lay.rooms[w.left].target_m2 + 0.3 * w.length_m, abs=1e-5)
    building = run_cli("building", path)
    assert building["type"] == "building"


@pytest.mark.parametrize("args, message", [
    (("layout", "missing.json"), "cannot read missing.json"),
    (("fill", "--length", "abc", "--panels", "0.6"), "comma-separated numbers"),
    (("fill", "--length", "3", "--panels", "0,-1"), "positive panel widths"),
    (("swap", "examples/programs/01_apartment_14_rooms.json", "a", "b"), "layout must carry its program"),
    ((), "expected a verb"),
])
def test_cli_bad_input_exits_2_with_one_line(run_cli, args, message):
    proc = run_cli(*args, expect=2)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr


def test_cli_bad_program(run_cli, tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"schema": 1, "type": "program", "outline_m": [5, 5], "rooms": [{"name": "a", "area_m2": 20},'
                 '{"name": "b", "area_m2": 20}], "adjacency": [["a", "b"]]}')
    proc = run_cli("layout", p, expect=2)
    assert "need 40 m² but the outline 5 × 5 m holds 25 m²" in proc.stderr


def test_a_session_of_random_edits_keeps_the_plan_sound(generated):
    """Moves and swaps drawn from a seed: after each, the storeys tile the outline, the stairs
    stay aligned, and casting does not add cuts; refused edits leave the layout unchanged."""
    import numpy as np
    rng = np.random.default_rng(7)
    res = generated["03_two_storey_house"]
    done = 0
    for _ in range(8):
        lay = res.layout
        s = int(rng.integers(lay.program.storeys))
        try:
            if rng.random() < 0.6:
                walls = _inner(lay, s)
                w = walls[int(rng.integers(len(walls)))]
                res = move_wall(lay, s, (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2, float(rng.choice([-0.6, 0.4])))
            else:
                idx = [i for i in lay.storey_rooms(s) if lay.rooms[i].kind != "stair"]
                i, j = rng.choice(idx, 2, replace=False)
                res = swap_rooms(lay, lay.rooms[i].name, lay.rooms[j].name)
            done += 1
        except ValueError:
            assert res.layout is lay
        for st in range(lay.program.storeys):
            g = Grid.of(res.layout, st)
            assert not g.overlap and (g.labels != NO_ROOM).all()
        stairs = [r.rect for r in res.layout.rooms if r.kind == "stair"]
        assert all(st == pytest.approx(stairs[0], abs=1e-9) for st in stairs)
        assert res.casting.cuts_optimized <= res.casting.cuts_direct
    assert done >= 4


def test_lost_connections_get_doors_along_their_route(generated):
    res = swap_rooms(generated["01_apartment_14_rooms"].layout, "master", "living")
    doors = {frozenset(op.rooms) for op in res.casting.openings_optimized if op.kind == "door"}
    routed = [r for r in res.routes if len(r) > 2]
    assert routed, "the swap should lose a connection that a neighbouring room restores"
    for route in routed:
        for a, b in zip(route, route[1:]):
            assert frozenset((a, b)) in doors
