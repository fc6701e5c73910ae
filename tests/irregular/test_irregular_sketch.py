"""Hand-drawn floor plans: strokes are walls, door gaps are closed and stay doors, text and
specks are ignored, the outer paper is removed (generated sketches with known rooms)."""
import numpy as np
import pytest
from scipy import ndimage

from lib.model import Program
from lib.solvers.irregular import WALL, segment_image, synthesize_raster
from lib.solvers.irregular.linework import is_line_drawing
from lib.solvers.irregular.sketches import sketch_image
from lib.solvers.irregular.synthetic import EXAMPLE_IMAGES, tiles_image

SEEDS = [0, 1, 2]


def room_at(sketch, polygon):
    """The sketched room whose cell holds the polygon's inner point."""
    p = polygon.representative_point()
    hits = [r for r in sketch.rooms if r.cell_m[0] < p.x < r.cell_m[2] and r.cell_m[1] < p.y < r.cell_m[3]]
    return hits[0] if len(hits) == 1 else None


@pytest.fixture(scope="module", params=SEEDS)
def sketch(request):
    return sketch_image(request.param)


@pytest.mark.parametrize("method", ["srm", "graph"])
def test_every_sketched_room_is_one_region_with_its_area(sketch, method):
    prog = Program.from_dict(sketch.program_dict())
    seg = segment_image(np.array(sketch.rgb), regions=12, program=prog, method=method)
    assert seg.method == "sketch" and any("hand-drawn" in n for n in seg.notes)
    assert len(seg.regions) == len(sketch.rooms) == 5
    found = {}
    for reg in seg.regions:
        room = room_at(sketch, reg.polygon)
        assert room is not None and room.name not in found
        found[room.name] = reg
        assert reg.area_m2 == pytest.approx(room.area_m2, rel=0.04)
        assert reg.polygon.area == pytest.approx(room.area_m2, rel=0.04)
    # strokes are walls, never rooms: no region pixel lies on a drawn wall stroke (its
    # anti-aliased rim aside), a few of the outer walls' outer rim go with the outside (-1)
    core = ndimage.binary_erosion(sketch.walls)
    assert (seg.labels[core] < 0).all()
    assert (seg.labels[core] == WALL).mean() > 0.99


def test_door_gaps_are_doors_between_the_rooms_on_both_sides(sketch):
    prog = Program.from_dict(sketch.program_dict())
    seg = segment_image(np.array(sketch.rgb), regions=12, program=prog)
    name = {reg.index: room_at(sketch, reg.polygon).name for reg in seg.regions}
    name[-1] = ""
    got = sorted(tuple(sorted(name[r] for r in d.regions)) for d in seg.doors)
    want = sorted(tuple(sorted(d.rooms)) for d in sketch.doors)
    assert got == want
    for d in seg.doors:
        true = next(t for t in sketch.doors if sorted(t.rooms) == sorted(name[r] for r in d.regions))
        assert np.hypot(d.centre_m[0] - true.centre_m[0], d.centre_m[1] - true.centre_m[1]) < 0.3
        assert d.width_m == pytest.approx(true.width_m, abs=0.15)


def test_synthesis_puts_each_room_on_its_sketched_room_through_the_doors(sketch):
    prog = Program.from_dict(sketch.program_dict())
    seg = segment_image(np.array(sketch.rgb), regions=12, program=prog)
    res = synthesize_raster(seg, prog, seed=0)
    assert res.status == "ok"
    lay = res.best
    assert lay.topology_error == 0 and not lay.missing
    for r in lay.rooms:
        room = room_at(sketch, r.polygon)
        assert room is not None and room.name == r.name and r.part is None
        assert r.area_m2 == pytest.approx(room.area_m2, rel=0.04)
    # every required connection is realised through a drawn door gap, a door wide
    assert len(lay.doors) == len(prog.adjacency)
    for a, b, width in lay.doors:
        assert width == pytest.approx(1.0, abs=0.15), (a, b)
    for a, b, length in lay.contacts:
        assert length >= prog.door_m[0]


def test_gaps_wider_than_a_door_and_slack_stay_open():
    """Gaps up to Program.door_m[0] + 0.3 m are closed: 1.6 m gaps stay open with 0.9 m doors
    (rooms run together), and are closed when the program's doors are 1.4 m wide."""
    sk = sketch_image(0, door_m=1.6)
    narrow = Program.from_dict({**sk.program_dict(), "door_m": [0.9, 2.1]})
    wide = Program.from_dict({**sk.program_dict(), "door_m": [1.4, 2.1]})
    open_ = segment_image(np.array(sk.rgb), regions=12, program=narrow)
    closed = segment_image(np.array(sk.rgb), regions=12, program=wide)
    assert len(open_.regions) < 5
    assert any("left open" in n and "1.6 m" in n for n in open_.notes)
    assert len(closed.regions) == 5 and len(closed.doors) == 5
    assert not any("left open" in n for n in closed.notes)


