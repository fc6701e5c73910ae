"""Photographed sketches (issue 18 §4): the shipped hand-drawn plan photographed as a phone does
it — turned by up to 5°, a shadow across the sheet, blur, JPEG at quality 60-80, up to 12 MP —
reads as the flat scan does: every room on its sketched room (IoU >= 0.9 against the scan's
result mapped into the photograph's frame) and every required connection present.

The photographs are generated (:func:`lib.solvers.irregular.sketches.photograph`), so the map
from the scan's pixels to the photograph's is known exactly; the polygons must come back in the
photograph's own frame (metres, origin at its bottom-left pixel, y up).
"""
import numpy as np
import pytest

from lib.model import Program, load_document
from lib.solvers.irregular import decode_image, load_image, segment_image, synthesize_raster
from lib.solvers.irregular.linework import dominant_angle_deg, even_light, grey, is_line_drawing
from lib.solvers.irregular.sketches import photograph
from lib.widgets.irregular_page import EXAMPLES, IMAGES

PHOTOS = {  # angle °, megapixels, shadow, blur σ px, JPEG quality, noise σ
    "turned +5, shadow, JPEG 60": dict(angle_deg=5.0, megapixels=1.0, shadow=0.6, blur_px=1.5, jpeg_quality=60),
    "turned -5, JPEG 80": dict(angle_deg=-5.0, megapixels=0.5, shadow=0.0, blur_px=1.0, jpeg_quality=80),
    "turned +3 at scan size, shadow": dict(angle_deg=3.0, megapixels=0.21, shadow=0.55, blur_px=1.0,
                                           jpeg_quality=70),
    "12 MP, turned -4, blurred": dict(angle_deg=-4.0, megapixels=12.0, shadow=0.5, blur_px=6.0, jpeg_quality=60,
                                      noise=8.0),
}


@pytest.fixture(scope="module")
def scan():
    program = load_document((EXAMPLES / "07_program_sketch.json").read_bytes())
    rgb = load_image(IMAGES / "05_sketch.png")
    flat = synthesize_raster(segment_image(rgb, regions=12, program=program), program, seed=0)
    assert flat.status == "ok" and flat.best.topology_error == 0
    return program, rgb, flat.best


@pytest.mark.parametrize("name", list(PHOTOS))
def test_a_photographed_sketch_reads_as_the_flat_scan(scan, name):
    program, rgb, flat = scan
    photo = photograph(rgb, program.scale_m_per_px, seed=3, **PHOTOS[name])
    img = decode_image(photo.jpeg)
    assert (img.shape[1], img.shape[0]) == photo.size_px
    prog = Program.from_dict(dict(program.to_dict(), scale_m_per_px=photo.scale_m_per_px))
    seg = segment_image(img, regions=12, program=prog)
    assert seg.method == "sketch"
    res = synthesize_raster(seg, prog, seed=0)
    assert res.status == "ok"
    lay = res.best
    assert lay.topology_error == 0 and not lay.missing          # every required connection is there
    assert all(w > 0 for _, _, w in lay.doors)                   # through the door drawn for it
    got = {r.name: r.polygon for r in lay.rooms}
    for room in flat.rooms:
        want = photo.scan_to_photo_m(room.polygon, rgb.shape[0])
        iou = want.intersection(got[room.name]).area / want.union(got[room.name]).area
        assert iou >= 0.9, (room.name, iou)


def test_the_walls_direction_is_read_to_a_few_tenths_of_a_degree(scan):
    _, rgb, _ = scan
    for angle in (-5.0, -2.0, 0.0, 3.0, 5.0):
        photo = photograph(rgb, 0.025, angle_deg=angle, megapixels=0.5, seed=1)
        img = decode_image(photo.jpeg)
        # OpenCV counts a counter-clockwise turn as positive; straightening turns it back
        assert dominant_angle_deg(grey(even_light(img, 12))) == pytest.approx(-angle, abs=0.3)


def test_a_shadow_across_the_sheet_is_evened_out():
    """Paper under a shadow of 60 % comes out within 10 levels of the lit paper; a stroke stays dark."""
    rgb = np.full((200, 300, 3), 230, np.uint8)
    rgb[:, 150:] = (rgb[:, 150:] * 0.4).astype(np.uint8)        # a hard shadow over the right half
    rgb[95:105, 20:280] = (rgb[95:105, 20:280] * 0.15).astype(np.uint8)   # a stroke across both
    out = even_light(rgb, 12).astype(int)
    assert abs(out[30, 60].mean() - out[30, 240].mean()) <= 10
    assert abs(out[30, 60].mean() - 240) <= 8
    assert out[100, 60].mean() < 80 and out[100, 240].mean() < 80
    assert is_line_drawing(rgb)     # a line drawing in a shadow is still a line drawing
