"""Regenerate the example pattern images in examples/images/ (300 x 200 px, 0.06 m a pixel).

Run from the repository root: ``python examples/irregular/make_examples.py``.
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

from lib.solvers.irregular.synthetic import EXAMPLE_IMAGES, png_bytes  # noqa: E402

out = pathlib.Path(__file__).resolve().parents[1] / "images"
out.mkdir(exist_ok=True)
for name, make in EXAMPLE_IMAGES.items():
    rgb, _ = make()
    (out / name).write_bytes(png_bytes(rgb))
    print(name, rgb.shape[1], "x", rgb.shape[0])
