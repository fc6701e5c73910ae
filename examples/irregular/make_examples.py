"""Regenerate the example pattern images in examples/images/ (300 x 200 px, 0.06 m a pixel) and
the hand-drawn plan 05_sketch.png (0.025 m a pixel) with its program 07_program_sketch.json.

Run from the repository root: ``python examples/irregular/make_examples.py``.
"""
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

from lib.solvers.irregular.sketches import sketch_image  # noqa: E402
from lib.solvers.irregular.synthetic import EXAMPLE_IMAGES, png_bytes  # noqa: E402

here = pathlib.Path(__file__).resolve().parent
out = here.parent / "images"
out.mkdir(exist_ok=True)
for name, make in EXAMPLE_IMAGES.items():
    rgb, _ = make()
    (out / name).write_bytes(png_bytes(rgb))
    print(name, rgb.shape[1], "x", rgb.shape[0])

SKETCH_SEED = 0
sk = sketch_image(SKETCH_SEED)
(out / "05_sketch.png").write_bytes(png_bytes(sk.rgb))
program = sk.program_dict("Sketched flat: five rooms drawn by hand, doors as gaps in the walls")
for room in program["rooms"]:  # targets as a designer would write them, to the half square metre
    room["area_m2"] = round(2 * room["area_m2"]) / 2
(here / "07_program_sketch.json").write_text(json.dumps(program, indent=1) + "\n")
print("05_sketch.png", sk.rgb.shape[1], "x", sk.rgb.shape[0], "at", sk.scale_m_per_px, "m a pixel;",
      "rooms", {r.name: round(r.area_m2, 2) for r in sk.rooms})