def test_the_scale_comes_from_the_program():
    """10 % more metres a pixel: areas 21 % larger, doors 10 % wider (still closed: 1.1 m)."""
    sk = sketch_image(1)
    base = Program.from_dict(sk.program_dict())
    larger = Program.from_dict({**sk.program_dict(), "scale_m_per_px": 1.1 * sk.scale_m_per_px})
    a = segment_image(np.array(sk.rgb), regions=12, program=base)
    b = segment_image(np.array(sk.rgb), regions=12, program=larger)
    assert len(a.regions) == len(b.regions) == 5
    # (the stroke and text sizes in pixels follow the scale, so a pixel or two may change hands)
    assert sorted(r.area_m2 * 1.21 for r in a.regions) == pytest.approx(sorted(r.area_m2 for r in b.regions),
                                                                        rel=0.01)
    assert sorted(d.width_m * 1.1 for d in a.doors) == pytest.approx(sorted(d.width_m for d in b.doors), abs=0.06)


def test_text_and_specks_are_not_walls():
    """The label sits inside the Living room: its pixels go to that room, not to a wall."""
    with_label = sketch_image(2)
    without = sketch_image(2, label="")
    a = segment_image(np.array(with_label.rgb), regions=12, scale_m_per_px=with_label.scale_m_per_px)
    b = segment_image(np.array(without.rgb), regions=12, scale_m_per_px=without.scale_m_per_px)
    la = {room_at(with_label, r.polygon).name: r.area_m2 for r in a.regions}
    lb = {room_at(without, r.polygon).name: r.area_m2 for r in b.regions}
    assert la.keys() == lb.keys() and la["Living"] == pytest.approx(lb["Living"], rel=0.01)


def test_colour_images_are_not_read_as_sketches():
    assert not any(is_line_drawing(make()[0]) for make in EXAMPLE_IMAGES.values())
    assert not is_line_drawing(tiles_image()[0])
    assert all(is_line_drawing(sketch_image(s).rgb) for s in SEEDS)


def test_a_blank_page_gives_no_rooms_and_a_plain_message():
    page = np.full((200, 300, 3), 240, np.uint8)
    seg = segment_image(page, regions=10, scale_m_per_px=0.05, method="sketch")
    assert seg.regions == ()
    prog = Program.from_dict({"schema": 1, "type": "program", "rooms": [{"name": "A", "area_m2": 9}]})
    with pytest.raises(ValueError, match="no regions"):
        synthesize_raster(seg, prog)


def test_the_example_sketch_is_the_generated_one_and_its_program_fits():
    """examples/images/05_sketch.png is sketch_image(0); with examples/irregular/07_program_sketch.json
    every room lands on its sketched room and every connection goes through a drawn door."""
    import pathlib

    from lib.solvers.irregular import load_image
    root = pathlib.Path(__file__).resolve().parents[2]
    rgb = load_image(root / "examples" / "images" / "05_sketch.png")
    sk = sketch_image(0)
    assert np.array_equal(rgb, sk.rgb)
    prog = Program.from_json((root / "examples" / "irregular" / "07_program_sketch.json").read_text())
    assert prog.scale_m_per_px == sk.scale_m_per_px
    res = synthesize_raster(segment_image(rgb, regions=12, program=prog), prog, seed=0)
    assert res.status == "ok"
    assert {r.name: room_at(sk, r.polygon).name for r in res.best.rooms} == {r.name: r.name for r in res.best.rooms}
    assert all(w > 0.8 for _, _, w in res.best.doors)


def _shadowed(rgb):
    h, w = rgb.shape[:2]
    shade = 0.55 + 0.45 * (np.arange(w) / w)  # light falling off to the left, as on a photographed page
    return np.clip(rgb.astype(np.float64) * shade[None, :, None], 0, 255).astype(np.uint8)


def _jpeg(rgb, quality=50):
    import cv2

    from lib.solvers.irregular import decode_image
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, quality])
    return decode_image(buf.tobytes())


@pytest.mark.parametrize("case", ["shadow", "jpeg 50", "wobbly and grainy", "coarse scan", "thick pen", "thin pen"])
def test_sketches_as_users_bring_them(case):
    """Photographed or scanned sketches: uneven light, JPEG artefacts, shakier strokes and more
    grain, a coarser scan (0.04 m a pixel, 3 px strokes), a thick or a thin pen."""
    make = {"shadow": lambda: sketch_image(3), "jpeg 50": lambda: sketch_image(4),
            "wobbly and grainy": lambda: sketch_image(5, wobble_px=4.0, noise=14.0),
            "coarse scan": lambda: sketch_image(6, scale_m_per_px=0.04, stroke_px=3),
            "thick pen": lambda: sketch_image(7, stroke_px=8), "thin pen": lambda: sketch_image(8, stroke_px=3)}
    sk = make[case]()
    rgb = np.array(sk.rgb)
    rgb = _shadowed(rgb) if case == "shadow" else _jpeg(rgb) if case == "jpeg 50" else rgb
    seg = segment_image(rgb, regions=12, program=Program.from_dict(sk.program_dict()))
    assert seg.method == "sketch" and len(seg.regions) == 5 and len(seg.doors) == 5
    for reg in seg.regions:
        room = room_at(sk, reg.polygon)
        assert room is not None
        assert reg.area_m2 == pytest.approx(room.area_m2, rel=0.05)
