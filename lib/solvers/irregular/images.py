"""Safe reading of uploaded raster images (PNG or JPEG) for the raster pipeline.

An upload is untrusted: Voila passes the browser's bytes straight to the kernel. The checks
run cheapest first, so a hostile file is refused before any pixel is decoded:

1. size: at most :data:`MAX_IMAGE_BYTES` (Voila's websocket limit is 10 MiB anyway);
2. type by the leading bytes (the decoder follows them, not the file name): PNG or JPEG only;
3. dimensions from the header with Pillow (milliseconds, no decoding): at most
   ``MAX_IMAGE_PIXELS`` pixels and 16384 px a side, so a 389 KB PNG claiming
   20000 x 20000 px (2.3 GB decoded) is refused in well under 50 ms;
4. decoding with ``cv2.imdecode``; ``None`` (a truncated or corrupt file) becomes an error.

``OPENCV_IO_MAX_IMAGE_PIXELS`` is set in the package ``__init__`` before cv2 is first imported,
as a second fence should a header lie about the size.
"""
from __future__ import annotations

import io
import os

import numpy as np

from . import MAX_IMAGE_PIXELS

MAX_IMAGE_BYTES = 8 * 1024 * 1024
MAX_SIDE_PX = 16384
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8\xff"


class ImageError(ValueError):
    """An image that cannot be used; the message is one plain sentence."""


def image_kind(data: bytes) -> str:
    """'png' or 'jpeg' from the leading bytes, or raise :class:`ImageError`."""
    if data.startswith(PNG_MAGIC):
        return "png"
    if data.startswith(JPEG_MAGIC):
        return "jpeg"
    raise ImageError("the file is not a PNG or JPEG image (its first bytes say otherwise)")


def image_size(data: bytes) -> tuple[int, int]:
    """(width_px, height_px) read from the header, without decoding the pixels.

    PNG: the IHDR chunk, which the format requires first; JPEG: Pillow's header parser.
    """
    if data.startswith(PNG_MAGIC):
        if len(data) < 24 or data[12:16] != b"IHDR":
            raise ImageError("the PNG file is truncated or corrupt (no image header)")
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(io.BytesIO(data)) as im:
            return int(im.size[0]), int(im.size[1])
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise ImageError(f"the image header cannot be read ({exc.__class__.__name__})") from None
    except Image.DecompressionBombError as exc:
        import re
        found = re.search(r"\((\d+) pixels\)", str(exc))
        claimed = f" ({int(found.group(1)):,} pixels)" if found else ""
        raise ImageError(f"the image claims more pixels than allowed{claimed}") from None


def decode_image(data: bytes, max_bytes: int = MAX_IMAGE_BYTES, max_pixels: int = MAX_IMAGE_PIXELS) -> np.ndarray:
    """Decode uploaded bytes into an RGB ``uint8`` array of shape (height, width, 3).

    Parameters
    ----------
    data : bytes
        The file's bytes, PNG or JPEG.
    max_bytes : int
        Largest accepted file, bytes.
    max_pixels : int
        Largest accepted width x height, pixels (checked from the header before decoding).

    Returns
    -------
    numpy.ndarray
        RGB image, uint8.

    Raises
    ------
    ImageError
        Empty, too large, not PNG/JPEG, a header claiming too many pixels, or truncated.
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ImageError(f"expected the image's bytes, got {type(data).__name__}")
    data = bytes(data)
    if not data:
        raise ImageError("the file is empty")
    if len(data) > max_bytes:
        raise ImageError(f"the file has {len(data) / 2**20:.1f} MB, more than the {max_bytes / 2**20:.0f} MB allowed")
    image_kind(data)
    w, h = image_size(data)
    if w < 1 or h < 1:
        raise ImageError(f"the image has no pixels ({w} x {h})")
    if w * h > max_pixels or max(w, h) > MAX_SIDE_PX:
        raise ImageError(f"the image claims {w} x {h} pixels, more than the {max_pixels:,} allowed")
    import cv2
    buf = np.frombuffer(data, dtype=np.uint8)
    try:
        # EXIF rotation would swap the sides the header promised; plans are read as drawn
        bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION)
    except cv2.error:
        bgr = None
    if bgr is None:
        raise ImageError("the image is truncated or corrupt and cannot be decoded")
    if bgr.shape[0] != h or bgr.shape[1] != w:
        raise ImageError("the image's header and its pixel data disagree")
    return np.ascontiguousarray(bgr[:, :, ::-1])


def load_image(path: str | os.PathLike, max_bytes: int = MAX_IMAGE_BYTES) -> np.ndarray:
    """Read an image file safely (see :func:`decode_image`); RGB uint8 array."""
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise ImageError(f"cannot read {os.fspath(path)!r}: {exc.strerror or exc}") from None
    if size > max_bytes:
        raise ImageError(f"the file has {size / 2**20:.1f} MB, more than the {max_bytes / 2**20:.0f} MB allowed")
    with open(path, "rb") as fh:
        return decode_image(fh.read(max_bytes + 1), max_bytes=max_bytes)
