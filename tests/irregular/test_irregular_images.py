"""Upload safety: bad bytes are refused before decoding (FACTS.md, OpenCV section)."""
import struct
import tracemalloc
import zlib

import numpy as np
import pytest

from lib.solvers.irregular import ImageError, decode_image
from lib.solvers.irregular.synthetic import png_bytes


def _png_claiming(width: int, height: int) -> bytes:
    """A tiny valid PNG whose IHDR is patched to claim width x height (CRC fixed up)."""
    data = bytearray(png_bytes(np.zeros((4, 4, 3), np.uint8)))
    ihdr = data[12:29]  # type + 13 bytes of header
    ihdr[4:12] = struct.pack(">II", width, height)
    data[12:29] = ihdr
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(ihdr)) & 0xFFFFFFFF)
    return bytes(data)


def test_png_round_trip_keeps_pixels():
    rgb = np.random.default_rng(0).integers(0, 256, size=(7, 9, 3), dtype=np.uint8)
    out = decode_image(png_bytes(rgb))
    assert out.shape == (7, 9, 3)
    assert np.array_equal(out, rgb)  # RGB order, not OpenCV's BGR


def test_jpeg_is_accepted():
    import cv2
    ok, buf = cv2.imencode(".jpg", np.full((16, 24, 3), 128, np.uint8))
    assert ok
    assert decode_image(buf.tobytes()).shape == (16, 24, 3)


@pytest.mark.parametrize("data, words", [
    (b"", "empty"),
    (b"GIF89a" + b"\0" * 40, "not a PNG or JPEG"),
    (b"hello, this is text", "not a PNG or JPEG"),
    (png_bytes(np.zeros((40, 40, 3), np.uint8))[:60], "truncated"),
])
def test_bad_bytes_get_a_plain_sentence(data, words):
    with pytest.raises(ImageError, match=words):
        decode_image(data)


def test_decompression_bomb_is_refused_from_the_header():
    bomb = _png_claiming(20000, 20000)
    tracemalloc.start()
    try:
        with pytest.raises(ImageError, match="20000 x 20000"):
            decode_image(bomb)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 50 * 2**20  # bytes: nothing was decoded


def test_oversized_file_is_refused_by_its_length():
    with pytest.raises(ImageError, match="MB"):
        decode_image(b"\x89PNG\r\n\x1a\n" + b"\0" * 100, max_bytes=50)


def test_cv2_pixel_limit_is_set_before_cv2_loads():
    import os
    import subprocess
    import sys
    code = ("import lib.solvers.irregular as m, os, sys; "
            "print(os.environ['OPENCV_IO_MAX_IMAGE_PIXELS'], 'cv2' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))),
                         env={k: v for k, v in os.environ.items() if k != "OPENCV_IO_MAX_IMAGE_PIXELS"})
    limit, loaded = out.stdout.split()
    assert int(limit) == 4096 * 4096
    assert loaded == "False"  # importing the package does not load cv2 before the limit is set


def test_jpeg_bomb_is_refused_from_the_header():
    import cv2
    ok, buf = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    data = bytearray(buf.tobytes())
    sof = data.find(b"\xff\xc0")
    data[sof + 5:sof + 9] = struct.pack(">HH", 30000, 30000)  # height, width in the SOF0 segment
    with pytest.raises(ImageError, match="claims"):
        decode_image(bytes(data))


@pytest.mark.parametrize("shape", [(10, 12), (10, 12, 4)])
def test_grey_and_rgba_pngs_become_rgb(shape):
    import cv2
    arr = np.full(shape, 200, np.uint8)
    ok, buf = cv2.imencode(".png", arr)
    out = decode_image(buf.tobytes())
    assert out.shape == (10, 12, 3) and out.dtype == np.uint8
